"""Oblique wet collisions, on strings and free: the reduced theory of ch. 5-6
(docs/physics.md section 6), its string forces (eqs 5.6-5.7) and its threshold searches.

Published numbers checked: St_n* = 1.4 head-on and St*(theta0) = 1.4, 1.3, 0.9, 0.4, 0.1
at 0-65 deg with strings (ch. 5.5.1 / Fig. 5.7, Fig. 6.2); no sticking without strings
(ch. 5.5.1); Ce* = 4.2, St_n* = 0.11, e_n > 1, and the Ce* sensitivities 1.0, 0.79, 0.99,
1.01, 1.01, 1.13 (Fig. 6.3, ch. 6.5); Table 5.2 trends.  Threshold searches use coarse
geometric bisections (10 steps) of the vectorised integrator, cached per module.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stokes_cradle.forces.lubrication import lubrication_integral, velocity_change_scale
from stokes_cradle.forces.rebound import rebound_gap
from stokes_cradle.forces.strings import G, string_forces, string_normal_force, string_tangential_force
from stokes_cradle.runners.theory.oblique import oblique_theory
from stokes_cradle.runners.theory.oblique_batch import simulate_batch
from stokes_cradle.runners.theory.oblique_ivp import integrate_ivp
from stokes_cradle.runners.theory.oblique_model import ObliqueParams, speed_from_centrifugal, speed_from_normal_stokes
from stokes_cradle.runners.theory.oblique_thresholds import critical_centrifugal, critical_stokes
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.params import ParameterError

S, SRS, B = 1, 2, 3
ANGLES = np.array([0.0, 15.0, 30.0, 45.0, 65.0])
PUBLISHED_ST = np.array([1.4, 1.3, 0.9, 0.4, 0.1])  # sec. 5.5.1, Fig. 5.7 (with strings)


def _fig62(**over):
    return ObliqueParams.from_spec(resolve("oblique-pendulum", "fig6.2", {"St": 1.0}), **over)


def _fig63(**over):
    return ObliqueParams.from_spec(resolve("oblique-free", "fig6.3", {"St": 0.05, "theta0": 45}), **over)


@functools.lru_cache(maxsize=None)
def _st_star_table(published: bool):
    return critical_stokes(_fig62(published_factors=published), ANGLES, lo=0.02, hi=5.0, steps=10)


@functools.lru_cache(maxsize=None)
def _ce_star(published=False, change=None, theta0=60.0):
    p = _fig63(published_factors=published)
    if change is not None:
        p = p.replace(**{change: 2.0 * getattr(p, change)})
    return critical_centrifugal(p, theta0, lo=2.5, hi=8.0, steps=10)


# ---------------------------------------------------------------------------------------
# String forces, eqs 5.6-5.7, against the pendulum geometry
# ---------------------------------------------------------------------------------------
def _pendulum_forces(beta, m, a, l, theta_n0=0.3):
    """Direct vector computation: pivots one diameter (4a) apart at height l above the
    doublet's centre of mass; the doublet turned by beta about it; each bob on its taut
    string at rest, tension T = M g cos(phi) (gravity along the string balanced), so the
    net force is T e - M g z.  Returns the normal (towards each other positive) and
    tangential (along t = z x n) components on sphere j, and the net horizontal force on
    the pair."""
    M = 2.0 * m
    n0 = np.array([math.cos(theta_n0), math.sin(theta_n0), 0.0])
    n = np.array([math.cos(theta_n0 + beta), math.sin(theta_n0 + beta), 0.0])
    t = np.array([-n[1], n[0], 0.0])
    z = np.array([0.0, 0.0, 1.0])
    forces = []
    for sgn in (+1.0, -1.0):  # sphere j at +2a n, sphere i at -2a n
        pivot = sgn * 2.0 * a * n0 + l * z
        horiz = sgn * 2.0 * a * n
        off = horiz - (pivot - l * z)
        bob = horiz + (l - math.sqrt(l**2 - off @ off)) * z
        e = (pivot - bob) / l
        T = M * G * (e @ z)
        forces.append(T * e - M * G * z)
    Fj, Fi = forces
    return -(Fj @ n), Fj @ t, (Fj + Fi)[:2]


@pytest.mark.parametrize("l", [1.0, 0.05])
@pytest.mark.parametrize("beta", [1e-3, 0.3, 1.2, 2.0, 3.1])
def test_string_forces_match_pendulum_geometry(beta, l):
    """Eqs 5.6-5.7 equal the direct geometric computation of two pendulums from pivots one
    diameter apart, for small and large beta, with the rig's 1 m strings and with a 5 cm
    string where the sqrt(1 - 16a^2/l^2 sin^2) factor is far from 1 (it is 0.57 at
    beta = 3.1).  Tolerance 1e-9 relative: both are exact expressions of the same geometry,
    so only round-off separates them.  The net horizontal force on the pair is zero (the
    centre of mass feels no string force), and F_St opposes the rotation."""
    m, a = 0.0336, 0.00635
    Fn_geo, Ft_geo, net = _pendulum_forces(beta, m, a, l)
    Fn, Ft = string_forces(beta, m, a, l)
    scale = 8.0 * m * G * a / l
    assert Fn == pytest.approx(Fn_geo, rel=1e-9, abs=1e-12 * scale)
    assert Ft == pytest.approx(Ft_geo, rel=1e-9, abs=1e-12 * scale)
    assert np.all(np.abs(net) < 1e-12 * scale)
    assert Fn >= 0.0 and Ft < 0.0


def test_string_forces_vectorised_and_small_angle():
    """Arrays in, arrays out; small beta: F_St -> -(4 m g a/l) beta (a linear restoring
    torque) and F_Sn -> (2 m g a/l) beta^2 (second order: strings do not act at impact,
    ch. 5.4.2).  Relative tolerance 1e-5 at beta = 1e-3 (next terms are O(beta^2))."""
    m, a, l = 0.0336, 0.00635, 1.0
    beta = np.array([1e-3, 0.5, 1.0])
    Fn, Ft = string_normal_force(beta, m, a, l), string_tangential_force(beta, m, a, l)
    assert Fn.shape == Ft.shape == (3,)
    assert Ft[0] == pytest.approx(-4 * m * G * a / l * 1e-3, rel=1e-5)
    assert Fn[0] == pytest.approx(2 * m * G * a / l * 1e-6, rel=1e-5)


# ---------------------------------------------------------------------------------------
# Head-on limit against the closed form of docs/physics.md section 4
# ---------------------------------------------------------------------------------------
def _closed_form_rebound(p, v0):
    """Approach leg v(x) = v0 - K I(x, x0); rebound where x = largest rebound gap with the
    current v (stokes_cradle.forces.rebound); returns (x_r, v_r)."""
    K = velocity_change_scale(p.mu, p.a, p.m)
    v = lambda x: v0 - K * lubrication_integral(x, p.x0, p.x0)
    gap = lambda x: rebound_gap(p.mu, p.a, v(x), p.x0, p.p_gt, p.x_b, p.E, p.nu, p.x_gt_form)[0]
    f = lambda x: x - gap(x)
    grid = np.geomspace(p.x0 * (1 - 1e-9), p.x_b * 0.999, 400)  # first crossing from x0 down
    k = next(i for i in range(len(grid)) if f(grid[i]) <= 0.0)
    x_r = brentq(f, grid[k], grid[k - 1], xtol=1e-16, rtol=1e-14)
    return x_r, v(x_r)


def test_head_on_restitution_matches_closed_form():
    """Fig. 6.2 head-on at St_n = 2: the outbound leg in closed form,
    e_n = (e_dry v_r - K I(x_r, x0)) / v0, against solve_ivp (rtol 1e-8, so 1e-6 is
    ample) and the vectorised integrator (eta = 0.02: measured error ~1e-5, 1e-3 allowed)."""
    p = _fig62()
    v0 = float(speed_from_normal_stokes(p, 2.0, 0.0))
    x_r, v_r = _closed_form_rebound(p, v0)
    K = velocity_change_scale(p.mu, p.a, p.m)
    e_closed = (p.e_dry * v_r - K * lubrication_integral(x_r, p.x0, p.x0)) / v0
    r = integrate_ivp(p, v0, 0.0)
    assert r["outcome"] == B
    assert -r["state"][1] / v0 == pytest.approx(e_closed, abs=1e-6)
    b = simulate_batch(p, np.array([v0]), np.array([0.0]))
    assert b["e_n"][0] == pytest.approx(e_closed, abs=1e-3)


def test_head_on_critical_stokes_fig6_2():
    """St_n* head-on (Fig. 6.2, sec. 5.5.1: 1.4).  Closed form: the outbound leg just reaches
    x0 when e_dry v_r = K I(x_r, x0), i.e. St* = I(x_r, x0)(1 + 1/e_dry) with x_r the
    rebound gap at v_r = K I/e_dry.  The bisection (10 steps over 0.02-5: resolution 0.54 %)
    must match it to 1 % (closed form 1.4339; the ODE gives 1.4387: the 1 % arrest
    threshold counts an outbound leg that would leave x0 below 0.01 v_n0 as stuck, +0.34 %;
    with arrest_fraction 1e-4 it is 1.4338).  Against the source: 1.44 is 2.8 % above the
    printed 1.4, which is quoted to two digits after the source tuned p_gt to its
    experiments; the printed a = 0.63 cm, m = 34 g (instead of the preset's R = 12.7 mm
    chrome, a = 6.35 mm, m = 33.6 g) give 1.451 - docs/physics.md's "about 1.45".  5 % allowed."""
    p = _fig62()
    K = velocity_change_scale(p.mu, p.a, p.m)

    def f(x):
        I = lubrication_integral(x, p.x0, p.x0)
        return x - rebound_gap(p.mu, p.a, K * I / p.e_dry, p.x0, p.p_gt, p.x_b, p.E, p.nu)[0]

    grid = np.geomspace(p.x0 * 0.999, p.x_b * 1.0001, 400)  # first crossing from x0 down
    k = next(i for i in range(len(grid)) if f(grid[i]) <= 0.0)
    x_r = brentq(f, grid[k], grid[k - 1], xtol=1e-15)
    st_closed = lubrication_integral(x_r, p.x0, p.x0) * (1.0 + 1.0 / p.e_dry)
    st = _st_star_table(False)[0]
    assert st == pytest.approx(st_closed, rel=0.01)
    assert st == pytest.approx(1.4, rel=0.05)


# ---------------------------------------------------------------------------------------
# St*(theta0) with strings, Fig. 6.2 / Fig. 5.7
# ---------------------------------------------------------------------------------------
def test_st_star_angle_first_principles_vs_published():
    """First principles match the published St* at 0 and 15 deg (within 10 %: 1.44 vs 1.4,
    1.39 vs 1.3) and are 1.5-2x higher at 30-65 deg (measured 1.35/0.9 = 1.49,
    0.78/0.4 = 1.94, 0.19/0.1 = 1.87; window 1.4-2.1): docs/physics.md section 11,
    traced to the source's use of the sphere mass in the centrifugal and Coriolis terms.
    St* falls with angle (centrifugal forces help separation)."""
    fp = _st_star_table(False)
    assert np.all(np.isfinite(fp))
    assert np.all(np.abs(fp[:2] / PUBLISHED_ST[:2] - 1.0) < 0.10)
    ratio = fp[2:] / PUBLISHED_ST[2:]
    assert np.all((ratio > 1.4) & (ratio < 2.1)), ratio
    assert np.all(np.diff(fp) < 0)


def test_st_star_angle_published_factors_reproduce_figure():
    """published_factors (sphere mass M = 2m in the centrifugal/Coriolis terms, the
    source's contact geometry) reproduces St*(theta0) = 1.4, 1.3, 0.9, 0.4, 0.1 to within
    half a unit of the last printed digit (0.05, the reading precision of values quoted
    to one decimal from Fig. 5.7) plus 5 %; measured 1.44, 1.35, 0.98, 0.35, 0.081.  At
    30-65 deg it is closer to the published values than first principles is."""
    pub = _st_star_table(True)
    fp = _st_star_table(False)
    assert np.all(np.abs(pub - PUBLISHED_ST) <= 0.05 + 0.05 * PUBLISHED_ST), pub
    assert np.all(np.abs(pub[2:] - PUBLISHED_ST[2:]) < np.abs(fp[2:] - PUBLISHED_ST[2:]))


def test_no_sticking_without_strings():
    """Sec. 5.5.1: "without string tension all oblique collisions are predicted to
    de-agglomerate".  A grid of St_n 0.05-1.0 (all below St_n* = 1.44) and 15-65 deg:
    every collision separates with strings off, while with strings on the low-St corner
    sticks (so the grid does test the strings)."""
    St = np.array([0.05, 0.2, 0.5, 1.0])[:, None]
    th = np.radians([15.0, 30.0, 45.0, 65.0])[None, :]
    off = _fig62(strings=False)
    out_off = simulate_batch(off, speed_from_normal_stokes(off, St, th), th)["outcome"]
    assert np.all((out_off == SRS) | (out_off == B)), out_off
    on = _fig62()
    out_on = simulate_batch(on, speed_from_normal_stokes(on, St, th), th)["outcome"]
    assert out_on[0, 0] == S and np.sum(out_on == S) >= 4


# ---------------------------------------------------------------------------------------
# Free collisions with a capillary bridge, Fig. 6.3
# ---------------------------------------------------------------------------------------
def test_free_head_on_critical_stokes_fig6_3():
    """St_n* = 0.11 (Fig. 6.3) with the small-gap x_gt of the preset: measured 0.115 (4 %
    above; the published value has two digits, 8 % allowed).  With the exact root of
    eq. 3.4 it is about 0.145 (docs/physics.md section 4: x_gt is close to x0 here), 5 % allowed."""
    p = _fig63()
    assert critical_stokes(p, 0.0, lo=0.02, hi=1.0, steps=10) == pytest.approx(0.11, rel=0.08)
    assert critical_stokes(p, 0.0, lo=0.02, hi=1.0, steps=10, x_gt_form="exact") == pytest.approx(0.145, rel=0.05)


def test_critical_centrifugal_fig6_3():
    """Ce* = 4.2 published (Fig. 6.3, ch. 6.5).  First principles with the corrected
    capillary prefactor: 4.40 at 60 deg (docs/physics.md section 5.3-4.4; window 4.25-4.5).  The
    published-factor variant (sphere mass in the centrifugal/Coriolis terms and the printed
    4 pi a sigma) gives 4.13, within 3 % of 4.2 (the printed value's two digits).  Ce*
    "depends very little on impact angle": 45-75 deg spread below 5 % (measured 3 %)."""
    fp = _ce_star(False)
    assert 4.25 <= fp <= 4.5
    assert _ce_star(True) == pytest.approx(4.2, rel=0.03)
    spread = critical_centrifugal(_fig63(), np.array([45.0, 75.0]), lo=2.5, hi=8.0, steps=8)
    assert np.all(np.abs(spread / fp - 1.0) < 0.05)


@pytest.mark.parametrize("change,published_ratio", [
    ("volume_star", 1.0), ("x0", 0.79), ("mu", 0.99), ("sigma", 1.01), ("m", 1.01), ("a", 1.13)])
def test_ce_star_sensitivities(change, published_ratio):
    """Doubling V*, x0, mu, sigma, m, a changes Ce* by 1.0, 0.79, 0.99, 1.01, 1.01, 1.13
    (ch. 6.5).  Measured at 60 deg (first principles): 1.044, 0.813, 0.985, 1.009, 1.009,
    1.100.  Tolerance 0.05 on the ratio: each Ce* comes from a 10-step bisection over
    2.5-8 (0.11 % resolution) and the source's ratios are quoted to two digits from its own
    (coarser) threshold search; the largest gap, V* (+4 %), is the bridge volume's effect
    on the rupture distance and on A = -1.1 V*^-0.53, which the source's printed
    prefactor halves in relative weight (the published variant gives 1.15 there)."""
    ratio = _ce_star(False, change) / _ce_star(False)
    assert ratio == pytest.approx(published_ratio, abs=0.05)


def test_ce_star_depends_on_m_and_sigma_only_through_ce_and_st():
    """Scaling check: in the reduced equations m and sigma enter only through St_n and Ce,
    so doubling m or doubling sigma (at fixed Ce: v0 -> v0/sqrt 2 or v0 sqrt 2, St_n ->
    sqrt 2 St_n either way) must give the same Ce*, to the bisection resolution (0.11 %)."""
    assert _ce_star(False, "m") == pytest.approx(_ce_star(False, "sigma"), rel=2e-3)


def test_normal_restitution_exceeds_one_at_large_angles_free():
    """Fig. 6.3b / ch. 6.5: e_n > 1 at large angles (the doublet's inertia grows from
    x0 = 8 um to the rupture gap 46.4 um; angular momentum conserved, rotational energy
    feeds the normal motion).  At 75 deg every separating collision has e_n > 1 (measured
    1.3-2.0); at 15 deg (nearly head-on) none does.  One point cross-checked with solve_ivp
    (batch error ~1e-3 at eta = 0.02, 5e-3 allowed)."""
    p = _fig63()
    St = np.geomspace(0.02, 1.0, 8)
    big = simulate_batch(p, speed_from_normal_stokes(p, St, np.radians(75.0)), np.radians(75.0))
    sep = (big["outcome"] == SRS) | (big["outcome"] == B)
    assert sep.sum() >= 6 and np.all(big["e_n"][sep] > 1.0)
    small = simulate_batch(p, speed_from_normal_stokes(p, St, np.radians(15.0)), np.radians(15.0))
    assert np.all(small["e_n"] < 1.0)
    v0 = float(speed_from_normal_stokes(p, 0.05, math.radians(75.0)))
    r = integrate_ivp(p, v0, math.radians(75.0))
    b = simulate_batch(p, np.array([v0]), np.array([math.radians(75.0)]))
    assert -r["state"][1] / r["vn0"] == pytest.approx(b["e_n"][0], abs=5e-3)


# ---------------------------------------------------------------------------------------
# Conservation and consistency of the equations
# ---------------------------------------------------------------------------------------
def _angular_momentum(p, state):
    x, v, beta, om, xi = state
    d = 4 * p.a + x
    return p.m * d**2 * om + 32.0 / 5.0 * p.m * p.a**2 * xi


@pytest.mark.parametrize("tangential", [False, True])
def test_free_doublet_conserves_angular_momentum(tangential):
    """A free doublet (Fig. 6.3 pair, 60 deg, Ce = 8: SRS out to the rupture gap) conserves
    L = m d^2 omega + (32/5) m a^2 xi, d = 4a + x (ch. 6.5 inertia m a^2[(x/a+4)^2 + 32/5]
    once xi = omega): exactly without tangential forces, and also with them in our exact
    geometry (the film force acts at the gap mid-plane, so it exerts no net torque).
    solve_ivp at rtol 1e-10: 1e-7 relative allowed.  The batch integrator: 1e-3 (frozen
    coefficients over each step; measured ~1e-5).  The source's contact geometry (d = 4a)
    does not conserve it: over the 38 um stretch of the bridge it is off by > 1 %."""
    p = _fig63(tangential=tangential)
    th = math.radians(60.0)
    v0 = float(speed_from_centrifugal(p, 8.0, th))
    r = integrate_ivp(p, v0, th, rtol=1e-10)
    assert r["outcome"] == SRS
    L0 = p.m * (4 * p.a + p.x0) ** 2 * r["om0"]
    assert _angular_momentum(p, r["state"]) == pytest.approx(L0, rel=1e-7)
    b = simulate_batch(p, np.array([v0]), np.array([th]), return_state=True)
    assert _angular_momentum(p, [c[0] for c in b["state"]]) == pytest.approx(L0, rel=1e-3)
    pc = p.replace(geometry="contact")
    rc = integrate_ivp(pc, v0, th, rtol=1e-10)
    L0c = pc.m * (4 * pc.a) ** 2 * rc["om0"] + 0.0
    x, v, beta, om, xi = rc["state"]
    Lc = pc.m * (4 * pc.a + x) ** 2 * om + 32.0 / 5.0 * pc.m * pc.a**2 * xi
    assert abs(Lc / L0c - 1.0) > 0.01


@pytest.mark.parametrize("scene", ["pendulum", "free"])
def test_batch_integrator_matches_solve_ivp(scene):
    """The vectorised exponential integrator (eta = 0.02) against solve_ivp (rtol 1e-8) on
    random collisions: Fig. 6.2 pendulum (20 points, St_n 0.1-2.5, 0-70 deg) and Fig. 6.3
    free pair (20 points, St_n 0.01-0.5, 0-80 deg, both sides of St_n* and Ce*).  Same
    outcome everywhere except possibly within 2 % of a threshold; e_n within 5e-3 and
    theta_R within 0.2 deg (measured on 200 points: 1.2e-4 pendulum, 2.3e-3 free, where the
    first-order error of the linear event location at the bridge rupture dominates)."""
    if scene == "pendulum":
        p, n, St_range, th_max = _fig62(), 20, (0.1, 2.5), 70.0
    else:
        p, n, St_range, th_max = _fig63(), 20, (0.01, 0.5), 80.0
    rng = np.random.default_rng(7)
    St = rng.uniform(*St_range, n)
    th = np.radians(rng.uniform(0.0, th_max, n))
    v0 = speed_from_normal_stokes(p, St, th)
    b = simulate_batch(p, v0, th)
    for k in range(n):
        r = integrate_ivp(p, float(v0[k]), float(th[k]))
        if r["outcome"] != b["outcome"][k]:
            near = critical_stokes(p, math.degrees(th[k]), lo=St[k] / 1.02, hi=St[k] * 1.02, steps=4)
            assert np.isfinite(near), (St[k], math.degrees(th[k]))
            continue
        e_ivp = -r["state"][1] / r["vn0"] if r["outcome"] in (SRS, B) else 0.0
        assert b["e_n"][k] == pytest.approx(e_ivp, abs=5e-3)
        if r["outcome"] in (SRS, B):
            assert math.degrees(b["theta_R"][k]) == pytest.approx(math.degrees(r["state"][2]), abs=0.2)


def test_oblique_theory_record_consistent():
    """oblique_theory on fig6.2 at 45 deg, St_n = 0.9 (SRS in first principles): the
    record's e_n equals eq. 5.15 evaluated on the reported lab velocities,
    e_n = -(v_f.n_f)/(v_0.n_0) with v = u_2 - u_1 and v_0 = (-v_imp, 0, 0); St_n is the
    spec's; momentum of the pair stays M v_imp along x; theta_R is the integral of omega
    (= beta, > 0); both methods agree (2e-3, as above); JSON-serialisable."""
    spec = resolve("oblique-pendulum", "fig6.2", {"St": 0.9, "theta0": 45})
    r = oblique_theory(spec)
    assert r.outcome == "SRS"
    u1, u2 = np.array(r.velocities["sphere_1"]), np.array(r.velocities["sphere_2"])
    n_f = np.array(r.extra["n_final"])
    th = math.radians(45.0)
    v_imp = spec.v_imp
    n0 = np.array([math.cos(th), math.sin(th), 0.0])
    e_vel = -((u2 - u1) @ n_f) / (np.array([-v_imp, 0.0, 0.0]) @ n0)
    assert r.restitution["12"]["e_n"] == pytest.approx(e_vel, rel=1e-12)
    assert r.numbers["St_n"] == pytest.approx(0.9, rel=1e-12)
    assert np.allclose(u1 + u2, [v_imp, 0.0, 0.0], atol=1e-15)
    assert r.restitution["12"]["theta_R_deg"] > 0
    rb = oblique_theory(spec, method="batch")
    assert rb.outcome == "SRS"
    assert rb.restitution["12"]["e_n"] == pytest.approx(r.restitution["12"]["e_n"], abs=2e-3)
    assert '"outcome": "SRS"' in r.to_json()
    free = oblique_theory(resolve("oblique-free", "fig6.3", {"St": 0.05, "theta0": 60}))
    assert free.outcome == "SRS" and free.numbers["Ce"] > 4.4 and free.extra["x_sep"] == pytest.approx(46.4e-6, rel=1e-3)


def test_bad_input_raises_parameter_error():
    """Unknown method and wrong scene fail with one-line ParameterErrors."""
    spec = resolve("oblique-pendulum", "fig6.2", {"St": 0.9, "theta0": 45})
    with pytest.raises(ParameterError, match="method"):
        oblique_theory(spec, method="euler")
    with pytest.raises(ParameterError, match="scene"):
        ObliqueParams.from_spec(resolve("wet-pair", "fig6.2", {"St": 1.0}))


# ---------------------------------------------------------------------------------------
# Table 5.2 trends (fixed St_n, 45 deg)
# ---------------------------------------------------------------------------------------
def test_table_5_2_trends():
    """Table 5.2 at 45 deg on the Fig. 6.2 pair (mu_med x0_large cs a_large), below St_n*
    (St_n = 0.9: SRS) and above it (St_n = 2: B):
    e_dry 0.90 -> 0.99: e_n unchanged below (e_dry is never used without a rebound:
    identical), up above; theta_R unchanged below.
    x0 270 -> 420 um: e_n down and theta_R up above St_n*; e_n changes little below
    (|change| < 0.02 absolute, measured 0.011).
    a 3.95 -> 6.35 mm (same density, Table 5.1's two radii): e_n down below St_n*, about
    unchanged above (within 2 %, measured 0.03 %)."""
    p = _fig62()
    th = math.radians(45.0)

    def run(q, St):
        return simulate_batch(q, speed_from_normal_stokes(q, np.array([St]), th), th)

    lo_base, hi_base = run(p, 0.9), run(p, 2.0)
    assert lo_base["outcome"][0] == SRS and hi_base["outcome"][0] == B
    soft = p.replace(e_dry=0.90)
    assert run(soft, 0.9)["e_n"][0] == lo_base["e_n"][0]
    assert run(soft, 0.9)["theta_R"][0] == lo_base["theta_R"][0]
    assert run(soft, 2.0)["e_n"][0] < hi_base["e_n"][0]
    thin = p.replace(x0=270e-6)
    assert run(thin, 2.0)["e_n"][0] > hi_base["e_n"][0]
    assert run(thin, 2.0)["theta_R"][0] < hi_base["theta_R"][0]
    assert abs(run(thin, 0.9)["e_n"][0] - lo_base["e_n"][0]) < 0.02
    small = p.replace(a=7.9e-3 / 2, m=p.m * (7.9 / 12.7) ** 3)
    assert run(small, 0.9)["e_n"][0] > lo_base["e_n"][0]
    assert run(small, 2.0)["e_n"][0] == pytest.approx(hi_base["e_n"][0], rel=0.02)


def test_table_5_1_radius_and_film_st_star():
    """Sec. 5.5.2: "the value of St_n* remains constant as particle radius increases"
    (Table 5.1 cases mu_med x0_med cs a_small / a_large: measured 1.03 and 1.05, within
    5 %), and the thin-layer (x0 = 263-270 um) St_n* is about 1.0 (Figs 5.10-5.11; ours
    1.03-1.05, 10 % allowed for a value quoted as "St_n* = 1.0")."""
    st = [critical_stokes(resolve("oblique-pendulum", name, {"St": 1.0}), 0.0, lo=0.3, hi=4.0, steps=9)
          for name in ("mmu_x0med_cs_asmall", "mmu_x0med_cs_alarge")]
    assert st[0] == pytest.approx(st[1], rel=0.05)
    assert np.allclose(st, 1.0, rtol=0.10)


@pytest.mark.parametrize("gap", ["frozen", "instantaneous"])
def test_doublet_locks_into_rigid_dumbbell(gap):
    """Ch. 5.4.1 / Fig. 5.3: tangential lubrication quickly brings the sphere spin xi up to
    the doublet spin omega ("rigid dumbbell"), with either gap in the log (docs/physics.md
    [open]: frozen x0, the source's, or the instantaneous x).  For the free Fig. 6.3 pair
    (60 deg, Ce = 8) at the rupture gap, |xi/omega - 1| < 1 % (the residual slip is the
    Coriolis drive over the spin-up rate, ~1e-4), and omega has dropped to
    L/I = omega0 d0^2 / (d^2 + 32 a^2/5) within 1 % (angular momentum, ch. 6.5)."""
    p = _fig63(tangential_gap=gap)
    th = math.radians(60.0)
    v0 = float(speed_from_centrifugal(p, 8.0, th))
    r = integrate_ivp(p, v0, th)
    x, v, beta, om, xi = r["state"]
    assert r["outcome"] == SRS
    assert abs(xi / om - 1.0) < 0.01
    d0, d = 4 * p.a + p.x0, 4 * p.a + x
    assert om == pytest.approx(r["om0"] * d0**2 / (d**2 + 32.0 / 5.0 * p.a**2), rel=0.01)
