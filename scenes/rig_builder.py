"""Scene spec -> rig geometry (bodies, strings, initial state) for the five scenes.

Conventions are those of :mod:`stokes_cradle.scenes.rig`: x along the cradle / impact direction, z up,
``sphere_1`` the striker.  Every string joins a fixed pivot to the *centre* of its sphere,
so it exerts no torque on the sphere (a pendulum bob that does not rotate with the swing,
as for a sphere hung by a thread through its centre in the limit of a thin thread).

Cradles and the wet pair (ch. 2.3, 3.3; docs/physics.md section 8)
--------------------------------------------------------------
Each sphere hangs on a V of two strings, ``string_<i>a`` from the pivot at y = -s and
``string_<i>b`` from y = +s, s = 0.165 m (pivots 33 cm apart).  Both have the rest length
``string_length`` L (pivot to sphere centre) and stiffness ``string_stiffness`` k.  The
centre then moves on a circle of radius h = sqrt(d^2 - s^2) about the pivot axis (d the
stretched string length), which keeps the motion in the x-z plane; h is the effective
pendulum length ``L_eff`` (period 2 pi sqrt(h/g) for small swings).

*Static stretch.*  With two strings each of tension T = k (d - L) and the radial load F on
the sphere (F = M g at rest, M g cos(phi) released at rest at angle phi, M g + M v^2/h at the
bottom moving at v), the balance along the pendulum radius is ``2 T h/d = F``; it is solved
for d and every sphere is placed at that stretch, so the stiff strings (vertical mode
period about 35 ms for the default rig) do not ring at the start.

*Targets.*  The real wet rig spaces the pivots 2.9 cm apart and the liquid bridge pulls the
targets together (strings tilt ~0.1 deg).  We leave the bridge force out of the engine
(Ca >> 1: the bridge is negligible beside the viscous film force during the impact) and
instead place the target pivots directly above the target centres at the requested gaps
(``x0_23`` for the Stokes cradle, ``gap_23`` for Newton's cradle), so the targets hang at
rest exactly there.

*Striker.*  Its pivots are placed so that at the bottom of its arc the striker is at the
first-contact gap from sphere 2 (``x0_12``; 0 for the dry cradle; ``x0`` for the wet pair):
first film contact then happens exactly at the bottom, where the string is vertical and the
speed is the largest, so there is no offset of film contact from the bottom to correct and
the line of centres is along x.  The striker's pivots are raised by the extra stretch its
strings take at the bottom when moving at v_imp (centripetal load M v^2/h, about 5 um at
0.4 m/s), so at first contact its centre is at the targets' height, z = 0.

*Release.*  ``start='release'``: the striker starts from rest at the angle phi for which it
reaches the bottom at v_imp.  The textbook relation is v_imp = sqrt(2 g L_eff (1 - cos phi))
(docs/physics.md section 8); we solve the energy balance including the change of stretch (quasi-static:
the string mode is ~60x faster than the swing) ``M g (z_release - z_bottom) +
k (e_release^2 - e_bottom^2) = M v_imp^2 / 2`` (two strings, each 1/2 k e^2), and report both
angles in ``meta``.  ``start='contact'``: the striker is at the bottom, at the contact gap,
moving at v_imp along +x, at its moving-stretch.

Oblique pendulum (ch. 5.3)
--------------------------
One string per sphere from a plate at height h above the spheres.  The striker's pivot is at
the plate centre, above the origin; the target's pivot is above the target's rest centre,
which is at distance 2R + x0 from the striker's bottom position in the direction
(cos theta0, sin theta0, 0).  docs/physics.md section 8 says the target hangs "one diameter away"; we use
2R + x0 (one diameter plus the film) so first film contact happens exactly at the bottom of
the striker's arc with the line of centres at theta0 to the velocity (the source's x0 is the
film at first contact).  ``strings`` off: no strings and no gravity, the striker at film
contact moving at v_imp.

Free scenes
-----------
``oblique-free`` and ``wet-pair`` with ``strings`` off: no strings, no gravity; the striker at
the origin moving at v_imp along +x, the target at rest at centre distance 2R + x0 in the
direction (cos theta0, sin theta0, 0) (theta0 = 0 for the wet pair).  ``start`` does not apply
(there is no arc to release from): ``meta['start']`` records ``'contact'``.
"""
from __future__ import annotations

import functools
import math
from array import array


from dataclasses import replace

from stokes_cradle.scenes.bodies import V_HALF_SPACING, RigDescription, line_positions
from stokes_cradle.scenes.builtin_rigs import clear_memos as clear_sphere_memos, description_from_spec, scene_meta
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.rig import WALL_MASS_FACTOR, WALL_RADIUS_FACTOR, Rig, SphereBody, StringSpec
from stokes_cradle.scenes.roots import bisect_root, brent_root, ellipk
from stokes_cradle.scenes.spec import SceneSpec

G = 9.81  #: gravitational acceleration (m/s^2), the value Rig uses
PIVOT_HALF_SPACING = V_HALF_SPACING  #: half the 33 cm spacing of a V's two pivots (m), ch. 3.3
#: highest release angle (rad): released from rest at phi the string tension along the
#: swing is M g (3 cos(theta) - 2 cos(phi)) > 0 for every theta < phi only if phi <= 90 deg;
#: above the horizontal the pull-only strings go slack and the sphere falls freely until
#: they snap taut, which is no pendulum release
PHI_MAX = math.pi / 2
#: largest string-mode period over pendulum period for a release (-): the release angle is
#: solved with the stretch following the load quasi-statically, which needs the stretch
#: mode well separated from the swing.  (T_string/T_pendulum)^2 = static stretch / L_eff, so
#: 0.1 is a static stretch of 1 % of L_eff.  Measured (MuJoCo, wet-pair, v_imp 0.01-4 m/s):
#: speed at first contact within 9e-4 of v_imp at ratio 0.106, off by up to 5 % at 0.32
STRING_MODE_RATIO_MAX = 0.1
#: largest loss of speed (fraction of v_imp) of a released striker in the film between its
#: end x_f and the first-contact gap x0 (wet-pair with xf > x0): the swing enters the film
#: before the bottom of the arc, and the theory's v_imp is the speed at x0
FILM_ARC_LOSS_MAX = 1e-3


# ---------------------------------------------------------------- string statics
def stretched_length(L: float, k: float, n: int, s: float, load: float) -> float:
    """Stretched length d of each of ``n`` identical strings (rest length L, stiffness k,
    pivots at +-s from the plane of swing; n = 1 with s = 0 for a single string) carrying a
    radial load ``load`` (N) on the sphere: solves ``n k (d - L) h/d = load`` with
    h = sqrt(d^2 - s^2).  Returns d (m).  The static stretch (load M g) is asked for four
    times per rig: a bounded memo of the exact arguments serves the repeats (a pure
    function: the value is the same computed or remembered)."""
    return _stretched_length(L, k, n, s, load)


@functools.lru_cache(maxsize=1024)
def _stretched_length(L: float, k: float, n: int, s: float, load: float) -> float:
    """:func:`stretched_length`, computed."""
    if load <= 0.0:
        return L
    if s == 0.0:
        return L + load / (n * k)

    # bisect_root(f, L, hi) with f(d) = n k (d - L) h(d)/d - load inlined (the same arithmetic and
    # steps, so the same root to the bit; a release rig solves this ~60 times)
    nk, s2, sqrt = n * k, s * s, math.sqrt
    hi = L + load / nk * (L / sqrt(L * L - s2)) * 2.0 + 1e-12
    while nk * (hi - L) * sqrt(hi * hi - s2) / hi - load < 0.0:
        hi = L + 2.0 * (hi - L)
    lo = L
    f_lo = nk * (lo - L) * sqrt(lo * lo - s2) / lo - load
    neg_lo = f_lo < 0.0
    for _ in range(2000):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        f_mid = nk * (mid - L) * sqrt(mid * mid - s2) / mid - load
        if f_mid == 0.0:
            return mid
        if (f_mid < 0.0) == neg_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def arm(d: float, s: float) -> float:
    """Pendulum arm h = sqrt(d^2 - s^2): distance of the centre from the pivot axis (m)."""
    return math.sqrt(d * d - s * s)


def release_angle(L, k, n, s, M, g, v):
    """Release angle phi (rad) from rest that gives speed v at the bottom, with the string
    stretch following the radial load quasi-statically (see the module docstring).
    Returns (phi, d_release, d_bottom).  v must not exceed :func:`max_release_speed`
    (:func:`check_release` says so in a user's terms)."""
    d_b = _moving_length(L, k, n, s, M, g, v)
    h_b = arm(d_b, s)
    e_b = d_b - L

    def residual(phi):
        d_r = stretched_length(L, k, n, s, M * g * math.cos(phi))
        h_r = arm(d_r, s)
        e_r = d_r - L
        drop = h_b - h_r * math.cos(phi)  # z_release - z_bottom
        return M * g * drop + n * 0.5 * k * (e_r * e_r - e_b * e_b) - 0.5 * M * v * v

    if residual(PHI_MAX) < 0.0:
        v_max = max_release_speed(L, k, n, s, M, g)
        raise ParameterError(
            f"parameter v_imp={v:g} is not allowed with start=release: a release from rest reaches at most "
            f"{v_max:.4g} m/s on {L:g} m strings: allowed range up to {v_max:.4g} m/s")
    phi = brent_root(residual, 0.0, PHI_MAX)
    return phi, stretched_length(L, k, n, s, M * g * math.cos(phi)), d_b


def max_release_speed(L, k, n, s, M, g) -> float:
    """The largest speed at the bottom of the arc of a release from rest (m/s): the release
    from phi_max = 90 deg (:data:`PHI_MAX`), v_max = sqrt(2 g L_eff (1 - cos phi_max)) for
    inextensible strings, solved here with the strings' stretch (the energy balance of the
    module docstring at phi = phi_max: zero radial load, so zero stretch, at release).  It
    depends on the rig only (strings, sphere), never on the speed a user asks for: the
    bisections (~3 ms, most of a release rig's build) run once per geometry and are
    remembered, keyed by the exact arguments (:func:`_max_release_speed`, a pure function:
    the value is the same computed or remembered)."""
    return _max_release_speed(float(L), float(k), int(n), float(s), float(M), float(g))


def release_margin(L, k, n, s, M, g, v) -> float:
    """The energy a release from phi_max = 90 deg has left at the bottom moving at ``v``
    (J): M g h(d_b) - n k (d_b - L)^2 / 2 - M v^2 / 2, d_b the stretched length there
    (module docstring).  It falls as v grows (the strings' pull exceeds M g at the bottom);
    its root is :func:`max_release_speed`, so ``v`` is reachable from rest while it is
    >= 0 (one evaluation, where the root takes ~55)."""
    d_b = _moving_length(L, k, n, s, M, g, v)
    e_b = d_b - L
    return M * g * arm(d_b, s) - n * 0.5 * k * e_b * e_b - 0.5 * M * v * v


@functools.lru_cache(maxsize=256)
def _max_release_speed(L: float, k: float, n: int, s: float, M: float, g: float) -> float:
    """:func:`max_release_speed`, computed (the bisection on the bottom speed)."""

    def residual(v):
        return release_margin(L, k, n, s, M, g, v)

    hi = 1.5 * math.sqrt(2.0 * g * L)
    for _ in range(60):
        if residual(hi) < 0.0:
            break
        hi *= 2.0
    return bisect_root(residual, 0.0, hi)


@functools.lru_cache(maxsize=256)
def _moving_length(L, k, n, s, M, g, v):
    """Stretched length at the bottom moving at v: load M g + M v^2/h(d), solved by
    fixed-point iteration (the centripetal part is a ~1% correction).  Remembered (a pure
    function of its arguments): a release rig asks for it twice, the builder and
    :func:`release_angle`."""
    d = stretched_length(L, k, n, s, M * g)
    for _ in range(50):
        d_new = stretched_length(L, k, n, s, M * g + M * v * v / arm(d, s))
        if abs(d_new - d) < 1e-16:
            break
        d = d_new
    return d_new


def clear_memos() -> None:
    """Forget every remembered value of the rig geometry (the largest release speed, the
    static and moving stretch of the strings, the pendulum geometries, the built-in sphere
    lines): `cradle bench` times a cold build with it."""
    for memo in (_max_release_speed, _moving_length, _stretched_length):
        memo.cache_clear()
    _geometry_memo.clear()
    clear_sphere_memos()


# ---------------------------------------------------------------- release checks
def _speed_source(spec: SceneSpec) -> str:
    St = spec.get("St")
    return f" (from St={float(St):g})" if St is not None else ""


def check_release(spec: SceneSpec, n: int, s: float, R: float | None = None, M: float | None = None) -> None:
    """What a release from rest (``start='release'``) needs, checked before a run, each
    failure one line naming the parameter, its value, what it implies and the allowed
    range: the speed within :func:`max_release_speed`; strings stiff enough for the
    quasi-static release (:data:`STRING_MODE_RATIO_MAX`); for a wet pair whose film ends
    beyond the first-contact gap (xf > x0), a film the swinging striker crosses without
    losing more than :data:`FILM_ARC_LOSS_MAX` of v_imp."""
    R = spec.radius if R is None else R  # the striker's radius (m) and mass (kg)
    M = spec.sphere_mass if M is None else M
    v = spec.v_imp
    L, k = float(spec["string_length"]), float(spec["string_stiffness"])
    if release_margin(L, k, n, s, M, G, v) < 0.0:  # beyond max_release_speed (its root: found for the message)
        v_max = max_release_speed(L, k, n, s, M, G)
        lo = spec_range_low(spec, "v_imp")
        h = arm(stretched_length(L, k, n, s, M * G), s)
        raise ParameterError(
            f"parameter v_imp={v:.4g} m/s{_speed_source(spec)} is not allowed with start=release: a release from "
            f"rest on the {L:g} m strings (pendulum arm L_eff={h:.4g} m) reaches at most {v_max:.4g} m/s = "
            f"sqrt(2 g L_eff (1 - cos phi_max)), phi_max = 90 deg (above the horizontal the pull-only strings go "
            f"slack): allowed range {lo:g} to {v_max:.4g} m/s on these strings (or --set start=contact, or "
            "longer strings)")
    d = stretched_length(L, k, n, s, M * G)
    h = arm(d, s)
    ratio = string_mode_ratio(L, k, n, s, M)
    if ratio > STRING_MODE_RATIO_MAX:
        stretch = d - L
        k_min, R_max = stiffest_release_bounds(spec, n, s)
        raise ParameterError(
            f"parameters radius={R:g} m and string_stiffness={k:g} N/m are not allowed together with start=release: "
            f"the {M:.3g} kg sphere stretches its strings by {stretch:.3g} m ({100 * stretch / h:.2g} % of L_eff), "
            f"so their stretch mode is only {1 / ratio:.3g}x faster than the swing and the release would not "
            f"deliver v_imp: allowed: a stretch mode at least {1 / STRING_MODE_RATIO_MAX:g}x faster (static stretch "
            f"<= {100 * STRING_MODE_RATIO_MAX ** 2:g} % of L_eff), i.e. string_stiffness from about {k_min:.3g} N/m, "
            f"or radius up to about {R_max:.3g} m (or --set start=contact)")
    if spec.scene == "wet-pair" and spec.get("xf") is not None and float(spec["xf"]) > float(spec["x0"]):
        x0, xf = float(spec["x0"]), float(spec["xf"])
        loss = film_arc_loss(spec, xf)
        if loss > FILM_ARC_LOSS_MAX * v:
            xf_max = film_arc_max(spec)
            slows = (f"slow it by {loss:.3g} of its {v:.3g} m/s" if loss < v
                     else f"stop it before it gets there (a loss of {loss:.3g} m/s against its {v:.3g} m/s)")
            raise ParameterError(
                f"parameter xf={xf:g} m is not allowed with start=release: the striker swings into the film at the "
                f"gap xf, before first contact at x0={x0:g} m, and the lubrication on that path would {slows}: "
                f"allowed range {x0:g} to {xf_max:.4g} m here (a loss of at "
                f"most {100 * FILM_ARC_LOSS_MAX:g} % of v_imp), or --set start=contact (the striker placed at x0 "
                "moving at v_imp)")


def spec_range_low(spec: SceneSpec, name: str) -> float:
    """The declared lower bound of parameter ``name`` of the spec's scene (0 if none)."""
    from stokes_cradle.scenes.catalog import scene as scene_def

    lo = scene_def(spec.scene).param(name).lo
    return 0.0 if lo is None else float(lo)


def string_mode_ratio(L: float, k: float, n: int, s: float, M: float) -> float:
    """Period of the strings' stretch mode over the pendulum period (-), at the static
    stretch: T_string = 2 pi / sqrt(n k (h/d)^2 / M), T_pendulum = 2 pi sqrt(h/g), so the
    ratio^2 = M g d^2 / (n k h^3), about the static stretch over L_eff."""
    d = stretched_length(L, k, n, s, M * G)
    h = arm(d, s)
    return math.sqrt(M * G * d * d / (n * k * h ** 3))


def stiffest_release_bounds(spec: SceneSpec, n: int, s: float) -> tuple[float, float]:
    """(k_min, R_max): the smallest string stiffness at the spec's sphere and the largest
    radius at the spec's strings for which :func:`string_mode_ratio` is within
    STRING_MODE_RATIO_MAX (solved on log scales: the ratio falls with k, rises with R)."""
    R, M = spec.radius, spec.sphere_mass
    L, k = float(spec["string_length"]), float(spec["string_stiffness"])
    target = STRING_MODE_RATIO_MAX

    def by_k(lk):
        return target - string_mode_ratio(L, math.exp(lk), n, s, M)

    def by_r(lr):
        r = math.exp(lr)
        return string_mode_ratio(L, k, n, s, M * (r / R) ** 3) - target

    k_min = math.exp(bisect_root(by_k, math.log(k) - 60.0, math.log(k) + 60.0))
    R_max = math.exp(bisect_root(by_r, math.log(R) - 30.0, math.log(R) + 30.0))
    return k_min * (1.0 + 1e-9), R_max * (1.0 - 1e-9)


def film_arc_loss(spec: SceneSpec, xf: float) -> float:
    """Speed a striker arriving at the film end xf at v_imp loses to pure lubrication
    before the first-contact gap x0 (m/s): K I(x0, xf; xf), K = 6 pi mu a^2/m
    (docs/physics.md section 4)."""
    from stokes_cradle.forces.lubrication import lubrication_integral, velocity_change_scale

    x0 = float(spec["x0"])
    K = float(velocity_change_scale(float(spec["mu"]), spec.a, spec.m))
    return K * float(lubrication_integral(x0, xf, xf))


def film_arc_max(spec: SceneSpec) -> float:
    """Largest film end xf (m) whose :func:`film_arc_loss` is at most FILM_ARC_LOSS_MAX v_imp."""
    x0, target = float(spec["x0"]), FILM_ARC_LOSS_MAX * spec.v_imp
    hi = 2.0 * x0
    while film_arc_loss(spec, hi) < target and hi < 1.0:
        hi *= 2.0
    return bisect_root(lambda xf: film_arc_loss(spec, xf) - target, x0, hi)


# ---------------------------------------------------------------- builders
#: pendulum geometries remembered (:func:`_pendulum_rig`), at most this many
GEOMETRY_MEMO_SIZE = 64
_geometry_memo: dict = {}


def _geometry_key(desc: RigDescription, rest: list) -> tuple:
    """Everything :func:`_pendulum_geometry` reads of ``desc`` and ``rest``: the rig's name,
    the strings, the start, each sphere's name, radius, mass and velocity, and the rest
    centres; the numbers by their exact bits when all are floats (so -0.0 and 0.0 differ, as
    do 1 and 1.0), else by ``repr`` (a float's repr is its exact value)."""
    st, start = desc.strings, desc.start
    nums = [st.length, st.stiffness, st.half_spacing, start.speed, *start.direction]
    for sp in desc.spheres:
        nums += (sp.radius, sp.mass, *sp.velocity)
    for p in rest:
        nums += p
    names = (desc.name, st.kind, start.mode, tuple(sp.name for sp in desc.spheres))
    if all(type(x) is float for x in nums):
        return names + (array("d", nums).tobytes(),)
    return names + (repr(nums),)


def _pendulum_rig(desc: RigDescription, spec: SceneSpec | None, rest: list) -> Rig:
    """Spheres hanging at their rest centres ``rest`` (m), the striker (index 0) at the bottom
    of its arc at rest[0]; ``desc.strings`` per sphere (V = 2, single = 1).  Each sphere
    hangs at its own static stretch (its own mass); the striker's pivots are raised by its
    moving stretch at v_imp (module docstring).

    The release checks (:func:`check_release`) run every time; the geometry
    (:func:`_pendulum_geometry`, a pure function of :func:`_geometry_key`) is remembered:
    a sweep's points that differ only in the film (``mu``, ``x_b``, ...) share it.  Each call gets its own Rig with its own ``meta`` dict (the
    bodies and strings are frozen), so nothing a run or a builder changes reaches the memo."""
    strings = desc.strings
    L, s = float(strings.length), strings.spacing
    if L <= 1.01 * s:
        raise ParameterError(
            f"parameter string_length={L:g} is not allowed: the V's pivots are {2 * s:g} m apart, "
            f"so it must exceed {1.01 * s:.4g} m (unit: m)"
        )
    if desc.start.mode == "release" and spec is not None:
        striker = desc.spheres[0]
        check_release(spec, strings.per_sphere, s, striker.radius, striker.mass)
    key = _geometry_key(desc, rest)
    rig = _geometry_memo.get(key)
    if rig is None:
        rig = _pendulum_geometry(desc, rest)
        if len(_geometry_memo) >= GEOMETRY_MEMO_SIZE:
            _geometry_memo.clear()
        _geometry_memo[key] = rig
    return replace(rig, meta=dict(rig.meta))


def _pendulum_geometry(desc: RigDescription, rest: list) -> Rig:
    """:func:`_pendulum_rig`'s geometry, computed (the release angle solved)."""
    strings = desc.strings
    n_str, s = strings.per_sphere, strings.spacing
    L, k = float(strings.length), float(strings.stiffness)
    striker = desc.spheres[0]
    R, M = striker.radius, striker.mass
    v = desc.start.speed
    start = desc.start.mode
    statics = [stretched_length(L, k, n_str, s, sp.mass * G) for sp in desc.spheres]
    d_static = statics[0]
    h_static = arm(d_static, s)
    d_move = _moving_length(L, k, n_str, s, M, G, v)
    h_move = arm(d_move, s)
    c = 1.0 - v * v / (2.0 * G * h_static)
    phi_simple = math.acos(c) if c > 0.0 else float("nan")  # release from above the pivot: refused below
    z_piv = [h_move + rest[0][2]] + [arm(d, s) + p[2] for d, p in zip(statics[1:], rest[1:])]

    if start == "release":
        phi, d_rel, _ = release_angle(L, k, n_str, s, M, G, v)
        h_rel = arm(d_rel, s)
        p1 = (rest[0][0] - h_rel * math.sin(phi), rest[0][1], z_piv[0] - h_rel * math.cos(phi))
        v1 = (0.0, 0.0, 0.0)
    else:
        phi = 0.0
        p1 = rest[0]
        ex, ey, ez = desc.start.direction
        v1 = (v * ex, v * ey, v * ez)
    spheres = [SphereBody(striker.name, R, M, p1, v1)]
    for sp, p in zip(desc.spheres[1:], rest[1:]):
        spheres.append(SphereBody(sp.name, sp.radius, sp.mass, p, sp.velocity))
    rig_strings = []
    for i, p in enumerate(rest):
        if n_str == 2:
            for tag, ys in (("a", -s), ("b", s)):
                rig_strings.append(StringSpec(f"string_{i + 1}{tag}", i, (p[0], p[1] + ys, z_piv[i]), L, k))
        else:
            rig_strings.append(StringSpec(f"string_{i + 1}", i, (p[0], p[1], z_piv[i]), L, k))
    quarter = math.sqrt(h_static / G) * float(ellipk(math.sin(phi / 2) ** 2)) if start == "release" else 0.0
    meta = {
        "start": start,
        "v_imp": v,
        "L_eff": h_static,
        "L_eff_striker_at_impact": h_move,
        "static_stretch": d_static - L,
        "static_tension": k * (d_static - L),
        "impact_stretch": d_move - L,
        "release_angle": phi,
        "release_angle_deg": math.degrees(phi),
        "release_angle_textbook": phi_simple if start == "release" else 0.0,
        "t_first_contact": quarter,
        "pivot_x": tuple(p[0] for p in rest),
        "pivot_z": tuple(z_piv),
        "pivot_half_spacing": s if n_str == 2 else 0.0,
        "strings_per_sphere": n_str,
        "pendulum_period": 2.0 * math.pi * math.sqrt(h_static / G),
        "vertical_period": 2.0 * math.pi / math.sqrt(n_str * k * (h_static / d_static) ** 2 / M),
    }
    return Rig(desc.name, tuple(spheres), tuple(rig_strings), (), (0.0, 0.0, -G), meta)


def _free_rig(desc: RigDescription, rest: list) -> Rig:
    """Free spheres at their rest centres, the striker moving at v_imp along the start
    direction (or every sphere at its own velocity, start mode 'state'), ``desc.gravity``."""
    v = desc.start.speed
    spheres = []
    for k, (sp, p) in enumerate(zip(desc.spheres, rest)):
        if k == 0 and desc.start.mode != "state":
            ex, ey, ez = desc.start.direction
            u = (v * ex, v * ey, v * ez)
        else:
            u = sp.velocity
        spheres.append(SphereBody(sp.name, sp.radius, sp.mass, p, u))
    meta = {"start": "contact" if desc.start.mode != "state" else "state", "v_imp": v, "t_first_contact": 0.0}
    return Rig(desc.name, tuple(spheres), (), (), tuple(desc.gravity), meta)


def _wall_bodies(desc: RigDescription, rig: Rig) -> tuple[SphereBody, ...]:
    """Each plate as a fixed body (scenes/rig.py SphereBody.fixed): radius R_w =
    WALL_RADIUS_FACTOR x the largest sphere radius, centred R_w behind its surface point along
    its normal, mass WALL_MASS_FACTOR x the heaviest sphere's."""
    if not desc.walls:
        return ()
    R_w = WALL_RADIUS_FACTOR * max(sp.radius for sp in rig.spheres)
    M_w = WALL_MASS_FACTOR * max(sp.mass for sp in rig.spheres)
    return tuple(SphereBody(w.name, R_w, M_w, tuple(p - R_w * n for p, n in zip(w.point, w.normal)), fixed=True,
                            normal=w.normal) for w in desc.walls)


def build_rig(desc: RigDescription, spec: SceneSpec | None = None) -> Rig:
    """The :class:`~stokes_cradle.scenes.rig.Rig` of a rig description: spheres at their line
    layout or given centres (:func:`stokes_cradle.scenes.bodies.line_positions`), hung on
    their strings or free, started as ``desc.start`` says; ``pairs`` are the sphere index
    pairs of ``desc.pairs`` (walls: see :mod:`stokes_cradle.scenes.walls`) and
    ``meta['contact_gaps']`` maps each to its gap at first contact (m).  ``spec`` (a
    built-in scene's) lets the release checks name its parameters."""
    rest = line_positions(desc)
    if desc.strings.kind != "none":
        rig = _pendulum_rig(desc, spec, rest)
    else:
        rig = _free_rig(desc, rest)
    walls = _wall_bodies(desc, rig)
    names = [sp.name for sp in rig.spheres] + [w.name for w in walls]
    pairs, gaps = [], {}
    for p in desc.pairs:
        ij = (names.index(p.body_a), names.index(p.body_b))
        pairs.append(ij)
        gaps[ij] = p.contact_gap
    rig = replace(rig, spheres=rig.spheres + walls, pairs=tuple(pairs), description=desc)
    rig.meta["contact_gaps"] = gaps
    return rig


def rig_from_spec(spec: SceneSpec) -> Rig:
    """Build the :class:`~stokes_cradle.scenes.rig.Rig` of a resolved built-in scene spec: its
    :func:`~stokes_cradle.scenes.builtin_rigs.description_from_spec`, built by
    :func:`build_rig` (see the module docstring for each scene's geometry), with the
    scene's own meta (theta0, centre distance of the oblique scenes; e_dry, scene, preset)."""
    if spec.rig is not None and spec.rig.mjcf is not None:  # a user's MJCF model (scenes/mjcf_rig.py)
        from stokes_cradle.scenes.mjcf_rig import rig_from_mjcf

        rig = rig_from_mjcf(spec.rig)
        rig.meta.update(e_dry=spec.e_dry, scene=spec.scene, preset=None)
        return rig
    if spec.rig is not None:  # a described rig (scenes/described.py), started at the spec's speed
        desc = spec.rig
        if desc.start.mode != "state" and desc.start.speed != spec.v_imp:
            desc = replace(desc, start=replace(desc.start, speed=spec.v_imp))
        rig = build_rig(desc, spec)
        rig.meta.update(e_dry=spec.e_dry, scene=spec.scene, preset=None)
        return rig
    desc = description_from_spec(spec)
    rig = build_rig(desc, spec)
    rig.meta.update(scene_meta(spec, rig))
    rig.meta["e_dry"] = spec.e_dry
    rig.meta["scene"] = spec.scene
    rig.meta["preset"] = spec.preset
    return rig
