"""The compiled loop's kernels (runners/engines/native/cradle_kernels.c) against their Python
references, one by one, on random inputs across every branch (issue 12 item 4).

Tolerance 1e-12 relative, as the issue asks; the kernels restate the Python expressions
operand by operand with the same libm calls and no contraction (-ffp-contract=off), so
they are in fact equal to the last bit (asserted: ==).  The exact-decay lubrication and
coupled decay of before wt-i9a's staggered films are no longer in the Python loop; their C
restatement and its tests are in the history (commit b03c989), and phase 2 restates the
staggered scheme instead (docs/compiled-loop.md)."""
from __future__ import annotations

import ctypes as C
import math
import random

import numpy as np
import pytest

from stokes_cradle.forces.dry import DRY_LAWS
from stokes_cradle.runners.engines.native import layout, loader
from stokes_cradle.runners.rig import capillary, film, lubrication, tangential
from stokes_cradle.runners.rig.film import FilmStates
from stokes_cradle.runners.rig.pair_model import pair_models
from stokes_cradle.runners.rig.pair_physics import PairPhysics, PairRuntime
from stokes_cradle.runners.engines.stepper import BodyState
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec

LIB = loader.library()
if LIB is None:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled loop unavailable: {loader.kernel_status()[1]}", allow_module_level=True)

D3 = C.c_double * 3


def _models(scene, preset=None, **over):
    spec = resolve(scene, preset, over)
    rig = rig_from_spec(spec)
    return pair_models(spec, rig), rig


def _same(a, b):
    """Equal to the bit, which also satisfies the issue's 1e-12 relative."""
    assert a == b or (math.isnan(a) and math.isnan(b)), (a, b)


def test_decay_and_film_integrals():
    rnd = random.Random(1)
    models, _ = _models("stokes-cradle", "hmu_cs_tk")
    for pm in models:
        X = pm.x_max
        for _ in range(3000):
            x = X * 10 ** rnd.uniform(-3, 0.3)  # inside and outside the film
            v = rnd.choice([-1, 1]) * 10 ** rnd.uniform(-6, 0.5)
            dt = 10 ** rnd.uniform(-8, -3)
            c = lubrication._PI6 * pm.mu * pm.a * pm.a / x
            _same(LIB.cr_decay_impulse(c, v, pm.m, dt), lubrication.decay_impulse(c, v, pm.m, dt))
            x1 = x * rnd.uniform(0.1, 1.0)
            _same(LIB.cr_film_integral(x1, x, X), lubrication.film_integral(x1, x, X))
            _same(LIB.cr_lub_integral(x1, x, X), lubrication.lub_integral(x1, x, X))


def test_bridge_force():
    rnd = random.Random(2)
    models, _ = _models("oblique-free", "fig6.3")
    pm = models[0]
    for published in (False, True):
        pc = layout.pack_pair(pm, None)
        pc.published_capillary = published
        pm_ = pm.__class__(**{**pm.__dict__, "published_capillary": published})
        for _ in range(2000):
            x = pm.x_rupture * rnd.uniform(-0.1, 1.2)
            _same(LIB.cr_bridge_force(C.byref(pc), x), capillary.bridge_force(pm_, x))


@pytest.mark.parametrize("law", list(DRY_LAWS))
def test_dry_laws(law):
    """Every law of the registry, loading, unloading and reloading below xi_max."""
    rnd = random.Random(4)
    models, _ = _models("newtons-cradle", None, law=law)
    pm = models[0]
    dl = DRY_LAWS[law]
    pc = layout.pack_pair(pm, dl)
    scale = dl.overlap_scale(pm.law_params, 1.0)
    new = C.c_double()
    for _ in range(2000):
        xi = scale * rnd.uniform(-0.1, 2.0)
        dxi = rnd.uniform(-1, 1)
        state = (scale * rnd.uniform(0.0, 2.0),) if dl.history else ()
        if xi <= 0.0:
            continue
        F, st2 = dl.force(xi, dxi, state, pm.law_params)
        _same(LIB.cr_dry_force(C.byref(pc), xi, dxi, state[0] if state else 0.0, C.byref(new)), F)
        if dl.history:
            _same(new.value, st2[0])


@pytest.mark.parametrize("form,elastic", [("exact", True), ("small_gap", True), ("exact", False)])
def test_rebound_gap_and_lub_stops(form, elastic):
    rnd = random.Random(5)
    models, _ = _models("wet-pair", "fig6.2", x_gt_form=form, elastohydro=elastic)
    pm = models[0]
    pc = layout.pack_pair(pm, None)
    crit = C.c_int32()
    for _ in range(2000):
        v = rnd.choice([-1, 1]) * 10 ** rnd.uniform(-6, 1)
        gap, name = film.rebound_gap(pm, v)
        _same(LIB.cr_rebound_gap(C.byref(pc), v, C.byref(crit)), gap)
        assert layout.CRITERIA[crit.value] == name
        x = pm.x_max * rnd.uniform(-0.1, 1.2)
        target = rnd.choice([None, x * rnd.uniform(0.0, 1.0)])
        speed = rnd.uniform(-0.5, 1.0)
        ref = FilmStates._lub_stops(pm, x, speed, target)
        assert bool(LIB.cr_lub_stops(C.byref(pc), x, speed, target is not None, target or 0.0)) == ref


@pytest.mark.parametrize("gap", ["frozen", "instantaneous"])
def test_tangential_lubrication_and_kinematics(gap):
    rnd = random.Random(6)
    spec = resolve("oblique-pendulum", "fig6.2", {"tangential_gap": gap})
    rig = rig_from_spec(spec)
    models = pair_models(spec, rig)
    pm = models[0]
    pc = layout.pack_pair(pm, None)
    crt = layout.Rt()
    phys = PairPhysics(models, 2, [s.mass for s in rig.spheres], [s.inertia for s in rig.spheres], 1.0)
    run = layout.Run()
    run.n_bodies, run.n_pairs = 2, 1
    run.pair[0] = pc
    for _ in range(1000):
        x = pm.x_max * rnd.uniform(1e-3, 1.3)
        n = np.array([rnd.uniform(-1, 1) for _ in range(3)])
        n = tuple(n / np.linalg.norm(n))
        u_t = tuple(rnd.uniform(-1, 1) for _ in range(3))
        dt = 10 ** rnd.uniform(-7, -3)
        out = [rnd.uniform(-1, 1) for _ in range(12)]
        cout = (C.c_double * 12)(*out)
        rt = PairRuntime()
        if rnd.random() < 0.7:  # the last step's slip record (the drive term), or none
            rt.slip = (tuple(rnd.uniform(-1, 1) for _ in range(3)), tuple(rnd.uniform(-1e-6, 1e-6) for _ in range(3)),
                       rnd.uniform(10, 1e3), 10 ** rnd.uniform(-7, -3))
        layout.pack_rt(rt, crt)
        Ft_i = tangential.tangential_lubrication(pm, rt, x, n, u_t, dt, 1.0 / dt, out, 0, 6)
        LIB.cr_tangential_lubrication(C.byref(pc), C.byref(crt), x, D3(*n), D3(*u_t), dt, 1.0 / dt, cout, 0, 6)
        assert list(cout) == out
        back = PairRuntime()
        layout.unpack_rt(crt, back, False, True)
        assert (back.slip, back.Ft_i) == (rt.slip, Ft_i)
        if x < pm.x_tangential:
            _same(crt.F_t, rt.F_t)
        # kinematics of random states near film contact
        st = BodyState(0.0, [tuple(c + rnd.uniform(-1e-3, 1e-3) for c in s.position) for s in rig.spheres],
                       [tuple(rnd.uniform(-1, 1) for _ in range(3)) for _ in rig.spheres],
                       [tuple(rnd.uniform(-50, 50) for _ in range(3)) for _ in rig.spheres])
        cst = layout.State()
        for b in range(2):
            cst.pos[b][:], cst.vel[b][:], cst.ang[b][:] = st.positions[b], st.velocities[b], st.angular_velocities[b]
        kin = (layout.Kin * 1)()
        LIB.cr_kinematics(C.byref(run), C.byref(cst), kin)
        (x_, n_, v_, ut_), = phys.kinematics(st)
        assert (kin[0].x, tuple(kin[0].n), kin[0].v, tuple(kin[0].ut)) == (x_, n_, v_, ut_)
