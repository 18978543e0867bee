"""The printed summary and the files of the work-precision bench
(:mod:`stokes_cradle.runners.bench.work_precision`): per case, one row per line (engine,
loop, ladder) with its observed orders, its default point (cost, steps, errors, outcome)
and its finest point; the cheapest run of each engine within 1e-2 and 1e-3 of v_imp; and
the CSV tables and PNG diagrams (:mod:`stokes_cradle.runners.bench.wp_plots`).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

#: velocity tolerances (fraction of v_imp) of the "cheapest run within" lines
TARGETS = (1e-2, 1e-3)


def _e(v) -> str:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return "-"
    return "-" if not math.isfinite(v) else ("0" if v == 0 else f"{v:.1e}")


def _p(v) -> str:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return "-"
    return f"{v:.2f}" if math.isfinite(v) else "-"


def _table(headers, rows) -> list[str]:
    widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(headers)]
    fmt = lambda cells: "  " + "  ".join(c.ljust(widths[k]) if k < 2 else c.rjust(widths[k])  # noqa: E731
                                          for k, c in enumerate(cells))
    return [fmt(headers), "  " + "  ".join("-" * w for w in widths)] + [fmt(r) for r in rows]


def summary(df) -> list[str]:
    """The printed tables, one per case."""
    if not len(df):
        return ["  (no points)"]
    lines = []
    for case, g in df.groupby("case", sort=False):
        lines.append("")
        lines.append(f"== {case}: {g['title'].iloc[0]} (ref. outcome {g['ref_outcome'].iloc[0]})")
        rows = []
        for (engine, kernel, ladder), line in g.groupby(["engine", "kernel", "ladder"], sort=False):
            ok = line[line["status"] == "ok"]
            bad = len(line) - len(ok)
            d = ok[ok["is_default"] == True]  # noqa: E712
            d = d.iloc[0] if len(d) else None
            fin = ok.sort_values("step").iloc[0] if len(ok) else None
            orders = "/".join(_p(line[c].iloc[0]) if c in line else "-"
                              for c in ("order_velocity", "order_e", "order_theta_R") if c in line)
            rows.append([f"{engine}" + ("" if kernel == "-" else f" [{kernel}]"), ladder,
                         f"{len(ok)}" + (f"+{bad}!" if bad else ""), orders or "-",
                         "-" if d is None else f"{d['cpu_s'] * 1e3:.1f}", "-" if d is None else f"{int(d['steps'])}",
                         "-" if d is None else _e(d["err_velocity"]), "-" if d is None else _e(d["err_e"]),
                         "-" if d is None else _e(d.get("err_theta_R")),
                         "-" if d is None else (str(d["outcome"]) + ("" if d["outcome_ok"] else " (wrong)")),
                         "-" if fin is None else _e(fin["err_velocity"]),
                         "-" if fin is None else f"{fin['cpu_s']:.3g}"])
        lines += _table(["engine", "ladder", "pts", "order v/e/th", "dflt ms", "steps", "err v", "err e",
                         "err th", "outcome", "finest err v", "cpu s"], rows)
        for target in TARGETS:
            best = []
            run = g[(g["status"] == "ok") & (g["group"] != "theory") & (g["outcome_ok"] == True)  # noqa: E712
                    & (g["err_velocity"] <= target)]
            for (engine, kernel), e in run.groupby(["engine", "kernel"], sort=False):
                r = e.sort_values("cpu_s").iloc[0]
                best.append(f"{engine}" + ("" if kernel == "-" else f" [{kernel}]")
                            + f" {r['ladder']}={r['value']:g} ({r['cpu_s'] * 1e3:.0f} ms, {int(r['steps'])} steps)")
            lines.append(f"  cheapest within {target:g} v_imp (right outcome): " + ("; ".join(best) or "none"))
        failed = g[g["status"] != "ok"]
        for _, r in failed.iterrows():
            lines.append(f"  {r['status']}: {r['engine']} {r['ladder']}={r['value']:g}: {r['note']}")
    if "est_velocity" not in df or df["est_velocity"].isna().all():
        lines.append("")
        lines.append("  no run carried an accuracy estimate (RunResult.accuracy): the estimate-vs-error diagram "
                     "is drawn when it does")
    return lines


def write(df, out: Path, plots: bool = True) -> list[Path]:
    """work_precision.csv (every point), work_precision_orders.csv (every line's order),
    references.json, and the PNG diagrams: <case>.png per case, accuracy.png (estimates
    against true errors, when runs carry them), defaults.png."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    table = out / "work_precision.csv"
    df.drop(columns=[c for c in ("title",) if c in df]).to_csv(table, index=False, float_format="%.6g")
    paths.append(table)
    orders = df.attrs.get("orders")
    if orders is not None and len(orders):
        p = out / "work_precision_orders.csv"
        orders.to_csv(p, index=False, float_format="%.4g")
        paths.append(p)
    refs = out / "references.json"
    refs.write_text(json.dumps({"load_1min": df.attrs.get("load"), "repeats": df.attrs.get("repeats"),
                                "titles": dict(zip(df["case"], df["title"])) if "title" in df else {},
                                "cases": df.attrs.get("references", {})}, indent=1, default=str))
    paths.append(refs)
    if not plots or not len(df):
        return paths
    return paths + plot_all(df, orders, out)


def replot(out: Path) -> list[Path]:
    """The diagrams again from a written report (work_precision.csv,
    work_precision_orders.csv, references.json in ``out``), without running anything: for
    a change of the figures' style.  A table written before the ladders' labels were kept
    in it gets them from the ladder definitions."""
    import pandas as pd

    from stokes_cradle.runners.bench.wp_cases import NATIVE_LADDER, OTHER_LADDER_LABELS, RIG_LADDERS, THEORY_LADDERS

    out = Path(out)
    df = pd.read_csv(out / "work_precision.csv")
    refs = json.loads((out / "references.json").read_text())
    df["title"] = df["case"].map(refs.get("titles", {})).fillna(df["case"])
    if "ladder_label" not in df:
        labels = {n: lad.label for n, lad in {**RIG_LADDERS, **THEORY_LADDERS}.items()}
        labels.update({NATIVE_LADDER.name: NATIVE_LADDER.label, **OTHER_LADDER_LABELS})
        df["ladder_label"] = df["ladder"].map(labels).fillna(df["ladder"])
    orders_path = out / "work_precision_orders.csv"
    orders = pd.read_csv(orders_path) if orders_path.exists() else None
    load = refs.get("load_1min")
    return plot_all(df, orders, out, load=load, repeats=refs.get("repeats"))


def plot_all(df, orders, out: Path, load=None, repeats=None) -> list[Path]:
    """<case>.png per case, accuracy.png and defaults.png (:mod:`stokes_cradle.runners.bench.wp_plots`)."""
    from stokes_cradle.runners.bench.wp_plots import plot_accuracy, plot_case, plot_defaults

    load = df.attrs.get("load") if load is None else load
    repeats = df.attrs.get("repeats") if repeats is None else repeats
    paths = []

    for case, g in df.groupby("case", sort=False):
        o = orders[orders["case"] == case] if orders is not None and len(orders) else None
        paths.append(plot_case(g, o, out / f"{case}.png", load=load, repeats=repeats))
    for fn, name in ((plot_accuracy, "accuracy.png"), (plot_defaults, "defaults.png")):
        p = fn(df, out / name)
        if p is not None:
            paths.append(p)
    return paths
