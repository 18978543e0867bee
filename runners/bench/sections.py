"""``cradle bench``: speed and error figures, measured side by side in one run.

Prints plain-text tables and never asserts anything about timing (the machine is shared:
compare the ratios printed in one run, not absolute figures across runs).  Writes nothing
except a temporary Rerun file in section f (deleted afterwards).

Sections:

a. wet normal collisions per second at 1e4, 1e5 and 1e6 speeds: the vectorised closed form
   (:func:`stokes_cradle.forces.wet_normal.wet_normal_collision`: chunked passes, safeguarded
   Newton) beside the single-pass bisection form it replaced
   (:func:`~stokes_cradle.forces.wet_normal.wet_normal_collision_reference`, results compared)
   and a plain per-point ``solve_ivp`` loop
   (:func:`stokes_cradle.runners.theory.wet_pair.integrate_wet_normal`), with the largest
   difference of e_w on the common points;
b. oblique collisions per second: the vectorised exponential integrator
   (:func:`stokes_cradle.runners.theory.oblique.simulate_batch`) against a per-point ``solve_ivp`` loop,
   via :func:`stokes_cradle.runners.theory.oblique.benchmark_collisions` (same random points);
c. injected step cost and whole runs (:mod:`stokes_cradle.runners.bench.loop_cost`): us
   per step of the Python and the compiled loop against a bare ``mj_step`` /
   ``stepSimulation`` loop on the same model and dt sequence, in free flight and in the
   film, on both engines; the fixed cost of a run, engine built or reset; runs per second
   of a Stokes's cradle speed sweep per engine and kernel; one-shot ``cradle run``
   processes; then the Python loop's per-phase profile;
d. every scene preset (and each scene's default) on mujoco and pybullet: steps, simulated
   time, wall time, outcome, the largest velocity difference between the two engines
   (relative to the impact speed), and the theory's outcome beside them;
e. accuracy against cost: post-collision velocities of the default dt policy and of
   refined / fixed-dt settings against a converged answer (the finest adaptive setting,
   or the closed form for the wet pair), with the wall time and steps of each;
f. logging: one run with and without a Rerun log (to a temporary file), and the file size
   per simulated second;
g. sweeps: points per second of three maps (theory wet pair, theory oblique, MuJoCo
   Stokes's cradle) in-process, on the local pool and on a Dask LocalCluster
   (:mod:`stokes_cradle.runners.bench.sweeps`);
h. the error estimate at the hard points: the default policy's true error against a tight
   reference, the verified run's error and estimate, and the overhead of verifying
   (:mod:`stokes_cradle.runners.bench.accuracy_cost`);
i. the pair physics inside MuJoCo: the passive-force plugin stepped by ``mujoco.rollout``
   (C) and from Python, beside the bare ``mj_step`` floor (C and Python), the compiled and
   the Python loop (first and next run), and batched rollouts on 1 and 2 threads
   (:mod:`stokes_cradle.runners.bench.plugin_cost`);
j. start-up: fresh ``cradle run`` processes (theory, MuJoCo) beside the python / numpy /
   MuJoCo import floors, the first run in a process against the next, and a fresh
   fixed-step run's wall over its steps against the bare ``mj_step`` C floor
   (:mod:`stokes_cradle.runners.bench.startup`).

``quick=True`` keeps every section small (well under a minute in total); ``smoke=True``
(tests) is a tiny variant of each section that only checks that it runs.  A measurement
that fails prints an error line for its row and the bench goes on.
"""
from __future__ import annotations

import math
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path

from stokes_cradle.runners.bench.startup import section_j  # (imports nothing heavy)
from stokes_cradle.runners.bench.tables import print_table as _table
from stokes_cradle.runners.bench.timing import best_of

SECTIONS = ("a", "b", "c", "d", "e", "f", "g", "h", "i", "j")
TITLES = {
    "a": "a. wet normal collisions per second (closed form, its former single-pass form, per-point solve_ivp)",
    "b": "b. oblique collisions per second (vectorised batch vs per-point solve_ivp)",
    "c": "c. injected step cost and runs per second (Python vs compiled loop vs bare engine step)",
    "d": "d. every scene preset on mujoco and pybullet, beside the theory",
    "e": "e. accuracy vs cost (post-collision velocities against a converged answer)",
    "f": "f. logging cost (Rerun log on vs off)",
    "g": "g. sweep points per second per engine and executor (in-process, local pool, Dask LocalCluster)",
    "h": "h. the error estimate at the hard points (default vs verified vs a tight reference; its overhead)",
    "i": "i. the pair physics inside MuJoCo (plugin) vs the loops and the bare mj_step floor, one fixed step",
    "j": "j. start-up: fresh cradle run processes, the first run in a process vs the next, vs the C floor",
}


class _Sizes:
    """Problem sizes of one bench mode."""

    def __init__(self, mode: str):
        self.mode = mode
        full, quick, smoke = mode == "full", mode == "quick", mode == "smoke"
        self.repeat = 5 if full else (2 if quick else 1)
        # a
        self.n_closed = (10_000, 100_000, 1_000_000) if full else ((10_000, 100_000) if quick else (500,))
        self.n_ivp_wet = 50 if full else (15 if quick else 3)
        # b
        self.n_batch = 400 if full else (100 if quick else 8)
        self.n_ivp_obl = 80 if full else (10 if quick else 2)
        # c
        self.free_steps = 4000 if full else (2000 if quick else 200)
        self.film_fraction = 0.001 if full else (0.003 if quick else 0.03)
        # d
        self.all_presets = not smoke
        # e
        self.e_cases = (("stokes-cradle", "hmu_cs_tk", {}), ("stokes-cradle", "lmu_ss_tk", {}),
                        ("wet-pair", "fig6.2", {"v_imp": 0.5}))
        if smoke:
            self.e_cases = (("wet-pair", "fig6.2", {"v_imp": 0.5}),)
        # f
        self.f_scenes = (("stokes-cradle", None, {}), ("oblique-pendulum", "fig6.2", {}))
        if smoke:
            self.f_scenes = (("wet-pair", None, {"start": "contact"}),)
        self.smoke = smoke


# ------------------------------------------------------------------ helpers
def _machine() -> str:
    """CPU model, cores, load and the versions the figures depend on (one line)."""
    from stokes_cradle.runners.version import installed_versions

    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    try:
        load = "load %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        load = "load unknown"
    versions = installed_versions(("stokes-cradle", "mujoco-core", "pybullet", "numpy", "scipy"))
    return f"machine: {cpu}, {os.cpu_count()} cores, {load}; {', '.join(versions)}"


def _err_line(label: str, exc: BaseException) -> str:
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return f"  {label}: ERROR {type(exc).__name__}: {msg[:160]}"


def _fmt_rate(x):
    return f"{x:,.0f}" if x >= 100 else f"{x:.3g}"


def _max_du(a: dict, b: dict) -> float:
    """Largest |component difference| between two velocity records (m/s)."""
    return max(abs(u - w) for name in a for u, w in zip(a[name], b[name]))


def _with_start(sc_def, over: dict, start: str | None) -> dict:
    over = dict(over)
    if start is not None and any(p.name == "start" for p in sc_def.params) and "start" not in over:
        over["start"] = start
    return over


# ------------------------------------------------------------------ a
def section_a(sz: _Sizes, out) -> None:
    import numpy as np

    from stokes_cradle.forces.wet_normal import INVERSE_CHUNK, wet_normal_collision, wet_normal_collision_reference
    from stokes_cradle.runners.theory.wet_pair import integrate_wet_normal, pair_params
    from stokes_cradle.scenes.catalog import resolve

    spec = resolve("wet-pair", "fig6.2")
    p = pair_params(spec)
    K = 6.0 * math.pi * p["mu"] * p["a"] ** 2 / p["m"]
    out(f"  wet-pair fig6.2 parameters, St 0.1-30 (log-spaced, around St* ~ 1.43): the closed form (today: one "
        f"mass, so the rebound gap as the inverse of a threshold speed, in passes of {INVERSE_CHUNK} speeds), the single-pass "
        f"36-bisection form it replaced (wet_normal_collision_reference), and solve_ivp (LSODA, rtol 1e-10) on "
        f"{sz.n_ivp_wet} of the speeds one by one; best of {sz.repeat}")
    rows = []
    try:
        ivp_rate, de, same = None, 0.0, 1.0
        for n in sz.n_closed:
            v = K * np.geomspace(0.1, 30.0, n)
            reps = sz.repeat if n <= 100_000 else max(1, sz.repeat // 2)
            t_c, res = best_of(lambda: wet_normal_collision(v, **p), reps)
            t_r, ref = best_of(lambda: wet_normal_collision_reference(v, **p), reps)
            equal = bool(np.allclose(res.e_w, ref.e_w, rtol=0.0, atol=1e-13) and np.array_equal(res.bounce, ref.bounce))
            rows.append([f"{n:,}", "closed form (today)", f"{t_c * 1e3:.1f}", _fmt_rate(n / t_c), f"{t_r / t_c:.2f}x",
                         "within 1e-13" if equal else "DIFFERENT"])
            rows.append([f"{n:,}", "single pass + bisection", f"{t_r * 1e3:.1f}", _fmt_rate(n / t_r), "1x", ""])
            if ivp_rate is None:
                pick = np.linspace(0, v.size - 1, sz.n_ivp_wet).astype(int)
                t_i, ivp = best_of(lambda: [integrate_wet_normal(float(v[k]), **p) for k in pick], 1)
                ivp_rate = len(pick) / t_i
                de = float(np.max(np.abs(np.array([r["e_w"] for r in ivp]) - res.e_w[pick])))
                same = float(np.mean(np.array([r["bounce"] for r in ivp]) == res.bounce[pick]))
        rows.append(["", "solve_ivp loop", "", _fmt_rate(ivp_rate), "", ""])
        _table(["speeds", "path", "wall ms", "collisions/s", "vs single pass", "e_w, outcome"], rows, out)
        out(f"  against solve_ivp on {sz.n_ivp_wet} common points: outcome {same * 100:.0f}% equal, "
            f"max |de_w| = {de:.2e}")
        from stokes_cradle.runners.bench.theory_rate import wet_pair_api_rates

        wet_pair_api_rates(sz.n_closed, sz.repeat, out, _table)
    except Exception as exc:  # noqa: BLE001 - a bench row never stops the bench
        out(_err_line("wet normal", exc))


# ------------------------------------------------------------------ b
def section_b(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.theory.oblique_thresholds import benchmark_collisions
    from stokes_cradle.scenes.catalog import resolve

    rows = []
    cases = (("oblique-pendulum", "fig6.2", dict(St_range=(0.1, 2.5), theta_range=(0.0, 70.0))),
             ("oblique-free", "fig6.3", dict(St_range=(0.02, 0.5), theta_range=(0.0, 75.0))))
    if sz.smoke:
        cases = cases[:1]
    out(f"  {sz.n_batch} random (St_n, theta0) points per case in one batch; solve_ivp (LSODA, rtol 1e-8) "
        f"on the first {sz.n_ivp_obl}")
    for scene, preset, kw in cases:
        label = f"{scene} [{preset}]"
        try:
            spec = resolve(scene, preset)
            r = benchmark_collisions(spec, n=sz.n_batch, n_ivp=sz.n_ivp_obl, **kw)
            rows.append([label, _fmt_rate(r["batch_per_s"]), _fmt_rate(r["ivp_per_s"]), f"{r['speedup']:.0f}x",
                         f"{r['outcome_agreement'] * 100:.0f}%", f"{r['max_abs_de_n']:.2e}"])
        except Exception as exc:  # noqa: BLE001
            rows.append([label, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}", "", "", ""])
    _table(["case", "batch coll/s", "ivp coll/s", "ratio", "same outcome", "max |de_n|"], rows, out)


# ------------------------------------------------------------------ c
def section_c(sz: _Sizes, out) -> None:
    """The injected step and whole runs, Python loop beside the compiled one
    (:mod:`stokes_cradle.runners.bench.loop_cost`), then the Python loop's phases."""
    from stokes_cradle.runners.bench.loop_cost import section_c as loop_cost

    loop_cost(sz, out, _err_line, _table)
    _phase_breakdown(sz, out)


def _phase_breakdown(sz: _Sizes, out) -> None:
    """Per-phase cost of the injected step on whole runs (stokes_cradle.runners.bench.step_cost), each beside a
    bare mj_step loop on the same model and dt sequence."""
    from stokes_cradle.runners.bench.step_cost import format_step_cost, measure_step_cost
    from stokes_cradle.scenes.catalog import resolve

    cases = [("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2, "start": "contact"}),
             ("wet-pair", "fig6.2", {"v_imp": 0.8})]
    if not sz.smoke:
        cases += [("oblique-pendulum", "fig6.2", {"theta0": 30.0, "St": 1.0}),
                  ("newtons-cradle", None, {})]
    out("  whole runs, per phase (runners/bench/step_cost.py): bare = a plain mj_step loop over the same dt "
        "sequence; release runs coast in free flight on the fast path")
    for scene, preset, over in cases:
        try:
            r = measure_step_cost(resolve(scene, preset, over), engine="mujoco", n=max(1, sz.repeat))
            out("  " + format_step_cost(r).replace("\n", "\n  "))
        except Exception as exc:  # noqa: BLE001
            out(_err_line(f"{scene} [{preset or 'default'}]", exc))


# ------------------------------------------------------------------ d
def section_d(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.runners.theory import run_theory
    from stokes_cradle.scenes.catalog import SCENES, resolve

    start = None if not sz.smoke else "contact"
    differ: list[str] = []
    out("  each scene as `cradle run` runs it (default settings" + (", start=contact" if start else ", default start")
        + "); du = max |u_mujoco - u_pybullet| over spheres and components / v_imp")
    rows = []
    for name, sc in SCENES.items():
        presets = [None] + (list(sc.presets) if sz.all_presets else [])
        for preset in presets:
            label = f"{name} [{preset or 'default'}]"
            try:
                spec = resolve(name, preset, _with_start(sc, {}, start))
            except Exception as exc:  # noqa: BLE001
                rows.append([label, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}"] + [""] * 9)
                continue
            v_ref = spec.v_imp
            try:
                th = run_theory(spec)
                th_out, th_ms = th.outcome, f"{th.wall_s * 1e3:.1f}"
            except Exception as exc:  # noqa: BLE001
                th_out, th_ms = f"ERROR {type(exc).__name__}", "-"
            cells, vel = [], {}
            for eng in ("mujoco", "pybullet"):
                try:
                    r = run(spec, eng)
                    vel[eng] = r.velocities
                    settled = "" if r.extra.get("settled", True) else "*"
                    cells += [r.outcome + settled, f"{r.steps}", f"{r.sim_time:.4f}", f"{r.wall_s:.3f}"]
                except Exception as exc:  # noqa: BLE001
                    cells += [f"ERROR {type(exc).__name__}", "-", "-", "-"]
                    out(_err_line(f"{label} on {eng}", exc))
            du = f"{_max_du(vel['mujoco'], vel['pybullet']) / v_ref:.1e}" if len(vel) == 2 else "-"
            rows.append([label, th_out, th_ms] + cells + [du])
            engine_outs = {cells[0].rstrip("*"), cells[4].rstrip("*")}
            if not th_out.startswith("ERROR") and not any(o.startswith("ERROR") for o in engine_outs) \
                    and engine_outs != {th_out}:
                differ.append(f"{label}: engines {'/'.join(sorted(engine_outs))}, theory {th_out}")
    _table(["scene [preset]", "theory", "th ms", "mujoco", "steps", "sim s", "wall s",
            "pybullet", "steps", "sim s", "wall s", "du/v"], rows, out)
    out("  * = not settled: the outcome word is the state at the time limit (first contact + t_window)")
    for line in differ:
        out(f"  outcome differs from the theory: {line}")
    if any("lmu_cs_tn" in d for d in differ):
        out("    (lmu_cs_tn: documented in tests/test_cross_engine.py KNOWN_DIFFERENCES - the simultaneous "
            "integration squeezes the 2-3 bridge during the 1-2 approach; the theory's series does not)")


# ------------------------------------------------------------------ e
def _e_settings(sz: _Sizes):
    from stokes_cradle.runners.rig.dt_policy import NumericalSettings, fixed

    sets = [("adaptive default (f=0.1)", NumericalSettings())]
    if sz.mode == "full":
        sets += [("adaptive f=0.03", NumericalSettings(gap_fraction=0.03, film_steps=60)),
                 ("adaptive f=0.01", NumericalSettings(gap_fraction=0.01, film_steps=200)),
                 ("adaptive f=0.003", NumericalSettings(gap_fraction=0.003, film_steps=600)),
                 ("fixed dt=1e-6", fixed(1e-6)), ("fixed dt=3e-7", fixed(3e-7)), ("fixed dt=1e-7", fixed(1e-7))]
        ref = ("adaptive f=0.001 (reference)", NumericalSettings(gap_fraction=0.001, film_steps=2000))
    elif sz.mode == "quick":
        sets += [("adaptive f=0.01", NumericalSettings(gap_fraction=0.01, film_steps=200)),
                 ("fixed dt=1e-6", fixed(1e-6))]
        ref = ("adaptive f=0.003 (reference)", NumericalSettings(gap_fraction=0.003, film_steps=600))
    else:
        ref = ("adaptive f=0.03 (reference)", NumericalSettings(gap_fraction=0.03, film_steps=60))
    return sets, ref


def section_e(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.runners.theory import run_theory
    from stokes_cradle.scenes.catalog import resolve

    sets, ref_set = _e_settings(sz)
    out("  start=contact, mujoco.  err = max |u - u_ref| over spheres (x) / v_imp; the reference is the finest "
        "adaptive setting; for the wet pair the closed form is shown too (its row is the theory's).")
    out("  Error floor ~1e-5..1e-4: a stuck pair's velocities are read once its relative speed is below "
        "1e-3 v_imp (the settle rule), so differences below that are not dt error.")
    for scene, preset, over in sz.e_cases:
        label = f"{scene} [{preset or 'default'}]" + (f" {over}" if over else "")
        try:
            spec = resolve(scene, preset, {**over, "start": "contact"})
        except Exception as exc:  # noqa: BLE001
            out(_err_line(label, exc))
            continue
        v_ref = spec.v_imp
        out(f"  {label}, v_imp = {v_ref:g} m/s")
        try:
            run(spec, "mujoco")  # warm-up (imports, caches): not timed
            ref = run(spec, "mujoco", ref_set[1])
        except Exception as exc:  # noqa: BLE001
            out(_err_line("    reference", exc))
            continue
        uref = {k: v[0] for k, v in ref.velocities.items()}
        theory = None
        if scene == "wet-pair":
            try:
                theory = run_theory(spec)
            except Exception as exc:  # noqa: BLE001
                out(_err_line("    theory", exc))
        rows = []

        def row(name, r, wall):
            err = max(abs(r.velocities[k][0] - uref[k]) for k in uref) / v_ref
            cells = [name, r.outcome, f"{r.steps}", f"{wall:.4f}", f"{err:.1e}"]
            if theory is not None:
                e_th = max(abs(r.velocities[k][0] - theory.velocities[k][0]) for k in uref) / v_ref
                cells.append(f"{e_th:.1e}")
            rows.append(cells)

        for name, s in sets:
            try:
                wall, r = best_of(lambda: run(spec, "mujoco", s), sz.repeat)
                row(name, r, wall)
            except Exception as exc:  # noqa: BLE001
                rows.append([name, "ERROR", f"{type(exc).__name__}: {str(exc)[:70]}", "", ""]
                            + ([""] if theory is not None else []))
        row(ref_set[0], ref, ref.wall_s)
        if theory is not None:
            rows.append(["theory (closed form)", theory.outcome, "-", f"{theory.wall_s:.4f}", "-", "0"])
        heads = ["setting", "outcome", "steps", "wall s", "err vs ref"] + (["err vs theory"] if theory is not None else [])
        _table(heads, rows, out)
    _oblique_accuracy(sz, out)


def _oblique_accuracy(sz: _Sizes, out) -> None:
    """e_n and theta_R of rotating pairs against the theory as the rotation step is refined
    (the line of centres turns at most ``rotation_step`` rad per step)."""
    from stokes_cradle.runners.rig.dt_policy import NumericalSettings
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.runners.theory import run_theory
    from stokes_cradle.scenes.catalog import resolve

    steps = (0.01, 1e-3) if sz.smoke else (0.01, 3e-3, 1e-3, 3e-4)
    cases = [("oblique-free", None, {"v_imp": 3.0, "theta0": 60.0})]
    if not sz.smoke:
        cases.append(("oblique-pendulum", "fig6.2", {"St": 1.2, "theta0": 45.0, "start": "contact"}))
    out("  rotating pairs (SRS: the bridge or the strings hold the doublet while it turns): e_n and theta_R "
        "against the theory as rotation_step is refined (default 0.01 rad)")
    for scene, preset, over in cases:
        label = f"{scene} [{preset or 'default'}] {over}"
        try:
            spec = resolve(scene, preset, over)
            th = run_theory(spec).restitution["12"]
        except Exception as exc:  # noqa: BLE001
            out(_err_line(label, exc))
            continue
        out(f"  {label}: theory e_n {th['e_n']:.4f}, theta_R {th['theta_R_deg']:.2f} deg")
        rows = []
        for rs in steps:
            try:
                r = run(spec, "mujoco", NumericalSettings(rotation_step=rs))
                e = r.restitution["12"]
                rows.append([f"{rs:g}", r.outcome, f"{r.steps}", f"{r.wall_s:.4f}", f"{e['e_n']:.4f}",
                             f"{(e['e_n'] - th['e_n']) / th['e_n']:+.3%}", f"{e['theta_R_deg']:.2f}",
                             f"{(e['theta_R_deg'] - th['theta_R_deg']) / th['theta_R_deg']:+.3%}"])
            except Exception as exc:  # noqa: BLE001
                rows.append([f"{rs:g}", "ERROR", f"{type(exc).__name__}: {str(exc)[:60]}", "", "", "", "", ""])
        _table(["rotation_step", "outcome", "steps", "wall s", "e_n", "vs theory", "theta_R deg", "vs theory"], rows, out)
    out("  a turning pair is advanced in its rotating frame after every engine step (runners/rig/rotating_frame.py: "
        "exponential midpoint, lubrication exact over the traversed gap), second order in the step: free, theta_R "
        "is within 1e-4 of the theory at the default; on strings the rest is the rig's own geometry (pivots 2R + x0 "
        "apart, the theory's 2R: -0.4 %), and, from rest (start=release), the engine's first-order swing to contact")


# ------------------------------------------------------------------ f
def section_f(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.record.rerun_log import RerunLog
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.scenes.catalog import resolve

    out("  default settings, mujoco; Rerun log to a temporary .rrd (default decimation); best of "
        f"{sz.repeat}")
    rows = []
    with tempfile.TemporaryDirectory(prefix="cradle-bench-") as tmp:
        for scene, preset, over in sz.f_scenes:
            label = f"{scene} [{preset or 'default'}]"
            try:
                spec = resolve(scene, preset, over)
                run(spec, "mujoco", log=RerunLog(Path(tmp) / f"{scene}-warm.rrd"))  # warm-up: rerun import
                t_off, r0 = best_of(lambda: run(spec, "mujoco"), sz.repeat)
                best_on, size = math.inf, 0
                for k in range(sz.repeat):
                    path = Path(tmp) / f"{scene}-{k}.rrd"
                    t = time.perf_counter()
                    run(spec, "mujoco", log=RerunLog(path))
                    best_on = min(best_on, time.perf_counter() - t)
                    size = path.stat().st_size
                rows.append([label, f"{r0.steps}", f"{r0.sim_time:.3f}", f"{t_off:.3f}", f"{best_on:.3f}",
                             f"{best_on / t_off:.1f}x", f"{size / 1024:.0f}", f"{size / 1024 / r0.sim_time:.0f}"])
            except Exception as exc:  # noqa: BLE001
                rows.append([label, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}", "", "", "", "", ""])
    _table(["scene [preset]", "steps", "sim s", "wall off s", "wall on s", "on/off", "file KiB", "KiB per sim s"],
           rows, out)


def section_g(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.bench.sweeps import section_g as sweeps_section

    sweeps_section(sz, out)


def section_h(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.bench.accuracy_cost import section_h as accuracy_section

    accuracy_section(sz, out)


def section_i(sz: _Sizes, out) -> None:
    from stokes_cradle.runners.bench.plugin_cost import section_i as plugin_section

    plugin_section(sz, out)


_FUNCS = {"a": section_a, "b": section_b, "c": section_c, "d": section_d, "e": section_e, "f": section_f,
          "g": section_g, "h": section_h, "i": section_i, "j": section_j}


def main(quick: bool = False, smoke: bool = False, sections=None, out=None, collect: dict | None = None) -> int:
    """Run the bench and print its tables.  ``quick``: small sizes (< 60 s in total);
    ``smoke``: tiny sizes (tests); ``sections``: a subset of 'abcdefghij'; ``out``: a
    print-like function (default: print, flushed); ``collect``: a dict filled with the
    figures as data (mode, wall_s, failures, sections: [{id, title, wall_s, lines, tables:
    [{headers, rows}]}], cells as printed; ``cradle bench --json``).  Returns 0, or 1 if
    any measurement failed (its row says ERROR; the bench still runs every other row and
    section)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    if out is None:
        def out(line=""):
            print(line, flush=True)
    failures = []
    user_out = out

    def out(line=""):  # every failed measurement prints "ERROR" in its row: count them
        if "ERROR" in line:
            failures.append(line)
        if out.lines is not None:
            out.lines.append(str(line))
        user_out(line)

    out.lines = out.tables = None
    done = []

    mode = "smoke" if smoke else ("quick" if quick else "full")
    sz = _Sizes(mode)
    chosen = SECTIONS if sections is None else tuple(s for s in SECTIONS if s in sections)
    t_all = time.perf_counter()
    out(f"cradle bench ({mode}); python {sys.version.split()[0]}, {os.cpu_count()} cpus; "
        "wall times are noisy on a shared machine: read the ratios")
    out("  " + _machine())
    for s in chosen:
        out("")
        out(f"== {TITLES[s]} ==")
        t = time.perf_counter()
        if collect is not None:
            out.lines, out.tables = [], []
        try:
            _FUNCS[s](sz, out)
        except Exception as exc:  # noqa: BLE001 - a failed section never stops the bench
            out(_err_line(f"section {s}", exc))
            out("  " + traceback.format_exc().strip().splitlines()[-1])
        out(f"  (section {s}: {time.perf_counter() - t:.1f} s)")
        if collect is not None:
            done.append({"id": s, "title": TITLES[s], "wall_s": time.perf_counter() - t, "lines": out.lines,
                         "tables": out.tables})
    out("")
    out(f"bench done in {time.perf_counter() - t_all:.1f} s")
    if collect is not None:
        collect.update(mode=mode, wall_s=time.perf_counter() - t_all, failures=len(failures), sections=done)
    if failures:
        user_out(f"bench: {len(failures)} measurement(s) failed (ERROR rows above)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(quick="--quick" in sys.argv, smoke="--smoke" in sys.argv))
