"""Per-pair physics configuration built from a scene spec (the run loop's input).

A :class:`PairModel` says, for one sphere pair of a rig, which interactions are on and
with which parameters (docs/physics.md sections 3-7):

- ``kind``: ``'wet'`` (lubrication + rebound criteria + dry restitution, optionally
  tangential lubrication and a capillary bridge), ``'dry'`` (a soft-sphere law of
  :data:`stokes_cradle.forces.dry.DRY_LAWS`, overlap xi = -x) or ``'hard'`` (the hard-sphere law of the
  dry cradle: an instantaneous binary collision with e_dry at touch, eqs 2.2-2.4);
- the film: ``x0`` (gap at first film contact), ``x_f`` (separation gap), ``x_max`` (film
  end in the lubrication law).  A fresh coating has x0 = x_f = x_max; the bridged 2-3 pair
  of the Stokes's cradle starts at x0_23 with x_f = x_max = xf_23 (= x_excess, ch. 3.4.3);
  in ``oblique-free`` lubrication acts only inside x0 (x_max = x0) while the pair separates
  at the bridge's rupture gap 2a V*^(1/3) (x_f = x_rupture, ch. 6.4);
- the rebound criteria (x_gt with the current v_n and ``x_gt_form``, x_r if ``elastohydro``,
  x_b), ``e_dry``;
- tangential lubrication (oblique scenes; gap in the log frozen at x0 or instantaneous);
- the capillary bridge (oblique-free only; Mikami regression, rupture).

Centrifugal, Coriolis and string forces are *not* pair physics here: in the engine scenes
they emerge from the rigid bodies and the strings (docs/physics.md section 6).  The
``published_factors`` option of the oblique scenes is the theory's alone: the run loop
refuses it (the sphere-mass factor in the centrifugal/Coriolis terms of the source's
reduced equations has no engine counterpart: the engine's dynamics are Newton's); the
``published_capillary`` field only serves tests of the capillary kernel.

Everything is plain picklable data; the dry law is kept by name and looked up in
:data:`stokes_cradle.forces.dry.DRY_LAWS` by the force code.
"""
from __future__ import annotations

import math
from dataclasses import field
from typing import Any

from stokes_cradle.forces.capillary import rupture_distance
from stokes_cradle.forces.geometry import reduced_mass, reduced_radius
from stokes_cradle.forces.lubrication import velocity_change_scale
from stokes_cradle.forces.film_variants import tension_coefficient
from stokes_cradle.scenes.builtin_rigs import pair_specs_from_spec
from stokes_cradle.scenes.film_model import cavitation_pressure
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.records import frozen_record
from stokes_cradle.scenes.rig import Rig
from stokes_cradle.scenes.spec import SceneSpec

WET_SCENES = ("stokes-cradle", "wet-pair", "oblique-pendulum", "oblique-free", "wet-wall")


@frozen_record
class PairModel:
    """Physics of one pair (i, j) of a rig; SI units throughout.

    Geometry and inertia: radii ``Ri``, ``Rj`` (m), masses ``Mi``, ``Mj`` (kg), moments of
    inertia ``Ii``, ``Ij`` (kg m^2), reduced radius ``a`` and reduced mass ``m``.
    """

    name: str
    i: int
    j: int
    kind: str  # 'wet' | 'dry' | 'hard'
    Ri: float
    Rj: float
    Mi: float
    Mj: float
    Ii: float
    Ij: float
    a: float
    m: float
    e_dry: float
    # ---- wet film
    mu: float = 0.0
    x0: float = 0.0
    x_f: float = 0.0
    x_max: float = 0.0
    p_gt: float = math.inf
    x_b: float = 0.0
    x_gt_form: str = "exact"
    E: float | None = None  # set only when the elastohydrodynamic criterion is on
    nu: float | None = None
    lubrication: bool = False
    #: 6 pi mu a^2 / m (m/s): converts the lubrication integral I into a change of v_n
    K: float = 0.0
    #: T = 2 pi a (p_atm - p_cav) (N/m): the film pulls a separating pair with at most
    #: T (x_max - x) (docs/physics.md section 4.10); inf = no tensile limit (the source)
    tension_cap: float = math.inf
    # ---- tangential lubrication
    tangential: bool = False
    tangential_gap: str = "frozen"  # 'frozen' (x0 in the log, the source) | 'instantaneous'
    # ---- capillary bridge
    bridge: bool = False
    sigma: float = 0.0
    volume_star: float = 0.0
    contact_angle: float = 0.0  # rad
    published_capillary: bool = False
    x_rupture: float = 0.0
    # ---- dry contact
    law: str | None = None
    law_params: dict[str, Any] = field(default_factory=dict)
    #: estimated binary contact time (s) at the reference speed (dry pairs; dt rule)
    t_contact: float = 0.0
    # ---- interaction range: the pair needs fine steps while x < x_range
    x_range: float = 0.0

    @property
    def inv_mass_sum(self) -> float:
        """1/Mi + 1/Mj (1/kg), the translational part of the slip's inverse mass."""
        return 1.0 / self.Mi + 1.0 / self.Mj

    @property
    def x_tangential(self) -> float:
        """Gap below which tangential lubrication acts (m): the separation gap x_f (the
        film's end, or the bridge's rupture in ``oblique-free``)."""
        return max(self.x_f, self.x_max)


def _pair_name(i: int, j: int) -> str:
    return f"{i + 1}{j + 1}"


def pair_models(spec: SceneSpec, rig: Rig, v_ref: float | None = None) -> tuple[PairModel, ...]:
    """The :class:`PairModel` of every pair in ``rig.pairs`` for the scene ``spec``.

    The pairs' laws and films are the rig description's
    (:class:`stokes_cradle.scenes.bodies.PairSpec`, ``rig.description`` when the rig
    was built from one, else the built-in scene's,
    :func:`stokes_cradle.scenes.builtin_rigs.pair_specs_from_spec`), looked up by the
    rig's sphere names.  ``v_ref`` (m/s) is the reference approach speed used for the dry
    contact-time estimate (default: the scene's impact speed)."""
    sc = spec.scene
    if sc not in ("newtons-cradle",) + WET_SCENES:
        raise ParameterError(f"parameter scene={sc!r} is not allowed: no pair model for it "
                             f"(allowed: newtons-cradle, {', '.join(WET_SCENES)}; unit: -)")
    p_cav = cavitation_pressure(spec)  # the films' tensile limit (docs/physics.md section 4.10)
    v_ref = float(spec.v_imp if v_ref is None else v_ref)
    pairs = rig.pairs or tuple((k, k + 1) for k in range(len(rig.spheres) - 1))
    desc = rig.description
    names = tuple(sp.name for sp in rig.spheres)
    specs = desc.pairs if desc is not None else pair_specs_from_spec(spec, names)
    materials = {s.name: s for s in desc.spheres} if desc is not None else {}
    out = []
    for (i, j) in pairs:
        si, sj = rig.spheres[i], rig.spheres[j]
        ps = _find_pair(specs, si.name, sj.name)
        if sj.fixed or si.fixed:  # a plate: infinite radius and mass, a = R and m = M of the sphere
            free = si if sj.fixed else sj
            a, m = free.radius, free.mass
        else:
            a, m = reduced_radius(si.radius, sj.radius), reduced_mass(si.mass, sj.mass)
        base = dict(
            name=_pair_name(i, j), i=i, j=j, Ri=si.radius, Rj=sj.radius, Mi=si.mass, Mj=sj.mass,
            Ii=si.inertia, Ij=sj.inertia, a=a, m=m, e_dry=spec.e_dry if ps.e_dry is None else ps.e_dry,
        )
        body = materials.get(si.name)
        material = body.material if body is not None else spec["material"]
        if ps.law == "wet":
            E, nu = (body.young, body.poisson) if body is not None else (spec.material.E, spec.material.nu)
            out.append(_wet_pair(ps, base, E, nu, bool(spec.get("published_factors", False)), p_cav))
        else:
            out.append(_dry_pair(ps, base, v_ref, material))
    return tuple(out)


def _find_pair(specs, a: str, b: str):
    for ps in specs:
        if {ps.body_a, ps.body_b} == {a, b}:
            return ps
    raise ParameterError(f"pair {a}-{b}: the rig joins these bodies but its description has no pair for them")


def _dry_pair(ps, base: dict, v_ref: float, material: str) -> PairModel:
    law = ps.law
    if law == "hard":
        return PairModel(kind="hard", x_range=0.0, **base)
    from stokes_cradle.forces.dry import dry_law

    dl = dry_law(law)
    # the law's coefficients are those of equal spheres of radius 2a (Table 2.3 scaled)
    radius = base["Ri"] if base["Ri"] == base["Rj"] else 2.0 * base["a"]
    params = dl.parameters(material, radius, base["m"], **dict(ps.law_params))
    t_c = float(dl.contact_time_scale(params, max(v_ref, 1e-6)))
    return PairModel(kind="dry", law=law, law_params=params, t_contact=t_c, x_range=0.0, **base)


def _wet_pair(ps, base: dict, E: float, nu: float, published: bool, p_cav: float = -math.inf) -> PairModel:
    film = ps.film
    mu = film.mu
    elastic = film.elastohydro
    kw: dict[str, Any] = dict(
        mu=mu, p_gt=film.p_gt, x_b=film.x_b, x_gt_form=film.x_gt_form,
        E=E if elastic else None, nu=nu if elastic else None, lubrication=True,
        K=float(velocity_change_scale(mu, base["a"], base["m"])),
        tension_cap=tension_coefficient(base["a"], p_cav),
    )
    x0 = film.x0
    x_f, x_max = film.separation, film.end
    if film.tangential:
        kw.update(tangential=True, tangential_gap=film.tangential_gap)
    x_range = x_max
    if ps.bridge is not None:
        V = ps.bridge.volume_star
        x_rup = float(rupture_distance(base["a"], V))
        kw.update(bridge=True, sigma=film.sigma, volume_star=V,
                  contact_angle=math.radians(ps.bridge.contact_angle),
                  published_capillary=published, x_rupture=x_rup)
        x_f = max(x_rup, x0)  # separation at rupture; lubrication only inside x0
        x_max = x0
        x_range = x_f
    return PairModel(kind="wet", x0=x0, x_f=x_f, x_max=x_max, x_range=x_range, **kw, **base)
