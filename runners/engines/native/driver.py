"""The compiled loop's face to the run loop (issue 12; docs/compiled-loop.md).

:class:`CompiledLoop` holds one run in the C layout (:mod:`.layout`) and advances it by
*quiet steps* - steps at states where the Python loop would do nothing but bookkeeping and
one step (phase 1: the states of the loop's free-flight fast path, ``run_loop._coast``) -
until it needs Python: then it hands back the state at which the Python loop takes the
iteration with its own code (films, events, the end of the run, failures), and is called
again; once a pair has engaged it steps aside for good.  The run's pair runtimes, the
stepper's clock and ``PairPhysics._dt_prev`` are copied into C on entry and back on
return, so everything outside looks exactly as if the Python loop had taken those steps.

- MuJoCo: ``cr_mj_advance`` steps the engine from C (the wheel's ``mj_step`` on the
  bindings' ``mjModel``/``mjData``), no Python per step;
- PyBullet (no C API to step from C): Python reads the state and steps the engine, the C
  kernel does the pair physics of the step (``cr_kernel_begin`` / ``cr_kernel_commit``).
"""
from __future__ import annotations

import ctypes as C

from stokes_cradle.runners.engines.native import layout, loader
from stokes_cradle.runners.engines.stepper import BodyState

_OBLIQUE = ("oblique-pendulum", "oblique-free")


def availability(backend: str, native: bool) -> tuple[bool, str]:
    """(the compiled loop can take runs of this engine, why not)."""
    if native:
        return False, "native contacts: nothing is injected, the Python loop only watches"
    if backend == "mujoco":
        return loader.mujoco_status()
    return loader.kernel_status()


class CompiledLoop:
    """One run's compiled quiet-step path (module docstring).  ``phys``: the run's
    PairPhysics; ``policy``: its DtPolicy; ``stepper``: the engine; the rest are the run
    loop's constants."""

    def __init__(self, phys, policy, stepper, *, backend, halves, e_max, t_max, max_steps, scene, settle_speed,
                 beta_stop, strings):
        from stokes_cradle.runners.rig.outcomes import ARREST_G_TOL

        self.lib = loader.library()
        self.phys, self.stepper, self.backend = phys, stepper, backend
        s = policy.s
        r = self.run = layout.Run()
        r.n_bodies, r.n_pairs = phys.n, len(phys.models)
        r.scene = 1 if scene in _OBLIQUE else 0
        r.strings, r.fixed, r.coupled, r.bridged = strings, policy.fixed, phys._coupled, phys._bridged
        r.dt_fixed, r.dt_coarse = s.dt_fixed, s.dt_coarse
        for name in ("gap_fraction", "rebound_window", "landing_overshoot", "film_steps", "rotation_step",
                     "contact_steps", "hard_overlap", "dt_min"):
            setattr(r, name, getattr(s, name))
        r.v_ref, r.v_arrest, r.arrest_g_tol = phys.v_ref, phys.v_arrest, ARREST_G_TOL
        r.e_max, r.t_max, r.settle_speed, r.beta_stop = e_max, t_max, settle_speed, beta_stop
        r.max_steps = max_steps
        for b, (hM, hI) in enumerate(halves):
            r.halves[b][0], r.halves[b][1] = hM, hI
        self._history, self._tangential = [], []
        for k, (pm, law) in enumerate(zip(phys.models, phys._laws)):
            r.pair[k] = layout.pack_pair(pm, law)
            self._history.append(bool(law is not None and law.history))
            self._tangential.append(bool(pm.tangential))
        #: once a pair has engaged, every later state is Python's (phase 1)
        self.off = False
        self._watch = tuple((rt, pm.x_range * (1.0 + 1e-5) if pm.kind == "wet" else 0.0)
                            for pm, rt in zip(phys.models, phys.rt))
        self.record = None  # the run's extra['kernel'] record (compiled_loop sets it)
        self._nb6 = 6 * phys.n
        self._forces = (C.c_double * (6 * layout.MAX_BODIES)).from_buffer(r, layout.Run.forces.offset)
        self._state = (C.c_double * layout.STATE_DOUBLES).from_buffer(r, layout.Run.st.offset)
        self._ref = C.byref(r)
        if backend == "mujoco":
            r.scaled = stepper._scaled
            r.lu, r.vu, r.wu, r.tu, r.fu, r.tqu = (stepper._lu, stepper._vu, stepper._wu, stepper._tu, stepper._fu,
                                                   stepper._tqu)
            r.m, r.d = stepper.model._address, stepper.data._address
            r.mj_step = loader.mj_step_address()
        else:  # PyBullet: the kernel adds the stepper's string forces (PybulletStepper.step)
            if len(stepper._strings) > len(r.pb_strings):
                raise ValueError(f"{len(stepper._strings)} strings: the compiled loop takes up to {len(r.pb_strings)}")
            for k, (i, px, py, pz, L, kk) in enumerate(stepper._strings):
                sg = r.pb_strings[k]
                sg.sphere, sg.px, sg.py, sg.pz, sg.L, sg.k = i, px, py, pz, L, kk
            r.n_strings = len(stepper._strings)
            self._applied = ((C.c_double * (6 * layout.MAX_BODIES)).from_buffer(r, layout.Run.applied.offset)
                             if r.n_strings else self._forces)  # no strings: the load is the pair forces
        self.reason = ""
        self.unstable_message = ""

    def _alive(self) -> bool:
        """Worth calling the kernel?  As ``run_loop._Coast.alive``: never again once a pair
        has engaged; not while a pair was inside its range (wet) or touching (dry, hard) at
        the last state the loop saw.  Only a heuristic (the kernel decides state by state),
        which spares the copy in and out at every film step."""
        for rt, x_in in self._watch:
            if rt.engaged:
                self.off = True
                if self.record is not None:
                    self.record["note"] += "; the Python loop from the first pair's engagement on (phase 1: free flight)"
                return False
            if rt.x <= x_in:
                return False
        return True

    # ------------------------------------------------------------ entry and exit
    def _enter(self, steps: int) -> None:
        r = self.run
        for k, rt in enumerate(self.phys.rt):
            layout.pack_rt(rt, r.rt[k])
        r.steps = steps
        r.dt_prev = self.phys._dt_prev
        if self.backend == "mujoco":
            s = self.stepper
            r.t, r.tm = s._t, s._tm
            r.dt_cur = s._dt if s._dt is not None else 0.0
            r.dtm = s._dtm if s._dtm is not None else 0.0

    def _leave(self) -> None:
        r = self.run
        for k, rt in enumerate(self.phys.rt):
            layout.unpack_rt(r.rt[k], rt, self._history[k], self._tangential[k])
        self.phys._dt_prev = r.dt_prev
        if self.backend == "mujoco":
            s = self.stepper
            s._t, s._tm = r.t, r.tm
            if r.dt_cur:
                s._dt, s._dtm = r.dt_cur, r.dtm
        self.reason = layout.REASONS[r.reason]

    def state(self) -> BodyState:
        """The BodyState of the last state the kernel read (the one before a failed step)."""
        v, nb = self._state, self.phys.n
        p0, u0, w0 = layout.POS0, layout.VEL0, layout.ANG0
        return BodyState(v[0], [tuple(v[p0 + 3 * b:p0 + 3 * b + 3]) for b in range(nb)],
                         [tuple(v[u0 + 3 * b:u0 + 3 * b + 3]) for b in range(nb)],
                         [tuple(v[w0 + 3 * b:w0 + 3 * b + 3]) for b in range(nb)])

    # ------------------------------------------------------------ advancing
    def advance(self, st, steps: int):
        """Quiet steps from state ``st`` (``steps`` taken so far): returns (steps taken,
        the state reached, why it stopped: a :data:`layout.REASONS` word).  'unstable':
        MuJoCo reset its data in the step from ``st`` (returned), whose message is in
        :attr:`unstable_message`; 'unsupported': an engaged turning pair (its rotating-frame
        step is Python's), and from then on this returns at once."""
        if self.off or not self._alive():
            return 0, st, "unsupported" if self.off else "event"
        self._enter(steps)
        try:
            if self.backend == "mujoco":
                n = self.lib.cr_mj_advance(self._ref, 1 << 62)
            else:
                n, st = self._advance_pybullet(st)
        finally:
            self._leave()
        if self.record is not None:
            self.record["compiled_steps"] += n
        if self.reason == "unsupported":
            self._alive()  # a pair has engaged: off for good, said once in the record
        if self.reason == "unstable":
            try:
                self.stepper._raise_unstable(self.run.t_expected, self.run.dt_failed)
            except Exception as exc:  # noqa: BLE001 - EngineUnstable: its message is the diagnostic
                self.unstable_message = str(exc)
            return n, self.state(), self.reason
        if n and self.backend == "mujoco":
            st = self.stepper.state()
        return n, st, self.reason

    def _advance_pybullet(self, st):
        """PyBullet: Python reads the state and steps the engine, C does the pair physics
        and adds the string forces (the whole load of the step: ``step_applied``)."""
        r, lib, ref = self.run, self.lib, self._ref
        begin, commit = lib.cr_kernel_begin, lib.cr_kernel_commit
        state_buf, applied = self._state, self._applied
        stepper = self.stepper
        step, read = stepper.step_applied, stepper.read_into
        nb6 = self._nb6
        p0, u0, w0 = layout.POS0, layout.VEL0, layout.ANG0
        n = 0
        fresh = False  # is the buffer's state newer than st?
        try:
            state_buf[0] = st.time
            state_buf[p0:p0 + 3 * self.phys.n] = [c for p in st.positions for c in p]
            state_buf[u0:u0 + 3 * self.phys.n] = [c for u in st.velocities for c in u]
            state_buf[w0:w0 + 3 * self.phys.n] = [c for w in st.angular_velocities for c in w]
            while True:
                if not begin(ref):
                    break
                step(applied[:nb6], r.dt)
                commit(ref)
                n += 1
                read(state_buf, p0, u0, w0)
                fresh = True
            return n, (stepper.state() if fresh else st)
        finally:
            if n:  # what the stepper holds after the Python loop's last push
                stepper.push_flat(self._forces[:nb6])


KERNELS = ("python", "compiled")


def compiled_loop(kernel, info, phys, policy, stepper, *, logging, log, **constants):
    """The run loop's hook: (a :class:`CompiledLoop` or None, the ``extra['kernel']``
    record {'loop': 'compiled' | 'python', 'note': why not compiled or where not,
    'compiled_steps': the steps the compiled loop took (compiled only)}).

    ``kernel`` None (default): compiled where it can run, else Python with the reason in
    the note; 'python': the Python loop; 'compiled': compiled, or a ParameterError saying
    why it cannot run.  ``info``: the engine's registry entry; ``constants``: the keyword
    arguments of :class:`CompiledLoop` the run loop owns."""
    from stokes_cradle.scenes.params import ParameterError

    if kernel not in (None,) + KERNELS:
        raise ParameterError(f"parameter kernel={kernel!r} is not allowed: expected one of {', '.join(KERNELS)}")
    if kernel == "python":
        return None, {"loop": "python", "note": "asked for (kernel=python)"}
    backend = getattr(info, "backend", None)  # (an engine entry without one: a test's stand-in)
    if backend not in ("mujoco", "pybullet"):
        ok, why = False, f"no compiled driver for this engine (backend {backend!r})"
    else:
        ok, why = availability(backend, info.native)
    if ok and logging:
        ok, why = False, "a logged run (phase 1: the compiled loop takes the steps the Python loop does not log)"
    if ok:
        why = layout.supported(phys.models) or ""
        ok = not why
    if ok and backend == "mujoco":
        ok, why = loader.probe(stepper.model, stepper.data)
    if not ok:
        if kernel == "compiled":
            stepper.close()
            raise ParameterError(f"parameter kernel=compiled is not allowed for this run: {why} (allowed: python)")
        return None, {"loop": "python", "note": why}
    loop = CompiledLoop(phys, policy, stepper, backend=backend, **constants)
    loop.record = {"loop": "compiled", "note": "MuJoCo stepped from C" if backend == "mujoco"
                   else "PyBullet stepped from Python, the pair physics in C", "compiled_steps": 0}
    return loop, loop.record
