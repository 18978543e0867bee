"""Rows and columns of a sweep table: one row per point and engine.

Columns, in order (units in :func:`unit_of`; SI except angles in degrees):

- ``point`` (the grid number, :mod:`stokes_cradle.runners.sweep.grid`), ``engine``;
- the inputs: every ``--vary`` axis and ``--set`` value under its parameter name, and
  ``preset``;
- ``status`` ('ok'; 'invalid' for a combination of values the scene refuses; 'unstable'
  for a rig run that stopped unstable, with its partial result; 'failed' for any other
  error) and ``error`` (the one-line reason, else empty);
- ``outcome`` (the README glossary's word) and ``settled`` (rig engines: False when the
  run stopped at its time limit, so the outcome is only the state there; None for the
  theory);
- velocities after the collision, ``v1x v1y v1z v2x ...`` (m/s, sphere 1 = the striker);
- restitution: for one-pair scenes (wet-pair, oblique-*) ``e_w``, ``e_n``, ``theta_R``
  (deg), for the three-sphere scenes with the pair appended (``e_w12``, ``e_w23``,
  ``e12``, ``e_norm23``, ...);
- numbers ``St``, ``St_n``, ``Ca``, ``Re``, ``Ce`` (-), except one that an input column
  already names (an oblique scene's input ``St`` is the normal St_n);
- the accuracy record of the run (``RunResult.accuracy``, a dict or None) flattened to
  ``acc.KEY`` / ``acc.KEY.SUBKEY`` columns (lists and other values as JSON text);
- ``steps``, ``sim_time`` (s), ``wall_s`` (s; for a vectorised theory batch, the batch's
  wall time shared equally among its points), ``method`` (how the theory computed it),
  ``scene``, ``version`` (the package's), ``sweep_id``, ``axes`` (the varied names,
  comma-joined: what plots use to find neighbouring points) and ``inputs`` (every input
  column: the axes and the --set values).
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable, Mapping

from stokes_cradle.scenes.params import UsageError

#: scenes with a single pair '12': restitution columns carry no pair suffix
SINGLE_PAIR_SCENES = ("wet-pair", "oblique-pendulum", "oblique-free")
#: RunResult restitution keys -> column stems
RESTITUTION_NAMES = {"e_w": "e_w", "e_n": "e_n", "theta_R_deg": "theta_R", "e": "e", "e_norm": "e_norm"}
NUMBER_NAMES = ("St", "St_n", "Ca", "Re", "Ce")
#: columns whose values differ between two runs of the same point (not compared by tests)
TIMING_COLUMNS = ("wall_s",)
LEAD = ("point", "engine")

_RESULT_UNITS = {
    "e_w": "-", "e_n": "-", "theta_R": "deg", "e": "-", "e_norm": "-", "St": "-", "St_n": "-", "Ca": "-",
    "Re": "-", "Ce": "-", "steps": "-", "sim_time": "s", "wall_s": "s", "string_share": "-",
}


def package_version() -> str:
    from stokes_cradle.runners.version import __version__

    return __version__


def unit_of(column: str, scene: str | None = None) -> str:
    """The unit of a sweep column (for axis labels): a parameter's declared unit, a result's
    (m/s for velocities, deg for theta_R), '-' for dimensionless, '' if unknown."""
    base = column
    for suffix in ("12", "23", "13"):
        if column.endswith(suffix) and column[:-2] in _RESULT_UNITS:
            base = column[:-2]
    if base in _RESULT_UNITS:
        return _RESULT_UNITS[base]
    if len(column) == 3 and column[0] == "v" and column[1].isdigit() and column[2] in "xyz":
        return "m/s"
    if scene is not None:
        from stokes_cradle.scenes.catalog import SCENES

        sdef = SCENES.get(scene)
        if sdef is not None:
            for p in sdef.params:
                if p.name == column:
                    return p.unit
    return ""


def label_of(column: str, scene: str | None = None) -> str:
    """``NAME (UNIT)`` for an axis label."""
    unit = unit_of(column, scene)
    name = "St (= St_n, normal)" if column == "St" and scene and scene.startswith("oblique") else column
    return f"{name} ({unit})" if unit else name


#: exact types taken as they are (the fast path of _flatten: the typing.Mapping test costs ~1 us a value)
_PLAIN_TYPES = frozenset((type(None), bool, int, float, str))


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    t = type(value)
    if t in _PLAIN_TYPES:
        out[prefix] = value
    elif t is dict:  # (the record's dicts; any other Mapping takes the general test below)
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif value is None or isinstance(value, (bool, int, float, str)):
        out[prefix] = value
    elif isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        out[prefix] = value.item()
    else:
        from stokes_cradle.runners.json_clean import jsonable

        out[prefix] = json.dumps(jsonable(value))


def flatten_accuracy(accuracy: Mapping[str, Any] | None) -> dict[str, Any]:
    """``RunResult.accuracy`` -> ``acc.KEY[.SUBKEY]`` columns ({} for None)."""
    out: dict[str, Any] = {}
    if accuracy:
        _flatten("acc", accuracy, out)
    return out


def base_row(point: int, engine: str, inputs: Mapping[str, Any], preset: str | None, context: Mapping[str, Any]) -> dict:
    """The columns every row has, before its results: identity and inputs."""
    row = {"point": int(point), "engine": engine}
    row.update(inputs)
    row["preset"] = preset
    row["status"] = "ok"
    row["error"] = None
    row["scene"] = context["scene"]
    row["sweep_id"] = context["sweep_id"]
    row["axes"] = context["axes"]
    row["inputs"] = ",".join(inputs)
    row["version"] = context["version"]
    return row


def restitution_columns(scene: str, restitution: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    out = {}
    single = scene in SINGLE_PAIR_SCENES
    for pair, coefs in restitution.items():
        for key, value in coefs.items():
            stem = RESTITUTION_NAMES.get(key, key)
            out[stem if single else f"{stem}{pair}"] = None if value is None else float(value)
    return out


def velocity_columns(velocities: Mapping[str, Iterable[float]]) -> dict[str, float]:
    out = {}
    for name, vec in velocities.items():
        idx = name.rsplit("_", 1)[-1]
        for axis, value in zip("xyz", vec):
            out[f"v{idx}{axis}"] = float(value)
    return out


def result_row(row: dict, result, inputs: Mapping[str, Any]) -> dict:
    """Fill ``row`` (from :func:`base_row`) with a :class:`RunResult`'s outcome, velocities,
    restitution, numbers, accuracy and cost."""
    row["outcome"] = result.outcome
    settled = (result.extra or {}).get("settled")
    row["settled"] = bool(settled) if settled is not None else None
    row.update(velocity_columns(result.velocities))
    row.update(restitution_columns(result.scene, result.restitution))
    for name in NUMBER_NAMES:
        if name in result.numbers and name not in inputs:
            row[name] = float(result.numbers[name])
    row.update(flatten_accuracy(getattr(result, "accuracy", None)))
    row["steps"] = int(result.steps) if result.steps is not None else None
    row["sim_time"] = float(result.sim_time)
    row["wall_s"] = float(result.wall_s)
    row.setdefault("method", (result.extra or {}).get("method") if result.engine == "theory" else None)
    return row


def failed_row(row: dict, status: str, reason: str, partial=None, inputs: Mapping[str, Any] | None = None) -> dict:
    """A row for a point that did not give a result: its status word and one-line reason
    (and the partial result of an unstable run, if any)."""
    if partial is not None:
        result_row(row, partial, inputs or {})
    row["status"] = status
    row["error"] = (reason.strip().splitlines() or [""])[0][:500]
    row.setdefault("outcome", status)
    return row


# ------------------------------------------------------------------ DataFrames and files
def order_columns(columns: Iterable[str], inputs: Iterable[str]) -> list[str]:
    cols = list(dict.fromkeys(columns))
    first = [c for c in LEAD if c in cols] + [c for c in inputs if c in cols and c not in LEAD]
    tail = [c for c in ("steps", "sim_time", "wall_s", "method", "scene", "version", "sweep_id", "axes", "inputs") if c in cols]
    middle = [c for c in cols if c not in first and c not in tail]
    status = [c for c in ("preset", "status", "error", "outcome", "settled") if c in middle]
    acc = [c for c in middle if c.startswith("acc.")]
    rest = [c for c in middle if c not in status and c not in acc]
    return first + status + rest + acc + tail


def to_frame(rows: list[dict], inputs: Iterable[str] = (), engines: Iterable[str] = ()):
    """Rows -> a pandas DataFrame sorted by (point, engine order), columns in the order
    of the module docstring; object columns of mixed kinds become text so every file
    format can hold them."""
    import pandas as pd

    df = pd.DataFrame.from_records(rows) if rows else pd.DataFrame(columns=list(LEAD))
    if len(df):
        order = {e: i for i, e in enumerate(engines)}
        df["_eng"] = df["engine"].map(lambda e: order.get(e, len(order)))
        df = df.sort_values(["point", "_eng"], kind="stable").drop(columns="_eng").reset_index(drop=True)
    df = df[order_columns(df.columns, inputs)]
    for col in df.columns:
        if df[col].dtype == object:
            kinds = {type(v) for v in df[col] if v is not None and not (isinstance(v, float) and math.isnan(v))}
            if len(kinds) > 1 and not kinds <= {int, float}:
                df[col] = df[col].map(lambda v: None if v is None else str(v))
    return df


def table_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        return "parquet"
    if suffix == ".csv":
        return "csv"
    raise UsageError(f"sweep file {path}: the name must end in .parquet or .csv")


def write_table(df, path: Path) -> None:
    """Write atomically: to ``PATH.part``, then moved into place (a reader never sees half
    a table)."""
    fmt = table_format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    if fmt == "parquet":
        df.to_parquet(tmp, index=False)
    else:
        df.to_csv(tmp, index=False)
    tmp.replace(path)


def read_table(path: str | Path):
    """A sweep table (.parquet or .csv) as a DataFrame."""
    import pandas as pd

    path = Path(path)
    fmt = table_format(path)
    if not path.is_file():
        raise UsageError(f"sweep file {path} does not exist")
    if fmt == "parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path, keep_default_na=True)


def comparable(df, drop: Iterable[str] = TIMING_COLUMNS):
    """The table without its timing columns (what two runs of the same sweep share): those
    named in ``drop`` and the accuracy record's (``acc.cost.*wall_s``)."""
    return df.drop(columns=[c for c in df.columns if c in drop or (c.startswith("acc.cost.") and "wall_s" in c)])
