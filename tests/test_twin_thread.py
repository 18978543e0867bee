"""The refined twin stepped on a second thread while level 0 runs
(runners/rig/twin_thread.py): the same runs as the sequential refine loop, so the same
answer and the same accuracy record bit for bit (walls aside), on MuJoCo with the compiled
loop; and when the early twin cannot be used (its smaller step cap binds), level 1 is run
again with the loop's own cap, again as the sequential loop runs it."""
from __future__ import annotations

import pytest

from stokes_cradle.runners.api import resolve
from stokes_cradle.runners.run_spec import execute
from stokes_cradle.runners.rig.dt_policy import NumericalSettings


def _without_walls(rec: dict) -> dict:
    rec = dict(rec)
    cost = dict(rec.pop("cost"))
    return {"record": rec, "cost": {k: v for k, v in cost.items() if "wall" not in k and k != "twin_thread"}}


def _same(a, b):
    assert a.velocities == b.velocities and a.restitution == b.restitution and a.outcome == b.outcome
    assert a.steps == b.steps and a.events == b.events
    assert _without_walls(a.accuracy) == _without_walls(b.accuracy)


@pytest.mark.parametrize("scene, preset, values", [
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.28}),  # near RNC -> FS: two levels
    ("oblique-pendulum", "fig6.2", {"theta0": 89.0, "St": 0.2}),  # grazing: refines to level 4 after the twin
])
def test_twin_on_a_thread_is_the_sequential_loop(scene, preset, values):
    spec = resolve(scene, preset, **values)
    seq = execute(spec, "mujoco")
    par = execute(spec, "mujoco", twin_thread=True)
    assert par.accuracy["cost"]["twin_thread"] is True and seq.accuracy["cost"]["twin_thread"] is False
    _same(seq, par)
    assert len(par.accuracy["levels"]) >= 2


def test_an_early_twin_whose_cap_binds_is_run_again():
    """max_steps 1000 and a 1800-step budget: the early twin may take 1800 - 1000 = 800
    steps, level 1 of the wet pair takes ~1140, so it is run again with the loop's cap
    (1800 less level 0's ~570 steps), which it meets: the sequential loop's answer."""
    spec = resolve("wet-pair", None, St=2.0)
    settings = NumericalSettings(max_steps=1000)
    seq = execute(spec, "mujoco", settings, budget="levels=1,steps=1800")
    par = execute(spec, "mujoco", settings, budget="levels=1,steps=1800", twin_thread=True)
    assert par.accuracy["cost"]["twin_thread"] is False
    assert seq.accuracy["levels"][1]["steps"] > 800
    _same(seq, par)
