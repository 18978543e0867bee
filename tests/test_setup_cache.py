"""What a sweep's points share of their set-up (docs/sweeps.md, "set-up shared between
points"): the pendulum geometry remembered by the rig builder, a pooled MuJoCo stepper
reset to the start it already holds without rewriting its model, the layout probe once per
stepper, the MJCF key by the rig's body tuples, the step budget's ceiling.  Each must leave
a run exactly what it is in a fresh process: whole RunResults compared with ``==`` (but
the wall time), as tests/test_engine_reuse.py does for the stepper pool - the same doubles
come out, so there is nothing to tolerate."""
from __future__ import annotations

import numpy as np
import pytest

from stokes_cradle.runners.engines import stepper_cache
from stokes_cradle.runners.engines.mujoco import MujocoStepper
from stokes_cradle.runners.rig.budget import minimum_steps
from stokes_cradle.runners.rig.dt_policy import NumericalSettings
from stokes_cradle.runners.rig.pair_model import pair_models
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.scenes import rig_builder
from stokes_cradle.scenes.catalog import resolve

# A and B differ in the film only (they share the geometry); C and D each have their own speed
POINTS = {"A": {"v_imp": 0.8, "mu": 10.0}, "B": {"v_imp": 0.8, "mu": 20.0},
          "C": {"v_imp": 1.3, "mu": 10.0}, "D": {"v_imp": 0.5, "mu": 25.0}}


def _spec(name):
    return resolve("stokes-cradle", "hmu_cs_tk", POINTS[name])


def _forget() -> None:
    """A fresh process's state of every set-up memo."""
    rig_builder.clear_memos()
    stepper_cache.clear()


def _record(result) -> dict:
    rec = result.to_dict()
    rec.pop("wall_s")
    return rec


def test_shared_setup_gives_a_fresh_runs_result():
    """Each point run after the others (A then B share the geometry, the reset skip and the
    probe; C, D and A again do not share with the run before them) equals the same point
    run with every memo forgotten first."""
    fresh = {}
    for name in POINTS:
        _forget()
        fresh[name] = _record(run(_spec(name), "mujoco"))
    _forget()
    for name in ("A", "B", "C", "D", "A", "B"):
        assert _record(run(_spec(name), "mujoco")) == fresh[name], name
    # the sharing is real: A and B get the same (frozen) bodies, C its own; each its own meta
    ra, rb, rc = (rig_builder.rig_from_spec(_spec(n)) for n in "ABC")
    assert ra.spheres is rb.spheres and ra.strings is rb.strings and ra.meta is not rb.meta
    assert ra.spheres is not rc.spheres
    assert fresh["A"] != fresh["B"] and fresh["A"] != fresh["C"]  # (the points are distinct runs)


def _model_arrays(m) -> dict:
    out = {name: getattr(m, name).copy() for name in dir(m)
           if not name.startswith("_") and isinstance(getattr(m, name), np.ndarray)}
    out["opt.timestep"] = np.array(m.opt.timestep)
    return out


def _same_model(a, b) -> list:
    A, B = _model_arrays(a), _model_arrays(b)
    return [k for k in B if not np.array_equal(A[k], B[k])]


def test_reset_to_the_same_start_leaves_a_fresh_compile():
    """A stepper used, then reset twice to one start (the second reset skips the writes and
    mj_setConst): its model equals a fresh compile's, its data the fresh build's; a model
    array changed by its holder after a reset is rewritten by the next one."""
    rig = rig_builder.rig_from_spec(_spec("A"))
    s, fresh = MujocoStepper(rig), MujocoStepper(rig)
    for _ in range(2):
        s.step(1e-4)
        s.step(3e-5)  # another timestep: the reset restores it
        s.reset(rig)
        assert _same_model(s.model, fresh.model) == []
        for name in ("qpos", "qvel", "qacc", "xpos", "xfrc_applied", "ten_length"):
            assert np.array_equal(getattr(s.data, name), getattr(fresh.data, name)), name
    s.model.qpos0[0] += 1e-3  # the model is public: someone wrote it
    s.model.key_qvel[0][0] = 0.25
    s.reset(rig)
    assert _same_model(s.model, fresh.model) == []
    assert np.array_equal(s.data.qpos, fresh.data.qpos) and np.array_equal(s.data.qvel, fresh.data.qvel)


@pytest.mark.parametrize("scene,preset,values,numerics", [
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.3, "mu": 30.0}, {}),
    ("stokes-cradle", None, {"v_imp": 1.6}, {"gap_fraction": 0.01}),
    ("wet-pair", None, {"v_imp": 0.05, "mu": 0.5, "start": "contact"}, {"dt_policy": "fixed", "dt": 1e-6}),
    ("oblique-free", "fig6.3", {"St": 0.3, "theta0": 40.0}, {"film_steps": 400}),
])
def test_budget_ceiling_is_an_upper_bound(scene, preset, values, numerics):
    """The budget check skips its bisection when the counts at the film distance's ceiling
    fit: those counts must be at least the lower bounds, phase by phase."""
    spec = resolve(scene, preset, values)
    rig = rig_builder.rig_from_spec(spec)
    models = pair_models(spec, rig)
    policy = numerics.pop("dt_policy", "adaptive")
    settings = NumericalSettings(policy=policy, **numerics)
    low = minimum_steps(spec, rig, models, settings, spec.v_imp)
    high = minimum_steps(spec, rig, models, settings, spec.v_imp, ceiling=True)
    assert low["film"] > 0.0 or scene == "oblique-free"
    for phase in ("swing", "film", "contact", "total"):
        assert high[phase] >= low[phase], phase


def test_resolve_parses_a_preset_changed_in_place_afresh(monkeypatch):
    """The parsed defaults and preset values are remembered per scene and preset; a preset
    changed in place is seen by the next resolve, and an override still wins."""
    from stokes_cradle.scenes.catalog import SCENES

    before = resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.8})
    preset = SCENES["stokes-cradle"].presets["hmu_cs_tk"]
    monkeypatch.setitem(preset, "x_b", "3e-6")  # a text: parsed like a preset's value
    changed = resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.8})
    assert changed["x_b"] == 3e-6 and before["x_b"] != 3e-6
    assert resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.8, "x_b": 2e-6})["x_b"] == 2e-6
    monkeypatch.undo()
    assert dict(resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.8}).values) == dict(before.values)
