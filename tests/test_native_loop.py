"""The compiled loop against the Python loop, whole runs (issue 12 items 1-3; phase 2: the
compiled loop takes every quiet iteration - free flight, the films, dry contacts, turning
pairs in their rotating frame, the event guards of every step - and hands the events,
rebound impulses, located steps and the end of the run to the Python code).

The issue asks for the same events, step counts and velocities to 1e-9 relative; the two
loops restate the same arithmetic operation by operation (docs/compiled-loop.md), so they
agree exactly and this file asserts ``==`` on every quantity of the result: outcome, step
count, simulated time, velocities, restitution, numbers, every event (time and text), the
per-pair records, the dry contacts' durations and the cost of locating events.

The matrix: every scene at its defaults and every preset, and every hard case of
tests/test_hard_cases.py (tests/data/self_convergence_references.json: their specs and numerical
settings), both kernels on both engines, unverified (one run each); the verified path
(the refine loop, several levels) on a few hard cases; logged runs (every log.step and
log.event call); every dry law; the fixed policy; the unstable stops."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.run_spec import execute
from stokes_cradle.runners.engines.native import loader
from stokes_cradle.runners.record.runlog import RunLog
from stokes_cradle.runners.rig.dt_policy import NumericalSettings, fixed
from stokes_cradle.runners.errors import RunUnstable
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.scenes.catalog import SCENES, resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec
from run_record import run_record

if not loader.kernel_status()[0]:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled loop unavailable: {loader.kernel_status()[1]}", allow_module_level=True)

REFS = json.loads((Path(__file__).parent / "data" / "self_convergence_references.json").read_text())["cases"]



def _both(spec, engine, settings=None, **kw):
    a = run(spec, engine, settings, kernel="python", **kw)
    b = run(spec, engine, settings, kernel="compiled", **kw)
    assert a.extra["kernel"]["loop"] == "python" and b.extra["kernel"]["loop"] == "compiled"
    return a, b


SCENE_CASES = [(name, None) for name in SCENES] + [(name, p) for name, sd in SCENES.items() for p in sd.presets]


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("scene,preset", SCENE_CASES, ids=[f"{s}[{p or 'default'}]" for s, p in SCENE_CASES])
def test_every_scene_and_preset(scene, preset, engine):
    a, b = _both(resolve(scene, preset, {}), engine)
    assert run_record(a) == run_record(b)
    assert b.extra["kernel"]["compiled_steps"] >= 0.9 * b.steps  # the compiled loop took the run


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("name", list(REFS))
def test_every_hard_case(name, engine):
    """The hard cases at their specs and numerical settings, one run each way (unverified):
    the Stokes's cradle through its transitions (nearly simultaneous rebounds, located),
    the SRS pairs turning for 670 deg in their rotating frame, grazing impacts, 99 and
    1e-3 Pa s films, the strings cut."""
    case = REFS[name]
    spec = resolve(case["scene"], case["preset"], case["values"])
    settings = NumericalSettings(**case["numerics"]) if case.get("numerics") else None
    a, b = _both(spec, engine, settings)
    assert run_record(a) == run_record(b)


def _accuracy(r):
    a = dict(r.accuracy)
    a.pop("cost", None)  # walls
    return a


@pytest.mark.parametrize("case", [
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38}, {}),                  # converged at level 1
    ("oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0}, {"budget": "levels=2"}),
    ("newtons-cradle", None, {"law": "hertz", "v_imp": 0.6, "start": "contact"}, {"dt": 3e-5}),  # refines (coarsest stable step)
], ids=["stokes-1.38", "srs-free30", "hertz-fixed"])
def test_verified_runs(case):
    """The verified path (the run refined level by level until its twin agrees): every
    level's run is the same on both kernels, so the reported answer and its accuracy
    record are too (MuJoCo; PyBullet's kernel is the same C, tested unverified above)."""
    scene, preset, values, opts = case
    spec = resolve(scene, preset, values)
    settings = fixed(opts["dt"]) if "dt" in opts else None
    budget = opts.get("budget")
    a = execute(spec, "mujoco", settings, budget=budget, kernel="python")
    b = execute(spec, "mujoco", settings, budget=budget, kernel="compiled")
    assert run_record(a) == run_record(b) and _accuracy(a) == _accuracy(b)
    assert len(b.accuracy["levels"]) >= 2


class _Recording(RunLog):
    """Every call the run loop makes to its log, in order."""

    takes_spins = True

    def __init__(self):
        self.calls = []

    def step(self, t, positions, pairs, spins=None):
        self.calls.append(("step", t, [tuple(p) for p in positions], pairs, [tuple(w) for w in spins]))

    def event(self, t, pair, kind, detail=""):
        self.calls.append(("event", t, pair, kind, detail))


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("scene,preset,over", [
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38}),
    ("oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0}),  # bridge, rotating frame, scaled MuJoCo units
    ("newtons-cradle", None, {"law": "lsd"}),
])
def test_logged_runs(scene, preset, over, engine):
    """A logged run is compiled too: the log rows are buffered in C and handed to
    ``log.step`` in order, between the Python loop's ``log.event`` calls, with the same
    positions, spins and pair quantities (pressure, forces, turn) as the Python loop's."""
    spec = resolve(scene, preset, over)
    la, lb = _Recording(), _Recording()
    a = run(spec, engine, log=la, kernel="python")
    b = run(spec, engine, log=lb, kernel="compiled")
    assert run_record(a) == run_record(b) and b.extra["kernel"]["compiled_steps"] > 0.9 * b.steps
    assert len(la.calls) == len(lb.calls) > b.steps
    assert la.calls == lb.calls


@pytest.mark.parametrize("law", ["hertz", "lsd", "kk", "lh", "wbce", "wbve", "thornton"])
def test_every_dry_law(law):
    """Touching and gapped targets, every law (the history laws' release overlap, the
    dashpots' coupled half kicks), both engines."""
    for over in ({"law": law, "start": "contact"}, {"law": law, "gap_23": 1e-4}):
        for engine in ("mujoco", "pybullet"):
            a, b = _both(resolve("newtons-cradle", None, over), engine)
            assert run_record(a) == run_record(b)


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_fixed_policy(engine):
    for spec, dt in ((resolve("wet-pair", "fig6.2", {"v_imp": 0.3, "start": "contact"}), 2e-6),
                     (resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2, "start": "contact"}), 1e-6)):
        a, b = _both(spec, engine, fixed(dt))
        assert run_record(a) == run_record(b)


def test_unstable_stops_say_the_same():
    """A fixed step that jumps through the film with the event bands opened up (the Python
    code's diagnostic, at a state the compiled loop handed back) and MuJoCo resetting its
    data in a step the C driver took (the target starts beyond MuJoCo's 1e10 velocity
    limit): the same message, place and partial result."""
    release = resolve("wet-pair", "fig6.2", {})  # the swing: the compiled loop steps MuJoCo
    rig = rig_from_spec(release)
    far = dataclasses.replace(rig, spheres=(rig.spheres[0], dataclasses.replace(rig.spheres[1], velocity=(2e10, 0, 0))))
    spec = resolve("wet-pair", "fig6.2", {"v_imp": 1.0, "strings": False})  # (tests/test_engine_numerics.py)
    for kwargs, why in (({"settings": fixed(2e-4, event_tolerance=0.9)}, "jumped through the film"),
                        ({"rig": far}, "engine unstable: MuJoCo went unstable")):
        out = []
        for kernel in ("python", "compiled"):
            with pytest.raises(RunUnstable) as info:
                run(spec if "rig" not in kwargs else release, "mujoco", kernel=kernel, **kwargs)
            e = info.value
            out.append((str(e), e.where, run_record(e.result) if e.result.extra.get("pairs") else e.result.steps))
        assert why in out[0][0]
        assert out[0] == out[1]


def test_kernel_choice_and_its_record():
    """Default: compiled where built, the whole run (but the iterations Python takes);
    'python' on request; native engines: the Python loop, and an explicit 'compiled' there
    a one-line error naming why; a bad name: error."""
    r = sc.run("stokes-cradle", engine="mujoco", verify=False)
    k = r.extra["kernel"]
    assert k["loop"] == "compiled" and r.steps - 30 < k["compiled_steps"] <= r.steps
    assert sc.run("wet-pair", engine="pybullet", start="contact", kernel="python").extra["kernel"]["loop"] == "python"
    assert sc.run("newtons-cradle", engine="mujoco-native", start="contact").extra["kernel"]["loop"] == "python"
    with pytest.raises(sc.ParameterError, match="kernel=compiled"):
        sc.run("newtons-cradle", engine="mujoco-native", start="contact", kernel="compiled")
    with pytest.raises(sc.ParameterError, match="kernel='fast'"):
        sc.run("wet-pair", engine="mujoco", kernel="fast")
