"""Engines reused between runs: a rig built once is reset, not rebuilt (issue 12 item 5).

Building a stepper is most of the fixed cost of a short run: MuJoCo compiles the MJCF
(~1.5-10 ms), PyBullet starts a physics server and creates its bodies (~60-130 ms, the
``connect`` alone 50-90 ms; both measured on the 2-core machine, `cradle bench` section c
prints them beside the reset).  Runs of a sweep mostly share their geometry, so
:func:`acquire` hands out an idle stepper built for the same *geometry key* and resets it to
the new rig's state; :meth:`close` of a pooled stepper gives it back (:func:`release`).

The geometry key is what the engine's world is made of, with everything a reset sets
taken out:

- MuJoCo: the MJCF text of the rig with the sphere positions and velocities and the string
  pivots zeroed (:func:`mujoco_key`); a reset writes the sphere body positions, ``qpos0``
  / ``qpos_spring``, the pivot sites, the keyframe and the viewer's contact camera,
  recomputes the model's constants at
  the new ``qpos0`` (``mj_setConst``, as the compiler does), resets the data to the keyframe
  and runs ``mj_forward``: every model array then equals a fresh compile's except the
  viewer's ``stat.center``, and the data is the fresh build's (tests/test_engine_reuse.py);
- PyBullet: the sphere radii and masses, gravity and the contact mode (strings are the
  stepper's own forces); a reset puts every body back at its position and velocity
  (native contacts: ``resetSimulation`` and new bodies, so no contact cache survives).

A run stays a pure function of (spec, engine, settings): a reset stepper gives results bit
for bit equal to a fresh one (tested on both engines and every scene).  The pool holds at
most :data:`CAPACITY` idle steppers (least recently used dropped); a stepper is handed to
one run at a time (checked out under a lock), so threads never share one; a PyBullet
stepper whose state went non-finite is not pooled.  :func:`clear` empties the pool.
"""
from __future__ import annotations

import dataclasses
import threading
from collections import OrderedDict

from stokes_cradle.scenes.rig import Rig

#: idle steppers kept at most (both engines together)
CAPACITY = 8

_lock = threading.Lock()
_idle: OrderedDict = OrderedDict()  # (key, serial) -> stepper, least recently used first
_serial = [0]


def _template(rig: Rig) -> Rig:
    """The rig with everything a reset sets zeroed: sphere positions and velocities,
    string pivots, meta."""
    zero = (0.0, 0.0, 0.0)
    spheres = tuple(dataclasses.replace(s, position=zero, velocity=zero, angular_velocity=zero) for s in rig.spheres)
    strings = tuple(dataclasses.replace(s, pivot=zero) for s in rig.strings)
    return dataclasses.replace(rig, spheres=spheres, strings=strings, meta={})


_mjcf_of_template: dict = {}
_STATE = ("position", "velocity", "angular_velocity")


_names: dict = {}


def _fields(obj, skip) -> tuple:
    """The values of a dataclass's fields but ``skip`` (every field: a field added later
    is in the key by itself)."""
    key = (type(obj), skip)
    names = _names.get(key)
    if names is None:
        names = _names[key] = tuple(f.name for f in dataclasses.fields(obj) if f.name not in skip)
    return tuple(_hashable(getattr(obj, n)) for n in names)


#: exact types a key takes as they are
_ATOMS = frozenset((type(None), bool, int, float, str))


def _hashable(v):
    """``v`` with every list or tuple in it a tuple (a tuple of atoms: ``v`` itself, an equal value)."""
    if type(v) is tuple and all(type(x) in _ATOMS for x in v):
        return v
    return tuple(_hashable(x) for x in v) if isinstance(v, (list, tuple)) else v


_texts: dict = {}


def mujoco_key(rig: Rig, native: bool) -> tuple:
    """Geometry key of a MuJoCo stepper: the MJCF of :func:`_template` (module docstring),
    remembered per template (the template rig is a function of the fields in ``t``: every
    field of the rig, its spheres and strings but those the template zeroes; so equal ``t``
    means equal MJCF, and a sweep pays ~30 us instead of the 0.3 ms of writing it).

    The text is also remembered by the identity of the rig's sphere and string tuples (with
    the rig's other fields and ``native`` compared by value): the rig builder's geometry
    memo hands the same tuples to a sweep's points that share a geometry, and a tuple of
    frozen bodies cannot change while it lives (the memo holds it, so its id is not reused)."""
    from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig

    own = (native, _fields(rig, ("spheres", "strings", "meta", "description")))
    at = (id(rig.spheres), id(rig.strings))
    hit = _texts.get(at)
    if hit is not None and hit[0] is rig.spheres and hit[1] is rig.strings and hit[2] == own:
        return ("mujoco", native, hit[3])
    t = (own, tuple(_fields(sp, _STATE) for sp in rig.spheres), tuple(_fields(st, ("pivot",)) for st in rig.strings))
    text = _mjcf_of_template.get(t)
    if text is None:
        if len(_mjcf_of_template) > 64:
            _mjcf_of_template.clear()
        text = _mjcf_of_template[t] = mjcf_from_rig(_template(rig), native_contacts=native)
    if len(_texts) >= 64:
        _texts.clear()
    _texts[at] = (rig.spheres, rig.strings, own, text)
    return ("mujoco", native, text)


def pybullet_key(rig: Rig, native: bool) -> tuple:
    """Geometry key of a PyBullet stepper: radii, masses, gravity, the contact mode and
    (native contacts) the restitution."""
    e = rig.meta.get("e_dry") if native else None
    return ("pybullet", native, tuple((s.radius, s.mass, s.fixed) for s in rig.spheres), tuple(rig.gravity), len(rig.spheres),
            tuple(rig.pairs), e)


def key_of(backend: str, rig: Rig, native: bool) -> tuple:
    return mujoco_key(rig, native) if backend == "mujoco" else pybullet_key(rig, native)


def acquire(backend: str, rig: Rig, native: bool):
    """A stepper for ``rig``: an idle one of the same geometry, reset to the rig's state,
    or a new one (which :meth:`close` will give back to the pool)."""
    key = key_of(backend, rig, native)
    stepper = None
    with _lock:
        for k in reversed(_idle):  # most recently used first
            if k[0] == key:
                stepper = _idle.pop(k)
                break
    if stepper is not None:
        stepper.reset(rig)
        return stepper
    if backend == "mujoco":
        from stokes_cradle.runners.engines.mujoco import MujocoStepper

        stepper = MujocoStepper(rig, native_contacts=native)
    else:
        from stokes_cradle.runners.engines.pybullet import PybulletStepper

        stepper = PybulletStepper(rig, native_contacts=native)
    stepper.pool_key = key
    stepper.give_back = release  # its close() calls it (the engines do not import this module)
    return stepper


def release(stepper) -> bool:
    """Give a closed stepper back to the pool (False if it is not poolable)."""
    key = getattr(stepper, "pool_key", None)
    if key is None:
        return False
    evicted = []
    with _lock:
        _serial[0] += 1
        _idle[(key, _serial[0])] = stepper
        while len(_idle) > CAPACITY:
            evicted.append(_idle.popitem(last=False)[1])
    for s in evicted:
        s.destroy()
    return True


def clear() -> None:
    """Destroy every idle stepper and forget the keys remembered by identity."""
    with _lock:
        steppers = list(_idle.values())
        _idle.clear()
    _texts.clear()
    for s in steppers:
        s.destroy()


def idle_count() -> int:
    """How many steppers wait in the pool."""
    with _lock:
        return len(_idle)
