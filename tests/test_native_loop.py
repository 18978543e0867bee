"""The compiled loop against the Python loop, whole runs (issue 12 items 3-5; phase 1: the
compiled loop takes what the Python loop coasts through, run_loop._coast, and hands every
other state, and the whole run once a pair engages, to the Python code).  The two must
agree exactly: the same steps, events (times and texts), film states, velocities and
restitution, bit for bit (==; the issue's 1e-9 is met with room).  Cases: release swings
and films of every scene family (the bridged Stokes's-cradle targets in their film from
the start, the scaled MuJoCo units of oblique-free, the strings of the oblique pendulum),
every dry law, the fixed dt policy, logged runs, and the two unstable stops (the film
jumped through, found by the Python code; MuJoCo resetting its data in a step C took)."""
from __future__ import annotations

import dataclasses

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines.native import driver, loader
from stokes_cradle.runners.record.runlog import RunLog
from stokes_cradle.runners.rig.dt_policy import fixed
from stokes_cradle.runners.rig.run_loop import RunUnstable, run
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec

if not loader.kernel_status()[0]:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled loop unavailable: {loader.kernel_status()[1]}", allow_module_level=True)


def _record(r):
    return (r.outcome, r.steps, r.sim_time, r.velocities, r.restitution, r.numbers,
            [(e["t"], e["pair"], e["event"], e["detail"]) for e in r.events], r.extra["pairs"])


CASES = [
    ("wet-pair", "fig6.2", {"v_imp": 0.8}, None),                     # release swing + film, bounce
    ("wet-pair", "fig6.2", {"v_imp": 0.3, "start": "contact"}, None),  # stick
    ("wet-pair", "fig6.2", {"v_imp": 0.5, "strings": False}, None),   # free pair
    ("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2}, None),              # both films, coupled decay
    ("stokes-cradle", "lmu_ss_tk", {"v_imp": 1.0, "start": "contact"}, None),
    ("newtons-cradle", None, {"law": "hard"}, None),
    ("oblique-pendulum", "fig6.2", {"theta0": 30.0}, None),            # strings, turning pair
    ("oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0}, None),     # bridge, scaled units
    ("wet-pair", "fig6.2", {"v_imp": 0.3, "start": "contact"}, fixed(2e-6)),
]


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("scene,preset,over,settings", CASES)
def test_compiled_equals_python(scene, preset, over, settings, engine):
    spec = resolve(scene, preset, over)
    a = run(spec, engine, settings, kernel="python")
    b = run(spec, engine, settings, kernel="compiled")
    assert b.extra["kernel"]["loop"] == "compiled" and a.extra["kernel"]["loop"] == "python"
    assert _record(a) == _record(b)


@pytest.mark.parametrize("law", ["hertz", "lsd", "kk", "lh", "wbce", "wbve", "thornton"])
def test_every_dry_law(law):
    spec = resolve("newtons-cradle", None, {"law": law, "start": "contact"})
    assert _record(run(spec, "mujoco", kernel="python")) == _record(run(spec, "mujoco", kernel="compiled"))


class _Recording(RunLog):
    def step(self, t, positions, pairs, *spins):
        pass


def test_logged_runs_take_the_python_loop():
    """Phase 1 compiles what the Python loop coasts through, which it never does when
    logging: a logged run is the Python loop's, and says so."""
    spec = resolve("wet-pair", "fig6.2", {"v_imp": 0.8})
    r = run(spec, "mujoco", log=_Recording())
    assert r.extra["kernel"]["loop"] == "python" and "logged" in r.extra["kernel"]["note"]


def test_unstable_stops_say_the_same():
    """A fixed step that jumps through the film with the event bands opened up (the Python
    code's diagnostic, reached after the compiled loop's hand-over) and MuJoCo resetting its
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
            out.append((str(e), e.where, _record(e.result) if e.result.extra.get("pairs") else e.result.steps))
        assert why in out[0][0]
        assert out[0] == out[1]


def test_kernel_choice_and_its_record():
    """Default: compiled where built; 'python' on request; native engines and an explicit
    'compiled' there: the Python loop / a one-line error naming why; a bad name: error."""
    r = sc.run("wet-pair", engine="mujoco")  # a release: the swing is compiled
    assert r.extra["kernel"]["loop"] == "compiled" and r.extra["kernel"]["compiled_steps"] > 0.8 * r.steps - 100
    assert sc.run("wet-pair", engine="pybullet", start="contact", kernel="python").extra["kernel"]["loop"] == "python"
    assert sc.run("newtons-cradle", engine="mujoco-native", start="contact").extra["kernel"]["loop"] == "python"
    obl = sc.run("oblique-free", engine="mujoco", preset="fig6.3", St=0.2)  # free from contact: all Python
    assert obl.extra["kernel"]["compiled_steps"] == 0 and "engagement" in obl.extra["kernel"]["note"]
    with pytest.raises(sc.ParameterError, match="kernel=compiled"):
        sc.run("newtons-cradle", engine="mujoco-native", start="contact", kernel="compiled")
    with pytest.raises(sc.ParameterError, match="kernel='fast'"):
        sc.run("wet-pair", engine="mujoco", kernel="fast")
