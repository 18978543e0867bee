"""The engine-agnostic run loop: ``run(spec, engine, settings, log) -> RunResult``.

Issue "full pendulum rigs in MuJoCo, pair physics injected every step".  The engine
carries the rigid bodies, gravity and the strings (so centrifugal, Coriolis and string
forces emerge, PHYSICS.md 5); our pair physics is computed here and pushed as external
forces and torques every step.  The loop talks only to the
:class:`runners.stepper.Stepper` face:

    state -> pair kinematics -> film states / rebound criteria (impulses)
          -> dt (policy, from the post-impulse kinematics) -> pair forces -> push -> step
          -> commit the dry laws' history -> checks -> log

and stops when the outcome is settled (:func:`runners.outcomes.settled`) or at the time
limit.  An unstable run (NaN/Inf state, runaway kinetic energy, a wet gap that jumped
through the film in one step, an engine instability, too many steps) stops with
:class:`RunUnstable`, which says where (time, step, pair) and why and carries the partial
result; ``log.end`` is called first.

A run is a pure function of (spec, engine, settings): no process-global state, every input
and the output picklable, deterministic (tests check reruns are identical).
"""
from __future__ import annotations

import math
import time

from runners import outcomes
from runners.dt_policy import DtPolicy, NumericalSettings
from runners.engines import engine as engine_info
from runners.pair_forces import PairPhysics, kinetic_energy
from runners.pair_model import pair_models
from runners.result import RunResult
from runners.runlog import NullLog, RunLog
from scenes.rig import Rig
from scenes.spec import SceneSpec


class RunUnstable(RuntimeError):
    """A run that went unstable.  ``where`` (dict: t, step, pair), ``why`` (text) and
    ``result`` (the partial RunResult, outcome 'unstable') are attributes; the message is one
    readable line with a suggested cure."""

    def __init__(self, why: str, where: dict, result: RunResult):
        self.why = why
        self.where = where
        self.result = result
        loc = ", ".join(f"{k}={v:.9g}" if isinstance(v, float) else f"{k}={v}" for k, v in where.items())
        super().__init__(f"{why} ({loc}); try a smaller dt or the adaptive dt policy")


def _settle_speed(settings: NumericalSettings, v_ref: float) -> float:
    return 0.1 * settings.arrest_fraction * v_ref


def run(spec: SceneSpec, engine: str = "mujoco", settings: NumericalSettings | None = None,
        log: RunLog | None = None, rig: Rig | None = None) -> RunResult:
    """Run scene ``spec`` on ``engine`` ('mujoco', 'mujoco-native', 'pybullet',
    'pybullet-native') with numerical ``settings`` (default :class:`NumericalSettings`)
    and an optional :class:`runners.runlog.RunLog`.  ``rig`` overrides the rig built from
    the spec (tests: two-ball Newton's cradle, a rotated doublet)."""
    wall0 = time.perf_counter()
    settings = NumericalSettings() if settings is None else settings
    log = NullLog() if log is None else log
    info = engine_info(engine)
    if rig is None:
        from scenes.rig_builder import rig_from_spec

        rig = rig_from_spec(spec)
    scene = spec.scene
    v_ref = float(spec.v_imp)
    arrest = spec.get("arrest_fraction")
    arrest = settings.arrest_fraction if arrest is None else float(arrest)
    models = pair_models(spec, rig, v_ref)
    masses = [sp.mass for sp in rig.spheres]
    inertias = [sp.inertia for sp in rig.spheres]
    phys = PairPhysics(models, len(rig.spheres), masses, inertias, v_ref, arrest, inject=not info.native,
                       rebound_tolerance=settings.rebound_tolerance)
    policy = DtPolicy(settings, phys, native=info.native)
    settle_speed = _settle_speed(settings, v_ref)
    beta_stop = math.radians(settings.beta_stop_deg)
    strings = bool(rig.strings)
    t_first = float(rig.meta.get("t_first_contact", 0.0) or 0.0)
    t_max = settings.t_max if settings.t_max is not None else t_first + settings.window(scene)
    logging = not isinstance(log, NullLog)

    stepper = info.stepper(rig)
    st = stepper.state()
    e_ref = kinetic_energy(masses, inertias, st) + 0.5 * masses[0] * v_ref * v_ref
    e_max = settings.energy_factor * e_ref
    events: list[dict] = []
    steps = 0
    outcome = None
    wet = [pm.kind == "wet" for pm in models]
    log.begin(spec, engine, rig)

    def partial(word: str, st_now) -> RunResult:
        return _result(spec, engine, word, st_now, rig, phys, events, steps, wall0, {
            "settled": False, "t_max": t_max, "settings": settings.__dict__.copy()})

    def fail(why: str, where: dict, st_now):
        res = partial("unstable", st_now)
        res.extra["unstable"] = {"why": why, **where}
        log.event(where.get("t", 0.0), str(where.get("pair", "")), "unstable", why)
        log.end(res)
        stepper.close()
        raise RunUnstable(why, where, res)

    try:
        while True:
            t = st.time
            # ---- checks on the state the engine gave us
            for p in st.positions:
                if not (math.isfinite(p[0]) and math.isfinite(p[1]) and math.isfinite(p[2])):
                    fail("non-finite position", {"t": t, "step": steps}, st)
            ke = kinetic_energy(masses, inertias, st)
            if not math.isfinite(ke) or ke > e_max:
                fail(f"runaway kinetic energy {ke:.6g} J (limit {e_max:.6g} J)", {"t": t, "step": steps}, st)
            kin = phys.kinematics(st)
            if phys.inject:
                for k, kn in enumerate(kin):
                    if wet[k] and kn[0] <= 0.0:
                        rt = phys.rt[k]
                        fail(f"gap jumped through the film in one step: x={kn[0]:.6g} m after x={rt.x:.6g} m "
                             f"(rebound gap {rt.x_reb:.6g} m)", {"t": t, "step": steps, "pair": models[k].name}, st)
            # ---- film states, rebound impulses
            evs, impulses = phys.transitions(t, kin, st)
            for k, rt in enumerate(phys.rt):
                if rt.jump is not None:
                    xa, xb, xr = rt.jump
                    fail(f"gap jumped through the film in one step: from x={xa:.6g} m to x={xb:.6g} m, past the "
                         f"rebound gap {xr:.6g} m by more than {100 * settings.rebound_tolerance:g} %",
                         {"t": t, "step": steps, "pair": models[k].name}, st)
            for name, kind, detail in evs:
                events.append({"t": t, "pair": name, "event": kind, "detail": detail})
                log.event(t, name, kind, detail)
            if not any(impulses):
                outcome = outcomes.settled(scene, phys, kin, settle_speed, beta_stop, strings)
                if outcome is not None:
                    break
            if t >= t_max:
                break
            if steps >= settings.max_steps:
                fail(f"step limit {settings.max_steps} reached before the outcome settled", {"t": t, "step": steps}, st)
            # ---- step
            vstar = phys.post_impulse_speeds(kin, impulses) if any(impulses) else None
            dt = policy.choose(kin, vstar)
            forces, torques = phys.forces(st, kin, dt, impulses)
            if logging:  # the state at t with the forces held over [t, t + dt]
                log.step(t, st.positions, phys.pair_quantities())
            stepper.push(forces, torques)
            try:
                stepper.step(dt)
            except Exception as exc:  # the engine's own instability detector
                if type(exc).__name__ == "EngineUnstable":
                    fail(f"engine unstable: {exc}", {"t": t, "step": steps}, st)
                raise
            phys.commit()
            steps += 1
            st = stepper.state()
    except RunUnstable:
        raise
    except BaseException:
        stepper.close()
        close = getattr(log, "close", None)
        if close is not None:  # keep what was buffered (Ctrl-C, a bug): written as incomplete
            close()
        raise
    if logging:  # the final state (its gap and speed; the forces of the last step)
        log.step(st.time, st.positions, phys.pair_quantities())
    settled = outcome is not None
    if outcome is None:
        outcome = outcomes.outcome_word(scene, phys, kin, st.velocities)
    elif scene == "newtons-cradle":
        outcome = outcomes.outcome_word(scene, phys, kin, st.velocities)
    stepper.close()
    res = _result(spec, engine, outcome, st, rig, phys, events, steps, wall0,
                  {"settled": settled, "t_max": t_max})
    log.event(st.time, "", "outcome", outcome)
    log.end(res)
    return res


def _result(spec, engine, outcome, st, rig, phys, events, steps, wall0, extra) -> RunResult:
    from forces.numbers import stokes_number

    u0 = outcomes.striker_speed(phys)
    numbers = {}
    pm0 = phys.models[0]
    if pm0.kind == "wet":
        numbers["St"] = float(stokes_number(pm0.m, u0, pm0.mu, pm0.a))
        n0, du0 = phys.rt[0].n_in, phys.rt[0].du_in
        if pm0.tangential and n0 is not None:
            # measured at film contact: St from the relative speed |du|, St_n from its
            # normal part, Ce = m w0^2/sigma with w0 = |du| sin(theta0)/(4a) (eq. 6.1)
            vn0 = -(du0[0] * n0[0] + du0[1] * n0[1] + du0[2] * n0[2])
            speed = math.sqrt(du0[0] ** 2 + du0[1] ** 2 + du0[2] ** 2)
            numbers["St"] = float(stokes_number(pm0.m, speed, pm0.mu, pm0.a))
            numbers["St_n"] = float(stokes_number(pm0.m, vn0, pm0.mu, pm0.a))
            if pm0.sigma > 0:
                w0 = math.sqrt(max(speed * speed - vn0 * vn0, 0.0)) / (4.0 * pm0.a)
                numbers["Ce"] = pm0.m * w0 * w0 / pm0.sigma
    pairs = {}
    for pm, rt in zip(phys.models, phys.rt):
        pairs[pm.name] = {"film": rt.film.value, "rebounds": rt.n_rebounds, "stuck": rt.stuck,
                          "v_in": rt.v_in, "x_min": rt.x_min, "criterion": rt.criterion,
                          "beta_deg": math.degrees(rt.beta) if pm.tangential else None}
    extra = dict(extra)
    extra.update(striker_speed=u0, pairs=pairs, t_first_contact=rig.meta.get("t_first_contact"))
    return RunResult(
        scene=spec.scene, engine=engine, outcome=outcome, params=dict(spec.values), preset=spec.preset,
        numbers=numbers, velocities=outcomes.lab_velocities(rig, st),
        restitution=outcomes.restitution(spec.scene, phys, st), events=events,
        interactions=list(spec.interactions), steps=steps, sim_time=st.time,
        wall_s=time.perf_counter() - wall0, extra=extra,
    )
