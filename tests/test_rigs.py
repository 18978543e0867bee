"""Every registered scene and preset builds a rig, an MJCF that MuJoCo compiles and a
PyBullet world; names are stable, builds are deterministic, the gaps at first film contact
are the spec's, and the spheres start at their static string equilibrium."""
from __future__ import annotations

import math

import mujoco
import pybullet as pb
import pytest

from stokes_cradle.runners.engines.mujoco import MujocoStepper
from stokes_cradle.runners.engines.pybullet import PybulletStepper
from stokes_cradle.scenes.catalog import SCENES, resolve
from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.pybullet_builder import build_pybullet_world
from stokes_cradle.scenes.rig_builder import rig_from_spec

CASES = [(name, preset) for name, sd in SCENES.items() for preset in [None, *sd.presets]]
VARIANTS = [
    ("stokes-cradle", None, {"start": "contact"}),
    ("newtons-cradle", None, {"gap_23": 1e-3, "start": "contact"}),
    ("wet-pair", None, {"strings": False}),
    ("wet-pair", None, {"start": "contact"}),
    ("oblique-pendulum", None, {"strings": False, "theta0": 30.0}),
    ("oblique-pendulum", None, {"theta0": 45.0}),
    ("oblique-pendulum", None, {"theta0": 45.0, "start": "contact"}),
    ("oblique-free", None, {"theta0": 60.0}),
]
ALL = [(n, p, {}) for n, p in CASES] + VARIANTS


def _spec(name, preset, over):
    return resolve(name, preset, over)


def _first_contact_positions(rig):
    """Sphere centres at first film contact: the striker at the bottom of its arc (pivot
    x, y and z = 0, see rig_builder) for a release start, else the start positions."""
    pos = [list(s.position) for s in rig.spheres]
    if rig.meta["start"] == "release":
        piv = [st.pivot for st in rig.strings if st.sphere == 0]
        pos[0] = [rig.meta["pivot_x"][0], sum(p[1] for p in piv) / len(piv),
                  rig.meta["pivot_z"][0] - rig.meta["L_eff_striker_at_impact"]]
    return pos


@pytest.mark.parametrize("name,preset,over", ALL)
def test_rig_builds_in_both_engines(name, preset, over):
    spec = _spec(name, preset, over)
    rig = rig_from_spec(spec)
    n = len(rig.spheres)
    balls = [s for s in rig.spheres if not s.fixed]  # (wet-wall: the plate is a fixed body named wall)
    assert [s.name for s in balls] == [f"sphere_{i + 1}" for i in range(len(balls))]
    assert [s.name for s in rig.spheres if s.fixed] == (["wall"] if name == "wet-wall" else [])
    assert rig.pairs == (((0, 1),) if n == 2 else ((0, 1), (1, 2)))
    for st in rig.strings:
        expected = {2: (f"string_{st.sphere + 1}a", f"string_{st.sphere + 1}b"), 1: (f"string_{st.sphere + 1}",)}
        assert st.name in expected[rig.meta.get("strings_per_sphere", 1)]
    if not rig.strings and name != "wet-wall":  # (wet-wall: a sphere falling onto its plate)
        assert rig.gravity == (0.0, 0.0, 0.0)  # free spheres: no strings, no gravity
    # determinism: two builds give identical rigs and identical MJCF text
    assert rig_from_spec(_spec(name, preset, over)) == rig
    xml = mjcf_from_rig(rig)
    assert mjcf_from_rig(rig_from_spec(_spec(name, preset, over))) == xml
    model = mujoco.MjModel.from_xml_string(xml)
    assert [model.body(i + 1).name for i in range(n)] == [s.name for s in rig.spheres]
    assert [model.tendon(i).name for i in range(model.ntendon)] == [s.name for s in rig.strings]
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert (model.geom_contype == 0).all() and (model.geom_conaffinity == 0).all()
    native = mujoco.MjModel.from_xml_string(mjcf_from_rig(rig, native_contacts=True))
    assert (native.geom_contype == 1).all()
    cid = pb.connect(pb.DIRECT)
    try:
        ids = build_pybullet_world(rig, cid)
        assert len(ids) == n
        for bid, sp in zip(ids, rig.spheres):
            info = pb.getDynamicsInfo(bid, -1, physicsClientId=cid)
            assert info[0] == pytest.approx(0.0 if sp.fixed else sp.mass, rel=1e-12)  # a plate is static
            # Bullet's inertia from the sphere shape equals (2/5) M R^2 (float32 shape data)
            if not sp.fixed:
                assert info[2] == pytest.approx((sp.inertia,) * 3, rel=1e-6)
    finally:
        pb.disconnect(physicsClientId=cid)


@pytest.mark.parametrize("name,preset,over", ALL)
def test_gaps_at_first_contact_are_the_specs(name, preset, over):
    """Surface gaps at first film contact equal the spec's x0 values to 1e-9 m (they are
    exact up to round-off, ~1e-17 m)."""
    spec = _spec(name, preset, over)
    rig = rig_from_spec(spec)
    pos = _first_contact_positions(rig)
    for (i, j), gap in rig.meta["contact_gaps"].items():
        d = math.dist(pos[i], pos[j])
        RR = rig.spheres[i].radius + rig.spheres[j].radius
        assert abs(d - RR - gap) < 1e-9, (i, j, d - RR, gap)
    expected = {"stokes-cradle": {(0, 1): "x0_12", (1, 2): "x0_23"}, "wet-pair": {(0, 1): "x0"}, "wet-wall": {(0, 1): "x0"},
                "oblique-pendulum": {(0, 1): "x0"}, "oblique-free": {(0, 1): "x0"},
                "newtons-cradle": {(1, 2): "gap_23"}}[name]
    for pair, pname in expected.items():
        assert rig.meta["contact_gaps"][pair] == spec[pname]
    if name in ("oblique-pendulum", "oblique-free"):  # line of centres at theta0 to the velocity
        n = [pos[1][k] - pos[0][k] for k in range(3)]
        assert math.atan2(n[1], n[0]) == pytest.approx(spec.theta0_rad, abs=1e-12)
        assert rig.spheres[0].velocity[0] == (0.0 if rig.meta["start"] == "release" else spec.v_imp)


def test_release_angle_formula():
    """The release angle solves the energy balance with stretch; it differs from the
    textbook acos(1 - v^2/(2 g L_eff)) only by the change of stretch (~1e-5 relative)."""
    rig = rig_from_spec(resolve("stokes-cradle", None, {"v_imp": 0.4}))
    phi, phi0 = rig.meta["release_angle"], rig.meta["release_angle_textbook"]
    assert math.degrees(phi) == pytest.approx(7.372, abs=1e-3)
    assert abs(phi / phi0 - 1) < 1e-4
    with pytest.raises(ParameterError, match="v_imp"):
        rig_from_spec(resolve("stokes-cradle", None, {"v_imp": 9.0}))
    with pytest.raises(ParameterError, match="string_length"):
        rig_from_spec(resolve("stokes-cradle", None, {"string_length": 0.1}))


@pytest.mark.parametrize("Stepper", [MujocoStepper, PybulletStepper])
def test_targets_start_at_equilibrium(Stepper):
    """Targets placed at their static stretch stay put: over 0.2 s (6 vertical string
    periods) they move less than 1e-9 m (a placement error of delta would ring with
    amplitude delta; the static stretch is 2.8e-4 m, so this is a 3e-6 relative check)."""
    rig = rig_from_spec(resolve("stokes-cradle", "hmu_cs_tk"))
    s = Stepper(rig)
    try:
        zero = [(0.0, 0.0, 0.0)] * 3
        worst = 0.0
        for _ in range(2000):
            st = s.state()
            for i in (1, 2):
                worst = max(worst, math.dist(st.positions[i], rig.spheres[i].position))
            s.push(zero, zero)
            s.step(1e-4)
        assert worst < 1e-9
        # equal tensions in the V, each k * static stretch
        tens = s.string_tensions()
        assert tens[2] == pytest.approx(rig.meta["static_tension"], rel=1e-6)
    finally:
        s.close()


def test_remembered_geometry_gives_the_rig_it_computes():
    """The rig builder remembers the pure functions of the geometry that a sweep asks for
    again (the largest release speed, the static and the moving stretch): a rig built with
    the memos warm is the rig built from nothing, field for field, whatever was built in
    between (no process-global state changes a result), and a remembered release speed is
    the computed one to the bit."""
    from stokes_cradle.scenes import rig_builder as rb

    specs = [_spec(n, p, o) for n, p, o in ALL if _spec(n, p, o).get("start") == "release"][:12]
    specs += [resolve("stokes-cradle", None, {"v_imp": v}) for v in (0.6, 1.38, 2.0)]

    def clear():
        for f in (rb._max_release_speed, rb._moving_length, rb._stretched_length):
            f.cache_clear()

    cold = []
    for spec in specs:
        clear()
        cold.append(rb.rig_from_spec(spec))
    warm = [rb.rig_from_spec(spec) for spec in reversed(specs)][::-1]
    assert warm == cold
    assert rb._moving_length.cache_info().hits > 0
    for L, k, M in ((1.0, 1200.0, 0.067), (0.4, 300.0, 0.12), (3.0, 5e4, 0.2)):
        assert rb.max_release_speed(L, k, 2, rb.PIVOT_HALF_SPACING, M, rb.G) == \
            rb._max_release_speed.__wrapped__(L, k, 2, rb.PIVOT_HALF_SPACING, M, rb.G)


def test_release_angle_root_agrees_with_the_bisection_to_round_off():
    """The release angle is found by Brent's method (~10 residual evaluations instead of the
    bisection's ~55, each a string-stretch solve): the Dottie number cos x = x to 1 ulp, and
    the release residual's root within 1e-15 relative of the bisection to the last bit, from
    a slow 0.01 m/s release to 4 m/s near the 90 deg limit."""
    import math

    from stokes_cradle.scenes import rig_builder as rb

    assert rb.brent_root(lambda x: math.cos(x) - x, 0.0, 1.0) == pytest.approx(0.7390851332151607, rel=2.3e-16)
    L, k, n, s, M, g = 1.0, 1200.0, 2, rb.PIVOT_HALF_SPACING, 0.067, rb.G
    for v in (0.01, 0.3, 1.38, 2.0, 4.0):
        phi, _, d_b = rb.release_angle(L, k, n, s, M, g, v)
        h_b, e_b = rb.arm(d_b, s), d_b - L

        def residual(p):
            d_r = rb.stretched_length(L, k, n, s, M * g * math.cos(p))
            return M * g * (h_b - rb.arm(d_r, s) * math.cos(p)) + n * 0.5 * k * ((d_r - L) ** 2 - e_b * e_b) - 0.5 * M * v * v

        assert phi == pytest.approx(rb.bisect_root(residual, 0.0, rb.PHI_MAX), rel=1e-15, abs=0.0)


def test_the_rig_numerics_agree_with_scipy():
    """scenes/roots.py keeps its own root finders and K(m) (scipy.optimize/special cost more
    import time than a whole rig run): they agree with scipy.optimize.brentq at its tightest
    tolerance and scipy.special.ellipk.  Tolerances: the roots to 4 ulp (brentq stops within
    4 eps relative, ours within 2 ulp, on either side of the root); K(m) to 2e-15 relative (AGM converged to 1e-16 in a and b, then
    pi/(2a): a few ulp) for m from 0 to 0.99, the release's m = sin^2(phi/2) <= 0.5."""
    import math

    from scipy.optimize import brentq
    from scipy.special import ellipk as scipy_ellipk

    from stokes_cradle.scenes import roots

    cases = [(lambda x: math.cos(x) - x, 0.0, 1.0), (lambda x: x ** 3 - 2.0, 0.0, 2.0),
             (lambda x: math.exp(x) - 10.0, 0.0, 5.0), (lambda x: math.tanh(50.0 * (x - 0.3)), 0.0, 1.0)]
    for f, a, b in cases:
        ref = brentq(f, a, b, xtol=1e-300, rtol=8.9e-16, maxiter=500)  # its tightest: 4 eps
        for ours in (roots.brent_root(f, a, b), roots.bisect_root(f, a, b)):
            assert abs(ours - ref) <= 4 * math.ulp(ref), (ours, ref)
    for m in (0.0, 1e-8, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99):
        assert roots.ellipk(m) == pytest.approx(float(scipy_ellipk(m)), rel=2e-15, abs=0.0), m
