"""The compiled loop's face to the run loop (issue 12; docs/compiled-loop.md).

:class:`CompiledLoop` holds one run in the C layout (:mod:`.layout`) and advances it by
*quiet steps* - every step at which the Python loop would change no film or contact state,
deliver no impulse, fire no event and not stop: the free-flight fast path while the loop
would take it, the films (staggered lubrication, films sharing a sphere solved together),
the dry contacts between their touch and separation, the turning pairs advanced in their
rotating frame, the event guards of every step (a step that would cross an event is
located by trial steps in C on MuJoCo, ``cradle_locate.c``; on PyBullet it is undone and
handed back, so that Python locates it), the settled test, the dt policy and the log
rows - until it needs Python: then it hands back the state at which the Python loop takes
the iteration with its own code (events, impulses, the end of the run, failures), and is
called again at the next iteration.  The run's pair runtimes, ``PairPhysics``' step
bookkeeping and the stepper's clock are copied into C on entry and back on return, so
everything outside looks exactly as if the Python loop had taken those steps.

- MuJoCo: ``cr_mj_advance`` steps the engine from C (the wheel's ``mj_step`` on the
  bindings' ``mjModel``/``mjData``), no Python per step;
- PyBullet (no C API to step from C): Python reads the state and steps the engine, the C
  kernel does the pair physics of the step (``cr_kernel_begin`` / ``cr_kernel_after``).
"""
from __future__ import annotations

import ctypes as C
from contextlib import contextmanager
from itertools import chain
from time import perf_counter

from stokes_cradle.runners.engines.native import fired, layout, loader
from stokes_cradle.runners.engines.stepper import BodyState

_OBLIQUE = ("oblique-pendulum", "oblique-free")
#: log rows buffered in C between flushes
LOG_CAP = 4096


def availability(backend: str, native: bool) -> tuple[bool, str]:
    """(the compiled loop can take runs of this engine, why not)."""
    if native:
        return False, "native contacts: nothing is injected, the Python loop only watches"
    if backend == "mujoco":
        return loader.mujoco_status()
    return loader.kernel_status()


class CompiledLoop:
    """One run's compiled path (module docstring).  ``phys``: the run's PairPhysics;
    ``policy``: its DtPolicy; ``stepper``: the engine; ``events``: its EventGuards; ``coast``:
    the run loop's free-flight fast path (:class:`~stokes_cradle.runners.rig.free_flight.FreeFlight`) or None; ``fired_into``:
    the run's event list, for an unlogged run whose wet pairs' film events the kernel fires
    itself (:meth:`fire_events`); the rest are the run loop's constants."""

    def __init__(self, phys, policy, stepper, *, backend, events, coast, log, spins, halves, e_max, t_max, max_steps,
                 scene, settle_speed, beta_stop, strings, fired_into=None):
        from stokes_cradle.runners.rig.events import MAX_TRIALS
        from stokes_cradle.runners.rig.outcomes import ARREST_G_TOL

        self.lib = loader.library()
        self.phys, self.stepper, self.backend, self.log = phys, stepper, backend, log
        s = policy.s
        r = self.run = layout.Run()
        r.n_bodies, r.n_pairs = phys.n, len(phys.models)
        r.scene = 1 if scene in _OBLIQUE else 0
        r.strings, r.fixed, r.coupled, r.bridged = strings, policy.fixed, phys.coupled, phys.bridged
        r.dt_fixed, r.dt_coarse = s.dt_fixed, s.dt_coarse
        for name in ("gap_fraction", "rebound_window", "landing_overshoot", "film_steps", "rotation_step",
                     "contact_steps", "hard_overlap", "dt_min", "rebound_tolerance"):
            setattr(r, name, getattr(s, name))
        r.v_ref, r.v_arrest, r.arrest_g_tol = phys.v_ref, phys.v_arrest, ARREST_G_TOL
        r.ev_tol = events.tol
        # a step that crosses an event is located in C (cradle_locate.c) where C steps the engine
        self.events = events
        r.locate_on, r.loc_max_trials = backend == "mujoco", MAX_TRIALS
        r.e_max, r.t_max, r.settle_speed, r.beta_stop = e_max, t_max, settle_speed, beta_stop
        r.max_steps = max_steps
        rows = r.halves  # (one view of the array: each r.halves makes a new one)
        for b, (hM, hI) in enumerate(halves):
            rows[b] = (hM, hI)
        lub = {k: a for a, (k, *_rest) in enumerate(phys.lubricated_pairs)}
        r.n_lub = len(lub)
        self._kinds = []
        for k, (pm, law) in enumerate(zip(phys.models, phys.laws)):
            r.pair[k] = layout.pack_pair(pm, law, events.dry_scale[k], phys.touch_band[k], lub.get(k, -1))
            self._kinds.append((pm.kind, bool(law is not None and law.history), bool(pm.tangential), k in lub))
        # the free-flight fast path: tried while the Python loop would try it (free_flight.FreeFlight)
        r.coast_on = coast is not None
        r.coast_usable = bool(coast is not None and coast.usable)
        self.record = None  # the run's extra['kernel'] record (compiled_loop sets it)
        self._nb6 = 6 * phys.n
        self._forces = (C.c_double * (6 * layout.MAX_BODIES)).from_buffer(r, layout.Run.forces.offset)
        self._state = (C.c_double * layout.STATE_DOUBLES).from_buffer(r, layout.Run.st.offset)
        self._state1 = (C.c_double * layout.STATE_DOUBLES).from_buffer(r, layout.Run.st1.offset)
        self._rts = (C.c_double * (layout.RT_DOUBLES * layout.MAX_PAIRS)).from_buffer(r, layout.Run.rt.offset)
        self._kin = (C.c_double * (8 * layout.MAX_PAIRS)).from_buffer(r, layout.Run.kin.offset)
        self._imp = (C.c_double * layout.MAX_PAIRS).from_buffer(r, layout.Run.imp.offset)
        self._ref = C.byref(r)
        self._cached = 0  # entries of phys.coupling_matrices mirrored in C (two-film groups: _n_cache)
        self._n_cache = 0
        # logging: rows buffered in C, flushed to log.step in order (the same calls as the Python loop's)
        self._spins = bool(spins)
        if log is not None:
            r.logging, r.spins = 1, self._spins
            r.log_row = layout.log_row_length(phys.n, len(phys.models), self._spins)
            r.log_cap = LOG_CAP
            self._rows = (C.c_double * (LOG_CAP * r.log_row))()
            r.log_rows = C.cast(self._rows, C.POINTER(C.c_double))
            self._quantities = tuple((pm.name, pm.kind == "wet", pm.mu, pm.a, pm.x_max, pm.tangential, pm.bridge)
                                     for pm in phys.models)
        if backend == "mujoco":
            r.scaled, r.lu, r.vu, r.wu, r.tu, r.fu, r.tqu = stepper.unit_factors()
            r.m, r.d = stepper.model._address, stepper.data._address  # the bindings' mjModel*/mjData*
            r.mj_step = loader.mj_step_address()
        else:  # PyBullet: the kernel adds the stepper's string forces (PybulletStepper.step)
            springs = stepper.string_springs
            if len(springs) > len(r.pb_strings):
                raise ValueError(f"{len(springs)} strings: the compiled loop takes up to {len(r.pb_strings)}")
            for k, (i, px, py, pz, L, kk) in enumerate(springs):
                sg = r.pb_strings[k]
                sg.sphere, sg.px, sg.py, sg.pz, sg.L, sg.k = i, px, py, pz, L, kk
            r.n_strings = len(springs)
            self._applied = ((C.c_double * (6 * layout.MAX_BODIES)).from_buffer(r, layout.Run.applied.offset)
                             if r.n_strings else self._forces)  # no strings: the load is the pair forces
        self.reason = ""
        self.unstable_message = ""
        self._event_sink = None  # RigRun.events, once the kernel fires events itself (fire_events)
        self._ev = (C.c_double * (layout.EV_DOUBLES * layout.EV_CAP)).from_buffer(r, layout.Run.ev.offset)
        if fired_into is not None and log is None:
            self.fire_events(fired_into)
        #: seconds spent stepping in the kernel (MuJoCo: in C; PyBullet: the kernel's step loop,
        #: engine calls included), and the steps taken there: what `cradle bench` section c
        #: sets against a bare engine step
        self.kernel_seconds = 0.0

    # ------------------------------------------------------------ entry and exit
    def _enter(self, st, steps: int, resume) -> None:
        r, phys, n = self.run, self.phys, self.phys.n
        if resume is not None:  # Python took the state's film states and impulses: C the rest of the iteration
            kin, impulses, hit = resume
            flat = []
            for x, nn, v, u_t in kin:
                flat.append(x)
                flat += nn
                flat.append(v)
                flat += u_t if u_t is not None else (0.0, 0.0, 0.0)
            self._kin[:len(flat)] = flat
            r.resume, r.hit = 1, bool(hit)
            if hit:
                self._imp[:len(impulses)] = impulses
        buf = self._state
        buf[0] = st.time
        p0, u0, w0 = layout.POS0, layout.VEL0, layout.ANG0
        buf[p0:p0 + 3 * n] = list(chain.from_iterable(st.positions))
        buf[u0:u0 + 3 * n] = list(chain.from_iterable(st.velocities))
        buf[w0:w0 + 3 * n] = list(chain.from_iterable(st.angular_velocities))
        rts, N = self._rts, layout.RT_DOUBLES
        for k, rt in enumerate(phys.rt):
            rts[k * N:(k + 1) * N] = layout.rt_values(rt)
        r.steps = steps
        b = phys.step_bookkeeping()
        r.dt_prev, r.dt_accepted, r.s_hold = b.dt_prev, b.dt_accepted, b.s_hold
        if b.head_on_checked != bool(r.head_on_checked):
            r.head_on_checked = b.head_on_checked
            A = b.head_on_A
            r.head_on_valid = A is not None
            if A is not None:
                P = len(A)
                for a in range(P):
                    for b in range(P):
                        r.head_on_A[a * P + b] = A[a][b]
        info = phys.coupling_matrices
        if len(info) != self._cached:  # mirror the two-film coupling matrices Python cached
            pairs = [(key, A) for key, A in info.items() if len(key) == 2][:layout.MAX_CACHE]
            for c, ((p, q), A) in enumerate(pairs):
                r.cache_mask[c] = (1 << p) | (1 << q)
                r.cache_A[c][0], r.cache_A[c][1], r.cache_A[c][2], r.cache_A[c][3] = A[0][0], A[0][1], A[1][0], A[1][1]
            r.n_cache = self._n_cache = len(pairs)
            self._cached = len(info)
        if self.backend == "mujoco":
            r.t, r.tm, dt, dtm = self.stepper.clock()
            r.dt_cur = dt if dt is not None else 0.0
            r.dtm = dtm if dtm is not None else 0.0

    def fire_events(self, sink: list) -> None:
        """Let the kernel fire the wet pairs' film events and rebound impulses itself
        (cradle_fire.c), the events appended to ``sink`` (the run's event list) in order as
        the Python loop appends them: for unlogged runs (a logged run's ``log.event`` calls
        interleave with its rows; they stay Python's)."""
        self._event_sink = sink
        self.run.fire_on = 1

    @contextmanager
    def events_handed_back(self):
        """Inside: every event is handed back to Python again (a shared swing ends at the
        first film contact, runners/rig/shared_swing.py)."""
        on = self.run.fire_on
        self.run.fire_on = 0
        try:
            yield
        finally:
            self.run.fire_on = on

    def _replay_events(self) -> None:
        """The events the kernel fired, into the run's list (:func:`.fired.replay`)."""
        r, D = self.run, layout.EV_DOUBLES
        flat = self._ev[:r.ev_n * D]
        fired.replay([flat[a:a + D] for a in range(0, len(flat), D)], self.phys, self._event_sink)
        if self.record is not None:
            self.record["events_fired"] += r.ev_n
        r.ev_n = 0

    def _leave(self, n: int) -> None:
        r, phys = self.run, self.phys
        self.reason = layout.REASONS[r.reason]
        if self.record is not None:
            self.record["hand_backs"] += 1
        if r.loc_rejected:
            self._take_located()
        if self.backend == "mujoco" and r.dt_cur:  # the timestep set for a step that was then undone stays set
            self.stepper.timestep_set(r.dt_cur, r.dtm)
        if n == 0 and r.reason != layout.UNSTABLE:
            return  # nothing changed (the kernel put the runtimes back)
        N = layout.RT_DOUBLES
        rts = self._rts[:N * len(self._kinds)]
        for k, (rt, (kind, history, tangential, lub)) in enumerate(zip(phys.rt, self._kinds)):
            layout.unpack_rt(rts[k * N:(k + 1) * N], rt, kind, history, tangential, lub)
        b = phys.step_bookkeeping()
        b.dt_prev, b.dt_accepted, b.s_hold = r.dt_prev, r.dt_accepted, r.s_hold
        if r.head_on_checked and not b.head_on_checked:
            b.head_on_checked = True
            if r.head_on_valid:
                P = r.n_pairs
                b.head_on_A = [[r.head_on_A[a * P + c] for c in range(P)] for a in range(P)]
        phys.set_step_bookkeeping(b)  # (drops the half-step lag memo: the state moved on)
        n_cache = r.n_cache
        if n_cache != self._n_cache:  # the kernel cached a two-film coupling matrix: Python's cache gets it too
            info = phys.coupling_matrices
            known = {(1 << key[0]) | (1 << key[1]) for key in info if len(key) == 2}
            for c in range(n_cache):
                mask = r.cache_mask[c]
                if mask not in known:
                    p, q = [k for k in range(r.n_pairs) if mask >> k & 1]
                    A = r.cache_A[c]
                    info[(p, q)] = [[A[0], A[1]], [A[2], A[3]]]
            self._cached = len(info)
            self._n_cache = n_cache
        if r.ev_n:
            self._replay_events()
        if self.backend == "mujoco":
            self.stepper.stepped_elsewhere(r.t, r.tm)

    def _take_located(self) -> None:
        """The located steps C took since the last hand-back: their cost into the run's
        EventGuards counters (as if ``EventGuards.locate`` had run), their number into the
        ``extra['kernel']`` record (``located_steps``)."""
        r, ev = self.run, self.events
        ev.rejected += r.loc_rejected
        ev.located += r.loc_located
        ev.unlocated += r.loc_unlocated
        if self.record is not None:
            self.record["located_steps"] += r.loc_steps
        r.loc_rejected = r.loc_located = r.loc_unlocated = r.loc_steps = 0

    def state(self) -> BodyState:
        """The BodyState the kernel holds (the last accepted step's, corrected by the rotating
        frame as the Python loop's after_step does, or the one before a failed step)."""
        v, n3 = self._state[:], 3 * self.phys.n
        P, U, W = v[layout.POS0:layout.POS0 + n3], v[layout.VEL0:layout.VEL0 + n3], v[layout.ANG0:layout.ANG0 + n3]
        return BodyState(v[0], list(zip(P[0::3], P[1::3], P[2::3])), list(zip(U[0::3], U[1::3], U[2::3])),
                         list(zip(W[0::3], W[1::3], W[2::3])))

    def _flush_rows(self) -> None:
        """The buffered log rows as log.step calls (pair quantities as PairPhysics.pair_quantities)."""
        from stokes_cradle.forces.lubrication import P_ATM

        r, log = self.run, self.log
        L, nb = r.log_row, self.phys.n
        rows = self._rows[:r.log_n * L]
        spins = self._spins
        q0 = 1 + 3 * nb * (2 if spins else 1)
        for at in range(0, r.log_n * L, L):
            row = rows[at:at + L]
            positions = [tuple(row[1 + 3 * b:4 + 3 * b]) for b in range(nb)]
            pairs = {}
            o = q0
            for name, wet, mu, a, xm, tangential, bridge in self._quantities:
                x, v_n, F_n, F_t, beta, omega, F_c = row[o:o + layout.LOG_PAIR]
                o += layout.LOG_PAIR
                q = {"gap": x, "v_n": v_n, "F_n": F_n}
                if wet and x > 0.0:
                    frac = 1.0 - (x / xm) ** 2 if x < xm else 0.0
                    q["pressure"] = 3.0 * mu * a * v_n / (x * x) * frac + P_ATM
                if tangential:
                    q.update(F_t=F_t, beta=beta, omega=omega)
                if bridge:
                    q["F_c"] = F_c
                pairs[name] = q
            if spins:
                log.step(row[0], positions, pairs, [tuple(row[1 + 3 * nb + 3 * b:4 + 3 * nb + 3 * b]) for b in range(nb)])
            else:
                log.step(row[0], positions, pairs)
        r.log_n = 0

    # ------------------------------------------------------------ advancing
    def advance(self, st, steps: int, resume=None):
        """Quiet steps from state ``st`` (``steps`` taken so far): returns (steps taken, the
        state reached, why it stopped: a :data:`layout.REASONS` word).  'unstable': the engine
        failed in the step from the state returned (MuJoCo reset its data, PyBullet's state
        went non-finite), its message in :attr:`unstable_message`.

        ``resume`` = (kin, impulses, hit): the Python loop took the film states and rebound
        impulses of the iteration at ``st`` (``kin`` as transitions left it); the kernel
        takes the rest of that iteration - dt, guards, forces, the step - and goes on.  If
        that step would cross an event, MuJoCo: the kernel locates it (its trials hold the
        iteration's impulses); PyBullet, or a step the kernel does not take: nothing is
        changed and it returns (0, st, 'crossed' / 'unsupported'), and the Python loop takes
        the step itself and locates the event."""
        self._enter(st, steps, resume)
        r = self.run
        total = 0
        try:
            while True:
                t0 = perf_counter()
                if self.backend == "mujoco":
                    with loader.profiler_off():  # (the bindings' timer callback: a third or more of a bare step)
                        n = self.lib.cr_mj_advance(self._ref, 1 << 62)
                else:
                    n = self._advance_pybullet()
                self.kernel_seconds += perf_counter() - t0
                total += n
                if r.log_n:
                    self._flush_rows()
                if not (r.reason == layout.BUDGET and r.logging):
                    break
        finally:
            self._leave(total)
        if self.record is not None:
            self.record["compiled_steps"] += total
        if self.reason == "unstable":
            if self.backend == "mujoco":
                from stokes_cradle.runners.errors import EngineUnstable

                try:
                    self.stepper.raise_unstable(r.t_expected, r.dt_failed)
                except EngineUnstable as exc:  # its message is the diagnostic
                    self.unstable_message = str(exc)
            return total, self.state(), self.reason
        return total, (self.state() if total else st), self.reason

    def _advance_pybullet(self) -> int:
        """PyBullet: Python reads the state and steps the engine, C does the pair physics
        of the step, adds the string forces (the whole load: ``step_applied``) and says which
        bodies the rotating frame put back on the arc (``set_linear_state``)."""
        from stokes_cradle.runners.errors import EngineUnstable

        r, lib, ref = self.run, self.lib, self._ref
        begin, after = lib.cr_kernel_begin, lib.cr_kernel_after
        st1, applied, state = self._state1, self._applied, self._state
        stepper = self.stepper
        step, read, snapshot, restore_read, set_linear = (stepper.step_applied, stepper.read_into, stepper.snapshot,
                                                          stepper.restore_as_read, stepper.set_linear_state)
        nb6 = self._nb6
        p0, u0, w0 = layout.POS0, layout.VEL0, layout.ANG0
        n = 0
        pushed = False
        try:
            while True:
                if not begin(ref):
                    break
                token = snapshot() if r.n_guards else None
                step(applied[:nb6], r.dt)
                pushed = True
                try:
                    read(st1, p0, u0, w0)
                except EngineUnstable as exc:
                    self.unstable_message = str(exc)
                    r.reason = layout.UNSTABLE
                    break
                if not after(ref):  # the step crossed an event: back to its start, Python locates it
                    restore_read(token)
                    break
                for s in range(r.n_set):
                    b = r.set_body[s]
                    set_linear(b, tuple(state[p0 + 3 * b:p0 + 3 * b + 3]), tuple(state[u0 + 3 * b:u0 + 3 * b + 3]))
                n += 1
                if r.logging and r.log_n >= r.log_cap:
                    r.reason = layout.BUDGET
                    break
            return n
        finally:
            if pushed:  # what the stepper holds after the Python loop's last push
                stepper.push_flat(self._forces[:nb6])



def _probe_once(stepper) -> tuple[bool, str]:
    """:func:`loader.probe` of the stepper's mjModel/mjData, once per pair of them: a pooled
    stepper keeps its model and data for life, and where the library sees their fields is
    fixed by the two builds' struct layouts, so a pair that passed passes again (a
    failure is probed again, every run)."""
    model, data = stepper.model, stepper.data
    seen = getattr(stepper, "layout_probed", None)
    if seen is not None and seen[0] is model and seen[1] is data:
        return True, ""
    ok, why = loader.probe(model, data)
    if ok:
        stepper.layout_probed = (model, data)
    return ok, why


def compiled_loop(kernel, info, phys, policy, stepper, *, logging, log, **constants):
    """The run loop's hook: (a :class:`CompiledLoop` or None, the ``extra['kernel']``
    record {'loop': 'compiled' | 'python', 'note': why not compiled or where not,
    'compiled_steps': the steps the compiled loop took, 'events_fired': the events it fired
    itself, 'hand_backs': how often it returned to Python (compiled only)}).

    ``kernel`` None (default): compiled where it can run, else Python with the reason in
    the note; 'python': the Python loop; 'compiled': compiled, or a ParameterError saying
    why it cannot run.  ``info``: the engine's registry entry; ``constants``: the keyword
    arguments of :class:`CompiledLoop` the run loop owns."""
    from stokes_cradle.runners.engines.names import KERNELS
    from stokes_cradle.runners.errors import ParameterError

    if kernel not in (None,) + KERNELS:
        raise ParameterError(f"parameter kernel={kernel!r} is not allowed: expected one of {', '.join(KERNELS)}")
    if kernel == "python":
        return None, {"loop": "python", "note": "asked for (kernel=python)"}
    backend = getattr(info, "backend", None)  # (an engine entry without one: a test's stand-in)
    if getattr(stepper, "user_model", False):
        ok, why = False, "a user's MJCF model: the Python loop steps it (runners/engines/mjcf_user.py)"
    elif backend not in ("mujoco", "pybullet"):
        ok, why = False, f"no compiled driver for this engine (backend {backend!r})"
    else:
        ok, why = availability(backend, info.native)
    if ok:
        why = layout.supported(phys.models) or ""
        ok = not why
    if ok and backend == "mujoco":
        ok, why = _probe_once(stepper)
        if ok and (stepper.model.nq != 7 * phys.n or stepper.model.nv != 6 * phys.n):
            ok, why = False, f"a model of {stepper.model.nq} qpos / {stepper.model.nv} dofs (not free spheres only)"
    if not ok:
        if kernel == "compiled":
            stepper.close()
            raise ParameterError(f"parameter kernel=compiled is not allowed for this run: {why} (allowed: python)")
        return None, {"loop": "python", "note": why}
    loop = CompiledLoop(phys, policy, stepper, backend=backend, log=log if logging else None, **constants)
    loop.record = {"loop": "compiled", "note": "MuJoCo stepped from C" if backend == "mujoco"
                   else "PyBullet stepped from Python, the pair physics in C", "compiled_steps": 0,
                   "located_steps": 0, "events_fired": 0, "hand_backs": 0}
    return loop, loop.record
