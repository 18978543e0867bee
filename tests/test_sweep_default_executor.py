"""The default executor (runners/sweep/executors.py make_executor): threads for a sweep whose
engines all step with the GIL released (MuJoCo on the compiled loop), the pool otherwise;
either way the same rows, bit for bit, as the pool's."""
import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines.native.loader import mujoco_status
from stokes_cradle.runners.sweep.executors import steps_without_the_gil
from stokes_cradle.runners.sweep.table import comparable

VARY = ["v_imp=0.5:1.5:3", "mu=5,30"]


def test_which_engines_step_without_the_gil():
    compiled = mujoco_status()[0]
    assert steps_without_the_gil(("mujoco",)) is compiled
    assert not steps_without_the_gil(("mujoco",), kernel="python")
    assert not steps_without_the_gil(("theory", "mujoco"))
    assert not steps_without_the_gil(("pybullet",))
    assert not steps_without_the_gil(())


@pytest.mark.skipif(not mujoco_status()[0], reason="the compiled MuJoCo loop is not built here")
def test_a_mujoco_sweep_runs_on_threads_by_default_with_the_pools_rows():
    kw = dict(engine="mujoco", preset="hmu_cs_tk", workers=2, verify=False)
    default = sc.sweep("stokes-cradle", VARY, **kw)
    pool = sc.sweep("stokes-cradle", VARY, executor="pool", **kw)
    assert "on threads (2 workers)" in default.attrs["report"][0]
    assert "on pool (2 workers)" in pool.attrs["report"][0]
    assert comparable(default).equals(comparable(pool))


def test_a_sweep_with_the_python_loop_or_another_engine_keeps_the_pool():
    python = sc.sweep("stokes-cradle", VARY[:1], engine="mujoco", preset="hmu_cs_tk", workers=2, verify=False,
                      kernel="python")
    mixed = sc.sweep("stokes-cradle", VARY[:1], engine="theory,mujoco", preset="hmu_cs_tk", workers=2, verify=False)
    assert "on pool (2 workers)" in python.attrs["report"][0]
    assert "on pool (2 workers)" in mixed.attrs["report"][0]
