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

from runners.mujoco_stepper import MujocoStepper
from runners.run_loop import run
from scenes.catalog import resolve
from scenes.mujoco_builder import mjcf_from_rig, model_units
from scenes.rig_builder import rig_from_spec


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
        a = run(spec, engine="mujoco")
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
