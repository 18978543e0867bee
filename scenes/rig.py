"""Engine-agnostic description of a rig: the bodies and strings an engine must carry.

Conventions (stable, used by builders, logs and tests):
- world frame: x along the line of the cradle / the impact direction, z up, gravity -z;
- bodies are named ``sphere_1``, ``sphere_2``, ... (striker first); strings
  ``string_1a``, ``string_1b`` (the V of sphere 1), or ``string_1`` for a single string;
- a string joins a fixed pivot (world point) to the centre of its sphere, so it exerts no
  torque; it is a one-sided spring: tension k (d - L) when its length d exceeds L, else 0.
"""
from __future__ import annotations

from dataclasses import field
from typing import Any

from stokes_cradle.scenes.records import frozen_record

Vec3 = tuple[float, float, float]


#: a plate's body radius over the largest sphere radius (-): the gap off the normal differs
#: from a flat plate's by y^2/(2 R_w), 5e-10 R at a lateral drift y = 1e-3 R
WALL_RADIUS_FACTOR = 1e3
#: a plate's body mass over the heaviest sphere's (-): the pair's 1/M + 1/M_w and the plate's
#: recoil differ from a fixed plate's by 1e-6 relative (PyBullet holds it exactly static).
#: Measured: at 1e12 MuJoCo's own contact solver (native baseline) lets the sphere fall
#: through the plate; at 1e6 and below it holds it
WALL_MASS_FACTOR = 1e6


@frozen_record
class SphereBody:
    """A rigid sphere: radius (m), mass (kg), initial centre (m), velocity (m/s), spin (rad/s).

    ``fixed``: a plate (scenes/bodies.py Wall) carried as this body: a sphere of radius
    :data:`WALL_RADIUS_FACTOR` times the largest sphere's, whose surface is the plate at the
    contact (the gap along the normal is exact; off the normal the plate curves by
    y^2/(2 R_w)), of mass :data:`WALL_MASS_FACTOR` times the heaviest sphere's (MuJoCo; a
    static body in PyBullet), held against gravity and drawn as a thin box; the pair physics uses a = R, m = M of the sphere
    (infinite radius and mass)."""

    name: str
    radius: float
    mass: float
    position: Vec3
    velocity: Vec3 = (0.0, 0.0, 0.0)
    angular_velocity: Vec3 = (0.0, 0.0, 0.0)
    fixed: bool = False
    #: a plate's outward unit normal (-), from its body centre to its surface (fixed only)
    normal: Vec3 = (0.0, 0.0, 1.0)

    @property
    def inertia(self) -> float:
        """Moment of inertia of a solid sphere, (2/5) M R^2 (kg m^2)."""
        return 0.4 * self.mass * self.radius**2


@frozen_record
class StringSpec:
    """A pull-only string from ``pivot`` (world point, m) to the centre of sphere index
    ``sphere``; rest length ``length`` (m), stiffness ``stiffness`` (N/m)."""

    name: str
    sphere: int
    pivot: Vec3
    length: float
    stiffness: float


@frozen_record
class Rig:
    """Everything an engine builder needs.  ``pairs`` lists the sphere index pairs (i, j)
    whose interaction the run loop computes (engine contacts between spheres are off).
    ``description``: the :class:`stokes_cradle.scenes.bodies.RigDescription` it was built
    from (its pairs' laws and films), None for a rig made by hand."""

    name: str
    spheres: tuple[SphereBody, ...]
    strings: tuple[StringSpec, ...] = ()
    pairs: tuple[tuple[int, int], ...] = ()
    gravity: Vec3 = (0.0, 0.0, -9.81)
    meta: dict = field(default_factory=dict)
    description: Any = field(default=None, compare=False, repr=False)
