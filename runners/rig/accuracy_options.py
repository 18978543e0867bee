"""What a verified run must meet and may spend: :class:`Tolerance` (``--tol``, ``tol=``)
and :class:`Budget` (``--budget``, ``budget=``) of the refine loop in
:mod:`stokes_cradle.runners.rig.accuracy`, with their parsers (one-line
:class:`~stokes_cradle.scenes.params.ParameterError` for bad input).

``--tol``: a number for every tolerance (``--tol 0.005``) or ``NAME=VALUE,...`` with the
names ``v`` (velocities, fraction of v_imp), ``e`` (each restitution coefficient, absolute),
``theta_R`` (relative) and ``theta_R_floor_deg`` (deg); default ``v=0.01,e=0.01,theta_R=0.01``
with a 0.1 deg floor.  ``--budget``: ``levels=N`` (refinements; level k is the policy
refined 2**k), ``steps=N`` (engine steps over all levels), ``wall=S`` (s over all levels);
default ``levels=10,steps=4e6,wall=60``.
"""
from __future__ import annotations

import math
from dataclasses import fields
from typing import Any, Mapping

from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.records import frozen_record


@frozen_record
class Tolerance:
    """What a verified run must meet.  velocity: fraction of v_imp (-); restitution:
    absolute error of each coefficient (-); theta_R: relative error of theta_R (-), with a
    floor of theta_R_floor_deg (deg) for angles near zero (head-on pairs)."""

    velocity: float = 0.01
    restitution: float = 0.01
    theta_R: float = 0.01
    theta_R_floor_deg: float = 0.1

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ParameterError(f"tolerance {f.name}={value!r} is not allowed: expected a finite number > 0")

    def theta_tol_deg(self, theta_deg: float) -> float:
        """The allowed theta_R error (deg) for an angle theta_deg."""
        return max(self.theta_R * abs(theta_deg), self.theta_R_floor_deg)


_TOL_NAMES = {"v": "velocity", "velocity": "velocity", "e": "restitution", "restitution": "restitution",
              "theta_R": "theta_R", "theta": "theta_R", "theta_R_floor_deg": "theta_R_floor_deg"}


def parse_tolerance(value: Any) -> Tolerance:
    """A :class:`Tolerance` from None (defaults), a Tolerance, a number (every tolerance),
    a mapping or the ``--tol`` text: ``0.01`` or ``v=0.01,e=0.005,theta_R=0.02`` (names
    v|velocity, e|restitution, theta_R|theta, theta_R_floor_deg)."""
    if value is None:
        return Tolerance()
    if isinstance(value, Tolerance):
        return value
    items: dict[str, Any]
    if isinstance(value, Mapping):
        items = dict(value)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        items = {"v": value, "e": value, "theta_R": value}
    else:
        text = str(value).strip()
        if "=" not in text:
            items = {"v": text, "e": text, "theta_R": text}
        else:
            items = {}
            for part in text.split(","):
                if "=" not in part:
                    raise ParameterError(f"option --tol {text!r} is not allowed: expected a number or NAME=VALUE,... "
                                         "(names v, e, theta_R; e.g. --tol v=0.01,theta_R=0.02)")
                k, v = (s.strip() for s in part.split("=", 1))
                items[k] = v
    out = {}
    for k, v in items.items():
        if k not in _TOL_NAMES:
            raise ParameterError(f"tolerance {k!r} is not known: names v (fraction of v_imp), e (restitution, -), "
                                 "theta_R (relative), theta_R_floor_deg (deg)")
        try:
            number = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"tolerance {k}={v} is not allowed: expected a number > 0") from None
        out[_TOL_NAMES[k]] = number
    return Tolerance(**out)


@frozen_record
class Budget:
    """What the refine loop may spend: at most ``levels`` refinements (level k is the policy
    refined 2**k), ``steps`` engine steps and ``wall_s`` seconds of wall time over all
    levels.  A level is started only if twice the last level's steps and wall time still
    fit (each level costs about twice the one before)."""

    levels: int = 10
    steps: int = 4_000_000
    wall_s: float = 60.0

    def __post_init__(self):
        if not (isinstance(self.levels, int) and self.levels >= 1):
            raise ParameterError(f"budget levels={self.levels!r} is not allowed: expected a whole number >= 1")
        if not (isinstance(self.steps, int) and self.steps >= 1):
            raise ParameterError(f"budget steps={self.steps!r} is not allowed: expected a whole number >= 1")
        if not (isinstance(self.wall_s, (int, float)) and self.wall_s > 0.0):
            raise ParameterError(f"budget wall={self.wall_s!r} is not allowed: expected a number > 0 (unit: s)")


def parse_budget(value: Any) -> Budget:
    """A :class:`Budget` from None, a Budget, a mapping or the ``--budget`` text
    ``levels=6,steps=1e6,wall=30`` (wall in s)."""
    if value is None:
        return Budget()
    if isinstance(value, Budget):
        return value
    items = dict(value) if isinstance(value, Mapping) else dict(
        (s.strip() for s in part.split("=", 1)) if "=" in part else (part.strip(), None)
        for part in str(value).split(","))
    out: dict[str, Any] = {}
    for k, v in items.items():
        name = {"wall": "wall_s", "wall_s": "wall_s", "steps": "steps", "levels": "levels"}.get(k)
        if name is None:
            raise ParameterError(f"budget {k!r} is not known: names levels, steps, wall (s); "
                                 "e.g. --budget levels=6,steps=1e6,wall=30")
        try:
            number = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"budget {k}={v} is not allowed: expected a number > 0") from None
        if name != "wall_s":
            if not (math.isfinite(number) and number == int(number)):
                raise ParameterError(f"budget {k}={v} is not allowed: expected a whole number >= 1")
            number = int(number)
        out[name] = number
    return Budget(**out)
