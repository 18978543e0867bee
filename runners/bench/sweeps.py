"""``cradle bench`` section g: sweep points per second, per engine and executor, side by side.

Three maps, each run as a full ``cradle sweep`` (journal, table written to a temporary
folder) in-process (1 worker), on the local process pool (``--workers`` = the cores) and
on a Dask LocalCluster with as many single-threaded workers (started once, its start-up
time printed apart; the pool's start-up is inside its wall time):

- the theory's wet pair, e_w over St and x0 (10^4 points; closed form, vectorised);
- the theory's oblique pendulum, outcome over St_n and theta0 (10^3 points; batch
  integrator);
- MuJoCo's Stokes's cradle, outcome over v_imp and x_f,2-3 (10^3 points; one rig run each).

``quick`` uses a fifth of those sizes for the theory and a tenth for MuJoCo; ``smoke``
tiny ones, and only the wet pair on the pool and Dask (the suite's bench test).

Then issue 22's sweep, ``cradle sweep stokes-cradle --preset hmu_cs_tk --engine mujoco
--vary v_imp=0.3:2.5:30 --vary mu=5:30:8 --workers N`` (240 points; ``quick`` v_imp in 10
values, 80 points; ``smoke`` 2 x 3 in-process), verified and ``--no-verify``, on every
executor: in-process with every swing stepped (``--no-share-swing``, the per-point path),
in-process, the pool, threads, Dask; the shared swings' rows are checked equal to the
per-point rows in the same run.  Every row starts with the rig-geometry memos and the
pooled steppers emptied (:func:`_forget_shared_set_up`).
Nothing is asserted about speed (the machine is
shared): read the ratios.
"""
from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path


def _maps(mode: str):
    f = {"full": 1.0, "quick": 0.2, "smoke": 0.005}[mode]
    fm = {"full": 1.0, "quick": 0.1, "smoke": 0.006}[mode]
    n_wet = max(2, round(100 * math.sqrt(f)))
    n_ob = max(2, round(math.sqrt(1000 * f)))
    n_mj = max(2, round(math.sqrt(1000 * fm)))
    return [
        ("theory wet-pair e_w(St, x0)", "wet-pair", "theory", "fig6.2",
         {"St": f"0.3:30:{n_wet}:log", "x0": f"100e-6:800e-6:{n_wet}"}),
        ("theory oblique outcome(St_n, theta0)", "oblique-pendulum", "theory", "fig6.2",
         {"St": f"0.05:3:{n_ob}:log", "theta0": f"0:80:{n_ob}"}),
        ("mujoco stokes-cradle outcome(v_imp, xf_23)", "stokes-cradle", "mujoco", "hmu_cs_tk",
         {"v_imp": f"0.5:2:{n_mj}", "xf_23": f"2e-5:2e-3:{n_mj}:log"}),
    ]


def _issue_map(mode: str) -> tuple[str, dict]:
    """(label, axes) of issue 22's sweep at this bench size (module docstring)."""
    n_v = {"full": 30, "quick": 10, "smoke": 2}[mode]
    n_mu = 8 if mode != "smoke" else 3
    return f"mujoco stokes-cradle outcome(v_imp, mu) {n_v}x{n_mu}", {"v_imp": f"0.3:2.5:{n_v}", "mu": f"5:30:{n_mu}"}


def _forget_shared_set_up() -> None:
    """Every row of the issue's sweep starts with the rig-geometry memos (the pendulum
    geometries, the sphere lines) and the pooled MuJoCo steppers emptied (docs/sweeps.md,
    "set-up shared between points"), since the rows run the same grid; the other memos (the
    scenes' parsed presets, a stepper's MJCF by template) stay, worth little."""
    from stokes_cradle.runners.engines import stepper_cache
    from stokes_cradle.scenes.rig_builder import clear_memos

    clear_memos()
    stepper_cache.clear()


def _issue_rows(sz, workers: int, dask_address, tmp: Path) -> list[list[str]]:
    """Issue 22's sweep on every executor, verified and not (module docstring)."""
    from stokes_cradle.runners.api import sweep
    from stokes_cradle.runners.sweep.table import comparable

    label, axes = _issue_map(sz.mode)
    executors = [("in-process, every swing stepped", dict(workers=1, share_swing=False)),
                 ("in-process", dict(workers=1))]
    if sz.mode != "smoke":
        executors += [(f"pool x{workers}", dict(workers=workers, executor="pool")),
                      (f"threads x{workers}", dict(workers=workers, executor="threads"))]
        if dask_address is not None:
            executors.append((f"dask LocalCluster x{workers}", dict(workers=workers, dask=dask_address)))
    rows = []
    for verify in (False, True):
        base = ref = None
        for k, (ex_label, kw) in enumerate(executors):
            path = tmp / f"issue22-{int(verify)}-{k}.parquet"
            _forget_shared_set_up()
            try:
                t, cpu = time.perf_counter(), time.process_time()
                df = sweep("stokes-cradle", axes, engine="mujoco", preset="hmu_cs_tk", out=path, verify=verify,
                           progress=False, **kw)
                wall, cpu = time.perf_counter() - t, time.process_time() - cpu
                same = comparable(df).equals(comparable(ref)) if ref is not None else None
                ref = df if ref is None else ref
                rate = len(df) / wall
                base = rate if base is None else base
                rows.append([label + (" verified" if verify else " --no-verify"), ex_label, f"{len(df):,}",
                             f"{int((df['status'] == 'ok').sum()):,}", f"{wall:.2f}",
                             f"{cpu:.2f}" if kw.get("workers") == 1 or kw.get("executor") == "threads" else "-",
                             f"{rate:,.0f}", f"{rate / base:.2f}x", "ref" if same is None else ("yes" if same else "NO")])
            except Exception as exc:  # noqa: BLE001 - a failed row never stops the bench
                rows.append([label, ex_label, "ERROR", f"{type(exc).__name__}: {str(exc)[:60]}", "", "", "", "", ""])
    return rows


def section_g(sz, out) -> None:
    from stokes_cradle.runners.api import sweep
    from stokes_cradle.runners.sweep.executors import default_workers

    workers = default_workers()
    cluster = None
    start_s = None
    try:
        from distributed import LocalCluster

        t = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=40)
        start_s = time.perf_counter() - t
    except ImportError:
        out("  (distributed not installed: pip install distributed (the dask extra) for the Dask rows)")
    except Exception as exc:  # noqa: BLE001
        out(f"  dask LocalCluster: ERROR {type(exc).__name__}: {str(exc)[:120]}")
    executors = [("in-process", 1, None), (f"pool x{workers}", workers, None)]
    if cluster is not None:
        executors.append((f"dask LocalCluster x{workers}", workers, cluster.scheduler_address))
    rows, issue = [], []
    try:
        with tempfile.TemporaryDirectory(prefix="cradle-bench-g-") as tmp:
            for label, scene, engine, preset, vary in _maps(sz.mode):
                base = None
                # smoke (tests): the theory wet pair on every executor, the other maps in-process only
                chosen = executors if sz.mode != "smoke" or scene == "wet-pair" else executors[:1]
                for k, (ex_label, n, address) in enumerate(chosen):
                    path = Path(tmp) / f"{scene}-{engine}-{k}.parquet"
                    try:
                        t = time.perf_counter()
                        df = sweep(scene, vary, engine=engine, preset=preset, out=path, workers=n, dask=address,
                                   progress=False)
                        wall = time.perf_counter() - t
                        ok = int((df["status"] == "ok").sum())
                        rate = len(df) / wall
                        base = rate if base is None else base
                        rows.append([label, ex_label, f"{len(df):,}", f"{ok:,}", f"{wall:.2f}", f"{rate:,.0f}" if rate >= 100
                                     else f"{rate:.3g}", f"{rate / base:.2f}x"])
                    except Exception as exc:  # noqa: BLE001 - a failed row never stops the bench
                        rows.append([label, ex_label, "ERROR", f"{type(exc).__name__}: {str(exc)[:60]}", "", "", ""])
            issue = _issue_rows(sz, workers, cluster.scheduler_address if cluster is not None else None, Path(tmp))
    finally:
        if cluster is not None:
            cluster.close()
    from stokes_cradle.runners.bench.tables import print_table

    print_table(["map", "executor", "points", "ok", "wall s", "points/s", "vs in-process"], rows, out)
    out("  issue 22's sweep: the rows of every executor compared with those of the first (every swing stepped);")
    out("  cpu s: this process's CPU time (in-process and threads; a loaded machine stretches the wall, not this)")
    print_table(["map", "executor", "points", "ok", "wall s", "cpu s", "points/s", "vs first", "same rows"], issue, out)
    if start_s is not None:
        out(f"  Dask LocalCluster start-up ({workers} workers): {start_s:.2f} s, not in the Dask rows' wall time; "
            "the pool's start-up is in its rows")
    out("  every sweep journals its rows and writes a parquet table (the real cost of `cradle sweep`)")
