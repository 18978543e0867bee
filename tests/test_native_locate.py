"""The located step inside the compiled loop (MuJoCo; runners/engines/native/cradle_locate.c)
against the Python loop's EventGuards.locate, whole runs.

A step that would cross an event is retried shorter by the Illinois regula falsi of
runners/rig/events.py.  On MuJoCo the compiled loop now does that itself, with the same trial
sequence and arithmetic, instead of handing the iteration back to Python ('crossed').  The
two loops restate the same arithmetic operation by operation, so this file asserts ``==``
(bit for bit) on the whole result: outcome, step count, simulated time, velocities,
restitution, every event (time and text), the per-pair records and the cost of locating
(event_trials, events_located, events_unlocated); and that every located step of the
compiled run was located in C (``extra['kernel']['located_steps']``), so that no
'crossed' hand-back remains on these runs.  PyBullet (stepped from Python) still hands the
crossed step back: the same answer, none located in C."""
from __future__ import annotations

import pytest

from stokes_cradle.runners.engines.native import loader
from stokes_cradle.runners.rig.dt_policy import NumericalSettings, fixed
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.scenes.catalog import resolve
from run_record import run_record

if not loader.mujoco_status()[0]:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled MuJoCo loop unavailable: {loader.mujoco_status()[1]}", allow_module_level=True)



def _located(r) -> int:
    return r.extra["events_located"] + r.extra["events_unlocated"]


# (scene, preset, values, settings): each has located steps on MuJoCo (measured counts in the comments)
CASES = {
    # Stokes's cradle presets through their transitions, several impact speeds (1-3 located steps)
    "stokes-hmu_cs_tk-0.8": ("stokes-cradle", "hmu_cs_tk", {"v_imp": 0.8}, None),
    "stokes-hmu_cs_tk-1.38": ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38}, None),
    "stokes-hmu_cs_tk-2.5": ("stokes-cradle", "hmu_cs_tk", {"v_imp": 2.5}, None),
    "stokes-hmu_ss_tk-1.0": ("stokes-cradle", "hmu_ss_tk", {"v_imp": 1.0}, None),  # 11 trials for one event
    "stokes-lmu_cs_tn-0.52": ("stokes-cradle", "lmu_cs_tn", {"v_imp": 0.52}, None),
    # a wet pair on the strings, and landing on its rebound gap with coarse fixed steps (14 trials, 2 located)
    "wet-pair-0.5": ("wet-pair", None, {"v_imp": 0.5}, None),
    "wet-pair-fixed": ("wet-pair", "fig6.2", {"strings": False, "v_imp": 1.0}, fixed(2e-4)),
    # dry touches of Newton's cradle (the touch guard's band); from contact on coarse fixed
    # steps, located at iterations where contacts start and end (the events fired first)
    "newtons-cradle": ("newtons-cradle", None, {}, None),
    "newtons-cradle-contact-fixed": ("newtons-cradle", None, {"law": "hertz", "start": "contact"}, fixed(3e-5)),
    # coarse fixed steps from film contact: a step located at the iteration of a rebound
    # impulse (its trials hold the impulse and start from the post-impulse speeds)
    "stokes-hmu_ss_tn-2.0-contact-fixed": ("stokes-cradle", "hmu_ss_tn", {"v_imp": 2.0, "start": "contact"}, fixed(3e-5)),
    # the narrowest event band allowed: two events the root finder gives up on, one of them
    # retried at its longest trial that crossed nothing ('safe': 41 trials, measured)
    "stokes-hmu_cs_tn-2.5-narrow": ("stokes-cradle", "hmu_cs_tn", {"v_imp": 2.5}, NumericalSettings(event_tolerance=1e-8)),
    # oblique pairs that stick and turn (SRS): the approach's film contact located in C (1
    # located step, measured), then the turning pair handed back ('unsupported': its phase
    # runs in Python), and the answer still the Python loop's to the bit
    "oblique-85-tight-band": ("oblique-pendulum", "fig6.2", {"theta0": 85}, NumericalSettings(event_tolerance=1e-8)),
    "oblique-70-fixed": ("oblique-pendulum", "fig6.2", {"theta0": 70}, fixed(3e-5)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_located_in_c_as_in_python(name):
    scene, preset, values, settings = CASES[name]
    spec = resolve(scene, preset, values)
    a = run(spec, "mujoco", settings, kernel="python")
    b = run(spec, "mujoco", settings, kernel="compiled")
    assert a.extra["kernel"]["loop"] == "python" and b.extra["kernel"]["loop"] == "compiled"
    assert run_record(a) == run_record(b)
    assert _located(b) > 0
    assert b.extra["kernel"]["located_steps"] == _located(b)  # every one in C: no 'crossed' hand-back
    if name.endswith("narrow"):
        assert b.extra["events_unlocated"] >= 1


def test_pybullet_still_hands_the_crossed_step_back():
    """PyBullet is stepped from Python: the crossed step goes back to EventGuards.locate, the
    answer is the same bit for bit, and none was located in C."""
    spec = resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38})
    a = run(spec, "pybullet", kernel="python")
    b = run(spec, "pybullet", kernel="compiled")
    assert run_record(a) == run_record(b) and _located(b) > 0
    assert b.extra["kernel"]["located_steps"] == 0
