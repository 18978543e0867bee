"""The built-in scenes as rig descriptions: scene spec -> :class:`~stokes_cradle.scenes.bodies.RigDescription`.

Each built-in scene is an instance of the general description (scenes/bodies.py), built
by :func:`stokes_cradle.scenes.rig_builder.build_rig`; the geometry of each is explained in
the rig_builder module docstring.  Scene parameters of the line scenes:

- ``n_spheres`` (newtons-cradle 2-7, stokes-cradle 3-5): the striker and n - 1 targets in a
  line; the target pairs all take the scene's target gap (``gap_23``: the surface gap of
  every pair of neighbouring targets in Newton's cradle; ``x0_23``, ``xf_23``: the bridged
  film of every target pair in Stokes's cradle);
- ``striker_radius`` (m) and ``striker_density`` (kg/m^3): a striker of another size or
  density than the targets (default: the targets' ``radius`` and the material's density).

``wet-wall``: one wet sphere against a fixed wetted plate (Barnocky and Davis 1988,
Gondret et al. 2002, Joseph et al. 2001), the wall at x0 from the sphere's surface.
"""
from __future__ import annotations

import functools
import math

from stokes_cradle.scenes.bodies import (Bridge, End, Film, PairSpec, RigDescription, Sphere, Start, Strings,
                                         V_HALF_SPACING, Wall)
from stokes_cradle.scenes.film_model import glass_transition_pressure
from stokes_cradle.scenes.spec import SceneSpec

#: scenes whose spheres hang on a V of two strings (when ``strings`` is on, if it exists)
_V_SCENES = ("newtons-cradle", "stokes-cradle", "wet-pair")


def _sphere_count(spec: SceneSpec) -> int:
    if spec.scene in ("newtons-cradle", "stokes-cradle"):
        return int(spec.get("n_spheres") or 3)
    return 1 if spec.scene == "wet-wall" else 2


def _spheres(spec: SceneSpec, n: int) -> tuple[Sphere, ...]:
    """The striker (``striker_radius``/``striker_density`` if set) and n - 1 equal targets."""
    R1 = spec.get("striker_radius")
    rho1 = spec.get("striker_density")
    return _sphere_line(spec["material"], spec.radius, None if R1 is None else float(R1),
                        None if rho1 is None else float(rho1), n)


def clear_memos() -> None:
    """Forget the remembered sphere lines (:func:`_spheres`)."""
    _sphere_line.cache_clear()


@functools.lru_cache(maxsize=64)
def _sphere_line(material: str, R: float, R1: float | None, rho1: float | None, n: int) -> tuple[Sphere, ...]:
    """:func:`_spheres`, built (remembered: the spheres are frozen, a pure function of these
    arguments, which a sweep's points mostly share)."""
    striker = Sphere("sphere_1", R if R1 is None else R1, material, density=rho1)
    return (striker,) + tuple(Sphere(f"sphere_{k + 1}", R, material) for k in range(1, n))


def _film(spec: SceneSpec, x0: float, x_f: float | None = None, tangential: bool = False) -> Film:
    """The scene's film with first-contact gap x0 and separation gap = film end x_f (m); its
    glass-transition pressure is the film model's (scenes/film_model.py: ``p_gt``, or the
    per-oil table, the law, Barus, or ``model=calibrated``)."""
    return Film(mu=float(spec["mu"]), x0=x0, p_gt=glass_transition_pressure(spec), x_b=float(spec["x_b"]),
                x_f=x_f, x_max=x_f, x_gt_form=spec.get("x_gt_form", "exact"),
                elastohydro=bool(spec.get("elastohydro", True)), sigma=float(spec.get("sigma") or 0.02),
                rho_l=float(spec.get("rho_l") or 970.0), tangential=tangential,
                tangential_gap=spec.get("tangential_gap", "frozen"))


def pair_specs_from_spec(spec: SceneSpec, names: tuple[str, ...]) -> tuple[PairSpec, ...]:
    """The interacting pairs of a built-in scene (neighbours in the line, striker first),
    with the spec's laws and films."""
    sc = spec.scene
    e = spec.e_dry
    out = []
    for k in range(len(names) - 1):
        a, b = names[k], names[k + 1]
        if sc == "newtons-cradle":
            gap = 0.0 if k == 0 else float(spec["gap_23"])
            out.append(PairSpec(a, b, law=spec["law"], gap=gap, e_dry=e))
        elif sc == "stokes-cradle":
            film = (_film(spec, float(spec["x0_12"])) if k == 0
                    else _film(spec, float(spec["x0_23"]), float(spec["xf_23"])))
            out.append(PairSpec(a, b, film=film, e_dry=e))
        elif sc in ("wet-pair", "wet-wall"):
            xf = spec.get("xf")
            out.append(PairSpec(a, b, film=_film(spec, float(spec["x0"]), None if xf is None else float(xf)),
                                e_dry=e))
        elif sc == "oblique-pendulum":
            out.append(PairSpec(a, b, film=_film(spec, float(spec["x0"]), tangential=True), e_dry=e))
        elif sc == "oblique-free":
            bridge = Bridge(float(spec["bridge_volume"]), float(spec.get("contact_angle") or 0.0))
            out.append(PairSpec(a, b, film=_film(spec, float(spec["x0"]), tangential=True), bridge=bridge,
                                e_dry=e))
    return tuple(out)


def _strings(spec: SceneSpec) -> Strings:
    sc = spec.scene
    if sc in ("oblique-free", "wet-wall") or not spec.get("strings", True):
        return Strings("none")
    kind = "V" if sc in _V_SCENES else "single"
    return Strings(kind, float(spec["string_length"]), float(spec["string_stiffness"]), V_HALF_SPACING)


def description_from_spec(spec: SceneSpec) -> RigDescription:
    """The rig description of a resolved built-in scene spec (module docstring)."""
    sc = spec.scene
    n = _sphere_count(spec)
    spheres = _spheres(spec, n)
    strings = _strings(spec)
    start = Start(spec.get("start", "contact") if strings.kind != "none" else "contact", spec.v_imp)
    if sc == "wet-wall":
        return wall_description(spec, spheres[0], strings, start)
    pairs = pair_specs_from_spec(spec, tuple(s.name for s in spheres))
    if sc.startswith("oblique"):
        # the target at centre distance 2R + x0 in the direction (cos theta0, sin theta0, 0)
        th = spec.theta0_rad
        D = 2 * spec.radius + float(spec["x0"])
        spheres = (Sphere(spheres[0].name, spheres[0].radius, spheres[0].material, spheres[0].density,
                          position=(0.0, 0.0, 0.0)),
                   Sphere(spheres[1].name, spheres[1].radius, spheres[1].material, position=(D * math.cos(th),
                                                                                             D * math.sin(th), 0.0)))
    return RigDescription(sc, sc, spheres, pairs, (), strings, start, End(), (0.0, 0.0, 0.0))


def wall_description(spec: SceneSpec, sphere: Sphere, strings: Strings, start: Start) -> RigDescription:
    """``wet-wall``: the sphere at the origin, the plate's surface x0 below it (normal +z)
    when ``gravity`` is on (a sphere dropped on a horizontal plate arriving at v_imp), else
    x0 ahead of it along +x (normal -x, free flight)."""
    x0 = float(spec["x0"])
    R = sphere.radius
    gravity = bool(spec.get("gravity", True))
    if gravity:
        wall = Wall("wall", (0.0, 0.0, -(R + x0)), (0.0, 0.0, 1.0), spec["material"])
        start = Start("contact", start.speed, (0.0, 0.0, -1.0))
        g = (0.0, 0.0, -9.81)
    else:
        wall = Wall("wall", (R + x0, 0.0, 0.0), (-1.0, 0.0, 0.0), spec["material"])
        g = (0.0, 0.0, 0.0)
    sphere = Sphere(sphere.name, sphere.radius, sphere.material, sphere.density, position=(0.0, 0.0, 0.0))
    pairs = pair_specs_from_spec(spec, (sphere.name, "wall"))
    return RigDescription("wet-wall", "wet-wall", (sphere,), pairs, (wall,), strings, start, End(), g)


def scene_meta(spec: SceneSpec, rig) -> dict:
    """The scene's own entries of ``rig.meta``: impact angle theta0 (rad) and centre distance
    (m) of the oblique scenes."""
    if spec.scene.startswith("oblique"):
        return {"theta0": spec.theta0_rad, "centre_distance": 2 * spec.radius + float(spec["x0"])}
    if spec.scene == "wet-pair" and not spec.get("strings", True):
        return {"theta0": 0.0, "centre_distance": 2 * spec.radius + float(spec["x0"])}
    return {}
