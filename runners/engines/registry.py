"""Engine name -> stepper factory (the only place the run loop's engines are named).

``mujoco``            MuJoCo, engine sphere contacts off, our pair physics injected;
``mujoco-native``     MuJoCo's own sphere contacts (default solref/solimp), nothing injected:
                      the baseline our laws are compared with;
``pybullet``          PyBullet, engine contacts off, our pair physics injected;
``pybullet-native``   PyBullet's own contacts, nothing injected.

An unknown name is a :class:`stokes_cradle.scenes.params.UsageError` naming the known ones.
"""
from __future__ import annotations

from stokes_cradle.scenes.params import UsageError
from stokes_cradle.scenes.records import frozen_record
from stokes_cradle.scenes.rig import Rig


@frozen_record
class Engine:
    """name, back-end ('mujoco' | 'pybullet') and whether the engine's own contacts are on
    (then the run loop injects no pair forces)."""

    name: str
    backend: str
    native: bool

    def stepper(self, rig: Rig):
        """A stepper for ``rig``, at the rig's initial state: one of the same geometry
        reset from the pool, or a new one (:mod:`.stepper_cache`; the back-end is imported
        lazily).  Its ``close()`` gives it back to the pool."""
        desc = getattr(rig, "description", None)
        if desc is not None and desc.mjcf is not None:  # a user's MJCF model (scenes/mjcf_rig.py)
            if self.backend != "mujoco" or self.native:
                raise UsageError(f"engine {self.name} cannot run the user's MJCF model {desc.mjcf.path!r}: MJCF rigs "
                                 "run on engine mujoco only (our pair physics injected into the model)")
            from stokes_cradle.runners.engines.mjcf_user import UserMjcfStepper

            return UserMjcfStepper(rig)
        from stokes_cradle.runners.engines.stepper_cache import acquire

        return acquire(self.backend, rig, self.native)


ENGINES: dict[str, Engine] = {
    "mujoco": Engine("mujoco", "mujoco", False),
    "mujoco-native": Engine("mujoco-native", "mujoco", True),
    "pybullet": Engine("pybullet", "pybullet", False),
    "pybullet-native": Engine("pybullet-native", "pybullet", True),
}


def engine(name: str) -> Engine:
    """Look up an engine by name (UsageError naming the known ones)."""
    try:
        return ENGINES[name]
    except KeyError:
        raise UsageError(f"unknown engine {name!r}; known: {', '.join(ENGINES)}") from None


def make_stepper(name: str, rig: Rig):
    """(stepper, native) for engine ``name`` and ``rig``."""
    e = engine(name)
    return e.stepper(rig), e.native
