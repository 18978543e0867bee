"""The engine-agnostic run loop: ``run(spec, engine, settings, log) -> RunResult``.

Issue "full pendulum rigs in MuJoCo, pair physics injected every step".  The engine
carries the rigid bodies, gravity and the strings (so centrifugal, Coriolis and string
forces emerge, docs/physics.md section 6); our pair physics is computed here and pushed as external
forces and torques every step.  The loop talks only to the
:class:`stokes_cradle.runners.engines.stepper.Stepper` face:

    state -> pair kinematics -> film states / rebound criteria (impulses)
          -> dt (policy, from the post-impulse kinematics) -> pair forces -> push -> step
          -> commit the dry laws' history -> checks -> log

and stops when the outcome is settled (:func:`stokes_cradle.runners.rig.outcomes.settled`) or at the time
limit.  An unstable run (NaN/Inf state, runaway kinetic energy, a wet gap that jumped
through the film in one step, an engine instability, too many steps) stops with
:class:`RunUnstable`, which says where (time, step, pair) and why and carries the partial
result; ``log.end`` is called first.

A run is a pure function of (spec, engine, settings): no process-global state, every input
and the output picklable, deterministic (tests check reruns are identical).

Cost (``runners/bench/step_cost.py`` measures it beside a bare engine loop): the per-step path
keeps the phases' bound methods and constants in locals, runs the state checks in one pass
(:func:`.free_flight.state_ok`), pushes one flat force list (``Stepper.push_flat``), and, until the first
pair engages, takes the *free-flight fast path* (:func:`.free_flight.coast`) at every state where the
full loop would provably do nothing but bookkeeping and a zero-force coarse step: the
pendulum swing before contact (~500 of the ~550 steps of a release run) then costs the
engine step plus a few microseconds.  Results are bit-identical to the full loop's (a
logged run never coasts; tests compare the two).
"""
from __future__ import annotations

import math
import time

from stokes_cradle.runners.rig import free_flight, outcomes, shared_swing
from stokes_cradle.runners.rig.budget import check_step_budget
from stokes_cradle.runners.rig.capillary import bridge_work
from stokes_cradle.runners.rig.dt_policy import DtPolicy, NumericalSettings, with_string_step_limit
from stokes_cradle.runners.rig.events import EventGuards
from stokes_cradle.runners.engines.registry import engine as engine_info
from stokes_cradle.runners.errors import EngineUnstable, RunUnstable
from stokes_cradle.runners.rig.pair_physics import PairPhysics, kinetic_energy
from stokes_cradle.runners.rig.pair_model import pair_models
from stokes_cradle.runners.result import RunResult
from stokes_cradle.runners.record.runlog import NullLog, RunLog
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.rig import Rig
from stokes_cradle.scenes.scene_numbers import attach_numbers
from stokes_cradle.scenes.spec import SceneSpec


#: the settings of a run given none (frozen, so one instance serves every run: its checks in
#: ``__post_init__`` are not repeated per run)
DEFAULT_SETTINGS = NumericalSettings()


def _settle_speed(settings: NumericalSettings, v_ref: float) -> float:
    return 0.1 * settings.arrest_fraction * v_ref


def check_rig_spec(spec: SceneSpec) -> None:
    """What a rig engine refuses of a spec before anything is built (ParameterError): the
    theory-only options ``published_factors=on`` and ``geometry=contact``."""
    if spec.get("published_factors"):
        # the source's factor of 2 sits in the centrifugal and Coriolis terms of its reduced
        # equations; a rig's rigid bodies follow Newton's laws and cannot carry it, and the
        # capillary prefactor alone would be neither the source nor first principles
        raise ParameterError(
            "parameter published_factors=on is not allowed on a rig engine: it reproduces the source's "
            "reduced equations, use --engine theory (allowed values here: off)")
    if spec.get("geometry", "exact") == "contact":
        # the rigs' bodies have their real centre distance 4a + x: the source's printed
        # d = 4a is a property of its reduced equations only
        raise ParameterError(
            "parameter geometry=contact is not allowed on a rig engine: the engine's spheres are at their real centre "
            "distance 4a + x; use --engine theory for the source's printed geometry (allowed values here: exact)")


def run(spec: SceneSpec, engine: str, settings: NumericalSettings | None = None,
        log: RunLog | None = None, rig: Rig | None = None, kernel: str | None = None,
        models: tuple | None = None) -> RunResult:
    """Run scene ``spec`` on the rig engine ``engine`` ('mujoco', 'mujoco-native',
    'pybullet', 'pybullet-native') with numerical ``settings`` (default
    :class:`NumericalSettings`) and an optional
    :class:`stokes_cradle.runners.record.runlog.RunLog`; returns the
    :class:`~stokes_cradle.runners.result.RunResult` with the scene's St, Ca, Re, Ce filled
    in (:func:`stokes_cradle.scenes.scene_numbers.attach_numbers`), as ``cradle run`` prints
    it.  ``rig`` overrides the rig built from the spec (tests: two-ball Newton's cradle, a
    rotated doublet).  ``kernel`` 'python' | 'compiled' | None (compiled where built): who
    takes the quiet steps (:func:`stokes_cradle.runners.engines.native.driver.compiled_loop`;
    the same steps either way).  ``models``: the pair models of (``spec``, ``rig``) at the
    spec's ``v_imp`` (:func:`pair_models`) when the caller has them (a verified run's levels
    share one rig and so their models: they depend on no numerical setting); built here
    by default.  The public face is :func:`stokes_cradle.run`.

    The run is a :class:`RigRun`: built (the rig, pair models, engine, policies), stepped
    iteration by iteration (:meth:`RigRun.step`) until the outcome settles or the time
    limit, then finished (:meth:`RigRun.finish`).  An unstable run raises
    :class:`RunUnstable` (its log ended, its engine closed); any other exception (Ctrl-C,
    SIGTERM, a bug) closes the engine and the log, kept as incomplete, and goes on up."""
    rig_run = RigRun(spec, engine, settings, log, rig, kernel, models)
    try:
        while rig_run.step():
            pass
    except RunUnstable:
        raise
    except BaseException:
        rig_run.abort()
        raise
    return rig_run.finish()


class RigRun:
    """One rig run, the loop of the module docstring in three parts: ``__init__`` sets it
    up, :meth:`step` takes one iteration (True while the run goes on), :meth:`finish`
    returns the :class:`RunResult`.  Arguments as :func:`run`.

    An iteration at state ``st``: the compiled loop's quiet steps (:meth:`_compiled_steps`)
    or the free-flight fast path (:meth:`_coast_steps`); the checks of the state the engine
    gave (:meth:`_check_state`); the film states and rebound impulses
    (:meth:`_transitions`); the stop tests; then the step, by the compiled loop when it can
    take the rest of the iteration (:meth:`_compiled_rest`), else here, retried shorter if
    it would cross an event (:meth:`_engine_step`)."""

    def __init__(self, spec: SceneSpec, engine: str, settings: NumericalSettings | None = None,
                 log: RunLog | None = None, rig: Rig | None = None, kernel: str | None = None, models=None):
        self.wall0 = time.perf_counter()
        check_rig_spec(spec)
        settings = DEFAULT_SETTINGS if settings is None else settings
        self.log = log = NullLog() if log is None else log
        self.spec, self.engine = spec, engine
        self.info = info = engine_info(engine)
        if rig is None:
            from stokes_cradle.scenes.rig_builder import rig_from_spec

            rig = rig_from_spec(spec)
        self.rig = rig
        self.scene = scene = spec.scene
        v_ref = float(spec.v_imp)
        arrest = spec.get("arrest_fraction")
        arrest = settings.arrest_fraction if arrest is None else float(arrest)
        self.models = models = pair_models(spec, rig, v_ref) if models is None else models
        # ranges of the numerics, a fixed step the strings carry, the step budget (issue 10);
        # then the adaptive free-flight step capped by the strings' stretch mode
        check_step_budget(spec, rig, models, settings, v_ref, injected=not info.native)
        self.settings = settings = with_string_step_limit(settings, rig)
        self.masses = masses = [sp.mass for sp in rig.spheres]
        self.inertias = inertias = [sp.inertia for sp in rig.spheres]
        self.phys = phys = PairPhysics(models, len(rig.spheres), masses, inertias, v_ref, arrest, inject=not info.native,
                                       rebound_tolerance=settings.rebound_tolerance,
                                       event_tolerance=settings.event_tolerance)
        self.policy = policy = DtPolicy(settings, phys, native=info.native)
        self.settle_speed = settle_speed = _settle_speed(settings, v_ref)
        self.beta_stop = beta_stop = math.radians(settings.beta_stop_deg)
        self.strings = strings = bool(rig.strings)
        t_first = float(rig.meta.get("t_first_contact", 0.0) or 0.0)
        self.t_max = t_max = settings.t_max if settings.t_max is not None else t_first + settings.window(scene, strings)
        self.logging = logging = not isinstance(log, NullLog)
        self.spins = spins = getattr(log, "takes_spins", False)  # the log draws the spheres' orientation
        self.stepper = stepper = info.stepper(rig)
        self.st = stepper.state()
        # the reference energy: what the bodies have, the striker's swing, and the work a
        # capillary bridge can do pulling its pair together (a slow bridged pair gains it)
        e_ref = kinetic_energy(masses, inertias, self.st) + 0.5 * masses[0] * v_ref * v_ref
        e_ref += sum(bridge_work(pm) for pm in models)
        if any(sp.fixed for sp in rig.spheres):  # a plate under gravity: a sphere on it can release at
            g = math.sqrt(sum(c * c for c in rig.gravity))  # most M g 2R sinking into it (a soft contact)
            e_ref += sum(sp.mass * g * 2.0 * sp.radius for sp in rig.spheres if not sp.fixed)
        self.e_max = e_max = settings.energy_factor * e_ref
        self.events: list[dict] = []
        self.steps = 0
        self.outcome = None
        self.kin = None
        self.wet_idx = tuple(k for k, pm in enumerate(models) if pm.kind == "wet")
        self.kernel_used = None
        log.begin(spec, engine, rig)
        # the per-step path: bound methods and constants looked up once
        self.kinematics, self.choose = phys.kinematics, policy.choose
        self.forces_flat, self.after_step = phys.forces_flat, phys.after_step
        self.settled_fn = outcomes.settled
        self.push_flat, self.engine_step, self.engine_state = stepper.push_flat, stepper.step, stepper.state
        # events located in time (runners/rig/events.py): injected runs only
        self.ev = ev = EventGuards(phys, settings) if phys.inject else None
        self.kin_next = None
        self.inject = inject = phys.inject
        self.max_steps = max_steps = settings.max_steps
        self.halves = halves = tuple((0.5 * M, 0.5 * I) for M, I in zip(masses, inertias))
        # free-flight fast path (runners/rig/free_flight.py): injected, unlogged runs, until the
        # first pair engages
        self.coast = coast = free_flight.FreeFlight(phys, policy, stepper, masses, inertias, e_max, t_max, max_steps,
                                    (scene, settle_speed, beta_stop, strings)) if inject and not logging else None
        # the compiled loop takes every quiet iteration (the fast path's too, while this loop
        # would take it); Python the events, impulses, located steps and the end
        # (docs/compiled-loop.md); unlogged, the wet pairs' film events too (into self.events)
        from stokes_cradle.runners.engines.native.driver import compiled_loop

        self.compiled, self.kernel_used = compiled_loop(
            kernel, info, phys, policy, stepper, logging=logging, log=log, events=ev, coast=coast, spins=spins,
            halves=halves, e_max=e_max, t_max=t_max, max_steps=max_steps, scene=scene, settle_speed=settle_speed,
            beta_stop=beta_stop, strings=strings, fired_into=self.events)
        if self.compiled is not None:
            self.coast = None
        self.handed = False  # st is a state the compiled loop handed back: the Python iteration takes it
        self.swing = shared_swing.for_run(self)  # a sweep's runs that differ only in mu: one swing

    # ------------------------------------------------------------ failing
    def partial(self, word: str, st_now) -> RunResult:
        """The result so far, with outcome ``word`` (not settled)."""
        return _result(self.spec, self.engine, word, st_now, self.rig, self.phys, self.events, self.steps, self.wall0,
                       {"settled": False, "t_max": self.t_max, "settings": self.settings.__dict__.copy(),
                        "kernel": self.kernel_used})

    def fail(self, why: str, where: dict, st_now):
        """Stop the run as unstable at ``st_now``: the partial result, an ``unstable`` event,
        the log ended, the engine closed; raises :class:`RunUnstable`."""
        res = self.partial("unstable", st_now)
        res.extra["unstable"] = {"why": why, **where}
        self.log.event(where.get("t", 0.0), str(where.get("pair", "")), "unstable", why)
        self.log.end(res)
        self.stepper.close()
        raise RunUnstable(why, where, res)

    def abort(self) -> None:
        """An exception other than RunUnstable went through the loop (Ctrl-C, a bug): close
        the engine and keep what the log buffered (written as incomplete)."""
        self.stepper.close()
        close = getattr(self.log, "close", None)
        if close is not None:
            close()

    # ------------------------------------------------------------ one iteration
    def step(self) -> bool:
        """One iteration of the loop from the current state; False when the run is over
        (the outcome settled or the time limit reached)."""
        if self.swing is not None:
            self._first_steps()
        elif self.compiled is not None and not self.handed:
            self._compiled_steps()
        self.handed = False
        if self.coast is not None:
            self._coast_steps()
        st = self.st
        t = st.time
        kin = self._check_state(st, t)
        impulses, hit = self._transitions(st, t, kin)
        if not hit:
            self.outcome = self.settled_fn(self.scene, self.phys, kin, self.settle_speed, self.beta_stop, self.strings)
            if self.outcome is not None:
                return False
        if t >= self.t_max:
            return False
        if self.steps >= self.max_steps:
            self.fail(f"step limit {self.settings.max_steps} reached before the outcome settled",
                      {"t": t, "step": self.steps}, st)
        # ---- step (rejected and retried shorter if it would cross a film event: events.py)
        if self.compiled is not None and self.compiled.reason != "crossed" and self._compiled_rest(kin, impulses, hit):
            return True
        self._engine_step(st, t, kin, impulses, hit)
        return True

    def _compiled_steps(self) -> None:
        """The compiled loop's quiet steps from the current state, up to a state it hands back."""
        n_c, self.st, why = self.compiled.advance(self.st, self.steps)
        self.steps += n_c
        if n_c:
            self.kin_next = None
        if why == "unstable":
            self.fail(f"engine unstable: {self.compiled.unstable_message}", {"t": self.st.time, "step": self.steps},
                      self.st)

    def _first_steps(self) -> None:
        """The first iteration's quiet steps with a shared swing: the kept swing taken over,
        or stepped here and kept for the others (:mod:`.shared_swing`)."""
        branch, self.swing = self.swing, None
        with self.compiled.events_handed_back():  # the swing ends at the first film contact
            if not branch.take(self):
                self._compiled_steps()
                branch.keep(self)
        if self.compiled.reason == "event":  # the kernel fires that contact itself where it can
            self._compiled_steps()

    def _coast_steps(self) -> None:
        """The free-flight fast path (:func:`.free_flight.coast`) while it is worth trying."""
        if not self.coast.alive():
            self.coast = None
            return
        n_c, self.st, exc = free_flight.coast(self.coast, self.st, self.steps)
        self.steps += n_c
        if n_c:
            self.kin_next = None
        if exc is not None:  # the engine's own instability detector, as in _engine_step
            if isinstance(exc, EngineUnstable):
                self.fail(f"engine unstable: {exc}", {"t": self.st.time, "step": self.steps}, self.st)
            raise exc

    def _check_state(self, st, t: float) -> list:
        """The checks on the state the engine gave (finite positions, the kinetic energy
        within its bound, no wet gap through its film); returns the pairs' kinematics."""
        if not free_flight.state_ok(st, self.halves, self.e_max):
            for p in st.positions:
                if not (math.isfinite(p[0]) and math.isfinite(p[1]) and math.isfinite(p[2])):
                    self.fail("non-finite position", {"t": t, "step": self.steps}, st)
            ke = kinetic_energy(self.masses, self.inertias, st)
            if not math.isfinite(ke) or ke > self.e_max:
                self.fail(f"runaway kinetic energy {ke:.6g} J (limit {self.e_max:.6g} J)",
                          {"t": t, "step": self.steps}, st)
        kin = self.kin_next if self.kin_next is not None else self.kinematics(st)
        self.kin = kin
        self.kin_next = None
        if self.inject:
            for k in self.wet_idx:
                kn = kin[k]
                if kn[0] <= 0.0:
                    rt = self.phys.rt[k]
                    self.fail(f"gap jumped through the film in one step: x={kn[0]:.6g} m after x={rt.x:.6g} m "
                              f"(rebound gap {rt.x_reb:.6g} m)", {"t": t, "step": self.steps,
                                                                  "pair": self.models[k].name}, st)
        return kin

    def _transitions(self, st, t: float, kin: list) -> tuple[list, bool]:
        """Film states and rebound impulses at ``st`` (events recorded and logged);
        returns (impulses, whether any is non-zero)."""
        phys = self.phys
        evs, impulses = phys.transitions(t, kin, st)
        if phys.jumped:
            for k, rt in enumerate(phys.rt):
                if rt.jump is not None:
                    xa, xb, xr = rt.jump
                    self.fail(f"gap jumped through the film in one step: from x={xa:.6g} m to x={xb:.6g} m, past the "
                              f"rebound gap {xr:.6g} m by more than {100 * self.settings.rebound_tolerance:g} %",
                              {"t": t, "step": self.steps, "pair": self.models[k].name}, st)
        if evs:
            for name, kind, detail in evs:
                self.events.append({"t": t, "pair": name, "event": kind, "detail": detail})
                self.log.event(t, name, kind, detail)
        return impulses, any(impulses)

    def _compiled_rest(self, kin: list, impulses: list, hit: bool) -> bool:
        """The compiled loop takes the rest of this iteration and goes on (True), unless its
        step would cross an event (False: :meth:`_engine_step` takes it and locates the event,
        as at a state it handed back because its step would cross one)."""
        n_c, st_c, why = self.compiled.advance(self.st, self.steps, (kin, impulses, hit))
        if not (n_c or why == "unstable"):
            return False
        self.steps += n_c
        self.st = st_c
        self.kin_next = None
        if why == "unstable":
            self.fail(f"engine unstable: {self.compiled.unstable_message}", {"t": self.st.time, "step": self.steps},
                      self.st)
        self.handed = True
        return True

    def _engine_step(self, st, t: float, kin: list, impulses: list, hit: bool) -> None:
        """One engine step from ``st`` with the pair forces held over it, retried shorter
        when it would cross an event (:meth:`EventGuards.locate`), logged, committed."""
        phys, stepper, ev, logging = self.phys, self.stepper, self.ev, self.logging
        kinematics, after_step, state = self.kinematics, self.after_step, self.engine_state
        vstar = phys.post_impulse_speeds(kin, impulses) if hit else None
        dt = self.choose(kin, vstar)
        guards, G0 = ev.start(kin, vstar) if ev is not None else (None, 0.0)
        if guards:
            token = stepper.snapshot()
            retry = phys.retry_token()
        self.push_flat(self.forces_flat(st, kin, dt, impulses, hit))
        quantities = phys.pair_quantities() if logging else None  # the forces held over the step
        try:
            self.engine_step(dt)
            # turning pairs: their radial motion and turn advanced in the rotating pair frame
            st_new = after_step(st, state(), dt, stepper)
            kin_new = None
            if guards:
                kin_new = kinematics(st_new)
                G1 = ev.value(guards, kin, kin_new, st_new)
                if G1 < -1.0:
                    trial = _TrialStep(self, st, kin, impulses, hit, token, retry)
                    dt, st_new, kin_new = ev.locate(trial, guards, G0, dt, G1, kin)
                    if logging:
                        quantities = trial.quantities[-1]
        except EngineUnstable as exc:  # the engine's own instability detector
            self.fail(f"engine unstable: {exc}", {"t": t, "step": self.steps}, st)
        if logging:  # the state at t with the forces held over [t, t + dt]
            self.log.step(t, st.positions, quantities, *((st.angular_velocities,) if self.spins else ()))
        phys.commit()
        self.steps += 1
        self.st = st_new
        self.kin_next = kin_new

    # ------------------------------------------------------------ the end
    def finish(self) -> RunResult:
        """The result of a run that stopped (settled or at the time limit): the outcome word,
        the engine closed, the log ended."""
        phys, st, kin, scene, log = self.phys, self.st, self.kin, self.scene, self.log
        if self.logging:  # the final state (its gap and speed; the forces of the last step)
            log.step(st.time, st.positions, phys.pair_quantities(), *((st.angular_velocities,) if self.spins else ()))
        outcome = self.outcome
        settled = outcome is not None
        provisional = None
        if not settled:
            # stopped by the time limit: no settled word is asserted (README glossary); what the
            # pair states read there is kept for the curious
            if any(rt.engaged for rt in phys.rt):
                provisional = outcomes.outcome_word(scene, phys, kin, st.velocities)
            outcome = "undecided"
        elif scene == "newtons-cradle":
            outcome = outcomes.outcome_word(scene, phys, kin, st.velocities)
        self.stepper.close()
        res = _result(self.spec, self.engine, outcome, st, self.rig, phys, self.events, self.steps, self.wall0,
                      {"settled": settled, "provisional_outcome": provisional, "t_max": self.t_max,
                       **_event_counts(self.ev), "kernel": self.kernel_used})
        attach_numbers(res, self.spec)
        if self.info.native:  # say what the baseline computed and flag its impossible restitution
            outcomes.native_baseline_record(res, self.engine, self.rig)
        log.event(st.time, "", "outcome", outcome)
        log.end(res)
        return res


class _TrialStep:
    """A step of length ``dt_try`` retried from the iteration's state (the event guards'
    root finder calls it): back to the snapshot, the forces for ``dt_try``, the step;
    returns (state, kinematics).  ``quantities``: the logged forces of each trial."""

    def __init__(self, rig_run: RigRun, st, kin, impulses, hit, token, retry):
        self.r, self.st, self.kin, self.impulses, self.hit = rig_run, st, kin, impulses, hit
        self.token, self.retry = token, retry
        self.quantities: list = []

    def __call__(self, dt_try: float):
        r = self.r
        r.stepper.restore(self.token)
        r.phys.restore_retry(self.retry)
        r.push_flat(r.forces_flat(self.st, self.kin, dt_try, self.impulses, self.hit))
        if r.logging:
            self.quantities.append(r.phys.pair_quantities())
        r.engine_step(dt_try)
        s1 = r.after_step(self.st, r.engine_state(), dt_try, r.stepper)
        return s1, r.kinematics(s1)


def _event_counts(ev) -> dict:
    """The cost of locating events: extra (retried) engine steps, events landed on, and
    events the root finder gave up on (runners/rig/events.py)."""
    if ev is None:
        return {}
    return {"event_trials": ev.rejected, "events_located": ev.located, "events_unlocated": ev.unlocated}


def _result(spec, engine, outcome, st, rig, phys, events, steps, wall0, extra) -> RunResult:
    from stokes_cradle.forces.numbers import stokes_number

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
    if any(pm.kind == "dry" for pm in phys.models):
        extra.update(outcomes.contact_durations(phys))
    return RunResult(
        scene=spec.scene, engine=engine, outcome=outcome, params=dict(spec.values), preset=spec.preset,
        numbers=numbers, velocities=outcomes.lab_velocities(rig, st, phys.physical_velocities(st)),
        restitution=outcomes.restitution(spec.scene, phys, st), events=events,
        interactions=list(spec.interactions), steps=steps, sim_time=st.time,
        wall_s=time.perf_counter() - wall0, extra=extra,
    )
