"""The fired-event kernels of the compiled loop (runners/engines/native/cradle_fire.c) against
the Python code they restate, on random states across every branch (issue 22;
docs/compiled-loop.md, "events fired in C"): ``cr_fire_wet`` against
``FilmStates._wet`` and ``cr_fire_impulses`` against ``_resolve_simultaneous`` plus
``_chain``, the C events replayed by ``fired.replay``.  The whole-run comparisons
(tests/test_native_fire.py) meet only the branches a catalog scene reaches; these reach
the rest (a bridged rebound held together, a fresh collision after separation, a hard
pair's rebound after a neighbour's impulse, a jump through the film).  Equality is exact
(the C restates the Python expressions operand by operand, docs/compiled-loop.md)."""
from __future__ import annotations

import copy
import dataclasses
import ctypes as C
import math
import random
from types import SimpleNamespace

import pytest

from stokes_cradle.runners.engines.native import fired, layout, loader
from stokes_cradle.runners.engines.stepper import BodyState
from stokes_cradle.runners.rig.film import AGGLOMERATED, APPROACH, REBOUND, SEPARATED
from stokes_cradle.runners.rig.pair_model import pair_models
from stokes_cradle.runners.rig.pair_physics import PairPhysics, PairRuntime
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec

LIB = loader.library()
if LIB is None:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled loop unavailable: {loader.kernel_status()[1]}", allow_module_level=True)

_MEMO = ("rg", "rg_v")
_FILMS = (APPROACH, REBOUND, SEPARATED, AGGLOMERATED)


def _physics(scene, preset, head_on=False, **over):
    """The pair physics and a C run of a scene; ``head_on``: its pairs without tangential
    lubrication (the bridged pair of oblique-free as a head-on pair: no catalog scene has
    one, a scene file can)."""
    spec = resolve(scene, preset, over)
    rig = rig_from_spec(spec)
    models = pair_models(spec, rig, float(spec.v_imp))
    if head_on:
        models = [dataclasses.replace(pm, tangential=False) for pm in models]
    phys = PairPhysics(models, len(rig.spheres), [s.mass for s in rig.spheres], [s.inertia for s in rig.spheres],
                       float(spec.v_imp))
    run = layout.Run()
    run.n_bodies, run.n_pairs = len(rig.spheres), len(models)
    run.v_arrest, run.rebound_tolerance = phys.v_arrest, phys.rebound_tolerance
    for k, pm in enumerate(models):
        run.pair[k] = layout.pack_pair(pm, None)
    return phys, run


def _fields(rt):
    return {name: getattr(rt, name) for name in PairRuntime.__slots__ if name not in _MEMO}


def _unit(rnd):
    n = [rnd.gauss(0, 1) for _ in range(3)]
    s = math.sqrt(sum(c * c for c in n))
    return tuple(c / s for c in n)


def _state(rnd, run, n_bodies):
    U = [tuple(rnd.uniform(-1, 1) for _ in range(3)) for _ in range(n_bodies)]
    t = rnd.uniform(0.0, 1.0)
    run.st.t = t
    for b in range(n_bodies):
        run.st.vel[b][:] = U[b]
    return BodyState(t, [(0.0, 0.0, 0.0)] * n_bodies, U, [(0.0, 0.0, 0.0)] * n_bodies)


def _c_side(phys, run, rt_c, k):
    """The C runtime back as a PairRuntime (the fields a step may write, then the replay's)."""
    out = copy.copy(rt_c)
    layout.unpack_rt_struct(run.rt[k], out, "wet", False, False, True)
    return out


def _replay(phys, run, rts):
    rows = [list(run.ev[e]) for e in range(run.ev_n)]
    events = []
    fired.replay(rows, SimpleNamespace(models=phys.models, rt=rts), events)
    return [(e["pair"], e["event"], e["detail"]) for e in events]


@pytest.mark.parametrize("scene,preset,head_on", [("wet-pair", "fig6.2", False), ("stokes-cradle", "hmu_cs_tn", False),
                                                  ("stokes-cradle", "ch4_reduced_bridge", False),
                                                  ("oblique-free", "fig6.3", True)])
def test_fire_wet_against_film_wet(scene, preset, head_on):
    rnd = random.Random(22)
    phys, run = _physics(scene, preset, head_on)
    codes = set()
    for _ in range(4000):
        k = rnd.randrange(len(phys.models))
        pm = phys.models[k]
        st = _state(rnd, run, phys.n)
        rt = PairRuntime()
        rt.film = rnd.choice(_FILMS)
        rt.engaged = rnd.random() < 0.7
        rt.stuck = rt.film is AGGLOMERATED
        rt.g = rnd.uniform(-1e3, 1e3)
        x = pm.x_f * 10 ** rnd.uniform(-3.5, 0.15)
        rt.x_prev = x * rnd.choice([rnd.uniform(0.5, 1.5), rnd.uniform(1.0, 40.0)])
        rt.x = x
        rt.n_rebounds = rnd.randrange(3)
        v = rnd.choice([-1, 1]) * phys.v_arrest * 10 ** rnd.uniform(-2, 2.5)
        n = _unit(rnd)
        run.kin[k].x, run.kin[k].v = x, v
        run.kin[k].n[:] = n
        run.ev_n = 0
        run.rg_init = 0
        run.imp[k] = 0.0
        rt_py, rt_c = copy.copy(rt), copy.copy(rt)
        layout.pack_rt(rt_c, run.rt[k])
        events, impulses = [], [0.0] * len(phys.models)
        phys.jumped = False
        phys._wet(pm, rt_py, k, x, n, v, st.velocities, events, impulses, st.time, st)
        ok = LIB.cr_fire_wet(C.byref(run), k, x, v)
        assert bool(ok) == (rt_py.jump is None), (x, v, rt.film)  # a jump: handed back, Python fails the run
        if not ok:
            codes.add("jump")
            continue
        back = _c_side(phys, run, rt_c, k)
        rts = list(phys.rt)
        rts[k] = back
        assert _replay(phys, run, rts) == [(pm.name, kind, detail) for _, kind, detail in events]
        assert _fields(back) == _fields(rt_py)
        assert run.imp[k] == impulses[k]
        codes.update(int(run.ev[e][2]) for e in range(run.ev_n))
    expected = {1, 3, 4, 5, 6, 7, 8, 9, 10, "jump"} | ({2} if any(pm.bridge for pm in phys.models) else set())
    assert expected <= codes, sorted(map(str, codes))


@pytest.mark.parametrize("scene,preset,over", [("stokes-cradle", "hmu_cs_tk", {}),
                                               ("stokes-cradle", "ch4_reduced_bridge", {}),
                                               ("newtons-cradle", None, {"law": "hard"})])
def test_fire_impulses_against_chain(scene, preset, over):
    """Two pairs sharing the middle sphere: the simultaneous solve (with its active set),
    then the chain of rebounds after a neighbour's impulse, wet and hard."""
    rnd = random.Random(23)
    phys, run = _physics(scene, preset, **over)
    P = len(phys.models)
    seen = set()
    for _ in range(3000):
        st = _state(rnd, run, phys.n)
        kin = []
        rts = []
        for k, pm in enumerate(phys.models):
            x = (pm.x_f * 10 ** rnd.uniform(-3.5, 0.1)) if pm.kind == "wet" else rnd.uniform(-1e-6, 1e-6)
            n = (1.0, 0.0, 0.0) if rnd.random() < 0.5 else _unit(rnd)
            v = rnd.uniform(-2.0, 2.0)
            kin.append((x, n, v, None))
            run.kin[k].x, run.kin[k].v = x, v
            run.kin[k].n[:] = n
            rt = PairRuntime()
            rt.film = rnd.choice(_FILMS)
            rt.engaged = rnd.random() < 0.6
            rt.v_n = v
            rts.append(rt)
        impulses = [0.0] * P
        for k, pm in enumerate(phys.models):
            if rnd.random() < 0.6:
                impulses[k] = pm.m * (1.0 + pm.e_dry) * abs(kin[k][2])
        if not any(impulses):
            continue
        rt_py = [copy.copy(r) for r in rts]
        rt_c = [copy.copy(r) for r in rts]
        for k in range(P):
            layout.pack_rt(rt_c[k], run.rt[k])
            run.imp[k] = impulses[k]
        run.ev_n = 0
        run.rg_init = 0
        phys.rt = rt_py
        events, imp_py = [], list(impulses)
        try:
            phys._resolve_simultaneous(kin, imp_py, [k for k, J in enumerate(imp_py) if J])
            phys._chain(st.time, kin, st.velocities, events, imp_py)
        except RuntimeError:  # the chain did not settle: C hands back too
            assert not LIB.cr_fire_impulses(C.byref(run))
            continue
        assert LIB.cr_fire_impulses(C.byref(run))
        backs = []
        for k, pm in enumerate(phys.models):
            out = copy.copy(rt_c[k])
            layout.unpack_rt_struct(run.rt[k], out, pm.kind, False, False, pm.kind == "wet")
            backs.append(out)
        assert _replay(phys, run, backs) == [(name, kind, detail) for name, kind, detail in events]
        assert [run.imp[k] for k in range(P)] == imp_py
        assert [_fields(b) for b in backs] == [_fields(r) for r in rt_py]
        seen.update(int(run.ev[e][2]) for e in range(run.ev_n))
    assert seen == ({12} if over.get("law") == "hard" else {11})  # a rebound after a neighbour's impulse, drawn
