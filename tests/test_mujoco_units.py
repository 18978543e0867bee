"""MuJoCo model units for tiny spheres (scenes/mujoco_builder.py ``model_units``).

The Fig. 6.3 glass beads (R = 100 um) are built in scaled units because MuJoCo refuses
inertias below mjMINVAL = 1e-15.  MuJoCo also flags |qpos|, |qvel|, |qacc| > mjMAXVAL = 1e10
(mujoco.h ``mju_isBad``) as unstable and resets; with time left in seconds the St_n ~ 0.1
impacts (~1e7 m/s^2, ~1e10 rad/s^2 spin-up by the tangential lubrication) went over it.
The time unit t_u = l_u/(1 m/s) keeps the model accelerations small; the stepper converts
everything back to SI, so MuJoCo and PyBullet (SI) integrate the same equations.
"""
import numpy as np
import pytest

from stokes_cradle.runners.rig.dt_policy import fixed
from stokes_cradle.runners.engines.mujoco import MujocoStepper
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.runners.record.runlog import RunLog
from stokes_cradle.runners.bench.step_cost import measure_step_cost
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig, model_units
from stokes_cradle.scenes.rig_builder import rig_from_spec


def test_units_of_the_glass_beads_and_of_ordinary_rigs():
    lu, mu, tu = model_units(rig_from_spec(resolve("oblique-free", "fig6.3")))
    assert (lu, mu, tu) == (1e-4, 1e-8, 1e-4)  # velocity unit lu/tu = 1 m/s
    assert "time 0.0001 s" in mjcf_from_rig(rig_from_spec(resolve("oblique-free", "fig6.3")))
    assert model_units(rig_from_spec(resolve("stokes-cradle"))) == (1.0, 1.0, 1.0)


@pytest.mark.parametrize("St,theta0", [(0.1, 30.0), (0.1, 60.0), (0.2, 30.0), (0.2, 0.0)])
def test_fig63_free_collision_runs_on_mujoco_and_matches_pybullet(St, theta0):
    """The Fig. 6.3 free collision at St_n ~ 0.1-0.2 (MuJoCo used to abort with 'huge value
    in QACC' at three of these four points): same outcome and step count as PyBullet,
    post-collision velocities within 0.5 % of the impact speed (measured: 1e-13)."""
    spec = resolve("oblique-free", "fig6.3", {"St": St, "theta0": theta0})
    peak = [0.0]
    orig = MujocoStepper.step

    def step(self, dt):  # record the model-unit accelerations MuJoCo checks
        orig(self, dt)
        peak[0] = max(peak[0], float(np.abs(self.data.qacc).max()))

    MujocoStepper.step = step
    try:
        a = run(spec, engine="mujoco", kernel="python")  # the Python loop calls the patched step
    finally:
        MujocoStepper.step = orig
    b = run(spec, engine="pybullet")
    assert a.outcome == b.outcome and a.steps == b.steps
    assert a.sim_time == pytest.approx(b.sim_time, rel=1e-12)
    v_ref = float(spec.v_imp)
    for k in b.velocities:
        for ca, cb in zip(a.velocities[k], b.velocities[k]):
            assert abs(ca - cb) <= 5e-3 * v_ref, (k, a.velocities[k], b.velocities[k])
    assert a.restitution["12"]["e_n"] == pytest.approx(b.restitution["12"]["e_n"], rel=5e-3, abs=1e-12)
    assert peak[0] < 1e7  # far below mjMAXVAL = 1e10 in model units


# ---------------------------------------------------------------- the per-step path
# (runners/rig/run_loop.py's free-flight fast path and runners/bench/step_cost.py; kept here with the
# other MuJoCo-stepper checks of this change)
class _Watching(RunLog):
    """A RunLog that records nothing: the loop then takes its logging path, which never
    uses the free-flight fast path - the reference the fast path must reproduce."""


def _record(r):
    return (r.outcome, r.steps, r.sim_time, r.velocities, r.restitution, r.numbers,
            [(e["t"], e["pair"], e["event"], e["detail"]) for e in r.events], r.extra["pairs"])


@pytest.mark.parametrize("scene,preset,over,engine,settings", [
    ("wet-pair", "fig6.2", {"v_imp": 0.8}, "mujoco", None),
    ("wet-pair", "fig6.2", {"v_imp": 0.8}, "pybullet", None),
    ("newtons-cradle", None, {"law": "hertz"}, "mujoco", None),
    ("newtons-cradle", None, {"law": "hard"}, "mujoco", None),
    ("oblique-pendulum", "fig6.2", {"theta0": 30.0}, "mujoco", None),
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2}, "mujoco", None),
    ("wet-pair", "fig6.2", {"v_imp": 0.3}, "mujoco", fixed(1e-4)),
])
def test_free_flight_fast_path_changes_nothing(scene, preset, over, engine, settings):
    """Release runs coast through the pendulum swing (hundreds of coarse steps with no pair
    in range) on the fast path; every recorded number is bit-identical to the full loop's."""
    spec = resolve(scene, preset, over)
    fast = run(spec, engine=engine, settings=settings)
    full = run(spec, engine=engine, settings=settings, log=_Watching())
    assert _record(fast) == _record(full)


def test_measure_step_cost_side_by_side():
    spec = resolve("wet-pair", "fig6.2", {"v_imp": 0.8})
    r = measure_step_cost(spec, "mujoco", n=1)
    res = run(spec, "mujoco")
    # the bench counts engine steps: the accepted ones and the retries that located events
    assert r["steps"] == res.steps + res.extra["event_trials"] and r["coast_steps"] > 0.8 * r["steps"] - 100
    # structure only: speed figures belong to `cradle bench`, never to a timed assertion
    assert r["bare_us"] > 0 and r["injected_us"] > 0 and r["ratio"] == pytest.approx(r["injected_us"] / r["bare_us"])
    assert {"state", "kinematics", "transitions", "dt", "forces", "push", "step", "loop"} <= set(r["phases_us"])
    r = measure_step_cost(resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2, "start": "contact"}), "pybullet", n=1)
    assert r["coast_steps"] == 0 and r["steps"] > 100


def test_inlined_pair_kinematics_equal_the_reference_bit_for_bit():
    """PairPhysics.kinematics inlines stokes_cradle.forces.geometry.pair_kinematics with the same
    arithmetic: x, n and v_n identical (==), u_t too on pairs that use it (tangential)."""
    import random

    from stokes_cradle.forces.geometry import pair_kinematics
    from stokes_cradle.runners.rig.pair_physics import PairPhysics
    from stokes_cradle.runners.rig.pair_model import pair_models
    from stokes_cradle.runners.engines.stepper import BodyState

    rnd = random.Random(7)
    for scene, preset in (("oblique-pendulum", "fig6.2"), ("stokes-cradle", None)):
        spec = resolve(scene, preset)
        rig = rig_from_spec(spec)
        models = pair_models(spec, rig)
        phys = PairPhysics(models, len(rig.spheres), [s.mass for s in rig.spheres],
                           [s.inertia for s in rig.spheres], 1.0)
        for _ in range(50):
            def vecs(scale):
                return [tuple(rnd.uniform(-scale, scale) for _ in range(3)) for _ in rig.spheres]
            st = BodyState(0.0, [tuple(c + d for c, d in zip(s.position, e)) for s, e in zip(rig.spheres, vecs(1e-3))],
                           vecs(1.0), vecs(50.0))
            for pm, (x, n, v, u_t) in zip(models, phys.kinematics(st)):
                i, j = pm.i, pm.j
                ref = pair_kinematics(st.positions[i], st.positions[j], st.velocities[i], st.velocities[j],
                                      st.angular_velocities[i], st.angular_velocities[j], pm.Ri, pm.Rj)
                assert (x, n, v) == ref[:3]
                assert u_t == (ref[3] if pm.tangential else None)
