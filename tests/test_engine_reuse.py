"""Engines reused between runs (issue 12 item 5; runners/engines/stepper_cache.py): a reset
stepper must give exactly what a fresh one gives, so a run stays a pure function of
(spec, engine, settings) whatever ran before it in the process.  Exact equality (==) on
every recorded number: the reset restores the same doubles, so there is nothing to
tolerate."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from stokes_cradle.runners.engines import stepper_cache
from stokes_cradle.runners.engines.mujoco import MujocoStepper
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec


def _record(r):
    return (r.outcome, r.steps, r.sim_time, r.velocities, r.restitution, r.numbers,
            [(e["t"], e["pair"], e["event"], e["detail"]) for e in r.events], r.extra["pairs"])


def _model_arrays(m):
    out = {}
    for name in dir(m):
        if not name.startswith("_"):
            v = getattr(m, name)
            if isinstance(v, np.ndarray):
                out[name] = v.copy()
    out["opt.timestep"] = np.array(m.opt.timestep)
    return out


# two specs of one geometry (the striker's pivots and start differ with the speed or angle)
PAIRS = [
    ("stokes-cradle", None, {"v_imp": 1.0}, {"v_imp": 1.6}),
    ("oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0}, {"St": 0.3, "theta0": 50.0}),  # scaled model units
    ("oblique-pendulum", "fig6.2", {"theta0": 10.0}, {"theta0": 45.0, "St": 1.2}),
    ("newtons-cradle", None, {"v_imp": 0.3}, {"v_imp": 0.7}),
]


@pytest.mark.parametrize("scene,preset,a,b", PAIRS)
def test_reset_model_equals_a_fresh_compile(scene, preset, a, b):
    """Build for A, use it, reset to B: every array of the mjModel (and opt.timestep)
    equals a fresh compile of B - only the viewer statistic stat.center, not an array of the
    model and never read by the physics, keeps A's value - and the data after the reset
    equals the fresh build's."""
    ra, rb = rig_from_spec(resolve(scene, preset, a)), rig_from_spec(resolve(scene, preset, b))
    assert stepper_cache.mujoco_key(ra, False) == stepper_cache.mujoco_key(rb, False)
    s, fresh = MujocoStepper(ra), MujocoStepper(rb)
    s.step(1e-4)  # a used stepper
    s.reset(rb)
    A, B = _model_arrays(s.model), _model_arrays(fresh.model)
    assert set(A) == set(B)
    assert [k for k in B if not np.array_equal(A[k], B[k])] == []
    for name in ("qpos", "qvel", "qacc", "xpos", "xfrc_applied", "ten_length", "qfrc_passive"):
        assert np.array_equal(getattr(s.data, name), getattr(fresh.data, name)), name
    assert s.data.time == fresh.data.time == 0.0
    assert s.state() == fresh.state()
    s.destroy(), fresh.destroy()


@pytest.mark.parametrize("engine", ["mujoco", "pybullet", "mujoco-native", "pybullet-native"])
def test_a_reused_engine_gives_the_fresh_result(engine):
    """A (fresh), B (A's stepper reset), A again (reset once more): the second A equals the
    first bit for bit, and B equals B run on a fresh stepper."""
    scene, over_a, over_b = "wet-pair", {"v_imp": 0.8, "start": "contact"}, {"v_imp": 0.3, "start": "contact"}
    if engine.endswith("native"):
        scene, over_a, over_b = "newtons-cradle", {"v_imp": 0.3}, {"v_imp": 0.6}
    spec_a, spec_b = resolve(scene, "fig6.2" if scene == "wet-pair" else None, over_a), \
        resolve(scene, "fig6.2" if scene == "wet-pair" else None, over_b)
    stepper_cache.clear()
    first = run(spec_a, engine)
    assert stepper_cache.idle_count() == 1
    b_reused = run(spec_b, engine)
    again = run(spec_a, engine)
    assert stepper_cache.idle_count() == 1  # one stepper served all three runs
    stepper_cache.clear()
    b_fresh = run(spec_b, engine)
    stepper_cache.clear()
    assert _record(again) == _record(first)
    assert _record(b_reused) == _record(b_fresh)


def test_pool_hands_a_stepper_to_one_run_at_a_time():
    """Two steppers of one geometry checked out together are distinct objects; both go
    back; the pool never keeps more than CAPACITY."""
    stepper_cache.clear()
    rig = rig_from_spec(resolve("wet-pair", "fig6.2", {"start": "contact"}))
    a = stepper_cache.acquire("mujoco", rig, False)
    b = stepper_cache.acquire("mujoco", rig, False)
    assert a is not b
    a.close(), b.close()
    assert stepper_cache.idle_count() == 2
    c = stepper_cache.acquire("mujoco", rig, False)
    assert c is b  # the most recently returned
    c.close()
    many = [stepper_cache.acquire("mujoco", rig, False) for _ in range(stepper_cache.CAPACITY + 2)]
    for s in many:
        s.close()
    assert stepper_cache.idle_count() == stepper_cache.CAPACITY
    stepper_cache.clear()
    assert stepper_cache.idle_count() == 0 and many[0].model is None  # destroyed
    assert mujoco.mj_version() > 0
