"""``cradle bench`` section c: the cost of the injected step and of whole runs, the Python
loop beside the compiled one (issue 12; docs/compiled-loop.md), measured side by side in
one process:

1. us per step in free flight (the wet pair's release swing, fixed 1e-4 s steps), in
   the film (the Stokes's cradle from contact, fine adaptive steps, both films injected)
   and over a whole release run, each on the same model and dt sequence as a bare engine
   loop (:func:`stokes_cradle.runners.bench.step_cost.measure_step_cost`): bare engine
   step, the stepper face, the Python loop, the compiled loop (whole loop, and its own
   steps timed inside the kernel), and their ratios to the bare step (issue target: the
   injected step within 1.5x of a bare ``mj_step``, in flight and in the film);
2. the fixed cost of a run (a run stopped before its first step: pair models, the engine,
   the result) with a fresh engine build and with a pooled engine reset
   (runners/engines/stepper_cache.py), and the rig geometry: a geometry's first build
   against another speed on it (its largest release speed remembered);
3. runs per second on one core for a Stokes's cradle speed sweep (release runs of the
   default preset, v_imp from 0.6 to 2 m/s, through the API one after the other in this
   process), on each engine and kernel, verify off and on, and whether the two kernels
   agree on every run (issue target: >= 200 runs/s on MuJoCo);
4. one-shot ``cradle run wet-pair`` processes per engine (the start-up a user waits for).

The per-phase profile of the Python loop (section c's old table) follows.
"""
from __future__ import annotations

import math
import subprocess
import sys
import time

from stokes_cradle.runners.bench.startup import user_environment


def _step_table(sz, out, err_line, table) -> dict:
    from stokes_cradle.runners.bench.step_cost import measure_step_cost
    from stokes_cradle.runners.rig.dt_policy import NumericalSettings
    from stokes_cradle.scenes.catalog import resolve
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    dt = 1e-4
    spec_free = resolve("wet-pair", "fig6.2", {"start": "release"})
    t_first = rig_from_spec(spec_free).meta["t_first_contact"]
    n = min(sz.free_steps, int(0.9 * t_first / dt))
    free = NumericalSettings(policy="fixed", dt=dt, t_max=n * dt * (1 - 1e-9))
    spec_film = resolve("stokes-cradle", None, {"start": "contact"})
    film = NumericalSettings(gap_fraction=sz.film_fraction, film_steps=2.0 / sz.film_fraction)
    spec_run = resolve("stokes-cradle", None, {"v_imp": 1.38})
    out(f"  1. us per step: free flight = {n} fixed steps of {dt:g} s of the wet pair's release swing (fig6.2: "
        f"2 spheres, 4 strings); film = the Stokes's cradle default rig (3 spheres, 6 strings) from contact, "
        f"gap_fraction {sz.film_fraction:g}, both films injected and solved together; release run = a whole "
        f"default Stokes's cradle release run at 1.38 m/s (swing, films, 8 events, located steps); the bare loop runs "
        f"the same dt sequence on the same model (MuJoCo: tendons included, mj_step looped in C, the strict baseline, "
        f"with MuJoCo's profiler callback off as the compiled loop steps; bare py = the same loop through the Python "
        f"bindings, profiler on as they install it; PyBullet: no strings, the stepper adds them, from "
        f"Python); python / compiled = the whole loop from log.begin to log.end per step; kernel = the compiled "
        f"loop's own steps timed inside the kernel (the iterations Python takes - events, located steps - left "
        f"out: the injected step itself); best of {sz.repeat}, interleaved.")
    rows, res = [], {}
    for eng in ("mujoco", "pybullet"):
        for phase, spec, settings in (("free flight", spec_free, free), ("in the film", spec_film, film),
                                      ("release run", spec_run, None)):
            try:
                r = measure_step_cost(spec, eng, n=sz.repeat, settings=settings)
            except Exception as exc:  # noqa: BLE001 - a bench row never stops the bench
                rows.append([eng, phase, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}"] + [""] * 8)
                continue
            res[(eng, phase)] = r
            comp, kern = r["compiled_us"], r["kernel_us"]
            rows.append([eng, phase, f"{r['steps']}", f"{r['bare_us']:.2f}",
                         "-" if eng != "mujoco" else f"{r['bindings_bare_us']:.2f}", f"{r['face_us']:.2f}",
                         f"{r['injected_us']:.2f}", "-" if comp is None else f"{comp:.2f}",
                         "-" if kern is None else f"{kern:.2f}", f"{r['ratio']:.2f}x",
                         "-" if comp is None else f"{r['compiled_ratio']:.2f}x",
                         "-" if kern is None else f"{r['kernel_ratio']:.2f}x"])
    table(["engine", "phase", "steps", "bare us", "bare py us", "face us", "python us", "compiled us", "kernel us", "python/bare",
           "compiled/bare", "kernel/bare"], rows, out)
    for (eng, phase), r in res.items():
        if eng == "mujoco" and r["kernel_ratio"] is not None and phase != "release run":
            verdict = "met" if r["kernel_ratio"] <= 1.5 else "NOT met"
            out(f"  target: injected step within 1.5x of a bare mj_step {phase}: {r['kernel_ratio']:.2f}x ({verdict}); "
                f"the whole compiled loop {r['compiled_ratio']:.2f}x (with the iterations Python takes)")
        if eng == "pybullet" and r["kernel_us"] is not None and phase != "release run":
            out(f"  pybullet {phase}: the compiled kernel leaves {r['kernel_us'] - r['bare_us']:.1f} us per step "
                f"beyond stepSimulation (the stepper face alone, no pair physics: {r['face_us'] - r['bare_us']:.1f} us; "
                f"the Python loop: {r['injected_us'] - r['bare_us']:.1f} us); the state read, the force calls and "
                f"setTimeStep are PyBullet's Python API, which no compiled kernel can skip")
    return res


def _rig_cost(sz, out) -> None:
    """The rig geometry of a release run, its first build against a rebuild at another
    speed (the geometry's largest release speed remembered: scenes/rig_builder.py)."""
    from stokes_cradle.scenes import rig_builder as rb
    from stokes_cradle.scenes.catalog import resolve

    specs = [resolve("stokes-cradle", None, {"v_imp": v}) for v in (1.0, 1.3, 1.6)]
    reps = max(3, sz.repeat)
    cold = warm = math.inf
    for _ in range(reps):
        rb.clear_memos()
        t = time.perf_counter()
        rb.rig_from_spec(specs[0])
        cold = min(cold, time.perf_counter() - t)
        t = time.perf_counter()
        rb.rig_from_spec(specs[1])
        rb.rig_from_spec(specs[2])
        warm = min(warm, (time.perf_counter() - t) / 2)
    out(f"  rig geometry (rig_from_spec, a Stokes's cradle release rig): first build of a geometry "
        f"{cold * 1e3:.2f} ms, another speed on it {warm * 1e3:.2f} ms (the largest release speed and the static "
        f"stretch, which depend on the geometry only, remembered; the release angle depends on the speed), "
        f"best of {reps}")


def _fixed_cost(sz, out, table) -> None:
    from stokes_cradle.runners.engines import stepper_cache
    from stokes_cradle.runners.rig.dt_policy import NumericalSettings
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.scenes.catalog import resolve
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    zero = NumericalSettings(t_max=0.0)
    specs = [resolve("stokes-cradle", None, {"v_imp": v}) for v in (1.0, 1.3, 1.6)]
    rigs = [rig_from_spec(s) for s in specs]
    reps = max(3, sz.repeat)
    out("  2. fixed cost of a run (stokes-cradle, stopped before its first step: pair models, engine, result, "
        f"close), best of {reps}: a fresh engine build against a pooled engine reset (same geometry, another "
        "speed); the rig geometry apart, below")
    rows = []
    for eng in ("mujoco", "pybullet"):
        run(specs[0], eng, zero, rig=rigs[0])  # imports, first compile
        fresh, reset = math.inf, math.inf
        for k in range(reps):
            stepper_cache.clear()
            t = time.perf_counter()
            run(specs[k % 3], eng, zero, rig=rigs[k % 3])
            fresh = min(fresh, time.perf_counter() - t)
            t = time.perf_counter()
            run(specs[(k + 1) % 3], eng, zero, rig=rigs[(k + 1) % 3])
            reset = min(reset, time.perf_counter() - t)
        rows.append([eng, "", f"{fresh * 1e3:.2f}", f"{reset * 1e3:.2f}", f"{fresh / reset:.0f}x"])
    table(["engine", "", "fresh build ms", "reset ms", "saved"], rows, out)
    _rig_cost(sz, out)


def _sweep(sz, out, table) -> None:
    from stokes_cradle.runners.run_spec import execute
    from stokes_cradle.scenes.catalog import resolve

    n = 100 if sz.mode == "full" else (20 if sz.mode == "quick" else 3)
    reps = 1 if sz.smoke else 2
    speeds = [0.6 + (2.0 - 0.6) * k / max(n - 1, 1) for k in range(n)]
    specs = [resolve("stokes-cradle", None, {"v_imp": v}) for v in speeds]
    out(f"  3. a {n}-point Stokes's cradle speed sweep (default preset, release runs, v_imp 0.6-2 m/s), one run "
        "after another in this process through the API (stokes_cradle.runners.run_spec.execute, as `cradle sweep`'s "
        "in-process executor runs each point: the rig geometry included, engines reused between runs), on one core; "
        f"verify off (--no-verify: one run) and on (the default: the run and its refined twin: see steps/run); "
        f"compiled: best of {reps}")
    rows, rates, results = [], {}, {}
    for eng in ("mujoco", "pybullet"):
        for verify in (False, True):
            for kernel in ("python", "compiled"):
                try:
                    execute(specs[0], eng, verify=verify, kernel=kernel)  # warm: imports, the pool
                    best = math.inf
                    for _ in range(reps if kernel == "compiled" else 1):
                        t = time.perf_counter()
                        res = [execute(s, eng, verify=verify, kernel=kernel) for s in specs]
                        best = min(best, time.perf_counter() - t)
                except Exception as exc:  # noqa: BLE001
                    rows.append([eng, kernel, "on" if verify else "off", "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}",
                                 "", ""])
                    continue
                results[(eng, verify, kernel)] = res
                rates[(eng, verify, kernel)] = n / best
                steps = sum(r.steps for r in res)
                rows.append([eng, kernel, "on" if verify else "off", f"{n / best:.1f}", f"{best / n * 1e3:.2f}",
                             f"{steps / n:.0f}", " ".join(sorted({r.outcome for r in res}))])
            a, b = results.get((eng, verify, "python")), results.get((eng, verify, "compiled"))
            if a and b:
                same = sum(_same_run(x, y) for x, y in zip(a, b))
                out(f"  {eng}, verify {'on' if verify else 'off'}: the python and compiled kernels agree on {same} of "
                    f"{n} runs (steps, events, velocities, restitution: exact)")
    table(["engine", "kernel", "verify", "runs/s", "ms/run", "steps/run", "outcomes"], rows, out)
    for verify in (False, True):
        r = rates.get(("mujoco", verify, "compiled"))
        if r:
            p = rates.get(("mujoco", verify, "python"), 0.0)
            out(f"  target: >= 200 Stokes's cradle runs per second per core on MuJoCo, verify "
                f"{'on' if verify else 'off'}: {r:.0f} ({'met' if r >= 200 else 'NOT met'}); the python loop: {p:.0f} "
                f"({r / p:.1f}x)" if p else "")


def _same_run(a, b) -> bool:
    return (a.outcome, a.steps, a.velocities, a.restitution, [(e["t"], e["event"], e["detail"]) for e in a.events]) == \
        (b.outcome, b.steps, b.velocities, b.restitution, [(e["t"], e["event"], e["detail"]) for e in b.events])


def _one_shot(sz, out, table) -> None:
    if sz.smoke:
        out("  4. one-shot processes: not in smoke mode (three extra processes)")
        return
    reps = 3 if sz.mode == "full" else 1
    out(f"  4. one-shot processes: `python -m stokes_cradle.runners.cli run wet-pair --engine E` (best of {reps})")
    rows = []
    env = user_environment()  # as section j: bytecode caches kept, as a user's processes keep them
    for eng in ("theory", "mujoco", "pybullet"):
        best = math.inf
        for _ in range(reps):
            t = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "run", "wet-pair", "--engine", eng],
                               capture_output=True, text=True, env=env)
            best = min(best, time.perf_counter() - t)
        rows.append([eng, "ok" if p.returncode == 0 else f"exit {p.returncode}", f"{best * 1e3:.0f}"])
    table(["engine", "", "wall ms"], rows, out)


def section_c(sz, out, err_line, table) -> None:
    """Section c of ``cradle bench`` (module docstring)."""
    for part in (lambda: _step_table(sz, out, err_line, table), lambda: _fixed_cost(sz, out, table),
                 lambda: _sweep(sz, out, table), lambda: _one_shot(sz, out, table)):
        try:
            part()
        except Exception as exc:  # noqa: BLE001
            out(err_line("section c part", exc))
