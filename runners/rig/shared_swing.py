"""Sweep points that share a swing: the release swing computed once, branched at the
first film contact (issue 22 item 2; docs/sweeps.md, "shared swings").

A Stokes's cradle run released at ``v_imp`` spends ~500 of its 550-2000 steps swinging
the striker in towards the films: free flight, no pair engaged, no force of ours, a step
chosen from the gaps alone.  Nothing in that swing depends on the liquid's viscosity
``mu``, so the points of a sweep that differ only in ``mu`` take the same steps to the same state at
the first iteration the compiled loop hands back to Python (the first film to be touched).
With sharing on (:func:`sharing`, what a sweep task sets around its points) the first run
of such a group is stepped in full and its state at that hand-back is kept; every other
run of the group is built as usual (its own pair models, viscosity, budget checks) and
then takes the kept state instead of stepping the swing.

What is taken over is decided field by field, not by a list of names: the run's plain
state (numbers, flags, tuples, lists, the body state), that of its pair physics, pair
runtimes, dt policy, event guards, compiled loop (its ctypes ``Run`` struct leaf by leaf)
and engine (MuJoCo's integration state, ``mj_getState``, and the model's timestep).  A
field the swing changed takes the kept value, but only if this run started with the same
value the first run started with; if any changed field started different here (it would
depend on the branch's parameters), or the first run's swing replaced an object the rule
does not look into, nothing is taken over and the run steps its own swing.  So a branch is
the independent run's state bit for bit when the swing's steps are the same (tests compare
whole sweeps both ways); what the rule cannot see is a swing whose steps themselves depend
on ``mu`` - the assumption above, which the tests check.

Only MuJoCo runs on the compiled loop, unlogged, share (PyBullet's state lives in its
server; a logged run draws its swing).
"""
from __future__ import annotations

import contextlib
import contextvars
import ctypes as C
import enum
import io
import math
import pickle

from stokes_cradle.runners.engines.stepper import BodyState

#: parameters that the swing before the first film contact does not read
SWING_FREE = ("mu",)
_ACTIVE: contextvars.ContextVar = contextvars.ContextVar("cradle_shared_swing", default=None)


class SwingCache:
    """The kept swings of one group of runs, by key (the spec's values but
    :data:`SWING_FREE`, the engine, the numerical settings); ``shared`` / ``stepped``: runs
    that took a kept swing / stepped their own."""

    def __init__(self):
        self.swings: dict = {}
        self.shared = 0
        self.stepped = 0


@contextlib.contextmanager
def sharing(cache: SwingCache | None = None):
    """Runs started inside share their swings through ``cache`` (a new one by default)."""
    cache = SwingCache() if cache is None else cache
    token = _ACTIVE.set(cache)
    try:
        yield cache
    finally:
        _ACTIVE.reset(token)


def swing_key(spec, engine: str, settings) -> tuple:
    """What two runs must share to share their swing (module docstring).  The step limit
    is not part of it (a verified run's later levels get what its budget has left): a
    branch only needs more steps left than the swing took (:func:`_fits`)."""
    values = _exact_bytes([kv for kv in sorted(spec.values.items()) if kv[0] not in SWING_FREE])
    numerics = _exact_bytes([kv for kv in sorted(vars(settings).items()) if kv[0] != "max_steps"])
    return (spec.scene, spec.preset, engine, numerics, values)


def _exact_bytes(pairs: list) -> bytes:
    """The (name, value) pairs as bytes that are equal exactly when the values are: a pickle
    without its memo (so shared parts are written out each time and only the values count),
    every float by its bits, every value with its type; ~10x cheaper than a repr per value
    (a float's shortest repr is the expensive part)."""
    out = io.BytesIO()
    writer = pickle.Pickler(out, pickle.HIGHEST_PROTOCOL)
    writer.fast = True  # (no memo: the pairs hold no cycle)
    writer.dump(pairs)
    return out.getvalue()


def for_run(rig_run) -> "Branch | None":
    """The share of this run (a :class:`RigRun` just built), or None: no sharing active, or
    a run that does not share (module docstring)."""
    cache = _ACTIVE.get()
    if cache is None or rig_run.compiled is None or rig_run.logging or rig_run.info.backend != "mujoco":
        return None
    if getattr(rig_run.stepper, "user_model", False):
        return None
    return Branch(cache, swing_key(rig_run.spec, rig_run.engine, rig_run.settings))


# ---------------------------------------------------------------- plain values
#: exact types that are plain and immutable (the fast paths of _plain and _mutable; their
#: subclasses take the general tests)
_SCALARS = frozenset((type(None), bool, int, float, str))


#: the kinds of value that can be plain (anything else is an object, held by identity)
_PLAIN_KINDS = (bool, int, float, str, enum.Enum, tuple, list, dict, BodyState)
#: type -> whether its instances can be plain (a type's bases do not change; at most
#: _KINDS_SIZE types remembered): most attributes of a run are objects, and the isinstance
#: chain below costs ~0.6 us each
_CAN_BE_PLAIN: dict = {}
_KINDS_SIZE = 512


def _plain(v) -> bool:
    """``v`` is a plain value: None, a number, a string, an enum member, or a tuple, list,
    dict (string, integer or tuple keys) or :class:`BodyState` of plain values."""
    t = type(v)
    if t in _SCALARS:
        return True
    if t is tuple or t is list:
        for x in v:
            if type(x) not in _SCALARS and not _plain(x):
                return False
        return True
    if t is BodyState:
        return _plain(v.positions) and _plain(v.velocities) and _plain(v.angular_velocities) and _plain(v.time)
    can = _CAN_BE_PLAIN.get(t)
    if can is None:
        if len(_CAN_BE_PLAIN) >= _KINDS_SIZE:
            _CAN_BE_PLAIN.clear()
        can = _CAN_BE_PLAIN[t] = issubclass(t, _PLAIN_KINDS)
    if not can:
        return False
    if v is None or isinstance(v, (bool, int, float, str, enum.Enum)):
        return True
    if isinstance(v, (tuple, list)):
        return all(_plain(x) for x in v)
    if isinstance(v, dict):
        return all(isinstance(k, (str, int, tuple)) and _plain(x) for k, x in v.items())
    if isinstance(v, BodyState):
        return _plain(v.positions) and _plain(v.velocities) and _plain(v.angular_velocities) and _plain(v.time)
    return False


#: exact types whose ``==`` is exact identity of value
_EXACT_EQ = frozenset((type(None), bool, int, str))


def _same(a, b) -> bool:
    """``a`` is ``b`` exactly, for plain values: the same type and the same value - a float
    by ``==`` and its sign (so -0.0 and 0.0 differ; a NaN is never the same: the safe side),
    an int, bool, string or None by ``==``, anything else by its ``repr`` (dicts must also
    agree in order, else they count as different: the safe side)."""
    if a is b:
        return True
    t = type(a)
    if t is not type(b):
        return False
    if t is float:
        return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))
    if t in _EXACT_EQ:
        return a == b
    return repr(a) == repr(b)


def _mutable(v) -> bool:
    t = type(v)
    if t in _SCALARS:
        return False
    if t is tuple:
        for x in v:
            if type(x) not in _SCALARS and _mutable(x):
                return True
        return False
    return isinstance(v, (list, dict, BodyState)) or (isinstance(v, tuple) and any(_mutable(x) for x in v))


def _copier(v):
    """How to copy the plain value ``v`` (and values shaped like it) so that the copy shares
    nothing mutable with it: None (immutable), ``list`` (a list of immutables),
    :func:`_copy_lists` (a BodyState or tuple whose mutable parts are lists of immutables:
    a run's state, the stepper's snapshot), or :func:`_copy`."""
    if not _mutable(v):
        return None
    if type(v) is list and not _any_mutable(v):
        return list
    t = type(v)
    parts = (v.time, v.positions, v.velocities, v.angular_velocities) if t is BodyState else v if t is tuple else None
    if parts is not None and all(not _mutable(x) or (type(x) is list and not _any_mutable(x)) for x in parts):
        return _copy_lists
    return _copy


def _any_mutable(items) -> bool:
    return any(_mutable(x) for x in items)


def _copy_lists(v):
    """:func:`_copy` of a BodyState or tuple whose mutable parts are lists of immutables
    (:func:`_copier` checked the shape): each such list copied, the rest shared."""
    if type(v) is BodyState:
        return BodyState(v.time, list(v.positions), list(v.velocities), list(v.angular_velocities))
    return tuple(list(x) if type(x) is list else x for x in v)


def _copy(v):
    """A copy of a plain value that shares nothing mutable with it (the immutable parts
    shared: cheaper than ``copy.deepcopy``)."""
    t = type(v)
    if t is list:
        return [_copy(x) for x in v]
    if t is tuple:
        return tuple(_copy(x) for x in v) if _mutable(v) else v
    if t is dict:
        return {k: _copy(x) for k, x in v.items()}
    if t is BodyState:
        return BodyState(v.time, _copy(v.positions), _copy(v.velocities), _copy(v.angular_velocities))
    return v


def _attrs(obj) -> dict:
    if isinstance(obj, dict):
        return obj
    d = getattr(obj, "__dict__", None)
    return d if d is not None else {s: getattr(obj, s) for s in getattr(type(obj), "__slots__", ())}


class _Probe(C.Structure):
    _fields_ = [("x", C.c_int)]


_CFIELD = type(_Probe.x)  # the descriptor type of a struct's fields (offset, size)


def _leaves(obj, base: int, size: int) -> list[tuple[int, int]]:
    """(offset, size) of every scalar of a ctypes struct instance, nested structs and arrays
    unrolled (through the public field descriptors and sequence protocol)."""
    if isinstance(obj, C.Structure):
        out = []
        for name, field in vars(type(obj)).items():
            if isinstance(field, _CFIELD):
                out += _leaves(getattr(obj, name), base + field.offset, field.size)
        return out
    if isinstance(obj, C.Array):
        step = C.sizeof(obj) // len(obj)
        out = []
        for i in range(len(obj)):
            out += _leaves(obj[i], base + i * step, step)
        return out
    return [(base, size)]


_LEAVES: dict = {}


def _changed_bytes(struct, before: bytes, after: bytes):
    """The offsets (ascending, an index array) of every byte of every scalar of ``struct``
    that differs between ``before`` and ``after`` (a scalar changed in one byte is taken
    whole; its leaves found once per struct type: ~6 ms for the compiled loop's ``Run``).
    The differing bytes are found word by word, then byte by byte inside the differing
    words only (the ``Run`` is 33 kB, of which a swing changes a few hundred bytes)."""
    import numpy as np

    t = type(struct)
    if t not in _LEAVES:
        leaves = _leaves(struct, 0, C.sizeof(struct))
        owner = np.zeros(C.sizeof(t), dtype=np.intp)  # 1 + the leaf each byte belongs to (0: padding)
        for k, (o, n) in enumerate(leaves):
            owner[o:o + n] = k + 1
        starts = np.array([0] + [o for o, _n in leaves], dtype=np.intp)  # by 1 + leaf, as owner
        sizes = np.array([0] + [n for _o, n in leaves], dtype=np.intp)
        ordered = bool((np.diff(starts[1:]) > 0).all())  # (the leaves in ascending offsets: no sort needed)
        _LEAVES[t] = (owner, starts, sizes, ordered)
    owner, starts, sizes, ordered = _LEAVES[t]
    b, a = np.frombuffer(before, dtype=np.uint8), np.frombuffer(after, dtype=np.uint8)
    whole = len(b) // 8 * 8
    words = np.flatnonzero(b[:whole].view(np.uint64) != a[:whole].view(np.uint64))
    at = np.concatenate(((words[:, None] * 8 + np.arange(8)).ravel(), np.arange(whole, len(b))))
    changed = np.zeros(len(starts), dtype=bool)  # by 1 + leaf (0: padding)
    changed[owner[at[b[at] != a[at]]]] = True
    ids = np.flatnonzero(changed[1:]) + 1
    if not len(ids):
        return np.zeros(0, dtype=np.intp)
    # every byte of those leaves: the ranges starts[k] .. starts[k] + sizes[k], joined
    first, n = starts[ids], sizes[ids]
    ends = np.cumsum(n)
    out = np.arange(ends[-1], dtype=np.intp) + np.repeat(first - (ends - n), n)
    return out if ordered else np.sort(out)


# ---------------------------------------------------------------- a run's state
def _containers(rig_run) -> list:
    """The objects whose plain attributes make up a run's state between iterations."""
    phys, comp = rig_run.phys, rig_run.compiled
    out = [rig_run, phys, *phys.rt, rig_run.policy, comp, rig_run.stepper, comp.record]
    if rig_run.ev is not None:
        out.append(rig_run.ev)
    return out


def _mj_state(stepper):
    """MuJoCo's integration state of the run's data (time, qpos, qvel, act, warm start,
    applied forces, ...) as an array."""
    import mujoco
    import numpy as np

    what = int(mujoco.mjtState.mjSTATE_INTEGRATION)  # (the bindings take the enum ~15x slower than its int)
    out = np.empty(mujoco.mj_stateSize(stepper.model, what))
    mujoco.mj_getState(stepper.model, stepper.data, out, what)
    return out


#: how a snapshot holds an attribute: a scalar by value; an immutable plain value (nothing
#: in it can change in place, :func:`_mutable`) by reference; a mutable plain value by its
#: type and pickle (:func:`_pickled`); any other object by reference, compared by identity
#: (held, so that its id stays its own while the snapshot lives)
_SCALAR, _FROZEN, _PICKLED, _OBJECT = 0, 1, 2, 3


def _pickled(v) -> bytes:
    """The pickle of a plain value: equal pickles (with equal types) are the same value
    exactly - every float by its bits, so -0.0 and 0.0 differ, dicts in order - several
    times cheaper than its ``repr`` (a pickle also writes shared parts once: a value whose
    parts are shared differently counts as different, the safe side)."""
    return pickle.dumps(v, pickle.HIGHEST_PROTOCOL)


def _matches(v, held) -> bool:
    """``v`` is the value a kept swing holds as ``held``: (:data:`_SCALAR`, value) or
    (:data:`_PICKLED`, (type, pickle))."""
    kind, x = held
    if kind == _SCALAR:
        return _same(v, x)
    t, b = x
    return type(v) is t and _plain(v) and _pickled(v) == b


def _is_object(v, t, inside) -> bool:
    """``v`` (of type ``t``, not a scalar) is held as an object: not plain, or one of the
    containers (ids ``inside``)."""
    return _CAN_BE_PLAIN.get(t) is False or id(v) in inside or not _plain(v)


class _Snapshot:
    """One run's state at the start of its swing: per container its attributes (entries
    :data:`_SCALAR` / :data:`_FROZEN` / :data:`_PICKLED` / :data:`_OBJECT`; the containers
    themselves as objects), the compiled loop's struct bytes, MuJoCo's state and the
    model's timestep."""

    def __init__(self, rig_run, conts):
        inside = {id(c) for c in conts}
        self.attrs = []
        for obj in conts:
            snap = {}
            for k, v in _attrs(obj).items():
                t = type(v)
                if t in _SCALARS:
                    snap[k] = (_SCALAR, v)
                elif _is_object(v, t, inside):
                    snap[k] = (_OBJECT, v)
                elif _mutable(v):
                    snap[k] = (_PICKLED, (t, _pickled(v)))
                else:
                    snap[k] = (_FROZEN, v)
            self.attrs.append(snap)
        self.struct, self.mj, self.timestep = _engine_state(rig_run)


def _engine_state(rig_run) -> tuple:
    """(the compiled loop's struct bytes, MuJoCo's integration state, the model's timestep)."""
    run = rig_run.compiled.run
    return (C.string_at(C.addressof(run), C.sizeof(run)), _mj_state(rig_run.stepper),
            float(rig_run.stepper.model.opt.timestep))


class _Kept:
    """A kept swing: what changed over it (the run's state now against its snapshot
    ``before``), from what (held as :func:`_matches` reads it) to what (a copy of the value
    now, and how to copy it for each branch).  Not ``usable`` (every branch steps its own)
    if the swing added, deleted or replaced an object attribute, or changed a mutable value
    that two attributes hold (``RigRun.events`` is ``CompiledLoop._event_sink``): a branch
    gets a copy per attribute, and the one value would become two."""

    def __init__(self, before: _Snapshot, rig_run, conts):
        inside = {id(c) for c in conts}
        self.attrs = []
        self.usable = True
        copied: set = set()  # the ids of the changed values each branch gets a copy of
        for b, obj in zip(before.attrs, conts):
            changed = {}
            now = _attrs(obj)
            if len(now) != len(b):  # an attribute added or deleted (an added one: _change too)
                self.usable = False
            for k, v1 in now.items():
                old = b.get(k)
                if old is not None and old[1] is v1:
                    continue  # the same scalar, frozen value or object (most attributes)
                entry = self._change(old, v1, inside)
                if entry is not None:
                    changed[k] = entry
                    if entry[2] is not None:
                        self.usable &= id(v1) not in copied  # one list two attributes hold: its copies would be two
                        copied.add(id(v1))
            self.attrs.append(changed)
        import numpy as np

        struct, mj, timestep = _engine_state(rig_run)
        # the changed struct bytes as one index array, their bytes before and after
        self.struct_at = _changed_bytes(rig_run.compiled.run, before.struct, struct)
        self.struct_before = np.frombuffer(before.struct, dtype=np.uint8)[self.struct_at].copy()
        self.struct_after = np.frombuffer(struct, dtype=np.uint8)[self.struct_at].copy()
        self.mj_at = (before.mj.view("u8") != mj.view("u8")).nonzero()[0]
        self.mj_before = before.mj[self.mj_at].copy()
        self.mj_after = mj[self.mj_at].copy()
        self.timestep = (before.timestep, timestep)
        self.steps = rig_run.steps

    def _change(self, old, v1, inside):
        """(held start, value now copied, its copier) of an attribute that changed from the
        snapshot's entry ``old`` to ``v1``; None if it did not; an object replaced (or a new
        attribute) makes the swing unusable (not looked into)."""
        if old is None:
            self.usable = False
            return None
        kind, x0 = old
        t1 = type(v1)
        if kind == _SCALAR and t1 in _SCALARS:
            return None if _same(x0, v1) else ((_SCALAR, x0), v1, None)
        if (kind == _OBJECT or kind == _FROZEN) and x0 is v1:
            return None  # the same object (a frozen value cannot have changed inside)
        if kind == _OBJECT or (t1 not in _SCALARS and _is_object(v1, t1, inside)):
            self.usable = False
            return None
        b0 = x0 if kind == _PICKLED else (type(x0), _pickled(x0))
        b1 = (t1, _pickled(v1))
        if b0 == b1:
            return None  # the same value exactly
        value = v1 if t1 in _SCALARS else pickle.loads(b1[1])  # (a copy: the run goes on, its lists change in place)
        return ((_SCALAR, x0) if kind == _SCALAR else (_PICKLED, b0)), value, _copier(value)


class Branch:
    """One run's share (module docstring): :meth:`take` the kept swing if there is one that
    fits, else the run steps its own and :meth:`keep` it for the others."""

    def __init__(self, cache: SwingCache, key):
        self.cache, self.key = cache, key
        self.before = None

    def take(self, rig_run) -> bool:
        """Put this freshly built run at the kept swing's end; False (nothing changed) if
        there is none, or it does not fit (module docstring)."""
        kept = self.cache.swings.get(self.key)
        conts = _containers(rig_run)
        if kept is None:
            self.before = _Snapshot(rig_run, conts)
            return False
        if not kept.usable:
            return False
        mj = _fits(kept, rig_run, conts)
        if mj is None:
            return False
        _apply(kept, rig_run, conts, mj)
        self.cache.shared += 1
        return True

    def keep(self, rig_run) -> None:
        """After this run stepped its swing: keep it for the others of its group."""
        self.cache.stepped += 1
        if self.before is None or self.key in self.cache.swings:
            return
        self.cache.swings[self.key] = _Kept(self.before, rig_run, _containers(rig_run))


def _fits(kept: _Kept, rig_run, conts):
    """MuJoCo's state of ``rig_run`` if every field the swing changed starts here as it did
    in the kept run, else None."""
    if len(conts) != len(kept.attrs) or kept.steps >= rig_run.max_steps:
        return None
    missing = object()
    for obj, changed in zip(conts, kept.attrs):
        get = obj.get if isinstance(obj, dict) else None
        for k, (held, _v1, _m) in changed.items():
            v = getattr(obj, k, missing) if get is None else get(k, missing)
            if held[0] == _SCALAR:  # (most of them; _matches inlined)
                if not _same(v, held[1]):
                    return None
            elif not _matches(v, held):
                return None
    if not (_struct_bytes(rig_run.compiled.run)[kept.struct_at] == kept.struct_before).all():
        return None
    mj = _mj_state(rig_run.stepper)
    if mj[kept.mj_at].tobytes() != kept.mj_before.tobytes():
        return None
    if float(rig_run.stepper.model.opt.timestep) != kept.timestep[0]:
        return None
    return mj


def _struct_bytes(struct):
    """A writable uint8 view of a ctypes struct's memory."""
    import numpy as np

    return np.frombuffer((C.c_char * C.sizeof(struct)).from_address(C.addressof(struct)), dtype=np.uint8)


def _apply(kept: _Kept, rig_run, conts, mj) -> None:
    """Write the kept swing's end into ``rig_run`` (after :func:`_fits`)."""
    import mujoco

    for obj, changed in zip(conts, kept.attrs):
        for k, (_held, v1, copier) in changed.items():
            value = v1 if copier is None else copier(v1)  # lists are changed in place later: each branch its own
            if isinstance(obj, dict):
                obj[k] = value
            else:
                setattr(obj, k, value)
    _struct_bytes(rig_run.compiled.run)[kept.struct_at] = kept.struct_after
    mj[kept.mj_at] = kept.mj_after
    st = rig_run.stepper
    mujoco.mj_setState(st.model, st.data, mj, int(mujoco.mjtState.mjSTATE_INTEGRATION))
    st.model.opt.timestep = kept.timestep[1]
