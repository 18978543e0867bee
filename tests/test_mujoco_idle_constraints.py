"""MuJoCo's collision and constraint stages switched off where they can do nothing
(runners/engines/mujoco.py, ``constraint_free`` / ``skip_idle_constraints``): only on models
that can make no constraint row, and then every step is the same bit for bit."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines import mujoco as mj_engine
from stokes_cradle.runners.engines import stepper_cache
from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
from stokes_cradle.scenes.rig_builder import rig_from_spec

SCENES = [("stokes-cradle", "hmu_cs_tk"), ("newtons-cradle", None), ("wet-pair", None),
          ("oblique-pendulum", None), ("oblique-free", None)]


def _model(scene, preset=None, native=False, **values):
    spec = sc.resolve(scene, preset, **values)
    return mujoco.MjModel.from_xml_string(mjcf_from_rig(rig_from_spec(spec), native_contacts=native, spec=spec))


@pytest.mark.parametrize("scene,preset", SCENES)
def test_every_scenes_rig_is_constraint_free(scene, preset):
    """The scenes' rigs: sphere contacts off, strings as passive tendon springs, no limit."""
    assert mj_engine.constraint_free(_model(scene, preset))


def test_native_contacts_and_constraints_keep_their_stages():
    """MuJoCo's own contacts (the baseline), an equality, a joint limit, a friction loss, a
    capstan: each can make a constraint row, so the stages stay on."""
    assert not mj_engine.constraint_free(_model("newtons-cradle", native=True))
    variants = {
        "limit": '<mujoco><worldbody><body><joint type="hinge" range="-1 1"/><geom size="0.1" contype="0" '
                 'conaffinity="0"/></body></worldbody></mujoco>',
        "frictionloss": '<mujoco><worldbody><body><joint type="hinge" frictionloss="0.1"/><geom size="0.1" '
                        'contype="0" conaffinity="0"/></body></worldbody></mujoco>',
        "contact": '<mujoco><worldbody><geom type="plane" size="1 1 0.1"/><body pos="0 0 1"><freejoint/>'
                   '<geom size="0.1"/></body></worldbody></mujoco>',
        "equality": '<mujoco><worldbody><body name="a"><freejoint/><geom size="0.1" contype="0" conaffinity="0"/>'
                    '</body></worldbody><equality><weld body1="a"/></equality></mujoco>',
        # a tendon path point's capstan friction: a constraint row of its own (mjCNSTR_FRICTION_CAPSTAN)
        "capstan": '<mujoco><worldbody><site name="a" pos="-0.5 0 1"/><site name="mid" pos="0 0 1.2"/>'
                   '<body pos="0 0 0.5"><freejoint/><geom size="0.1" contype="0" conaffinity="0" mass="1"/>'
                   '<site name="s"/></body></worldbody><tendon><spatial stiffness="100" springlength="0.5">'
                   '<site site="a"/><site site="mid" capstan="0.5"/><site site="s"/></spatial></tendon></mujoco>',
    }
    for name, xml in variants.items():
        m = mujoco.MjModel.from_xml_string(xml)
        assert not mj_engine.constraint_free(m), name
        assert not mj_engine.skip_idle_constraints(m) and m.opt.disableflags == 0, name


@pytest.mark.parametrize("scene,preset", SCENES[:3])
def test_stepping_with_the_stages_off_is_the_same_bit_for_bit(scene, preset):
    """The model alone under the same applied forces (a push on every sphere, changing each
    step, large enough to stretch the strings): 4000 steps with the stages on and off give
    the same state to the last bit (nefc = 0 either way: qacc = qacc_smooth)."""
    states = []
    for skip in (False, True):
        m = _model(scene, preset)
        if skip:
            assert mj_engine.skip_idle_constraints(m)
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        rng = np.random.default_rng(7)
        for _ in range(4000):
            d.xfrc_applied[1:, :3] = rng.normal(0.0, 0.5, (m.nbody - 1, 3))
            mujoco.mj_step(m, d)
        assert d.nefc == 0
        states.append(np.concatenate([d.qpos, d.qvel, d.qacc]).tobytes())
    assert states[0] == states[1]


@pytest.mark.parametrize("scene,values", [("stokes-cradle", dict(preset="hmu_cs_tk", v_imp=1.28)),
                                          ("newtons-cradle", {}), ("oblique-pendulum", {})])
def test_whole_runs_are_the_same_with_the_stages_on(scene, values, monkeypatch):
    """A verified run (compiled loop) with the stages skipped, as shipped, against the same
    run with them on: the same record but the wall times."""
    records = []
    for skip in (True, False):
        stepper_cache.clear()  # a pooled stepper keeps the model it was built with
        if not skip:
            monkeypatch.setattr(mj_engine, "skip_idle_constraints", lambda model: False)
            assert not mj_engine.MujocoStepper(rig_from_spec(sc.resolve("wet-pair"))).idle_constraints_skipped
        r = sc.run(scene, engine="mujoco", **values)
        d = r.to_dict()
        d.pop("wall_s", None)
        d["accuracy"].pop("cost", None)
        for level in d["accuracy"].get("levels", []):
            level.pop("wall_s", None)
        records.append(repr(d))
    stepper_cache.clear()
    assert records[0] == records[1]


def test_a_stepper_says_whether_it_skipped_them():
    spec = sc.resolve("wet-pair")
    assert mj_engine.MujocoStepper(rig_from_spec(spec)).idle_constraints_skipped
    assert not mj_engine.MujocoStepper(rig_from_spec(spec), native_contacts=True).idle_constraints_skipped
