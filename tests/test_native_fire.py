"""Film events and rebound impulses fired inside the compiled loop (issue 22;
docs/compiled-loop.md, "events fired in C"): whole runs ``kernel="python"`` against
``kernel="compiled"`` on the cases where the fired events are hardest to get right - the
Stokes's cradle on both sides of its sticking / rebound transitions (simultaneous rebounds,
rebounds after a neighbour's impulse, rebound stopped and re-approach), the issue's sweep
corners, thin films, the wet pair around its critical Stokes number St* ~ 1.4 (rebound
against agglomeration, separation at x_f) - with ``==`` on the whole result (events with
their texts, velocities, restitution, per-pair records) and on every field of every pair
runtime at the end (the engagement and separation records, rebound counts and speeds that
the replay sets on the Python side).  The two loops restate the same arithmetic, so the
reference is exact equality (the Python loop is the independent reference: its
transitions are the code the C restates, not its output)."""
from __future__ import annotations

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines.native import loader
from stokes_cradle.runners.rig.pair_physics import PairRuntime
from stokes_cradle.runners.rig.run_loop import RigRun
from stokes_cradle.scenes.catalog import resolve

if not loader.kernel_status()[0]:  # pragma: no cover - only where the install could not compile
    pytest.skip(f"compiled loop unavailable: {loader.kernel_status()[1]}", allow_module_level=True)

_MEMO = ("rg", "rg_v")  # rebound_gap_of's pure memo: the C kernel keeps its own


def _run(spec, engine, kernel):
    rr = RigRun(spec, engine, None, None, None, kernel)
    while rr.step():
        pass
    res = rr.finish()
    rts = [{name: getattr(rt, name) for name in PairRuntime.__slots__ if name not in _MEMO} for rt in rr.phys.rt]
    return res, rts


def _record(r):
    return (r.outcome, r.steps, r.sim_time, r.velocities, r.restitution, r.numbers, r.events, r.extra["pairs"],
            r.extra.get("event_trials"), r.extra.get("events_located"), r.extra.get("events_unlocated"),
            r.extra.get("provisional_outcome"))


def _same(scene, preset, values, engine="mujoco"):
    spec = resolve(scene, preset, values)
    a, rt_a = _run(spec, engine, "python")
    b, rt_b = _run(spec, engine, "compiled")
    assert b.extra["kernel"]["loop"] == "compiled"
    assert _record(a) == _record(b)
    assert rt_a == rt_b
    return b


CRADLE = [("hmu_cs_tk", {"v_imp": v, "mu": mu}) for v in (0.3, 1.0, 1.38, 2.5) for mu in (5.0, 30.0)] + [
    ("hmu_cs_tk", {"v_imp": v}) for v in (1.04, 1.16, 1.36, 1.40, 1.60)] + [
    ("hmu_cs_tk", {"v_imp": 1.210344827586207, "mu": 30.0})] + [  # a stuck pair rebounding again (from agglomerated)
    ("lmu_cs_tn", {"v_imp": v}) for v in (0.4, 0.56, 0.72, 1.0)] + [  # thin films
    ("hmu_ss_tn", {}), ("lmu_ss_tk", {}), ("ch4_reduced_bridge", {}), ("fig4.3", {})]


@pytest.mark.parametrize("preset,values", CRADLE, ids=[f"{p}-{v}" for p, v in CRADLE])
def test_stokes_cradle_events_fired_in_c(preset, values):
    b = _same("stokes-cradle", preset, values)
    assert b.extra["kernel"]["events_fired"] > 0


WET_PAIR = [{"St": s} for s in (0.5, 1.3, 1.4, 1.45, 1.5, 2.0, 10.0)] + [
    {"St": 1.45, "start": "contact", "strings": "off"}, {"St": 3.0, "x0": 2e-5}]


@pytest.mark.parametrize("values", WET_PAIR, ids=[str(v) for v in WET_PAIR])
def test_wet_pair_near_st_star(values):
    b = _same("wet-pair", "fig6.2" if "x0" not in values else None, values)
    assert b.extra["kernel"]["events_fired"] > 0


@pytest.mark.parametrize("values", [{"v_imp": 1.0, "mu": 5.0}, {"v_imp": 2.5, "mu": 30.0}])
def test_pybullet_events_fired_in_c(values):
    """PyBullet runs the same kernel between Python's engine calls."""
    b = _same("stokes-cradle", "hmu_cs_tk", values, engine="pybullet")
    assert b.extra["kernel"]["events_fired"] > 0


def test_hand_backs_drop():
    """The issue's sweep point: every event used to be a hand-back to Python (one per
    event, plus the located steps and the end); now the kernel fires them, and it returns
    to Python only for what it still hands back."""
    r = sc.run("stokes-cradle", preset="hmu_cs_tk", engine="mujoco", v_imp=1.0, mu=5.0, verify=False)
    k = r.extra["kernel"]
    assert k["events_fired"] >= len(r.events) - 2  # at most the located ones handed back
    assert k["hand_backs"] < len(r.events)


def test_logged_runs_keep_events_in_python():
    """A logged run's ``log.event`` calls interleave with its rows: Python fires them."""
    from stokes_cradle.runners.record.runlog import RunLog

    class _Events(RunLog):
        def __init__(self):
            self.n = 0

        def step(self, *args, **kw):
            pass

        def event(self, *args, **kw):
            self.n += 1

    log = _Events()
    r = sc.run("stokes-cradle", preset="hmu_cs_tk", engine="mujoco", v_imp=1.0, verify=False, log=log)
    assert r.extra["kernel"]["events_fired"] == 0 and log.n == len(r.events) + 1  # + the outcome
