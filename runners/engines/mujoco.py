"""MuJoCo back-end of the :class:`stokes_cradle.runners.engines.stepper.Stepper` face.

The model is the MJCF of :func:`stokes_cradle.scenes.mujoco_builder.mjcf_from_rig` (free spheres, strings
as one-sided dead-band tendon springs, no sphere-sphere engine contacts, Euler integrator,
zero damping).  Per step:

- ``state()`` reads ``qpos``/``qvel`` (the integrated state after ``mj_step``; ``xpos`` and
  ``ten_length`` are computed at the *start* of ``mj_step`` and so are one step stale);
  free-joint linear velocities are world-frame, angular velocities are body-frame in MuJoCo
  (overview, "floating bodies") and are rotated to the world frame with the body quaternion;
- ``push()`` writes ``xfrc_applied`` (world-frame force and torque at the body's centre of
  mass; the sphere's body frame and centre of mass are both at its centre);
- ``step(dt)`` sets ``opt.timestep`` (only when it changes) and calls ``mj_step``.

The per-step path works on flat Python lists: ``ndarray.tolist()`` once per read and one
slice assignment per write, because a numpy call on a 3-element array costs about as much
as ``mj_step`` itself for these tiny models.

Instability: when an acceleration or state becomes NaN/Inf/huge, MuJoCo warns and silently
*resets* the data to the model's initial state.  After every step we compare ``data.time``
with the expected ``t + dt`` (a reset makes it ``dt``) and, on the first step, the warning
counters, and raise :class:`EngineUnstable` naming the time, the step and MuJoCo's message.

``MUJOCO_LOG.TXT``: MuJoCo's default log handler writes warnings to that file in the
current directory.  The Python bindings offer no way to redirect the file (no
``mju_setLogConfig``), so on import we install, only if no one else has, a legacy warning
handler (``mujoco.set_mju_user_warning``) that forwards MuJoCo's warnings to the Python
logger ``stokes_cradle.mujoco`` and keeps the last ones for :class:`EngineUnstable`
messages (per thread: a run quotes its own); then nothing is written to the user's working directory.  This handler is
process-global but stateless for physics (it only records text).

``EngineUnstable`` lives in :mod:`stokes_cradle.runners.errors` (shared by every engine).
"""
from __future__ import annotations

import collections
import math
import re
import threading
from array import array
from typing import Sequence

import mujoco
import numpy as np

from stokes_cradle.runners.engines.stepper import BodyState
from stokes_cradle.runners.errors import EngineUnstable  # noqa: F401 - handed on (tests import it from here)
from stokes_cradle.scenes.mujoco_builder import contact_camera, rig_in_model_units, mjcf_from_rig, model_units
from stokes_cradle.scenes.rig import Rig

#: the Python logger MuJoCo's warnings go to (module docstring)
LOGGER = "stokes_cradle.mujoco"
_WARNINGS_OF_THREAD = threading.local()  # the compiled loop steps with the GIL released: one store a thread
_CAM_POS = re.compile(r'pos="([^"]+)"')




def _thread_warnings() -> collections.deque:
    """The last MuJoCo warnings of the calling thread.  MuJoCo calls its warning callback
    in the thread that steps, and a sweep's threads (or a verification twin on its own
    thread) step at once: a run must quote its own warning, not another thread's."""
    store = getattr(_WARNINGS_OF_THREAD, "store", None)
    if store is None:
        store = _WARNINGS_OF_THREAD.store = collections.deque(maxlen=8)
    return store


def _on_mujoco_warning(msg: str) -> None:
    _thread_warnings().append(msg)
    import logging  # at the first warning: ~2 ms of a start that has none

    logging.getLogger(LOGGER).warning("MuJoCo: %s", msg)


if mujoco.get_mju_user_warning() is None:
    mujoco.set_mju_user_warning(_on_mujoco_warning)

#: the constraint types whose sources :func:`constraint_free` checks (MuJoCo 4.2's nine):
#: a MuJoCo with another type is not judged constraint-free (its source is not looked for)
KNOWN_CONSTRAINTS = frozenset({"mjCNSTR_EQUALITY", "mjCNSTR_FRICTION_DOF", "mjCNSTR_FRICTION_TENDON",
                               "mjCNSTR_FRICTION_CAPSTAN", "mjCNSTR_LIMIT_JOINT", "mjCNSTR_LIMIT_TENDON",
                               "mjCNSTR_CONTACT_FRICTIONLESS", "mjCNSTR_CONTACT_PYRAMIDAL",
                               "mjCNSTR_CONTACT_ELLIPTIC"})


def constraint_free(model) -> bool:
    """True if ``model`` can never make a constraint row: no geom pair that may collide
    (``contype_i & conaffinity_j`` zero both ways for every pair, no explicit ``<pair>``), no
    equality, no limited joint or tendon, no friction loss (dof, tendon, or a tendon path
    point's capstan friction), no flex, and no constraint type beyond
    :data:`KNOWN_CONSTRAINTS`.  Then MuJoCo's constraint stage always has ``nefc = 0`` and
    its solver sets ``qacc = qacc_smooth`` (MuJoCo's computation chapter, "constraint
    model"), which is what the stage does when disabled."""
    types = {name for name in dir(mujoco.mjtConstraint) if name.startswith("mjCNSTR_")}
    if not types <= KNOWN_CONSTRAINTS:
        return False
    contype = model.geom_contype.astype(np.int64)
    conaffinity = model.geom_conaffinity.astype(np.int64)
    may_collide = (contype[:, None] & conaffinity[None, :]) | (conaffinity[:, None] & contype[None, :])
    return bool(model.npair == 0 and model.neq == 0 and getattr(model, "nflex", 0) == 0
                and getattr(model, "ncap", 0) == 0
                and not may_collide.any() and not model.jnt_limited.any() and not model.tendon_limited.any()
                and not model.dof_frictionloss.any() and not model.tendon_frictionloss.any())


#: the stages :func:`skip_idle_constraints` switches off: collision detection and the constraint solver
IDLE_CONSTRAINT_STAGES = int(mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


def skip_idle_constraints(model) -> bool:
    """Switch off the collision and constraint stages of ``model`` (``opt.disableflags``) if it
    is :func:`constraint_free`; returns whether it did.  The steps are the same bit for bit
    (``tests/test_mujoco_idle_constraints.py``) and about 12 % cheaper on the scenes' rigs
    (``cradle bench --sections i``: a bare ``mj_step`` of the Stokes's cradle 2.05 against
    2.34 us).  The exported MJCF is left as written (a user who turns contacts on in it gets
    them): only the model a stepper steps, and the bench's floor on the same model, are set."""
    if not constraint_free(model):
        return False
    model.opt.disableflags |= IDLE_CONSTRAINT_STAGES
    return True


_BAD = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


def _rotate(qw, qx, qy, qz, ax, ay, az):
    """World-frame omega = R(q) omega_body, q = (w, u), u = (x, y, z):
    v' = v + 2 w (u x v) + 2 u x (u x v)."""
    cx = qy * az - qz * ay
    cy = qz * ax - qx * az
    cz = qx * ay - qy * ax
    return (ax + 2.0 * (qw * cx + qy * cz - qz * cy),
            ay + 2.0 * (qw * cy + qz * cx - qx * cz),
            az + 2.0 * (qw * cz + qx * cy - qy * cx))


class MujocoStepper:
    """Stepper for a :class:`~stokes_cradle.scenes.rig.Rig` in MuJoCo (see the module docstring).

    ``native_contacts=True`` switches MuJoCo's own sphere-sphere contacts on (default
    solref/solimp), as a baseline for comparison with our injected laws.
    ``model`` and ``data`` are public for inspection (viewer, tests)."""

    def __init__(self, rig: Rig, native_contacts: bool = False):
        self.native_contacts = native_contacts
        self.pool_key = None  # set by stepper_cache.acquire: close() then gives it back ...
        self.give_back = None  # ... with this function (stepper_cache.release; the pool is above the engines)
        self.xml = mjcf_from_rig(rig, native_contacts=native_contacts)
        lu, mu, tu = self.units = model_units(rig)
        self._scaled = (lu, mu, tu) != (1.0, 1.0, 1.0)
        self._lu = lu                       # positions: model -> SI
        self._tu = tu                       # time: model -> SI
        self._vu = lu / tu                  # velocities: model -> SI
        self._wu = 1.0 / tu                 # angular velocities: model -> SI
        self._fu = tu * tu / (mu * lu)      # forces: SI -> model
        self._tqu = tu * tu / (mu * lu * lu)  # torques: SI -> model
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.idle_constraints_skipped = skip_idle_constraints(self.model)
        self.data = mujoco.MjData(self.model)
        self._timestep0 = float(self.model.opt.timestep)
        self._pivot_sites = tuple(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"pivot_{st.name}")
                                  for st in rig.strings)
        self._camera = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "contact")
        self._mj_step = mujoco.mj_step
        self._last_start = self._written = None  # what the last reset wrote (reset)
        self._start(rig)

    def _start(self, rig: Rig) -> None:
        """The stepper's run state for ``rig`` (after a build or a reset): the data at the
        keyframe, forward kinematics, the flat views, the clock."""
        self.rig = rig
        self.n_bodies = len(rig.spheres)
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        # angular velocities of the rig are world-frame; the start orientation is identity
        mujoco.mj_forward(self.model, self.data)
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        # memoryviews: .tolist() on them is ~2x cheaper than on the ndarrays
        self._qmv = memoryview(self._qpos)
        self._vmv = memoryview(self._qvel)
        self._idx = tuple((7 * i, 6 * i) for i in range(self.n_bodies))
        xf = self.data.xfrc_applied.reshape(-1)  # a view on MuJoCo's buffer (checked below)
        if not np.shares_memory(xf, self.data.xfrc_applied):  # reshape must not copy
            raise RuntimeError("xfrc_applied is not contiguous: cannot take a flat view")
        self._xf_bodies = xf[6:]  # body 0 is the world
        self._flat_units = ((self._fu,) * 3 + (self._tqu,) * 3) * self.n_bodies
        self._dt = None
        self._dtm = None
        self._tm = float(self.data.time)  # model time (model units)
        self._t = self._tm * self._tu     # SI time (s): the sum of the SI steps
        self._strings = [(st.sphere, st.pivot[0], st.pivot[1], st.pivot[2], st.length, st.stiffness)
                         for st in rig.strings]  # SI: string_tensions converts qpos first
        self._opt = self.model.opt  # one wrapper: model.opt builds a new one on every access (~1 us)
        self._closed = False
        self._snap = None

    def reset(self, rig: Rig) -> None:
        """Put the stepper at the start of a run of ``rig``, a rig of the same geometry key
        (:func:`stokes_cradle.runners.engines.stepper_cache.mujoco_key`): the model's
        initial positions (sphere bodies, ``qpos0``, ``qpos_spring``), pivot sites and
        keyframe (and the viewer's contact camera) are rewritten in model units exactly as
        the builder writes them, the constants at ``qpos0`` recomputed (``mj_setConst``, as the compiler does) and the
        timestep restored; then :meth:`_start` (module stepper_cache docstring: the model
        then equals a fresh compile's but for the viewer's ``stat.center``).  A rig that
        starts where the last reset put the model (a sweep's points differing only in the
        film) skips the writes and ``mj_setConst``, which would change nothing
        (:meth:`_holds`)."""
        m = self.model
        r = rig_in_model_units(rig, *self.units) if self._scaled else rig
        qpos, qvel = [], []
        for sp in r.spheres:
            qpos += list(sp.position) + [1.0, 0.0, 0.0, 0.0]
            qvel += list(sp.velocity) + list(sp.angular_velocity)
        m.opt.timestep = self._timestep0
        if self._holds(qpos, qvel, r, rig.meta.get("start")):  # a rig of the same start as the last: the model is as a reset leaves it
            self._start(rig)
            return
        for i, sp in enumerate(r.spheres):
            m.body_pos[i + 1] = sp.position
        for sid, st in zip(self._pivot_sites, r.strings):
            m.site_pos[sid] = st.pivot
        m.qpos0[:] = qpos
        m.qpos_spring[:] = qpos
        m.key_qpos[0] = qpos
        m.key_qvel[0] = qvel
        if self._camera >= 0:  # the viewer's contact camera sits at the first contact (the builder's own rule)
            cam = contact_camera(r, rig.name.startswith("oblique"))
            m.cam_pos[self._camera] = [float(c) for c in _CAM_POS.search(cam).group(1).split()]
        mujoco.mj_setConst(m, self.data)
        self._written = self._start_arrays()
        self._start(rig)

    def _start_arrays(self) -> tuple:
        """The bytes of every model array a reset writes (:meth:`reset`)."""
        m = self.model
        return (m.body_pos.tobytes(), m.site_pos.tobytes(), m.qpos0.tobytes(), m.qpos_spring.tobytes(),
                m.key_qpos.tobytes(), m.key_qvel.tobytes(), m.cam_pos.tobytes())

    def _holds(self, qpos: list, qvel: list, r: Rig, start_mode) -> bool:
        """The model already holds what a reset to ``r`` writes, to the bit: its start
        (``qpos``, ``qvel``, the pivots; the bodies and the camera follow from them) is the
        last reset's, and no array a reset writes was changed since (someone holding
        ``model`` may write it).  Then the writes and ``mj_setConst`` (a function of them
        and of what the geometry key fixes) would leave every value as it is."""
        start = (array("d", qpos).tobytes(), array("d", qvel).tobytes(),
                 array("d", [c for st in r.strings for c in st.pivot]).tobytes(), r.name, start_mode)
        last, self._last_start = self._last_start, start
        return last == start and self._written == self._start_arrays()

    # ---- Stepper face
    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self._t

    def state(self) -> BodyState:
        qp = self._qmv.tolist()
        qv = self._vmv.tolist()
        self._snap = (qp, qv, self._tm, self._t)
        if self._scaled:
            return self._state_scaled(qp, qv)
        pos = []
        vel = []
        ang = []
        for j, k in self._idx:
            pos.append((qp[j], qp[j + 1], qp[j + 2]))
            vel.append((qv[k], qv[k + 1], qv[k + 2]))
            qx, qy, qz = qp[j + 4], qp[j + 5], qp[j + 6]
            ax, ay, az = qv[k + 3], qv[k + 4], qv[k + 5]
            if qx == 0.0 and qy == 0.0 and qz == 0.0:  # not rotated (yet): body = world frame
                ang.append((ax, ay, az))
                continue
            # world omega = R(q) omega_body (_rotate, inlined: the per-step path)
            qw = qp[j + 3]
            cx = qy * az - qz * ay
            cy = qz * ax - qx * az
            cz = qx * ay - qy * ax
            ang.append((ax + 2.0 * (qw * cx + qy * cz - qz * cy),
                        ay + 2.0 * (qw * cy + qz * cx - qx * cz),
                        az + 2.0 * (qw * cz + qx * cy - qy * cx)))
        return BodyState(self._t, pos, vel, ang)

    def _state_scaled(self, qp, qv) -> BodyState:
        lu, vu, wu = self._lu, self._vu, self._wu
        pos = []
        vel = []
        ang = []
        for j, k in self._idx:
            pos.append((qp[j] * lu, qp[j + 1] * lu, qp[j + 2] * lu))
            vel.append((qv[k] * vu, qv[k + 1] * vu, qv[k + 2] * vu))
            ax, ay, az = qv[k + 3] * wu, qv[k + 4] * wu, qv[k + 5] * wu
            qx, qy, qz = qp[j + 4], qp[j + 5], qp[j + 6]
            if qx == 0.0 and qy == 0.0 and qz == 0.0:
                ang.append((ax, ay, az))
            else:
                ang.append(_rotate(qp[j + 3], qx, qy, qz, ax, ay, az))
        return BodyState(self._t, pos, vel, ang)

    def push(self, forces: Sequence, torques: Sequence) -> None:
        """Hold world-frame ``forces`` (N) and ``torques`` (N m) on the spheres' centres over
        the next step (``xfrc_applied`` rows are [force, torque])."""
        flat = []
        ext = flat.extend
        if self._scaled:
            fu, tu = self._fu, self._tqu
            for f, t in zip(forces, torques):
                ext((f[0] * fu, f[1] * fu, f[2] * fu, t[0] * tu, t[1] * tu, t[2] * tu))
        else:
            for f, t in zip(forces, torques):
                ext(f)
                ext(t)
        self._xf_bodies[:] = flat

    def push_flat(self, flat: list) -> None:
        """:meth:`push` from one flat SI list [fx, fy, fz, tx, ty, tz] per body, in body
        order (the run loop's hot path: one slice assignment, no per-body tuples)."""
        if self._scaled:
            flat = [c * u for c, u in zip(flat, self._flat_units)]
        self._xf_bodies[:] = flat

    def set_linear_state(self, body: int, position, velocity) -> None:
        """Stepper face: write the free joint's position and linear velocity (world frame,
        model units if scaled) of ``body``; ``mj_step`` recomputes everything from
        ``qpos``/``qvel``."""
        j, k = self._idx[body]
        if self._scaled:
            lu, vu = self._lu, self._vu
            self._qpos[j:j + 3] = (position[0] / lu, position[1] / lu, position[2] / lu)
            self._qvel[k:k + 3] = (velocity[0] / vu, velocity[1] / vu, velocity[2] / vu)
        else:
            self._qpos[j:j + 3] = position
            self._qvel[k:k + 3] = velocity
        if self._snap is not None:  # a later restore() returns to the corrected state
            qp, qv, tm, t = self._snap
            qp, qv = list(qp), list(qv)
            qp[j:j + 3] = self._qpos[j:j + 3].tolist()
            qv[k:k + 3] = self._qvel[k:k + 3].tolist()
            self._snap = (qp, qv, tm, t)

    def _set_dt(self, dt: float) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt={dt!r} must be positive (s)")
        opt = self._opt
        opt.timestep = dt / self._tu if self._scaled else dt
        self._dt = dt
        self._dtm = opt.timestep

    def step(self, dt: float) -> None:
        if dt != self._dt:
            self._set_dt(dt)
        tm = self._tm
        t_expected = tm + self._dtm
        self._mj_step(self.model, self.data)
        t = self.data.time
        if t != t_expected or (tm == 0.0 and self._bad_warning()):
            self.raise_unstable(t_expected, dt)
        self._tm = t
        self._t = t if not self._scaled else self._t + dt

    def step_many(self, dt: float, n: int) -> None:
        """``n`` steps of ``dt`` with the pushed forces held (the run loop's free-flight fast
        path: exactly ``n`` calls of :meth:`step`, without the Python round trip)."""
        if n <= 0:
            return
        if dt != self._dt:
            self._set_dt(dt)
        model, data, mj_step = self.model, self.data, self._mj_step
        scaled = self._scaled
        dtm = self._dtm
        for _ in range(n):
            tm = self._tm
            t_expected = tm + dtm
            mj_step(model, data)
            t = data.time
            if t != t_expected or (tm == 0.0 and self._bad_warning()):
                self.raise_unstable(t_expected, dt)
            self._tm = t
            self._t = t if not scaled else self._t + dt

    def snapshot(self):
        """The (qpos, qvel, model time, SI time) read by the last :meth:`state` (free: the
        lists :meth:`state` made).  The models have no constraints (strings are passive
        tendon springs, sphere contacts off), so qpos and qvel are the whole state
        ``mj_step`` reads besides the pushed ``xfrc_applied``."""
        return self._snap

    def restore(self, token) -> None:
        """Write a :meth:`snapshot` back into ``qpos``/``qvel``/``time``."""
        qp, qv, tm, t = token
        self._qpos[:] = qp
        self._qvel[:] = qv
        self.data.time = tm
        self._tm = tm
        self._t = t

    # ---- views for the compiled loop (runners/engines/native/driver.py), which steps
    # ``mj_step`` from C on this stepper's model and data and keeps its clock in step
    def unit_factors(self) -> tuple:
        """(scaled, lu, vu, wu, tu, fu, tqu): whether the model is in scaled units, and the
        factors from model units to SI of positions (m), velocities (m/s), angular
        velocities (rad/s) and time (s), and from SI to model units of forces and torques."""
        return self._scaled, self._lu, self._vu, self._wu, self._tu, self._fu, self._tqu

    def clock(self) -> tuple:
        """(SI time (s), model time, the SI step last set or None, its model-unit length or None)."""
        return self._t, self._tm, self._dt, self._dtm

    def timestep_set(self, dt: float, dtm: float) -> None:
        """Record that the model's timestep was set to ``dtm`` (model units) for the SI step ``dt``."""
        self._dt, self._dtm = dt, dtm

    def stepped_elsewhere(self, t: float, tm: float) -> None:
        """The data were stepped from C to SI time ``t`` (model time ``tm``): take that clock,
        and the current qpos/qvel as the last state read (:meth:`snapshot`)."""
        self._t, self._tm = t, tm
        self._snap = (self._qmv.tolist(), self._vmv.tolist(), tm, t)

    def string_tensions(self) -> list[float]:
        """Tension of every string, in ``rig.strings`` order: k max(d - L, 0) with d the
        pivot-to-centre distance from the current ``qpos`` (N)."""
        qp = self._qmv.tolist()
        if self._scaled:
            qp = [q * self._lu for q in qp]  # quaternions are not used here
        out = []
        for i, px, py, pz, L, k in self._strings:
            j = 7 * i
            d = math.sqrt((qp[j] - px) ** 2 + (qp[j + 1] - py) ** 2 + (qp[j + 2] - pz) ** 2)
            out.append(k * (d - L) if d > L else 0.0)
        return out

    def close(self) -> None:
        """End of a run: a pooled stepper goes back to the pool (reset by the next run
        that takes it), any other one is destroyed."""
        if self._closed:
            return
        self._closed = True
        if self.model is None or self.give_back is None or not self.give_back(self):
            self.destroy()

    def destroy(self) -> None:
        """Free the model and data (the stepper cannot be used again)."""
        self._closed = True
        self.pool_key = None
        self._qpos = self._qvel = self._xf_bodies = self._qmv = self._vmv = self._opt = None
        self.data = None
        self.model = None

    # ---- helpers
    def _bad_warning(self) -> bool:
        return any(self.data.warning[w].number for w in _BAD)

    def raise_unstable(self, t_expected: float, dt: float) -> None:
        names = {mujoco.mjtWarning.mjWARN_BADQPOS: "qpos", mujoco.mjtWarning.mjWARN_BADQVEL: "qvel",
                 mujoco.mjtWarning.mjWARN_BADQACC: "qacc"}
        which = [f"{names[w]} (dof {self.data.warning[w].lastinfo})" for w in _BAD if self.data.warning[w].number]
        warnings = _thread_warnings()
        msg = warnings[-1] if warnings else "no MuJoCo message captured"
        raise EngineUnstable(
            f"MuJoCo went unstable in the step from t={self._t:.9g} s (dt={dt:g} s) of rig "
            f"{self.rig.name!r}: bad {', '.join(which) or 'state'}; MuJoCo reset its state "
            f"(model time {self.data.time:g} instead of {t_expected:.9g}, time unit {self._tu:g} s). "
            f"MuJoCo says: {msg}"
        )
