"""Cost of the injected step, measured side by side in one process:
``measure_step_cost(spec, engine='mujoco', n=5) -> dict``.

On the same model and the same dt sequence (recorded from one run of the loop):

- ``bare_us``: a bare engine loop, nothing but the engine step (MuJoCo: the wheel's
  ``mj_step`` with ``opt.timestep`` set when dt changes, looped in C by the compiled
  library's ``cr_mj_bare`` where it is built - the strict baseline, no Python between the
  steps, with MuJoCo's profiler callback off as the compiled loop steps
  (:func:`~stokes_cradle.runners.engines.native.loader.profiler_off`); PyBullet: ``stepSimulation`` with ``setTimeStep`` when dt changes, from Python,
  there being no C API), on a fresh data/world of the same model; ``bindings_bare_us``: the
  same MuJoCo loop through the Python bindings (``mujoco.mj_step`` in a Python for loop:
  0.3-0.5 us a step more);
- ``face_us``: the :class:`stokes_cradle.runners.engines.stepper.Stepper` face alone (``state()``, a push of zero
  forces, ``step(dt)``) - what any Python driver of the engine pays;
- ``injected_us``: the full run loop (:func:`stokes_cradle.runners.rig.run_loop.run`, no logging), the loop
  only (from ``log.begin`` to ``log.end``: the model build and the result record excluded),
  on the Python loop (``kernel='python'``, the reference);
- ``compiled_us``: the same on the compiled loop (``kernel='compiled'``, the same steps;
  None where it is not built); ``kernel_us``: the compiled loop's own steps timed inside
  the kernel (the iterations the Python code takes left out: events, located steps), per
  step, and ``kernel_ratio`` that over the bare step;
- ``phases_us``: the loop's time per step by phase, from one more run with every phase
  wrapped in a timer (the timer's own cost, calibrated, subtracted): ``state`` (read the
  bodies), ``checks`` (finite state, kinetic energy), ``kinematics``, ``transitions`` (film
  states, rebound impulses), ``outcome`` (settle check), ``dt`` (policy), ``forces``,
  ``push``, ``step`` (the stepper's step, engine step included), ``commit``, ``coast``
  (the free-flight fast path's own bookkeeping, if it ran), and ``loop`` (the rest: the
  run loop's own lines).  ``engine_us`` is the bare step again, so ``step - engine`` is the
  stepper's overhead around the engine step.

Every time is the best of ``n`` repetitions (µs per step); the machine is shared, so
compare the ratios of one call, not absolute numbers across calls.  ``ratio`` is
injected/bare.  Nothing is written; the phase timers are removed before returning (they
patch class attributes for the duration of one run: do not call this from two threads).
"""
from __future__ import annotations

import time

from stokes_cradle.runners.rig import outcomes
from stokes_cradle.runners.rig import free_flight
from stokes_cradle.runners.rig import run_loop as _rl
from stokes_cradle.runners.rig.dt_policy import DtPolicy, NumericalSettings
from stokes_cradle.runners.engines.registry import engine as engine_info
from stokes_cradle.runners.rig.pair_physics import PairPhysics
from stokes_cradle.runners.record.runlog import NullLog

_pc = time.perf_counter


class _Clock(NullLog):
    """A NullLog (so the loop does not log) that notes when the loop starts and ends."""

    def begin(self, spec, engine, rig=None):
        self.t0 = _pc()

    def end(self, result):
        self.t1 = _pc()


def _stepper_class(engine: str):
    if engine_info(engine).backend == "mujoco":
        from stokes_cradle.runners.engines.mujoco import MujocoStepper

        return MujocoStepper
    from stokes_cradle.runners.engines.pybullet import PybulletStepper

    return PybulletStepper


class _Patch:
    """Temporarily replace attributes (restored by ``undo``)."""

    def __init__(self):
        self.saved = []

    def set(self, owner, name, value):
        if name in vars(owner) or hasattr(owner, name):
            self.saved.append((owner, name, vars(owner).get(name, _MISSING)))
            setattr(owner, name, value)

    def undo(self):
        for owner, name, old in reversed(self.saved):
            if old is _MISSING:
                delattr(owner, name)
            else:
                setattr(owner, name, old)
        self.saved.clear()


_MISSING = object()


def _record_dts(spec, engine, settings, rig):
    """One run of the loop, recording every engine step's dt (step_many expanded)."""
    cls = _stepper_class(engine)
    dts: list[float] = []
    p = _Patch()
    step0 = cls.step
    many0 = getattr(cls, "step_many", None)

    def step(self, dt):
        dts.append(dt)
        return step0(self, dt)

    def step_many(self, dt, k):
        dts.extend([dt] * k)
        return many0(self, dt, k)

    p.set(cls, "step", step)
    if many0 is not None:
        p.set(cls, "step_many", step_many)
    try:
        res = _rl.run(spec, engine, settings, None, rig, kernel="python")
    finally:
        p.undo()
    return dts, res


def _rig(spec, rig):
    if rig is not None:
        return rig
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    return rig_from_spec(spec)


def _bare_c(rig, dts):
    """Seconds of the bare MuJoCo loop over ``dts`` run in C (the compiled library's
    ``cr_mj_bare``: the wheel's ``mj_step`` and the timestep, no Python between the steps),
    or None where the compiled MuJoCo driver is not usable."""
    import ctypes

    from stokes_cradle.runners.engines.mujoco import MujocoStepper
    from stokes_cradle.runners.engines.native import loader

    ok, _ = loader.mujoco_status()
    if not ok:
        return None
    lib = loader.library()
    s = MujocoStepper(rig)
    try:
        buf = (ctypes.c_double * len(dts))(*dts)
        tu = s.units[2] if len(s.units) > 2 else 1.0
        with loader.profiler_off():  # as the compiled loop steps: like for like with its kernel
            t0 = _pc()
            lib.cr_mj_bare(s.model._address, s.data._address, loader.mj_step_address(), buf, len(dts), tu)
            return _pc() - t0
    finally:
        s.close()


def _bare(engine, rig, dts, n):
    """Best-of-n seconds of the bare engine loop over ``dts`` (MuJoCo: the loop in C where
    the compiled library is there, the strict baseline, and the loop through the Python
    bindings), and of the stepper face: (bare, face, bare through the bindings)."""
    info = engine_info(engine)
    zero = [(0.0, 0.0, 0.0)] * len(rig.spheres)
    best_bare = best_face = best_c = float("inf")
    for _ in range(n):
        if info.backend == "mujoco":
            c = _bare_c(rig, dts)
            best_c = min(best_c, c) if c is not None else best_c
        s = info.stepper(rig)
        try:
            if info.backend == "mujoco":
                import mujoco

                model, data, mj_step = s.model, s.data, mujoco.mj_step
                scale = s.units[2] if len(s.units) > 2 else 1.0  # the model's time unit (s)
                opt = model.opt
                last = None
                t0 = _pc()
                for dt in dts:
                    if dt != last:
                        opt.timestep = dt / scale
                        last = dt
                    mj_step(model, data)
                t = _pc() - t0
            else:
                from stokes_cradle.scenes.pybullet_import import quiet_pybullet

                pb = quiet_pybullet()
                cid, stepsim, setp = s.client, pb.stepSimulation, pb.setTimeStep
                last = None
                t0 = _pc()
                for dt in dts:
                    if dt != last:
                        setp(dt, cid)
                        last = dt
                    stepsim(cid)
                t = _pc() - t0
        finally:
            s.close()
        best_bare = min(best_bare, t)
        s = info.stepper(rig)
        try:
            state, push, step = s.state, s.push, s.step
            t0 = _pc()
            for dt in dts:
                state()
                push(zero, zero)
                step(dt)
            t = _pc() - t0
        finally:
            s.close()
        best_face = min(best_face, t)
    if best_c == float("inf"):  # PyBullet, or no compiled MuJoCo driver: the bindings' loop is the baseline
        return best_bare, best_face, best_bare
    return best_c, best_face, best_bare


def _loop_time(spec, engine, settings, rig, kernel="python"):
    clock = _Clock()
    res = _rl.run(spec, engine, settings, clock, rig, kernel=kernel)
    return clock.t1 - clock.t0, res


def _compiled_time(spec, engine, settings, rig):
    """(loop seconds, seconds inside the kernel's stepping, steps it took there) of one
    compiled run (the loop instance is caught as it is made)."""
    from stokes_cradle.runners.engines.native import driver

    made = []
    init0 = driver.CompiledLoop.__init__

    def init(self, *a, **kw):
        init0(self, *a, **kw)
        made.append(self)

    p = _Patch()
    p.set(driver.CompiledLoop, "__init__", init)
    try:
        loop, res = _loop_time(spec, engine, settings, rig, "compiled")
    finally:
        p.undo()
    k = made[0] if made else None
    return loop, (k.kernel_seconds if k else float("nan")), res.extra["kernel"].get("compiled_steps", 0)


def _timer_overhead() -> float:
    """Seconds a phase timer adds *inside its own timed window* per call: the recorded time
    of an empty function (one clock read and the forwarded call; the rest of the timer's
    cost falls outside the windows and is not in the plain run the phases are set against)."""
    acc = [0.0]
    stack = [0.0]

    def f(*args, **kw):
        return None

    def w(*args, **kw):
        stack.append(0.0)
        t0 = _pc()
        r = f(*args, **kw)
        el = _pc() - t0
        acc[0] += el - stack.pop()
        stack[-1] += el
        return r

    best = float("inf")
    for _ in range(5):
        k = 20000
        acc[0] = 0.0
        for _ in range(k):
            w(1, 2)
        best = min(best, acc[0] / k)
    return max(best, 0.0)


def _phases(spec, engine, settings, rig):
    """One run with every phase wrapped in a timer: {phase: [exclusive seconds, calls]},
    loop seconds, result.  Nested phases (the free-flight fast path reads the state and
    steps the engine) count in their own phase, not in the caller's."""
    cls = _stepper_class(engine)
    acc: dict[str, list] = {}
    stack = [0.0]  # inclusive time of the children of the current frame
    p = _Patch()

    def wrap(owner, name, phase, count=None):
        f = getattr(owner, name, None)
        if f is None:
            return
        a = acc.setdefault(phase, [0.0, 0])

        def w(*args, **kw):
            stack.append(0.0)
            t0 = _pc()
            r = f(*args, **kw)
            el = _pc() - t0
            a[0] += el - stack.pop()
            a[1] += 1
            stack[-1] += el
            if count is not None:
                count(r)
            return r

        p.set(owner, name, w)

    wrap(cls, "state", "state")
    wrap(cls, "push", "push")
    wrap(cls, "push_flat", "push")
    wrap(cls, "step", "step")
    wrap(cls, "step_many", "step")
    wrap(free_flight, "state_ok", "checks")
    wrap(PairPhysics, "kinematics", "kinematics")
    wrap(PairPhysics, "transitions", "transitions")
    wrap(outcomes, "settled", "outcome")
    wrap(DtPolicy, "choose", "dt")
    wrap(PairPhysics, "post_impulse_speeds", "dt")
    wrap(PairPhysics, "forces", "forces")
    wrap(PairPhysics, "forces_flat", "forces")
    wrap(PairPhysics, "commit", "commit")
    coast_steps = [0]

    def count(r):
        coast_steps[0] += r[0]

    wrap(free_flight, "coast", "coast", count)
    try:
        loop, res = _loop_time(spec, engine, settings, rig)
    finally:
        p.undo()
    return acc, loop, res, coast_steps[0]


def measure_step_cost(spec, engine: str = "mujoco", n: int = 5, settings: NumericalSettings | None = None,
                      rig=None) -> dict:
    """Bare engine loop vs the full injected loop on scene ``spec`` (module docstring).

    Returns a dict: scene, preset, engine, steps, sim_time, bare_us, bindings_bare_us, face_us, injected_us,
    ratio (injected/bare), face_ratio, phases_us {phase: us per step}, phase_calls
    {phase: calls}, timer_us (the calibrated timer cost per call), coast_steps (steps taken
    by the free-flight fast path), outcome.  Times in microseconds per engine step."""
    settings = NumericalSettings() if settings is None else settings
    rig = _rig(spec, rig)
    dts, res = _record_dts(spec, engine, settings, rig)
    steps = len(dts)
    if steps == 0:
        raise ValueError("the run took no steps: nothing to measure")
    from stokes_cradle.runners.engines.native.driver import availability

    compiled = availability(engine_info(engine).backend, engine_info(engine).native)[0]
    best_bare = best_face = best_py_bare = best_loop = best_compiled = best_kernel = float("inf")
    kernel_steps = 0
    for _ in range(max(1, n)):  # interleaved: the machine load affects all alike
        b, f, pb = _bare(engine, rig, dts, 1)
        best_bare, best_face, best_py_bare = min(best_bare, b), min(best_face, f), min(best_py_bare, pb)
        loop, _ = _loop_time(spec, engine, settings, rig)
        best_loop = min(best_loop, loop)
        if compiled:
            loop, kt, kernel_steps = _compiled_time(spec, engine, settings, rig)
            best_compiled = min(best_compiled, loop)
            if kernel_steps:
                best_kernel = min(best_kernel, kt / kernel_steps)
    over = _timer_overhead()
    best_acc, best_total, coast_steps = None, float("inf"), 0
    for _ in range(max(1, min(n, 3))):
        acc, loop, _, cs = _phases(spec, engine, settings, rig)
        if loop < best_total:
            best_acc, best_total, coast_steps = acc, loop, cs
    us = 1e6 / steps
    # phases: their timed windows less the timer's own share of them; loop: the rest of the
    # plain loop's time (so phases + loop = injected_us)
    phases = {}
    calls = {}
    for name, (sec, k) in best_acc.items():
        if k:
            phases[name] = max(sec - k * over, 0.0) * us
            calls[name] = k
    phases["loop"] = max(best_loop * us - sum(phases.values()), 0.0)
    return {
        "scene": spec.scene, "preset": spec.preset, "engine": engine, "steps": steps, "sim_time": res.sim_time,
        "outcome": res.outcome, "bare_us": best_bare * us, "bindings_bare_us": best_py_bare * us,
        "face_us": best_face * us,
        "injected_us": best_loop * us, "ratio": best_loop / best_bare, "face_ratio": best_face / best_bare,
        "compiled_us": best_compiled * us if compiled else None,
        "compiled_ratio": best_compiled / best_bare if compiled else None,
        # the steps the kernel took, timed inside it (no Python iteration: events, located steps)
        "kernel_us": best_kernel * 1e6 if compiled and kernel_steps else None,
        "kernel_ratio": best_kernel / (best_bare / steps) if compiled and kernel_steps else None,
        "kernel_steps": kernel_steps,
        "engine_us": best_bare * us, "phases_us": phases, "phase_calls": calls, "timer_us": over * 1e6,
        "coast_steps": coast_steps,
    }


def format_step_cost(r: dict) -> str:
    """One readable block of a :func:`measure_step_cost` record."""
    ph = "  ".join(f"{k} {v:.2f}" for k, v in r["phases_us"].items())
    comp = (f", compiled {r['compiled_us']:.2f} us ({r['compiled_ratio']:.2f}x)" if r.get("compiled_us") is not None
            else ", compiled loop not built")
    return (f"{r['scene']}[{r['preset'] or 'default'}] {r['engine']}: {r['steps']} steps, bare {r['bare_us']:.2f} us, "
            f"face {r['face_us']:.2f} us, python loop {r['injected_us']:.2f} us ({r['ratio']:.2f}x){comp}; "
            f"{r['coast_steps']} steps on the free-flight path\n  python-loop phases (us/step): {ph}")
