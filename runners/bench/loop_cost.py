"""``cradle bench`` section c: the cost of the injected step and of whole runs, the Python
loop beside the compiled one (issue 12; docs/compiled-loop.md), measured side by side in
one process:

1. us per step in free flight (the wet pair's release swing, fixed 1e-4 s steps) and in
   the film (the Stokes's cradle from contact, fine adaptive steps, both films injected),
   each on the same model and dt sequence as a bare engine loop
   (:func:`stokes_cradle.runners.bench.step_cost.measure_step_cost`): bare engine step,
   the stepper face, the Python loop, the compiled loop, and their ratios to the bare step
   (issue target: the injected step within 1.5x of a bare ``mj_step``, in flight and in
   the film);
2. the fixed cost of a run (a run stopped before its first step: pair models, the engine,
   the result; the rig geometry timed apart) with a fresh engine build and with a pooled
   engine reset (runners/engines/stepper_cache.py);
3. runs per second on one core for a Stokes's cradle speed sweep (release runs of the
   default preset, v_imp from 0.6 to 2 m/s, run one after the other in this process), on
   each engine and kernel, and whether the two kernels agree on every run (issue target:
   >= 200 runs/s on MuJoCo);
4. one-shot ``cradle run wet-pair`` processes per engine (the start-up a user waits for).

The per-phase profile of the Python loop (section c's old table) follows.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time


def _best(fn, repeat):
    best, out = math.inf, None
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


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
    out(f"  1. us per step: free flight = {n} fixed steps of {dt:g} s of the wet pair's release swing (fig6.2: "
        f"2 spheres, 4 strings); film = the Stokes's cradle default rig (3 spheres, 6 strings) from contact, "
        f"gap_fraction {sz.film_fraction:g}; the bare loop runs the same dt sequence on the same model (MuJoCo: "
        f"tendons included; PyBullet: no strings, the stepper adds them); loop time from log.begin to log.end; "
        f"best of {sz.repeat}.  (Phase 1 compiles the free flight; the film is the Python loop's either way.)")
    rows, res = [], {}
    for eng in ("mujoco", "pybullet"):
        for phase, spec, settings in (("free flight", spec_free, free), ("in the film", spec_film, film)):
            try:
                r = measure_step_cost(spec, eng, n=sz.repeat, settings=settings)
            except Exception as exc:  # noqa: BLE001 - a bench row never stops the bench
                rows.append([eng, phase, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}", "", "", "", "", ""])
                continue
            res[(eng, phase)] = r
            comp = r["compiled_us"]
            rows.append([eng, phase, f"{r['steps']}", f"{r['bare_us']:.2f}", f"{r['face_us']:.2f}",
                         f"{r['injected_us']:.2f}", "-" if comp is None else f"{comp:.2f}",
                         f"{r['ratio']:.2f}x", "-" if comp is None else f"{r['compiled_ratio']:.2f}x"])
    table(["engine", "phase", "steps", "bare us", "face us", "python us", "compiled us", "python/bare",
           "compiled/bare"], rows, out)
    for (eng, phase), r in res.items():
        if eng == "mujoco" and r["compiled_ratio"] is not None:
            verdict = "met" if r["compiled_ratio"] <= 1.5 else "NOT met"
            out(f"  target: injected step within 1.5x of a bare mj_step {phase}: {r['compiled_ratio']:.2f}x ({verdict})")
        if eng == "pybullet" and r["compiled_us"] is not None:
            out(f"  pybullet {phase}: the compiled kernel leaves {r['compiled_us'] - r['bare_us']:.1f} us per step "
                f"beyond stepSimulation (the stepper face alone: {r['face_us'] - r['bare_us']:.1f} us); "
                f"python loop {r['injected_us'] / r['compiled_us']:.1f}x slower")
    return res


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
    t_rig, _ = _best(lambda: [rig_from_spec(s) for s in specs], reps)
    out("  2. fixed cost of a run (stokes-cradle, stopped before its first step: pair models, engine, result, "
        f"close), best of {reps}: a fresh engine build against a pooled engine reset (same geometry, another "
        f"speed); the rig geometry (rig_from_spec, scenes/rig_builder.py) costs {t_rig / 3 * 1e3:.2f} ms more per run")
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


def _sweep(sz, out, table) -> None:
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.scenes.catalog import resolve

    n = 100 if sz.mode == "full" else (20 if sz.mode == "quick" else 3)
    speeds = [0.6 + (2.0 - 0.6) * k / max(n - 1, 1) for k in range(n)]
    specs = [resolve("stokes-cradle", None, {"v_imp": v}) for v in speeds]
    out(f"  3. a {n}-point Stokes's cradle speed sweep (default preset, release runs, v_imp 0.6-2 m/s), one run "
        "after another in this process (one core; engines reused between runs)")
    rows, rates = [], {}
    for eng in ("mujoco", "pybullet"):
        results = {}
        for kernel in ("python", "compiled"):
            try:
                run(specs[0], eng, kernel=kernel)  # warm: imports, the pool
                t = time.perf_counter()
                results[kernel] = [run(s, eng, kernel=kernel) for s in specs]
                wall = time.perf_counter() - t
            except Exception as exc:  # noqa: BLE001
                rows.append([eng, kernel, "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}", "", ""])
                continue
            rates[(eng, kernel)] = n / wall
            steps = sum(r.steps for r in results[kernel])
            rows.append([eng, kernel, f"{n / wall:.1f}", f"{wall / n * 1e3:.2f}", f"{steps / n:.0f}",
                         " ".join(sorted({r.outcome for r in results[kernel]}))])
        if len(results) == 2:
            same = sum(_same_run(a, b) for a, b in zip(results["python"], results["compiled"]))
            out(f"  {eng}: python and compiled kernels agree on {same} of {n} runs (steps, events, velocities: exact)")
    try:  # the same runs with their rigs built beforehand: what the run itself costs
        from stokes_cradle.scenes.rig_builder import rig_from_spec

        rigs = [rig_from_spec(s) for s in specs]
        t = time.perf_counter()
        res = [run(s, "mujoco", rig=g) for s, g in zip(specs, rigs)]
        wall = time.perf_counter() - t
        rates[("mujoco", "compiled, rig prebuilt")] = n / wall
        rows.append(["mujoco", "compiled, rig prebuilt", f"{n / wall:.1f}", f"{wall / n * 1e3:.2f}",
                     f"{sum(r.steps for r in res) / n:.0f}", " ".join(sorted({r.outcome for r in res}))])
    except Exception as exc:  # noqa: BLE001
        rows.append(["mujoco", "compiled, rig prebuilt", "ERROR", f"{type(exc).__name__}: {str(exc)[:80]}", "", ""])
    table(["engine", "kernel", "runs/s", "ms/run", "steps/run", "outcomes"], rows, out)
    r = rates.get(("mujoco", "compiled"))
    if r:
        out(f"  target: >= 200 Stokes's cradle runs per second per core on MuJoCo: {r:.0f} "
            f"({'met' if r >= 200 else 'NOT met'}); the python loop: {rates.get(('mujoco', 'python'), 0):.0f}; "
            f"without the rig geometry: {rates.get(('mujoco', 'compiled, rig prebuilt'), 0):.0f}")


def _same_run(a, b) -> bool:
    return (a.outcome, a.steps, a.velocities, a.restitution, [(e["t"], e["event"]) for e in a.events]) == \
        (b.outcome, b.steps, b.velocities, b.restitution, [(e["t"], e["event"]) for e in b.events])


def _one_shot(sz, out, table) -> None:
    if sz.smoke:
        out("  4. one-shot processes: not in smoke mode (three extra processes)")
        return
    reps = 3 if sz.mode == "full" else 1
    out(f"  4. one-shot processes: `python -m stokes_cradle.runners.cli run wet-pair --engine E` (best of {reps})")
    rows = []
    env = dict(os.environ)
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
