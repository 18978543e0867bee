"""Work-precision diagrams: what an accuracy costs on each engine, at hard points
(``cradle bench --work-precision``; issue 14).

For every case of :mod:`stokes_cradle.runners.bench.wp_cases` (a scene at a hard point) and
every engine that runs it, each ladder of numerical settings is run from coarse to fine;
each point's cost (CPU time of the whole run, ``time.process_time``, the minimum over
``repeats`` runs; the wall time's minimum is kept beside it) and steps are put against its
errors relative to the case's converged reference
(:mod:`stokes_cradle.runners.bench.wp_reference`): velocities (fraction of v_imp), the
restitution coefficient (e_w, e_n or e_norm), theta_R (deg) and whether the outcome word is
right.  Lines (one per case, engine, loop and ladder):

- MuJoCo (each loop, ``kernel=``, where the run loop offers a choice): the uniform ladder
  (every resolution setting scaled by h), one ladder per setting that matters at the case
  (``gap_fraction``, ``film_steps``, ``rebound_window``, ``rotation_step``,
  ``contact_steps``, ``event_tolerance``, ``dt_free``), and fixed steps;
- PyBullet: the uniform ladder (it takes the same steps as MuJoCo; its cost differs);
- the native baselines: their free-flight step ``dt_free`` (they take it throughout);
- the theory: its own tolerances (oblique solve_ivp rtol and batch eta, the dry chain's
  rtol, the wet pair's ODE rtol) against its tight reference; the Stokes's cradle theory
  has none (a series of closed-form binary collisions: one point, a different model);
- verified runs (when runs carry an accuracy record, ``RunResult.accuracy``): the default
  settings at a ladder of ``tol``, the whole refine loop's cost against the reported
  answer's true error; their estimates are drawn against their true errors.

The observed order of each line is the least-squares slope of log error against log step
parameter (the ladder's value; 1/contact_steps; h), over the points on the right outcome
above three times the reference's uncertainty.  :func:`run` returns the table as a pandas
DataFrame (``attrs['orders']`` the orders, ``attrs['references']`` the references) and
writes ``work_precision.csv``, ``work_precision_orders.csv`` and the PNG diagrams
(:mod:`stokes_cradle.runners.bench.wp_plots`) to ``out``.
"""
from __future__ import annotations

import inspect
import json
import math
import os
import time
from pathlib import Path

from stokes_cradle.runners.bench.wp_cases import (NATIVE_LADDER, OTHER_LADDER_LABELS, RIG_LADDERS, THEORY_LADDERS, Case, Ladder,
                                                  case_values, select)
from stokes_cradle.runners.bench.wp_reference import errors, published_check, reference, theory_reference

ENGINES = ("theory", "mujoco", "pybullet", "mujoco-native", "pybullet-native")
KINDS = {"velocity": "err_velocity", "e": "err_e", "theta_R": "err_theta_R"}
#: the tolerance ladder of verified runs (``--tol``: velocities, restitution, theta_R)
TOLS = (3e-2, 1e-2, 3e-3, 1e-3)
DEFAULT_TOL = 1e-2
#: errors below this are round-off (plotted at this floor)
ERROR_FLOOR = 1e-13


class _Sizes:
    def __init__(self, quick: bool, repeats: int | None):
        self.quick = quick
        self.repeats = repeats if repeats is not None else (1 if quick else 3)
        self.max_point_s = 1.5 if quick else 20.0  # a ladder stops descending after a point this dear (CPU s)
        self.repeat_below_s = 0.5 if quick else 5.0  # dearer points are measured once
        #: (case, engine, kernel, ladder) lines whose first call has been made: the first call
        #: of a line pays one-time costs (a lazy import such as scipy's ODE solvers, the first
        #: model build), so with one repeat it is made once untimed
        self.warm: set = set()


def kernels() -> tuple:
    """The run loops a rig run can take (``kernel=`` of the run loop when it has one)."""
    from stokes_cradle.runners.rig.run_loop import run as run_rig

    return ("compiled", "python") if "kernel" in inspect.signature(run_rig).parameters else (None,)


def verify_supported() -> bool:
    """True when rig runs can verify themselves (``execute(..., tol=)`` and the accuracy record)."""
    from stokes_cradle.runners.run_spec import execute

    return "tol" in inspect.signature(execute).parameters


# ------------------------------------------------------------------ one point
def _rig_call(spec, engine, settings, kernel):
    from stokes_cradle.runners.rig.run_loop import run as run_rig

    kw = {"kernel": kernel} if kernel is not None else {}
    return lambda: run_rig(spec, engine, settings, **kw)


def _verified_call(spec, engine, tol, kernel):
    from stokes_cradle.runners.run_spec import execute

    kw = {"kernel": kernel} if kernel is not None else {}
    return lambda: execute(spec, engine, None, tol=tol, **kw)


def _theory_call(case: Case, spec, ladder: str, value):
    if ladder in ("ivp_rtol", "batch_eta"):
        from stokes_cradle.runners.theory.oblique import oblique_theory

        return (lambda: oblique_theory(spec, method="ivp", rtol=value)) if ladder == "ivp_rtol" else (
            lambda: oblique_theory(spec, method="batch", eta=value))
    if ladder == "chain_rtol":
        from stokes_cradle.runners.theory.newtons import newtons_cradle_theory

        return lambda: newtons_cradle_theory(spec, rtol=value)
    if ladder == "ode_rtol":
        from stokes_cradle.runners.theory.wet_pair import wet_pair_ode

        return lambda: wet_pair_ode(spec, rtol=value)
    from stokes_cradle.runners.theory import run_theory

    return lambda: run_theory(spec)


def _measure(fn, sz: _Sizes, line=None):
    """(result, min CPU s, min wall s, repeats) over the repeats (one if the first is dear);
    with a single repeat, the first point of a ``line`` is run once untimed before."""
    best_cpu = best_wall = math.inf
    result, n = None, 0
    if sz.repeats <= 1 and line is not None and line not in sz.warm:
        sz.warm.add(line)
        fn()
    for k in range(max(1, sz.repeats)):
        c, w = time.process_time(), time.perf_counter()
        result = fn()
        best_cpu, best_wall = min(best_cpu, time.process_time() - c), min(best_wall, time.perf_counter() - w)
        n += 1
        if best_cpu > sz.repeat_below_s:
            break
    return result, best_cpu, best_wall, n


def _accuracy_fields(result, case: Case) -> dict:
    acc = getattr(result, "accuracy", None)
    if not isinstance(acc, dict) or not acc.get("estimated"):
        return {}
    per_pair = acc.get("per_pair") or {}
    est_e = [v.get(case.e_key) for v in per_pair.values() if isinstance(v, dict) and v.get(case.e_key) is not None]
    cost = acc.get("cost") or {}
    return {"est_velocity": acc.get("velocity_error"), "est_e": max(est_e) if est_e else acc.get("restitution_error"),
            "est_theta_R": acc.get("theta_R_error_deg"), "converged": acc.get("converged"),
            "acc_method": acc.get("method"), "acc_levels": len(acc.get("levels") or []) or None,
            "acc_steps": cost.get("steps")}


def _loop_used(result, asked: str) -> dict:
    """The loop that took the run's steps (``extra['kernel']``: the loop and how many steps
    it took compiled), where the run loop says."""
    k = (result.extra or {}).get("kernel")
    if isinstance(k, dict):
        return {"kernel_used": k.get("loop", asked), "compiled_steps": k.get("compiled_steps")}
    return {"kernel_used": k or asked}


def _point(case, spec, ref, engine, kernel, ladder: Ladder, value, fn, sz, group) -> dict:
    row = {"case": case.name, "scene": case.scene, "preset": case.preset, "title": case.title, "e_key": case.e_key,
           "engine": engine,
           "kernel": kernel or ("python" if engine in ("mujoco", "pybullet") else "-"), "group": group,
           "ladder": ladder.name, "ladder_label": ladder.label, "unit": ladder.unit, "value": value,
           "step": ladder.step(value), "is_default": ladder.default is not None and math.isclose(value, ladder.default),
           "reference": ref.source, "ref_outcome": ref.outcome, "load_1min": os.getloadavg()[0],
           **{f"ref_unc_{k}": ref.uncertainty.get(k) for k in KINDS}}
    try:
        r, cpu, wall, n = _measure(fn, sz, (case.name, engine, kernel, ladder.name))
    except Exception as exc:  # noqa: BLE001 - a failed point is a row of the table, never the end of the bench
        kind = type(exc).__name__
        status = "unstable" if kind == "RunUnstable" else ("refused" if "ParameterError" in kind else "error")
        row.update(status=status, note=str(exc).splitlines()[0][:200] if str(exc) else kind, cpu_s=math.nan)
        return row
    row.update(status="ok", note="", cpu_s=cpu, wall_s=wall, repeats=n, steps=int(r.steps), outcome=r.outcome,
               **_loop_used(r, row["kernel"]), **errors(r, ref, case),
               **_accuracy_fields(r, case))
    if group == "verified" and row.get("acc_steps"):  # the cost of a verified run is every level's
        row.update(reported_steps=row["steps"], steps=int(row["acc_steps"]))
    return row


# ------------------------------------------------------------------ the lines of a case
def _values(ladder: Ladder, sz: _Sizes):
    return ladder.quick if sz.quick else ladder.values


def _rig_lines(case: Case, engine: str, sz: _Sizes):
    """(ladder, values) of a rig engine at the case."""
    if engine.endswith("-native"):
        return [(NATIVE_LADDER, _values(NATIVE_LADDER, sz))]
    lines = [(RIG_LADDERS["uniform"], _values(RIG_LADDERS["uniform"], sz))]
    if engine == "mujoco" and not sz.quick:
        lines += [(RIG_LADDERS[name], RIG_LADDERS[name].values) for name in case.ladders]
        if case.fixed:
            lines.append((Ladder("fixed", OTHER_LADDER_LABELS["fixed"], "s", tuple(case.fixed), (), None), tuple(case.fixed)))
    return lines


def _ladder_settings(ladder: Ladder, value):
    if ladder.name == "fixed":
        from stokes_cradle.runners.rig.dt_policy import NumericalSettings

        return NumericalSettings(policy="fixed", dt=value, max_steps=int(1e8))
    return ladder.settings(value)


def _run_case(case: Case, engines, sz: _Sizes, say) -> tuple[list, dict]:
    import stokes_cradle as sc

    values = case_values(case)
    spec = sc.resolve(case.scene, case.preset, **values)
    rows, refs = [], {}
    ref = reference(case, spec, sz.quick)
    refs["engines"] = ref
    say(f"  reference: {ref.source}: {ref.outcome}, CPU {ref.cost_s:.2f} s; own uncertainty "
        + ", ".join(f"{k} {v:.1e}" for k, v in ref.uncertainty.items() if isinstance(v, float))
        + ("" if ref.uncertainty.get("outcome_stable", True) else "; OUTCOME NOT STABLE"))
    line = published_check(case, ref)
    if line:
        say("  " + line)
    for engine in engines:
        if engine == "theory":
            th_ref = ref if case.reference != "rig" else None
            for name in case.theory:
                if name == "model":
                    lad = Ladder("model", OTHER_LADDER_LABELS["model"], "-", (0.0,), (0.0,), 0.0)
                    rows.append(_point(case, spec, ref, "theory", None, lad, 0.0,
                                       _theory_call(case, spec, "model", None), sz, "theory"))
                    continue
                if th_ref is None:
                    th_ref = theory_reference(case, spec)
                    refs["theory"] = th_ref
                    say(f"  theory reference: {th_ref.source}: {th_ref.outcome}; own uncertainty "
                        + ", ".join(f"{k} {v:.1e}" for k, v in th_ref.uncertainty.items() if isinstance(v, float)))
                lad = THEORY_LADDERS[name]
                for v in _values(lad, sz):
                    rows.append(_point(case, spec, th_ref, "theory", None, lad, v, _theory_call(case, spec, name, v),
                                       sz, "theory"))
            if case.reference == "closed-form":  # the closed form's own cost: a run with no error
                lad = Ladder("closed_form", OTHER_LADDER_LABELS["closed_form"], "-", (0.0,), (0.0,), 0.0)
                rows.append(_point(case, spec, ref, "theory", None, lad, 0.0, _theory_call(case, spec, "model", None),
                                   sz, "theory"))
            continue
        loops = kernels() if engine in ("mujoco", "pybullet") else (None,)
        for kernel in loops:
            _rig_call(spec, engine, None, kernel)()  # warm-up (imports, first model compile): not timed
            lines = _rig_lines(case, engine, sz) if kernel in (None, loops[0]) else [
                (RIG_LADDERS["uniform"], _values(RIG_LADDERS["uniform"], sz))]
            for lad, vals in lines:
                for v in vals:
                    row = _point(case, spec, ref, engine, kernel, lad, v,
                                 _rig_call(spec, engine, _ladder_settings(lad, v), kernel), sz, "run")
                    rows.append(row)
                    if row.get("cpu_s", 0.0) > sz.max_point_s:
                        break  # finer points would cost more still
            if verify_supported() and not engine.endswith("-native") and kernel in (None, loops[0]):
                if engine == "pybullet" and sz.quick:
                    continue
                lad = Ladder("verified", OTHER_LADDER_LABELS["verified"], "-", TOLS, (DEFAULT_TOL,), DEFAULT_TOL)
                for t in _values(lad, sz):
                    rows.append(_point(case, spec, ref, engine, kernel, lad, t, _verified_call(spec, engine, t, kernel),
                                       sz, "verified"))
    return rows, refs


# ------------------------------------------------------------------ orders
def observed_orders(df):
    """One row per line (case, engine, kernel, ladder) and error kind: the least-squares
    slope p of log(error) against log(step) over the points on the right outcome above
    3x the reference's uncertainty (at least 3 points; else NaN), and the points used."""
    import numpy as np
    import pandas as pd

    out = []
    ok = df[(df["status"] == "ok") & df["ladder"].isin(list(RIG_LADDERS) + ["fixed", "native_dt"]
                                                          + list(THEORY_LADDERS))]
    for key, g in ok.groupby(["case", "engine", "kernel", "ladder"], sort=False):
        for kind, col in KINDS.items():
            if col not in g or g[col].isna().all():
                continue
            unc = g[f"ref_unc_{kind}"].fillna(0.0).astype(float) if f"ref_unc_{kind}" in g else 0.0
            floor = np.maximum(3.0 * unc, ERROR_FLOOR)
            use = g[(g["outcome_ok"] == True) & (g[col].astype(float) > floor) & (g["step"] > 0)]  # noqa: E712
            p = math.nan
            if len(use) >= 3 and use["step"].nunique() >= 3:
                p = float(np.polyfit(np.log(use["step"].astype(float)), np.log(use[col].astype(float)), 1)[0])
            out.append({"case": key[0], "engine": key[1], "kernel": key[2], "ladder": key[3], "kind": kind,
                        "order": p, "points": int(len(use))})
    return pd.DataFrame(out, columns=["case", "engine", "kernel", "ladder", "kind", "order", "points"])


# ------------------------------------------------------------------ the bench
def run(scenes=None, engines=None, quick: bool = False, out: str | Path | None = None, repeats: int | None = None,
        plots: bool = True, say=print):
    """Run the work-precision bench and return its table (pandas DataFrame, one row per
    point; ``attrs['orders']`` the observed orders, ``attrs['references']`` each case's
    references, ``attrs['load']`` the load average before and after).  ``scenes``: scene or
    case names (default all cases; ``quick``: the quick subset); ``engines``: a subset of
    :data:`ENGINES`; ``quick``: short ladders, one repeat, cheap references (about a
    minute on 2 cores); ``out``: a folder for the CSV tables and the PNG diagrams (None:
    nothing written); ``repeats``: runs per point (min of their CPU times; default 3, quick
    1); ``plots``: draw the PNGs (needs matplotlib, the [plots] extra)."""
    import pandas as pd

    from stokes_cradle.scenes.params import UsageError

    engines = list(engines) if engines else list(ENGINES)
    for e in engines:
        if e not in ENGINES:
            raise UsageError(f"option --engine={e!r} is not allowed: one of {', '.join(ENGINES)}")
    cases = select(scenes, quick)
    sz = _Sizes(quick, repeats)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    say(f"work-precision ({'quick' if quick else 'full'}): {len(cases)} case(s), engines {', '.join(engines)}; "
        f"loops {', '.join(k or 'python (the only one)' for k in kernels())}; verified runs "
        f"{'yes' if verify_supported() else 'no (no accuracy record on this version)'}; cost = CPU time "
        f"(process_time), min of {sz.repeats}; load average {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f}")
    rows, refs = [], {}
    for case in cases:
        say(f"== {case.name}: {case.title}: {case.why}")
        c0 = time.perf_counter()
        r, rf = _run_case(case, [e for e in engines if e != "theory" or case.theory or case.reference == "closed-form"],
                          sz, say)
        rows += r
        refs[case.name] = {k: dict(v.__dict__) for k, v in rf.items()}
        say(f"  ({len(r)} points, {time.perf_counter() - c0:.1f} s)")
    df = pd.DataFrame(rows)
    orders = observed_orders(df) if len(df) else pd.DataFrame()
    if len(df) and len(orders):
        piv = orders.pivot_table(index=["case", "engine", "kernel", "ladder"], columns="kind", values="order",
                                 aggfunc="first").reset_index()
        piv.columns = [f"order_{c}" if c in KINDS else c for c in piv.columns]
        df = df.merge(piv, on=["case", "engine", "kernel", "ladder"], how="left")
    load1 = os.getloadavg()
    df.attrs.update(orders=orders, references=refs,
                    load=(load0[0], load1[0]), quick=quick, repeats=sz.repeats)
    from stokes_cradle.runners.bench.wp_report import summary

    for line in summary(df):
        say(line)
    say(f"work-precision done in {time.perf_counter() - t0:.1f} s; load average {load0[0]:.1f} -> {load1[0]:.1f}")
    if out is not None:
        from stokes_cradle.runners.bench.wp_report import write

        for path in write(df, Path(out), plots=plots):
            say(f"  wrote {path}")
    return df


def cli_bench(args) -> int:
    """``cradle bench --work-precision [--scene S ...] [--engine E ...] [--quick] [--out DIR]
    [--json]``: the bench, its tables and diagrams written to ``--out`` (default
    ./work-precision).  With ``--json`` the printed lines go to stderr and stdout gets one
    ``stokes-cradle/bench/1`` record whose one section holds the table.  Returns 0, or 1
    if a point failed with an error (a run that stops unstable or is refused is a result,
    not a failure)."""
    import sys

    from stokes_cradle.scenes.params import UsageError

    if not args.work_precision:
        raise UsageError("options --scene, --engine and --out belong to --work-precision "
                         "(cradle bench --work-precision --scene S --engine E --out DIR)")
    if args.smoke or args.sections:
        raise UsageError("option --work-precision takes --quick, --scene, --engine and --out, not --smoke or --sections")
    lines: list[str] = []

    def say(line=""):
        lines.append(str(line))
        print(line, file=sys.stderr if args.json else sys.stdout, flush=True)

    t0 = time.perf_counter()
    df = run(args.scene, args.engine, args.quick, args.out or "work-precision", say=say)
    failures = int((df["status"] == "error").sum()) if len(df) else 0
    if args.json:
        from stokes_cradle.runners.json_out import bench_record

        cols = [str(c) for c in df.columns]
        table = {"headers": cols, "rows": [["" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
                                            for v in row] for row in df.itertuples(index=False)]}
        section = {"id": "work-precision", "title": "work-precision: error against cost at hard points",
                   "wall_s": time.perf_counter() - t0, "lines": lines, "tables": [table]}
        print(json.dumps(bench_record("quick" if args.quick else "full", [section], failures, time.perf_counter() - t0)))
    return 1 if failures else 0
