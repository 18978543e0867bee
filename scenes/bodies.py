"""The general rig description: bodies, strings, interacting pairs, start and end.

Every rig the toolkit runs is built from a :class:`RigDescription`: the five built-in
scenes make one from their parameters (:func:`stokes_cradle.scenes.builtin_rigs.description_from_spec`),
a scene file or a Python user writes one directly, and
:func:`stokes_cradle.scenes.rig_builder.build_rig` turns it into the
:class:`~stokes_cradle.scenes.rig.Rig` the engines carry.  Everything is SI: lengths in m,
speeds in m/s, densities in kg/m^3, moduli and pressures in Pa, viscosity in Pa s, surface
tension in N/m, angles in degrees.

Layout.  Spheres without a ``position`` are placed in a *line* along +x, in the order
listed, the striker (the first sphere) at the origin: sphere k+1's centre is at
x_k + R_k + gap_k + R_(k+1), where gap_k is the surface gap (m) of the pair (k, k+1) at
first contact (its film thickness x0 for a wet pair, the declared gap of a dry pair, 0 if
the pair is not listed).  A :class:`Wall` is a fixed flat plate; a sphere may face it
through a pair whose ``gap`` places the sphere at that distance from the plate.

Validation happens when the description is made (``__post_init__``): overlapping spheres,
a pair naming a missing body, a sphere in two places, a string longer than its rig allows,
a film thinner than its roughness, each fail with one line (:class:`RigError`, a
:class:`~stokes_cradle.scenes.params.ParameterError`) naming the element and why.
"""
from __future__ import annotations

import math
from dataclasses import field

from stokes_cradle.forces.materials import MATERIALS
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.records import frozen_record

Vec3 = tuple[float, float, float]
#: half the 33 cm spacing of a V's two pivots (m), ch. 3.3 (the rigs of the source)
V_HALF_SPACING = 0.165
#: the dry laws a pair may name (besides ``wet`` and ``hard``); forces/dry_names.py holds them
PAIR_KINDS = ("wet", "hard", "dry")


class RigError(ParameterError):
    """A rig description that cannot be built: the message names the element and why."""


def _positive(where: str, name: str, value, unit: str) -> None:
    if value is None or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
        raise RigError(f"{where}: {name}={value!r} is not allowed: it must be a finite number > 0 ({unit})")


def _vec(where: str, name: str, value) -> Vec3:
    try:
        v = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise RigError(f"{where}: {name}={value!r} is not allowed: give three numbers [x, y, z] (m or m/s)") from None
    if len(v) != 3 or not all(math.isfinite(c) for c in v):
        raise RigError(f"{where}: {name}={value!r} is not allowed: give three finite numbers [x, y, z] (m or m/s)")
    return v  # type: ignore[return-value]


@frozen_record
class Sphere:
    """A solid sphere.

    ``radius`` R (m); ``material`` a name of :data:`stokes_cradle.forces.materials.MATERIALS`
    (chrome, stainless, glass) that gives the defaults of ``density`` rho (kg/m^3), Young's
    modulus ``E`` (Pa), Poisson ratio ``nu`` (-), ``yield_stress`` Y (Pa) and the dry
    restitution ``e_dry`` (-); any of them may be given to override the material's.
    ``position`` (m) the initial centre (None: placed by the line layout, module
    docstring); ``velocity`` (m/s) the initial velocity (a released or launched striker
    takes its speed from :class:`Start`)."""

    name: str
    radius: float
    material: str = "chrome"
    density: float | None = None
    E: float | None = None
    nu: float | None = None
    yield_stress: float | None = None
    e_dry: float | None = None
    position: Vec3 | None = None
    velocity: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        where = f"sphere {self.name!r}"
        _positive(where, "radius", self.radius, "m")
        if self.material not in MATERIALS:
            raise RigError(f"{where}: material={self.material!r} is not allowed: one of {', '.join(MATERIALS)}")
        for name, unit in (("density", "kg/m^3"), ("E", "Pa"), ("yield_stress", "Pa")):
            if getattr(self, name) is not None:
                _positive(where, name, getattr(self, name), unit)
        if self.nu is not None and not (-1.0 < self.nu < 0.5):
            raise RigError(f"{where}: nu={self.nu!r} is not allowed: Poisson ratio between -1 and 0.5 (-)")
        if self.e_dry is not None and not (0.0 <= self.e_dry <= 1.0):
            raise RigError(f"{where}: e_dry={self.e_dry!r} is not allowed: range 0 to 1 (-)")
        if self.position is not None:
            object.__setattr__(self, "position", _vec(where, "position", self.position))
        object.__setattr__(self, "velocity", _vec(where, "velocity", self.velocity))

    @property
    def rho(self) -> float:
        """Density (kg/m^3): ``density``, else the material's."""
        return MATERIALS[self.material].rho if self.density is None else float(self.density)

    @property
    def mass(self) -> float:
        """M = (4/3) pi R^3 rho (kg), the arithmetic of Material.sphere_mass."""
        return 4.0 / 3.0 * math.pi * self.radius**3 * self.rho

    @property
    def young(self) -> float:
        """Young's modulus (Pa): ``E``, else the material's."""
        return MATERIALS[self.material].E if self.E is None else float(self.E)

    @property
    def poisson(self) -> float:
        """Poisson ratio (-): ``nu``, else the material's."""
        return MATERIALS[self.material].nu if self.nu is None else float(self.nu)

    @property
    def restitution(self) -> float:
        """Dry restitution (-): ``e_dry``, else the material's."""
        return MATERIALS[self.material].e_dry if self.e_dry is None else float(self.e_dry)


@frozen_record
class Wall:
    """A fixed flat plate (infinite mass): a point on its surface ``point`` (m) and its unit
    outward ``normal`` (-, normalised here), ``material`` for its E and nu (the film's
    elastohydrodynamic rebound length uses both bodies' moduli)."""

    name: str
    point: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)
    material: str = "chrome"

    def __post_init__(self):
        where = f"wall {self.name!r}"
        object.__setattr__(self, "point", _vec(where, "point", self.point))
        n = _vec(where, "normal", self.normal)
        norm = math.sqrt(sum(c * c for c in n))
        if norm == 0.0:
            raise RigError(f"{where}: normal={self.normal!r} is not allowed: a non-zero vector (-)")
        object.__setattr__(self, "normal", tuple(c / norm for c in n))
        if self.material not in MATERIALS:
            raise RigError(f"{where}: material={self.material!r} is not allowed: one of {', '.join(MATERIALS)}")


@frozen_record
class Strings:
    """How the spheres hang: ``kind`` 'V' (two strings per sphere from pivots at
    y = -+``half_spacing``, m, ch. 3.3), 'single' (one string from a pivot straight above the
    centre) or 'none' (free spheres); rest ``length`` L (m, pivot to sphere centre) and
    ``stiffness`` k (N/m, each string, pull only).  The builder places the pivots so every
    sphere hangs at rest at its layout position (rig_builder module docstring)."""

    kind: str = "none"
    length: float = 1.0
    stiffness: float = 1200.0
    half_spacing: float = V_HALF_SPACING

    def __post_init__(self):
        if self.kind not in ("V", "single", "none"):
            raise RigError(f"strings: kind={self.kind!r} is not allowed: one of V, single, none")
        if self.kind == "none":
            return
        _positive("strings", "length", self.length, "m")
        _positive("strings", "stiffness", self.stiffness, "N/m")
        if self.kind == "V":
            _positive("strings", "half_spacing", self.half_spacing, "m")
            if self.length <= 1.01 * self.half_spacing:
                raise RigError(
                    f"strings: length={self.length:g} m is not allowed with kind=V: the V's pivots are "
                    f"{2 * self.half_spacing:g} m apart, so it must exceed {1.01 * self.half_spacing:.4g} m")

    @property
    def per_sphere(self) -> int:
        """Strings per sphere: 2 (V), 1 (single), 0 (none)."""
        return {"V": 2, "single": 1, "none": 0}[self.kind]

    @property
    def spacing(self) -> float:
        """The pivots' half spacing s (m): ``half_spacing`` for a V, 0 otherwise."""
        return self.half_spacing if self.kind == "V" else 0.0


@frozen_record
class Film:
    """The liquid film of a wet pair (docs/physics.md sections 3-5).

    ``mu`` viscosity (Pa s); ``x0`` gap at first film contact (m); ``x_f`` the separation
    gap (m, default x0) and ``x_max`` the film end in the lubrication law (m, default x_f);
    ``p_gt`` glass-transition pressure (Pa); ``x_b`` roughness (m); ``x_gt_form`` 'exact' or
    'small_gap'; ``elastohydro`` the x_r criterion (eq. 5.14) on; ``sigma`` surface tension
    (N/m) and ``rho_l`` liquid density (kg/m^3) for Ca and Re; ``tangential`` tangential
    lubrication on (oblique pairs) with ``tangential_gap`` 'frozen' | 'instantaneous'."""

    mu: float
    x0: float
    p_gt: float
    x_b: float = 1e-6
    x_f: float | None = None
    x_max: float | None = None
    x_gt_form: str = "exact"
    elastohydro: bool = True
    sigma: float = 0.02
    rho_l: float = 970.0
    tangential: bool = False
    tangential_gap: str = "frozen"

    def __post_init__(self):
        for name, unit in (("mu", "Pa s"), ("x0", "m"), ("p_gt", "Pa"), ("x_b", "m"), ("sigma", "N/m"),
                           ("rho_l", "kg/m^3")):
            _positive("film", name, getattr(self, name), unit)
        if self.x0 <= self.x_b:
            raise RigError(f"film: x0={self.x0:g} m is not allowed with x_b={self.x_b:g} m: the film must be "
                           "thicker than the roughness (m)")
        if self.x_f is not None and self.x_f < self.x0:
            raise RigError(f"film: x_f={self.x_f:g} m is not allowed: at least x0={self.x0:g} m")
        if self.x_max is not None and self.x_max < self.x0:
            raise RigError(f"film: x_max={self.x_max:g} m is not allowed: at least x0={self.x0:g} m")
        if self.x_gt_form not in ("exact", "small_gap"):
            raise RigError(f"film: x_gt_form={self.x_gt_form!r} is not allowed: one of exact, small_gap")

    @property
    def separation(self) -> float:
        """x_f (m): the gap at which the pair separates."""
        return self.x0 if self.x_f is None else float(self.x_f)

    @property
    def end(self) -> float:
        """x_max (m): the film end of the lubrication law."""
        return self.separation if self.x_max is None else float(self.x_max)


@frozen_record
class Bridge:
    """A pendular capillary bridge (ch. 6.4): dimensionless volume ``volume_star`` V* = V/R^3
    (-), ``contact_angle`` (deg); its surface tension is the film's sigma."""

    volume_star: float
    contact_angle: float = 0.0


@frozen_record
class PairSpec:
    """Two bodies that interact, by name (``body_a`` the one nearer the striker).

    ``law``: 'wet' (the film of ``film``: lubrication, rebound criteria, dry restitution
    ``e_dry`` at rebound, optionally a ``bridge``), 'hard' (instantaneous binary collision with
    ``e_dry``, eqs 2.2-2.4) or a dry soft-contact law name (forces/dry.py: hertz, lsd, ...;
    ``law_params`` override its coefficients).  ``gap`` (m): the surface gap at first contact
    (the line layout uses it; a wet pair's default is its film's x0).  ``e_dry`` (-): default
    the first body's material's."""

    body_a: str
    body_b: str
    law: str = "wet"
    film: Film | None = None
    bridge: Bridge | None = None
    gap: float | None = None
    e_dry: float | None = None
    law_params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        where = f"pair {self.body_a}-{self.body_b}"
        if self.body_a == self.body_b:
            raise RigError(f"{where}: a body cannot interact with itself")
        if self.law == "wet" and self.film is None:
            raise RigError(f"{where}: law=wet needs a film (mu, x0, p_gt, ...)")
        if self.gap is not None and (not math.isfinite(self.gap) or self.gap < 0.0):
            raise RigError(f"{where}: gap={self.gap!r} is not allowed: range 0 to inf (m)")
        if self.e_dry is not None and not (0.0 <= self.e_dry <= 1.0):
            raise RigError(f"{where}: e_dry={self.e_dry!r} is not allowed: range 0 to 1 (-)")

    @property
    def contact_gap(self) -> float:
        """Surface gap at first contact (m): ``gap``, else the film's x0, else 0."""
        if self.gap is not None:
            return float(self.gap)
        return float(self.film.x0) if self.film is not None else 0.0


@frozen_record
class Start:
    """How the run starts: ``mode`` 'release' (the striker let go from rest on its arc so it
    reaches first contact at ``speed``), 'contact' (the striker at first contact moving at
    ``speed``, m/s, towards the next body) or 'state' (every sphere at its own position and
    velocity, as given).  ``direction`` (-): the striker's direction of motion at first
    contact (+x along the line by default; normalised here)."""

    mode: str = "contact"
    speed: float = 0.1
    direction: Vec3 = (1.0, 0.0, 0.0)

    def __post_init__(self):
        if self.mode not in ("release", "contact", "state"):
            raise RigError(f"start: mode={self.mode!r} is not allowed: one of release, contact, state")
        if self.mode != "state":
            _positive("start", "speed", self.speed, "m/s")
        d = _vec("start", "direction", self.direction)
        norm = math.sqrt(sum(c * c for c in d))
        if norm == 0.0:
            raise RigError(f"start: direction={self.direction!r} is not allowed: a non-zero vector (-)")
        object.__setattr__(self, "direction", d if norm == 1.0 else tuple(c / norm for c in d))


@frozen_record
class End:
    """When the run ends: ``t_max`` (s, None: the scene's settle window after first contact)
    and ``settle`` (stop as soon as the outcome is settled)."""

    t_max: float | None = None
    settle: bool = True


@frozen_record
class MjcfModel:
    """A user's own MuJoCo model (MJCF file ``path``) that carries the bodies: its sphere
    geoms named in the description's pairs are the wetted spheres (the description's
    ``spheres`` are read from the model by :func:`stokes_cradle.scenes.mjcf_rig.mjcf_description`);
    the run starts from keyframe ``keyframe`` (a name; None: the model's first keyframe if
    it has one, else its default state).  MuJoCo only (docs/rigs.md)."""

    path: str
    keyframe: str | None = None


@frozen_record
class RigDescription:
    """A whole rig (module docstring).  ``family`` names the outcome vocabulary and the
    theory that applies: 'newtons-cradle' (dry line), 'stokes-cradle' (wet line of three
    or more), 'wet-pair', 'wet-wall', 'oblique-pendulum', 'oblique-free'.  ``gravity``
    (m/s^2) along -z when ``strings`` hang the spheres, else as given.  ``mjcf``: the
    bodies are a user's MuJoCo model's (:class:`MjcfModel`); its ``spheres`` may then be
    left empty (read from the model's geoms named in the pairs)."""

    name: str
    family: str
    spheres: tuple[Sphere, ...]
    pairs: tuple[PairSpec, ...] = ()
    walls: tuple[Wall, ...] = ()
    strings: Strings = field(default_factory=Strings)
    start: Start = field(default_factory=Start)
    end: End = field(default_factory=End)
    gravity: Vec3 = (0.0, 0.0, 0.0)
    mjcf: MjcfModel | None = None

    def __post_init__(self):
        object.__setattr__(self, "spheres", tuple(self.spheres))
        object.__setattr__(self, "pairs", tuple(self.pairs))
        object.__setattr__(self, "walls", tuple(self.walls))
        if self.mjcf is not None and not self.spheres:
            return  # the spheres are the model's geoms, read by scenes/mjcf_rig.py (complete_mjcf)
        if not self.spheres:
            raise RigError(f"rig {self.name!r}: no spheres: give at least one")
        names = [s.name for s in self.spheres] + [w.name for w in self.walls]
        for n in names:
            if names.count(n) > 1:
                raise RigError(f"rig {self.name!r}: body name {n!r} is used twice: names must be unique")
        for p in self.pairs:
            for b in (p.body_a, p.body_b):
                if b not in names:
                    raise RigError(f"pair {p.body_a}-{p.body_b}: names body {b!r}, which the rig does not have "
                                   f"(bodies: {', '.join(names)})")
            if p.body_a in self.wall_names and p.body_b in self.wall_names:
                raise RigError(f"pair {p.body_a}-{p.body_b}: two walls cannot interact (both are fixed)")
        seen = set()
        for p in self.pairs:
            key = frozenset((p.body_a, p.body_b))
            if key in seen:
                raise RigError(f"pair {p.body_a}-{p.body_b}: listed twice")
            seen.add(key)
        if self.walls and self.strings.kind != "none":
            raise RigError(f"rig {self.name!r}: walls with strings are not supported (a wet sphere meets a plate "
                           "in free flight or falling under gravity): use strings kind=none")
        self._check_overlaps()

    @property
    def wall_names(self) -> tuple[str, ...]:
        return tuple(w.name for w in self.walls)

    def sphere_index(self, name: str) -> int:
        """Index of sphere ``name`` in ``spheres`` (RigError if it is a wall or unknown)."""
        for k, s in enumerate(self.spheres):
            if s.name == name:
                return k
        raise RigError(f"rig {self.name!r}: no sphere named {name!r}")

    def pair(self, a: str, b: str) -> PairSpec | None:
        """The pair joining bodies ``a`` and ``b`` (either order), or None."""
        for p in self.pairs:
            if {p.body_a, p.body_b} == {a, b}:
                return p
        return None

    def _check_overlaps(self) -> None:
        """Spheres given at explicit positions must not overlap one another (a sphere is
        at most touching its neighbour: centre distance >= R_i + R_j, 1e-12 relative)."""
        placed = [s for s in self.spheres if s.position is not None]
        for k, a in enumerate(placed):
            for b in placed[k + 1:]:
                d = math.dist(a.position, b.position)
                if d < (a.radius + b.radius) * (1.0 - 1e-12):
                    raise RigError(
                        f"spheres {a.name!r} and {b.name!r} overlap: their centres are {d:.6g} m apart, less than "
                        f"the sum of the radii {a.radius + b.radius:.6g} m (move one, or shrink a radius)")
        for w in self.walls:
            for s in placed:
                h = sum((p - q) * n for p, q, n in zip(s.position, w.point, w.normal))
                if h < s.radius * (1.0 - 1e-12):
                    raise RigError(f"sphere {s.name!r} overlaps wall {w.name!r}: its centre is {h:.6g} m from the "
                                   f"plate, less than its radius {s.radius:g} m")


def line_positions(desc: RigDescription) -> list[Vec3]:
    """Rest centres (m) of the spheres: each sphere's ``position`` if given, else the line
    layout of the module docstring, x_k = sum_(l<k) (R_l + R_(l+1)) + sum_(l<k) gap_l (the
    contact sums first, then the gaps, left to right: the arithmetic the built-in rigs have
    always used, so their centres are the same to the bit)."""
    spheres = desc.spheres
    out: list[Vec3] = []
    contact = 0.0
    gaps: list[float] = []
    for k, s in enumerate(spheres):
        if k > 0:
            prev = spheres[k - 1]
            contact = contact + (prev.radius + s.radius)
            pair = desc.pair(prev.name, s.name)
            gaps.append(pair.contact_gap if pair is not None else 0.0)
        if s.position is not None:
            out.append(s.position)
            continue
        x = contact
        for g in gaps:
            x = x + g
        out.append((x, 0.0, 0.0))
    return out
