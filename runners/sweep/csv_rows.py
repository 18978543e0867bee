"""A sweep's rows written as CSV without pandas: the same bytes as the DataFrame's
``to_csv`` (:func:`stokes_cradle.runners.sweep.table.to_frame`, then ``to_csv(index=False)``).

``cradle sweep ... --out FILE.csv`` needs no DataFrame: importing pandas costs a fresh
process ~0.4 s beyond numpy (more than the issue-22 sweep's 240 points on two threads), so the command
line writes its CSV here and the Python API (``sc.sweep``, which returns a DataFrame)
goes on building one.  What pandas does to a column is restated per column: a column of
ints only is written as ints, ints with a missing value (None or NaN) or mixed with floats
as floats (``repr``: ``3.0``, ``1e-05``), a column of bools only as ``True``/``False``,
anything else value by value with ``str``; a missing value is an empty field; quoting is
the csv module's minimal quoting, as pandas'.  ``tests/test_sweep_csv.py`` checks the bytes
against pandas' on real sweeps.
"""
from __future__ import annotations

import csv
import math
import numbers
from pathlib import Path
from typing import Iterable

from stokes_cradle.runners.sweep.table import LEAD, order_columns


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _kind(v) -> str:
    if isinstance(v, bool) or type(v).__name__ == "bool_":
        return "bool"
    if isinstance(v, numbers.Integral):
        return "int"
    if isinstance(v, numbers.Real):
        return "float"
    return "other"


def _column_writer(values: list):
    """The function that writes one value of this column as pandas writes its dtype."""
    present = [v for v in values if not _missing(v)]
    kinds = {_kind(v) for v in present}
    gaps = len(present) < len(values)
    if present and kinds <= {"int", "float"} and ("float" in kinds or gaps):
        return lambda v: "" if _missing(v) else repr(float(v))  # float64
    return lambda v: "" if _missing(v) else str(v)  # int64, bool, text and object columns


def ordered(rows: list[dict], inputs: Iterable[str] = (), engines: Iterable[str] = ()) -> tuple[list[str], list[dict]]:
    """(columns, rows) in the table's order: rows by (point, engine order), stable;
    columns in the order of first appearance in ``rows`` as given, then
    :func:`order_columns`'s."""
    seen: dict[str, None] = {}
    for r in rows:  # (the rows as computed: pandas collects the keys before it sorts)
        seen.update(dict.fromkeys(r))
    order = {e: i for i, e in enumerate(engines)}
    rows = sorted(rows, key=lambda r: (r["point"], order.get(r["engine"], len(order))))
    return order_columns(seen if rows else LEAD, inputs), rows


def write_csv(rows: list[dict], path: Path, inputs: Iterable[str] = (), engines: Iterable[str] = ()) -> None:
    """Write ``rows`` to ``path`` atomically (``PATH.part``, then moved into place), the
    bytes of ``to_frame(rows, inputs, engines).to_csv(path, index=False)``."""
    columns, rows = ordered(rows, inputs, engines)
    writers = [_column_writer([r.get(c) for r in rows]) for c in columns]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow(columns)
        for r in rows:
            out.writerow([w(r.get(c)) for c, w in zip(columns, writers)])
    tmp.replace(path)


def outcome_counts(rows: list[dict]) -> dict[str, int]:
    """{outcome word: rows}, the most frequent first (a row without an outcome not counted),
    as ``df['outcome'].value_counts()``."""
    counts: dict[str, int] = {}
    for r in rows:
        word = r.get("outcome")
        if not _missing(word):
            counts[str(word)] = counts.get(str(word), 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))
