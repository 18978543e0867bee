"""The seven dry contact laws (ch. 2.4.1, Tables 2.1-2.3) and the hard-sphere collision
(ch. 2.4.2, eqs 2.2-2.4).

Binary collisions are integrated with :func:`stokes_cradle.runners.theory.newtons.soft_binary_collision`
(DOP853, rtol 1e-10).  Measured there: the integrated e and contact time agree with every
closed form to ~1e-8 relative (global error ~ 50-100 x rtol; see the convergence test),
so closed-form comparisons use 1e-7.
"""
from __future__ import annotations

import math
import random

import pytest

from stokes_cradle.forces.dry import DRY_LAWS, dry_law
from stokes_cradle.forces.dry_base import TABLE_2_3, hertz_constant, repulsive_only
from stokes_cradle.forces.dry_names import DRY_LAW_NAMES
from stokes_cradle.forces.hard_sphere import binary_collision, hard_sphere_chain
from stokes_cradle.forces.materials import MATERIALS
from stokes_cradle.runners.theory.newtons import law_parameters, soft_binary_collision
from stokes_cradle.scenes.params import ParameterError

STEELS = ("chrome", "stainless")
R = 0.0127
CLOSED = 1e-7  # integration vs closed form: ~100 x rtol (1e-10) of accumulated global error


def params(law, mat, **kw):
    return law_parameters(law, mat, R, **kw)


_cache: dict = {}


def binary(law, mat, v):
    key = (law, mat, v)
    if key not in _cache:
        _cache[key] = soft_binary_collision(law, params(law, mat), v)
    return _cache[key]


# ---------------------------------------------------------------- registry and inputs
def test_registry_matches_names_and_declares_history():
    """One registry keyed by DRY_LAW_NAMES; the Walton-Braun and Thornton laws carry
    history (xi_max), the others none (Table 2.1: plastic vs elastic/visco-elastic)."""
    assert tuple(DRY_LAWS) == DRY_LAW_NAMES
    for name, law in DRY_LAWS.items():
        assert law.name == name
        assert law.history == (name in ("wbce", "wbve", "thornton"))
        assert law.initial_state() == ((0.0,) if law.history else ())
        assert len(law.state_names) == len(law.initial_state())


@pytest.mark.parametrize("mat", STEELS)
def test_table_2_3_values_at_12_7_mm(mat):
    """At R = 12.7 mm the coefficients are Table 2.3's exactly; the Hertz constant from
    E and nu (Table 2.1) agrees with the printed 1.17e10 to 0.15 % (rounding of the table)."""
    M = MATERIALS[mat].sphere_mass(R)
    for name, law in DRY_LAWS.items():
        p = law.parameters(mat, R, M / 2)
        for key, value in TABLE_2_3[mat][name].items():
            if key == "p_y_over_Y":
                assert p["p_y"] == value * MATERIALS[mat].Y
            else:
                assert p[key] == value
    E_eff = params("hertz", mat)["E_eff"]
    assert hertz_constant(R / 2, E_eff) == pytest.approx(1.17e10, rel=1.5e-3)


def test_glass_hertz_from_modulus_and_other_laws_need_coefficients():
    """glass has no Table 2.3 data: Hertz comes from E and nu; other laws raise a one-line
    ParameterError unless every coefficient is given."""
    mat = MATERIALS["glass"]
    r = 100e-6
    p = DRY_LAWS["hertz"].parameters("glass", r, mat.sphere_mass(r) / 2)
    assert p["k"] == pytest.approx(4 / 3 * math.sqrt(r / 2) * mat.E / (2 * (1 - mat.nu**2)), rel=1e-12)
    with pytest.raises(ParameterError, match="Table 2.3") as err:
        DRY_LAWS["kk"].parameters("glass", r, mat.sphere_mass(r) / 2)
    assert "\n" not in str(err.value)
    p = DRY_LAWS["kk"].parameters("glass", r, mat.sphere_mass(r) / 2, k=1e6, gamma2=1.0)
    assert p["k"] == 1e6


@pytest.mark.parametrize(
    "law, coeffs, needle",
    [("lsd", {"kn": -1.0}, "kn=-1.0"), ("lsd", {"beta": 1.2}, "beta=1.2"),
     ("wbce", {"kU": 1e7}, "kU=10000000.0"), ("kk", {"gamma2": float("nan")}, "gamma2"),
     ("hertz", {"kn": 1.0}, "no coefficient 'kn'")],
)
def test_bad_coefficients_raise_one_line_errors(law, coeffs, needle):
    """Coefficients are validated where they are read: the message names the
    coefficient, its value, the allowed range and the unit (kU < kL would give e > 1)."""
    with pytest.raises(ParameterError) as err:
        params(law, "chrome", **coeffs)
    msg = str(err.value)
    assert needle in msg and "\n" not in msg
    with pytest.raises(ParameterError, match="law='nope'"):
        dry_law("nope")


# ---------------------------------------------------------------- closed forms
@pytest.mark.parametrize("mat, e_table", [("stainless", 0.88), ("chrome", 0.99)])
def test_lsd_restitution_closed_form(mat, e_table):
    """LSD: e = exp(-pi beta / sqrt(1 - beta^2)) with beta dimensionless [fix]; Table 2.3's
    beta give 0.879 (stainless) and 0.986 (chrome), i.e. the measured 0.88 / 0.99 of
    Stevens & Hrenya to within 0.005 (the source rounds).  The contact time is
    pi / (omega0 sqrt(1 - beta^2)), independent of speed (Table 2.2)."""
    law = DRY_LAWS["lsd"]
    p = params("lsd", mat)
    b = p["beta"]
    e_cf = math.exp(-math.pi * b / math.sqrt(1 - b * b))
    assert e_cf == pytest.approx(e_table, abs=0.005)
    for v in (0.2, 1.5):
        r = binary("lsd", mat, v)
        assert r["e"] == pytest.approx(e_cf, rel=CLOSED)
        assert r["contact_time"] == pytest.approx(law.closed_form_contact_time(p, v), rel=CLOSED)


@pytest.mark.parametrize("mat", STEELS)
def test_wbce_restitution_is_sqrt_kl_over_ku(mat):
    """WBCE: e = sqrt(kL/kU) exactly (0.879 stainless, 0.986 chrome), at any speed."""
    p = params("wbce", mat)
    for v in (0.2, 1.5):
        assert binary("wbce", mat, v)["e"] == pytest.approx(math.sqrt(p["kL"] / p["kU"]), rel=CLOSED)


@pytest.mark.parametrize("mat", STEELS)
def test_wbve_and_thornton_closed_forms(mat):
    """WBVE: e = sqrt(kL/(kL + S kL xi_max)), xi_max = v sqrt(m/kL), t_c = (pi/2)(sqrt(m/kL)
    + sqrt(m/kU)).  Thornton: e^2 = W_unload/W_load (energy under the Table 2.1 curves)."""
    for name in ("wbve", "thornton"):
        law, p = DRY_LAWS[name], params(name, mat)
        for v in (0.2, 1.5):
            r = binary(name, mat, v)
            assert r["e"] == pytest.approx(law.closed_form_restitution(p, v), rel=CLOSED)
            t = law.closed_form_contact_time(p, v)
            if t is not None:
                assert r["contact_time"] == pytest.approx(t, rel=CLOSED)


@pytest.mark.parametrize("mat", STEELS)
def test_hertz_is_elastic_and_matches_hertz_contact_time(mat):
    """Hertz conserves energy: e = 1, and along the trajectory the kinetic energy plus
    (2/5) k xi^(5/2) stays constant (to 1e-8 of the initial energy, the integration
    tolerance).  Contact time t_c = 3.218 (m/k)^(2/5) v^(-1/5) (closed form)."""
    p = params("hertz", mat)
    v = 0.5
    r = soft_binary_collision("hertz", p, v, record=True)
    assert r["e"] == pytest.approx(1.0, abs=CLOSED)
    assert r["contact_time"] == pytest.approx(DRY_LAWS["hertz"].closed_form_contact_time(p, v), rel=CLOSED)
    tr = r["run"].trajectory
    M = 2 * p["m"]
    E0 = 0.5 * M * v * v
    for xi, (v1, v2) in zip(tr["xi"][:, 0], tr["v"]):
        E = 0.5 * M * (v1 * v1 + v2 * v2) + 0.4 * p["k"] * max(xi, 0.0) ** 2.5
        assert abs(E - E0) < 1e-8 * E0


def test_thornton_yield_overlap_squared_makes_slope_continuous():
    """[fix] xi_y = R_eff (pi p_y / (2 E_eff))^2: then the Hertz slope 1.5 k sqrt(xi_y)
    equals the plastic slope pi p_y R_eff (exactly when k = (4/3) sqrt(R_eff) E_eff; to the
    0.13 % by which Table 2.3's rounded k = 1.17e10 differs).  The printed, unsquared
    xi_y = R_eff pi p_y / (2 E_eff) would make the slope jump by a factor
    1/sqrt(pi p_y/(2E)) (4.0 chrome, 5.0 stainless) and put the yield speed at 29 m/s
    (chrome), so Thornton would be pure Hertz over the whole experimental range, against the
    source's finding that it reverses the striker only over a limited range of V_imp."""
    for mat in STEELS:
        p = params("thornton", mat)
        hertz_slope = 1.5 * p["k"] * math.sqrt(p["xi_y"])
        assert hertz_slope == pytest.approx(p["k_p"], rel=2e-3)
        xi_printed = p["a"] * math.pi * p["p_y"] / (2 * p["E_eff"])
        assert 1.5 * p["k"] * math.sqrt(xi_printed) / p["k_p"] > 3.5
        V_y_printed = math.sqrt(0.8 * p["k"] * xi_printed**2.5 / p["m"])
        assert V_y_printed > 10.0
        law = DRY_LAWS["thornton"]
        d = 1e-9 * p["xi_y"]  # force is continuous at xi_y
        lo = law.force(p["xi_y"] - d, 1.0, (0.0,), p)[0]
        hi = law.force(p["xi_y"] + d, 1.0, (0.0,), p)[0]
        assert hi - lo == pytest.approx(2 * d * p["k_p"], rel=3e-3)


# ---------------------------------------------------------------- Table 2.2, row by row
SPEEDS = (0.2, 0.5, 1.5)


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
@pytest.mark.parametrize("mat", STEELS)
def test_table_2_2_rebound_force_sign(name, mat):
    """Table 2.2 column 1: LSD, KK and LH give an attractive force at the end of rebound
    (our force returns the raw Table 2.1 formula); Hertz, WBCE, WBVE and Thornton stay
    repulsive.  The attraction is small (source: 'fairly small'): measured up to 7.7 %
    of the peak force (stainless LSD), so < 10 %."""
    r = binary(name, mat, 0.5)
    if name in ("lsd", "kk", "lh"):
        assert DRY_LAWS[name].can_attract
        assert r["min_force"] < 0.0
        assert -r["min_force"] < 0.1 * r["max_force"]
    else:
        assert not DRY_LAWS[name].can_attract
        assert r["min_force"] >= 0.0
    assert repulsive_only(-3.0) == 0.0 and repulsive_only(2.0) == 2.0


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
def test_table_2_2_force_as_overlap_vanishes(name):
    """Table 2.2 column 2: F(xi -> 0+) on first touch at 0.5 m/s is nonzero for LSD and LH
    (the dashpot term gamma dxi does not vanish with xi) and zero for the others (F drops
    at least like sqrt(xi): a 100x smaller overlap gives a >= 10x smaller force)."""
    law = DRY_LAWS[name]
    p = params(name, "chrome")
    F1 = law.force(1e-12, 0.5, law.initial_state(), p)[0]
    F2 = law.force(1e-14, 0.5, law.initial_state(), p)[0]
    assert law.force(0.0, 0.5, law.initial_state(), p)[0] == 0.0  # out of contact
    if name in ("lsd", "lh"):
        assert law.jumps_at_contact
        assert F2 == pytest.approx(p["gamma"] * 0.5, rel=1e-3)
    else:
        assert not law.jumps_at_contact
        assert F2 <= F1 / 10 + 1e-300


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
@pytest.mark.parametrize("mat", STEELS)
def test_table_2_2_trends_with_impact_speed(name, mat):
    """Table 2.2 columns 3-4 at V_imp = 0.2, 0.5, 1.5 m/s.  e: Hertz 1; LSD, WBCE constant;
    KK, WBVE decreasing; LH increasing (contrary to experiments, as the source says);
    Thornton 1 below the yield speed V_y (0.89 m/s chrome, 0.31 m/s stainless) and
    decreasing above.  Contact time: constant for LSD and WBCE, decreasing for all others
    (the OCR prints Thornton's two trend cells swapped; this is the reading that fits
    Table 2.1).  'Constant' means equal to the 1e-7 integration tolerance; every trend
    step measured is at least 1e-4 relative, far above it."""
    es = [binary(name, mat, v)["e"] for v in SPEEDS]
    ts = [binary(name, mat, v)["contact_time"] for v in SPEEDS]
    d_e = [b - a for a, b in zip(es, es[1:])]
    d_t = [b - a for a, b in zip(ts, ts[1:])]
    if name == "hertz":
        assert all(e == pytest.approx(1.0, abs=CLOSED) for e in es)
    elif name in ("lsd", "wbce"):
        assert all(abs(x) < CLOSED for x in d_e)
    elif name in ("kk", "wbve"):
        assert all(x < -1e-4 for x in d_e)
    elif name == "lh":
        assert all(x > 1e-4 for x in d_e)
    else:  # thornton
        p = params("thornton", mat)
        V_y = DRY_LAWS["thornton"].yield_speed(p)
        assert V_y == pytest.approx({"chrome": 0.894, "stainless": 0.308}[mat], abs=1e-3)
        below = [e for v, e in zip(SPEEDS, es) if v < V_y]
        above = [e for v, e in zip(SPEEDS, es) if v > V_y]
        assert all(e == pytest.approx(1.0, abs=CLOSED) for e in below)
        assert all(e < 1 - 1e-3 for e in above)
        assert all(b < a for a, b in zip(above, above[1:]))
    if name in ("lsd", "wbce"):
        assert all(abs(x) < CLOSED * ts[0] for x in d_t)
    else:
        assert all(x < -1e-4 * ts[0] for x in d_t)


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
def test_contact_time_scale_estimates_the_contact(name):
    """contact_time_scale (the engines' steps-per-contact rule) is within 15 % of the
    integrated contact time at 0.2-1.5 m/s (measured worst: 9 %, stainless Thornton at
    1.5 m/s, where plasticity lengthens the Hertz estimate); overlap_scale within 15 %."""
    for mat in STEELS:
        law, p = DRY_LAWS[name], params(name, mat)
        for v in SPEEDS:
            r = binary(name, mat, v)
            assert law.contact_time_scale(p, v) == pytest.approx(r["contact_time"], rel=0.15)
            assert law.overlap_scale(p, v) == pytest.approx(r["max_overlap"], rel=0.15)


# ---------------------------------------------------------------- history and scaling
@pytest.mark.parametrize("name", ("wbce", "wbve", "thornton"))
def test_history_is_explicit_and_engine_stepping_converges(name):
    """History is returned, never mutated: force() hands back (xi_max,) and resets it on
    separation.  An engine-style loop (symplectic Euler, committing the state each step)
    converges to the closed-form e: measured errors 0.6-3e-5 at 100 steps per contact and
    0.5-1.6e-7 at 1600 (not monotone in between, because the loading/unloading switch
    falls between steps), so we assert < 1e-4, < 1e-6 and a 20x reduction."""
    law = DRY_LAWS[name]
    p = params(name, "stainless")
    v0 = 1.0
    s0 = law.initial_state()
    F, s1 = law.force(1e-6, 1.0, s0, p)
    assert s0 == (0.0,) and s1 == (1e-6,)
    assert law.force(-1e-9, -1.0, (5e-6,), p) == (0.0, (0.0,))
    e_cf = law.closed_form_restitution(p, v0)
    tc = law.contact_time_scale(p, v0)

    def stepped(n):
        dt = tc / n
        M = 2 * p["m"]
        x1, x2, u1, u2, state = 0.0, 0.0, v0, 0.0, law.initial_state()
        for _ in range(20 * n):
            F, state = law.force(x1 - x2, u1 - u2, state, p)
            u1 -= F / M * dt
            u2 += F / M * dt
            x1 += u1 * dt
            x2 += u2 * dt
            if x1 - x2 < 0 and u1 < u2:
                break
        return -(u1 - u2) / v0

    coarse = abs(stepped(100) - e_cf)
    fine = abs(stepped(1600) - e_cf)
    assert coarse < 1e-4
    assert fine < 1e-6 and fine < coarse / 20


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
def test_radius_scaling_is_self_similar(name):
    """For R other than 12.7 mm the coefficients are scaled self-similarly (stokes_cradle.forces.dry_base
    docstring, an [open] choice): at R = 6.35 mm every law gives the same e(v) as at
    12.7 mm and half the contact time (t ~ R), to the integration tolerance."""
    big = binary(name, "chrome", 0.5)
    p = law_parameters(name, "chrome", R / 2)
    small = soft_binary_collision(name, p, 0.5)
    assert small["e"] == pytest.approx(big["e"], abs=CLOSED)
    assert small["contact_time"] == pytest.approx(0.5 * big["contact_time"], rel=CLOSED)


# ---------------------------------------------------------------- hard spheres
def test_hard_binary_collision_conserves_momentum_and_defines_e():
    """Eqs 2.2-2.4 with the [fix] mass fractions: momentum conserved to round-off
    (4 ulp of the summed |M u|), e = -(ua' - ub')/(ua - ub) to round-off, and the energy
    loss equals (1 - e^2) (1/2) m (ua - ub)^2 (m reduced mass)."""
    rng = random.Random(7)
    for _ in range(200):
        Ma, Mb = rng.uniform(0.01, 2), rng.uniform(0.01, 2)
        ua, ub = rng.uniform(-1, 2), rng.uniform(-2, 1)
        if ua <= ub:
            ua, ub = ub + 0.1, ua
        e = rng.uniform(0, 1)
        a, b = binary_collision(ua, ub, Ma, Mb, e)
        scale = abs(Ma * ua) + abs(Mb * ub) + abs(Ma * a) + abs(Mb * b)
        assert abs((Ma * a + Mb * b) - (Ma * ua + Mb * ub)) <= 4 * 2.2e-16 * scale
        assert -(a - b) / (ua - ub) == pytest.approx(e, abs=1e-12)
        m = Ma * Mb / (Ma + Mb)
        loss = 0.5 * (Ma * ua**2 + Mb * ub**2 - Ma * a**2 - Mb * b**2)
        assert loss == pytest.approx((1 - e * e) * 0.5 * m * (ua - ub) ** 2, rel=1e-9, abs=1e-15)
    assert binary_collision(0.0, 1.0, 1.0, 1.0, 0.5) == (0.0, 1.0)  # separating: unchanged
    with pytest.raises(ParameterError, match="e_dry=1.5"):
        binary_collision(1.0, 0.0, 1.0, 1.0, 1.5)


@pytest.mark.parametrize("n", (3, 5))
def test_hard_chain_elastic_is_the_textbook_cradle(n):
    """e = 1 (ch. 2.4.2): velocity passed on intact, V1 = ... = V_{n-1} = 0, V_n = V_imp,
    in n-1 collisions (exactly, in floating point: the equal-mass exchange is exact)."""
    u, hits = hard_sphere_chain([0.5] + [0.0] * (n - 1), 0.067, 1.0)
    assert u == [0.0] * (n - 1) + [0.5]
    assert [c.pair for c in hits] == [f"{i + 1}{i + 2}" for i in range(n - 1)]


@pytest.mark.parametrize("e", (0.99, 0.88))
def test_hard_chain_inelastic_follows_the_source_sequence(e):
    """ch. 2.4.2: 1-2, 2-3, then one secondary 1-2 collision ('catching up'), after which
    V1 < V2 < V3 with V1 > 0 (no reversal).  Closed form of the three collisions:
    after 1-2: ((1-e)/2, (1+e)/2) v; after 2-3: u2 = (1-e^2)/4 v, u3 = (1+e)^2/4 v;
    catch-up closing speed w = (1-e)^2/4 v."""
    v = 0.5
    u, hits = hard_sphere_chain([v, 0.0, 0.0], 0.067, e)
    assert [c.pair for c in hits] == ["12", "23", "12"]
    w = (1 - e) ** 2 / 4 * v
    expect = [(1 - e) / 2 * v - (1 + e) / 2 * w, (1 - e * e) / 4 * v + (1 + e) / 2 * w, (1 + e) ** 2 / 4 * v]
    assert u == pytest.approx(expect, rel=1e-13)
    assert 0 < u[0] < u[1] < u[2]
    assert sum(u) == pytest.approx(v, rel=1e-15)


@pytest.mark.parametrize("name", DRY_LAW_NAMES)
def test_stiffness_is_the_force_derivative(name):
    """stiffness(xi, state) = dF/dxi at fixed dxi (the engines' time-step input), checked
    by central differences (step 1e-6 of xi: truncation ~1e-12 relative for these smooth
    branches, round-off ~1e-10) on loading and, for history laws, on unloading from
    xi_max = 2 xi (beyond Thornton's yield)."""
    law = DRY_LAWS[name]
    p = params(name, "stainless")
    for xi in (3e-6, 2e-5):
        states = [law.initial_state()] + ([(2 * xi,)] if law.history else [])
        for s in states:
            h = 1e-6 * xi
            dF = (law.force(xi + h, 0.0, s, p)[0] - law.force(xi - h, 0.0, s, p)[0]) / (2 * h)
            if law.history and s[0] == 0.0:  # fresh: loading curve, state (xi,) after
                s = (0.0,)
            assert law.stiffness(xi, s, p) == pytest.approx(dF, rel=1e-6)
