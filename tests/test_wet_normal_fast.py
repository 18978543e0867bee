"""The closed form's fast path (issue 12 item 7): chunked passes and the safeguarded Newton
for the minimum of each rebound criterion, against the kept reference (one pass over all
speeds, the minimum by 36 bisections: forces/wet_normal.py wet_normal_collision_reference).

Why the results are identical (and so why the tolerances below are round-off):
- chunking only splits elementwise array arithmetic: every speed sees the same operations;
- the minimum x_min enters in two places.  (1) The existence test h(x_min) <= 0: h' = 0 at
  the minimum, so an error d in x_min moves h(x_min) by O(d^2); the bisection's d is 4e-10
  in ln x, Newton's 1e-12, so they can only disagree where h(x_min) is within ~1e-19 of
  zero relative to its terms - a tangency, i.e. a speed within ~1e-10 of a criterion's
  switch.  (2) The floor of Newton from x0, which on a convex h never binds except by
  round-off.  The root itself is Newton from x0 with the same arithmetic.
So on grids that do not sit on a switch to 1e-10 the outputs are equal bit for bit; we
assert equality of the discrete outputs and 1e-13 relative on the gaps and speeds (a few
ulps of room for the floor) - measured: identical on 2e5-point grids of seven parameter
sets.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from stokes_cradle.forces import wet_normal as wn
from stokes_cradle.forces.lubrication import velocity_change_scale
from stokes_cradle.runners.theory.wet_pair import pair_params
from stokes_cradle.scenes.catalog import resolve

CHROME = dict(E=2.03e11, nu=0.28)


def _cases():
    spec = resolve("wet-pair", "fig6.2")
    fig62 = pair_params(spec)
    return {
        "fig6.2 (x_gt exact + x_r)": fig62,
        "small-gap x_gt": dict(fig62, x_gt_form="small_gap"),
        "x_gt only": dict(fig62, E=None, nu=None),
        "x_r only": dict(fig62, p_gt=None),
        "thick film x_max = 4 x0": dict(fig62, x_max=4 * fig62["x0"], x_f=4 * fig62["x0"]),
        "immersed x_max = inf": dict(fig62, x_max=np.inf, x_f=None),
        "bridged 2-3 (x0 << x_max)": dict(mu=12.0, a=spec.a, m=spec.m, x0=10e-6, x_max=1534e-6, e_dry=0.99,
                                          x_b=1e-6, p_gt=5.5e8, **CHROME),
        "fig6.3 beads": dict(mu=2.0, a=50e-6, m=5.2e-9, x0=8e-6, e_dry=0.99, x_b=0.2e-6, p_gt=20e6),
    }


@pytest.mark.parametrize("name", list(_cases()))
def test_chunked_newton_equals_the_reference(name):
    """3 chunks and a remainder of speeds from St 0.05 to 500 (both sides of St*, every
    criterion acting somewhere), plus a random permutation (chunks then mix speeds)."""
    p = _cases()[name]
    K = velocity_change_scale(p["mu"], p["a"], p["m"])
    n = 3 * wn.CHUNK + 17
    v = K * np.geomspace(0.05, 500.0, n)
    v = np.concatenate([v, np.random.default_rng(3).permutation(v)[:wn.CHUNK + 5]])
    # m per speed: the per-speed Newton (one scalar m takes the inverse path, tested below)
    fast = wn.wet_normal_collision(v, **dict(p, m=np.full(v.size, p["m"])))
    ref = wn.wet_normal_collision_reference(v, **p)
    assert fast.bounce.any() and (~fast.bounce).any()
    for field in ("bounce", "criterion", "stuck_on_approach"):
        assert np.array_equal(getattr(fast, field), getattr(ref, field)), field
    for field in ("x_rebound", "v_rebound", "u_f", "e_w"):
        a, b = getattr(fast, field), getattr(ref, field)
        assert np.array_equal(np.isnan(a), np.isnan(b)), field
        ok = ~np.isnan(a)
        np.testing.assert_allclose(a[ok], b[ok], rtol=1e-13, atol=0.0, err_msg=field)


def test_newton_minimum_is_the_root_of_h_prime():
    """The safeguarded Newton lands on h' = 0 (to round-off of h''s two terms), inside the
    reference bisection's final bracket (4e-10 in ln x), in at most 8 evaluations of
    (h', h'') per speed (the bisection takes 36)."""
    p = _cases()["fig6.2 (x_gt exact + x_r)"]
    K = velocity_change_scale(p["mu"], p["a"], p["m"])
    x0, X = p["x0"], p["x_max"]
    C = 6.0 * math.pi * 2.0 * (1 - p["nu"] ** 2) / (math.pi * p["E"]) * p["mu"] * p["a"] ** 1.5 / math.sqrt(2.0)
    v0 = K * np.geomspace(0.1, 30.0, 500)
    sel = np.arange(v0.size)
    calls = []

    def hpd(x, s):  # elastohydrodynamic h = x^2.5 - C v(x): h' and h''
        calls.append(x.size)
        f = 1.0 - x / X
        dv = K * f * f / x
        ddv = -K * (1.0 - x * x / X**2) / (x * x)
        return 2.5 * x**1.5 - C * dv, 3.75 * np.sqrt(x) - C * ddv

    x_n = wn._convex_minimum(hpd, x0, sel, (C * K / 2.5) ** 0.4 * np.ones(v0.size))
    assert len(calls) <= 8
    x_b = wn._bisect_minimum(lambda x, s: hpd(x, s)[0], x0, sel)
    assert np.all(np.abs(np.log(x_n / x_b)) <= 27.6 / 2**36)
    g, _ = hpd(x_n, sel)
    scale = 2.5 * x_n**1.5  # one of the two cancelling terms
    assert np.all(np.abs(g) <= 1e-12 * scale)


# ------------------------------------------------------------------ one mass: the inverse path
# Every speed of one pair shares K = 6 pi mu a^2 / m, and then the rebound gap is the inverse
# of a threshold speed G(x) that does not depend on v0 (forces/wet_normal_inverse.py).  That
# path and the per-speed Newton (taken when m is given per speed) solve the same equation
# h(x) = 0 to round-off, so they differ only by the round-off of h amplified by the root's
# conditioning: v_n = v0 - K I(x) is a difference of terms of size v0, so the root is
# defined to ~eps St relative (1e-13 at St 500).  Measured on the cases below at St 0.05-500
# (2e5 speeds): x_rebound within 8e-14 relative, e_w within 1.3e-15 absolute but on the
# Fig. 6.3 beads at St 0.1455, where the rebound first becomes possible at the minimum of G
# (a tangency: a double root, infinitely sensitive to v0): 1.2e-13 there, both paths within
# 1e-13 of an 80-bit Newton (9e-14 and 7e-14).  Tolerances: (2e-13 + 1e-15 St) relative on
# the gaps and absolute on v_reb/v0, u_f/v0 and e_w (e_w <= 1); the random sets below allow
# 1e-12 (measured worst 3e-13 over 300 random sets, at a tangency).

def _inverse_vs_per_speed(p, v, tol):
    fast = wn.wet_normal_collision(v, **p)
    general = wn.wet_normal_collision(v, **dict(p, m=np.full(v.size, p["m"])))
    bound = tol + 1e-15 * fast.St  # the root's conditioning, eps St (comment above)
    for field in ("bounce", "criterion", "stuck_on_approach"):
        assert np.array_equal(getattr(fast, field), getattr(general, field)), field
    for field, scale in (("x_rebound", np.abs(general.x_rebound)), ("v_rebound", v)):  # v_reb: of v0
        a, b = getattr(fast, field), getattr(general, field)
        assert np.array_equal(np.isnan(a), np.isnan(b)), field
        ok = ~np.isnan(a)
        assert np.all(np.abs(a[ok] - b[ok]) <= bound[ok] * scale[ok]), field
    assert np.all(np.abs(fast.e_w - general.e_w) <= bound)
    assert np.all(np.abs(fast.u_f - general.u_f) <= bound * v)
    return fast


@pytest.mark.parametrize("name", list(_cases()))
def test_one_mass_inverse_equals_the_per_speed_newton(name):
    """St 0.05-500 (both sides of St*, every criterion acting somewhere, the criterion met at
    film contact at the fast end), shuffled: the inverse path against today's per-speed path."""
    p = _cases()[name]
    K = velocity_change_scale(p["mu"], p["a"], p["m"])
    v = np.random.default_rng(5).permutation(K * np.geomspace(0.05, 500.0, 200_000))
    fast = _inverse_vs_per_speed(p, v, tol=2e-13)
    assert fast.bounce.any() and (~fast.bounce).any()
    assert wn.inverse_criteria(wn._prepare(v, **p)[3]) is not None  # the inverse path was taken


def test_one_mass_inverse_on_random_pairs():
    """Random pairs inside the allowed ranges (a 10 um - 1 cm, mu 1e-3 - 100 Pa s, x0 1e-3 -
    0.3 a, a fresh film x_max = x0, a thicker one or an immersed pair, x_b down to 1e-4 x0,
    p_gt 1-1000 MPa or off, x_r on or off, both x_gt forms) and random St 0.01-1000,
    including the fresh film's edge x0 = X where G(x0) is infinite."""
    for seed in range(12):
        rng = np.random.default_rng(seed)
        a = 10 ** rng.uniform(-5, -2)
        x0 = a * 10 ** rng.uniform(-3, -0.5)
        X = [x0, x0 * 10 ** rng.uniform(0, 2), np.inf][seed % 3]
        p = dict(mu=10 ** rng.uniform(-3, 2), a=a, m=0.5 * 4 / 3 * np.pi * a**3 * rng.uniform(2000, 8000), x0=x0,
                 x_max=X, x_f=None if np.isinf(X) else X, e_dry=rng.uniform(0.5, 1.0),
                 x_b=x0 * 10 ** rng.uniform(-4, -0.5), x_gt_form=["exact", "small_gap"][seed % 2])
        if seed % 4 != 3:
            p["p_gt"] = 10 ** rng.uniform(6, 9)
        if seed % 5 != 4:
            p.update(E=10 ** rng.uniform(9, 11.5), nu=0.3)
        K = velocity_change_scale(p["mu"], p["a"], p["m"])
        v = K * 10 ** rng.uniform(-2, 3, 3000)
        _inverse_vs_per_speed(p, v, tol=1e-12)


def test_several_masses_keep_the_per_speed_newton():
    """m per speed (the Stokes's cradle's agglomerates) takes the per-speed path: no inverse."""
    p = _cases()["fig6.2 (x_gt exact + x_r)"]
    v = np.array([0.1, 0.2])
    assert wn.inverse_criteria(wn._prepare(v, **dict(p, m=np.array([p["m"], 2 * p["m"]])))[3]) is None


@pytest.mark.parametrize("name", list(_cases()))
def test_one_mass_inverse_at_the_edges(name):
    """St from 1e-6 to 1e6 (far stick, rebound at first film contact) and within 1e-6 of St*:
    the discrete outputs are equal everywhere; the values within the bound above except
    within 1e-5 of St*, where on the Fig. 6.3 beads St* is a tangency (the rebound first
    possible at the minimum of G, e_w jumping from 0 to 0.17): there the double root is
    defined only to ~1e-11 (an 80-bit Newton: the inverse path 8e-12 from it, the per-speed
    path 4e-11), so the gaps are compared to 1e-10 relative."""
    p = _cases()[name]
    K = velocity_change_scale(p["mu"], p["a"], p["m"])
    st_star = wn.critical_stokes(**p)
    near = st_star * (1.0 + np.linspace(-1e-6, 1e-6, 201))
    far = np.geomspace(1e-6, 1e6, 2001)
    far = far[np.abs(far / st_star - 1.0) > 1e-5]
    _inverse_vs_per_speed(p, K * far, tol=2e-13)
    fast = wn.wet_normal_collision(K * near, **p)
    general = wn.wet_normal_collision(K * near, **dict(p, m=np.full(near.size, p["m"])))
    assert np.array_equal(fast.bounce, general.bounce) and np.array_equal(fast.criterion, general.criterion)
    ok = np.isfinite(general.x_rebound)
    np.testing.assert_allclose(fast.x_rebound[ok], general.x_rebound[ok], rtol=1e-10, atol=0.0)
