"""Sweeps whose points share the release swing (runners/rig/shared_swing.py) and the
threaded executor: the rows are those of the independent per-point runs, bit for bit
(the shared swing is the same steps from the same state, so nothing may differ but the
wall times), verified and not, in-process, on threads, on a Dask LocalCluster; a kept
swing that does not fit a run (its start differs) is not taken."""
from __future__ import annotations

import subprocess
import sys

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.sweep.table import comparable

# two releases x three viscosities of the Stokes's cradle (Donahue 2011, ch. 3 rig):
# film contact at ~0.5 s after ~500 swing steps, then the films; 4 of the 6 runs share
AXES = {"v_imp": [0.6, 1.8], "mu": [5.0, 12.0, 30.0]}
KW = dict(engine="mujoco", preset="hmu_cs_tk", progress=False)


def _same_rows(a, b):
    import pandas.testing as pdt

    a, b = comparable(a), comparable(b)
    assert list(a.columns) == list(b.columns)
    pdt.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_dtype=False, check_exact=True)


@pytest.mark.parametrize("verify", [False, True])
def test_shared_swings_give_the_per_point_rows_bit_for_bit(verify):
    shared = sc.sweep("stokes-cradle", AXES, workers=1, verify=verify, **KW)
    alone = sc.sweep("stokes-cradle", AXES, workers=1, verify=verify, share_swing=False, **KW)
    _same_rows(shared, alone)
    assert (shared["status"] == "ok").all()
    # every level of a verified run shares its own swing: each of the 2 groups steps it once per level
    runs = shared["acc.cost.runs"].astype(int) if verify else shared["status"].map(lambda _: 1)
    said = [line for line in shared.attrs["report"] if "took the swing" in line]
    assert said, shared.attrs["report"]
    n_shared, n_runs = (int(w) for w in said[0].split()[1:4:2])
    assert n_runs == runs.sum() and n_shared == n_runs - 2 * runs.max(), said
    assert not any("took the swing" in line for line in alone.attrs["report"])


def test_threads_and_dask_give_the_in_process_rows():
    inline = sc.sweep("stokes-cradle", AXES, workers=1, verify=False, **KW)
    threads = sc.sweep("stokes-cradle", AXES, workers=2, verify=False, executor="threads", **KW)
    assert "threads (2 workers)" in threads.attrs["report"][0]
    _same_rows(inline, threads)
    pytest.importorskip("distributed")
    dask = sc.sweep("stokes-cradle", AXES, workers=2, verify=False, dask="local", **KW)
    _same_rows(inline, dask)


def test_a_kept_swing_that_does_not_fit_is_not_taken():
    """A kept swing offered (under the same key, on purpose) to a run released at another
    speed: its start differs in the fields the swing changes, so it steps its own swing
    and gives its independent result."""
    from stokes_cradle.runners.rig import shared_swing
    from stokes_cradle.runners.rig.run_loop import RigRun, run
    from stokes_cradle.scenes.catalog import resolve

    slow, fast = (resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": v, "mu": 10.0}) for v in (1.0, 1.6))
    alone = run(fast, "mujoco")
    with shared_swing.sharing() as cache:
        first = RigRun(slow, "mujoco")
        while first.step():
            pass
        first.finish()
        (kept,) = cache.swings.values()
        cache.swings.clear()
        second = RigRun(fast, "mujoco")
        cache.swings[second.swing.key] = kept  # the slow release's swing under the fast run's key
        while second.step():
            pass
        result = second.finish()
    assert (cache.shared, cache.stepped) == (0, 2)
    assert (result.steps, result.velocities, result.outcome) == (alone.steps, alone.velocities, alone.outcome)


def _swing_changing(change, monkeypatch):
    """Two runs of one swing group (mu 10 and 20 Pa s) with ``change(compiled_loop)`` done
    at the end of the first run's swing (its first hand-back, where the swing is kept):
    (the cache, the second run's result, that run alone)."""
    from stokes_cradle.runners.engines.native import driver
    from stokes_cradle.runners.rig import shared_swing
    from stokes_cradle.runners.rig.run_loop import RigRun, run
    from stokes_cradle.scenes.catalog import resolve

    advance, calls = driver.CompiledLoop.advance, []

    def advance_then_change(self, *args, **kw):
        out = advance(self, *args, **kw)
        if not calls:
            change(self)
        calls.append(1)
        return out

    specs = [resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": 1.2, "mu": mu}) for mu in (10.0, 20.0)]
    alone = run(specs[1], "mujoco")
    monkeypatch.setattr(driver.CompiledLoop, "advance", advance_then_change)
    with shared_swing.sharing() as cache:
        for spec in specs:
            r = RigRun(spec, "mujoco")
            while r.step():
                pass
            result = r.finish()
    return cache, result, alone


def test_a_swing_that_changes_a_list_two_attributes_hold_is_not_taken(monkeypatch):
    """RigRun.events is CompiledLoop._event_sink: a branch given a copy per attribute would
    hold two lists where the independent run holds one, so such a swing is not taken over
    (today's swings never touch that list: the events are handed back first)."""
    cache, result, alone = _swing_changing(lambda loop: loop._event_sink.append(("marker", 0.0)), monkeypatch)
    assert (cache.shared, cache.stepped) == (0, 2)
    assert (result.steps, result.velocities, result.outcome) == (alone.steps, alone.velocities, alone.outcome)


def test_a_swing_that_deletes_an_attribute_is_not_taken(monkeypatch):
    """An attribute missing at the swing's end would stay in a branch built with it: such a
    swing is not taken over.  (The loop's ``kernel_seconds`` is taken away while the swing
    is kept, and put back before the run goes on.)"""
    from stokes_cradle.runners.rig import shared_swing

    keep, usable = shared_swing.Branch.keep, []

    def keep_without_a_field(self, rig_run):
        saved = rig_run.compiled.__dict__.pop("kernel_seconds")
        try:
            keep(self, rig_run)
        finally:
            rig_run.compiled.kernel_seconds = saved
        usable[:] = [k.usable for k in self.cache.swings.values()]  # (each run that stepped its own calls keep)

    monkeypatch.setattr(shared_swing.Branch, "keep", keep_without_a_field)
    cache, result, alone = _swing_changing(lambda loop: None, monkeypatch)
    assert usable == [False] and (cache.shared, cache.stepped) == (0, 2)
    assert (result.steps, result.velocities, result.outcome) == (alone.steps, alone.velocities, alone.outcome)


def test_a_swing_that_changes_nothing_odd_is_taken(monkeypatch):
    """The same two runs with nothing changed: the second takes the swing (so the two tests
    above see the guards, not a group that never shares)."""
    cache, result, alone = _swing_changing(lambda loop: None, monkeypatch)
    assert (cache.shared, cache.stepped) == (1, 1)
    assert (result.steps, result.velocities, result.outcome) == (alone.steps, alone.velocities, alone.outcome)


def test_the_swing_rules_tell_exact_values_apart():
    """What the shared swing counts as "the same value" is the exact value: -0.0 is not 0.0,
    1 is not 1.0 nor True, a NaN is never the same (the safe side: the run steps its own
    swing), a pickled plain value matches only a value of its type with its exact bits, and
    two swing keys differ for specs one ulp apart and agree across the step cap."""
    import math

    from stokes_cradle.runners.engines.stepper import BodyState
    from stokes_cradle.runners.rig import shared_swing as ss
    from stokes_cradle.runners.rig.settings import NumericalSettings
    from stokes_cradle.scenes.catalog import resolve

    assert ss._same(0.1 + 0.2, 0.30000000000000004) and ss._same("wet", "wet") and ss._same(None, None)
    assert not ss._same(-0.0, 0.0) and not ss._same(1, 1.0) and not ss._same(1, True)
    assert not ss._same(float("nan"), float("nan"))  # (two NaN objects; one object is itself)
    state = BodyState(0.5, [(0.0, 1.0, 2.0)], [(-0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)])
    held = (ss._PICKLED, (BodyState, ss._pickled(state)))
    assert ss._matches(BodyState(0.5, [(0.0, 1.0, 2.0)], [(-0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)]), held)
    assert not ss._matches(BodyState(0.5, [(0.0, 1.0, 2.0)], [(0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)]), held)
    assert not ss._matches(BodyState(0.5, [[0.0, 1.0, 2.0]], [(-0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)]), held)

    def key(v, **numerics):
        return ss.swing_key(resolve("stokes-cradle", "hmu_cs_tk", {"v_imp": v, "mu": 7.0}), "mujoco",
                            NumericalSettings(**numerics))

    assert key(1.0) == key(1.0, max_steps=5) != key(math.nextafter(1.0, 2.0))
    assert key(1.0) != key(1.0, gap_fraction=math.nextafter(0.1, 1.0))


def test_the_changed_struct_bytes_are_those_of_every_changed_scalar():
    """The compiled loop's Run struct compared word by word finds every byte of every scalar
    with a changed byte, as a byte-by-byte reference over the struct's leaves does
    (padding never counts)."""
    import ctypes

    import numpy as np

    from stokes_cradle.runners.engines.native import layout
    from stokes_cradle.runners.rig import shared_swing as ss

    run = layout.Run()
    size = ctypes.sizeof(run)
    leaves = ss._leaves(run, 0, size)
    rng = np.random.default_rng(7)
    for trial in range(40):
        before = bytearray(rng.integers(0, 256, size, dtype=np.uint8).tobytes()) if trial % 2 else bytearray(size)
        after = bytearray(before)
        for i in rng.integers(0, size, int(rng.integers(0, 50))):
            after[i] ^= 1 << int(rng.integers(0, 8))
        want = [b for o, n in leaves if before[o:o + n] != after[o:o + n] for b in range(o, o + n)]
        got = ss._changed_bytes(run, bytes(before), bytes(after))
        assert got.dtype == np.intp and got.tolist() == want


def test_executor_option_errors_are_one_line():
    with pytest.raises(sc.UsageError, match="option --executor=bogus is not allowed: one of inline, pool, threads"):
        sc.sweep("stokes-cradle", AXES, workers=1, executor="bogus", **KW)
    proc = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "sweep", "stokes-cradle", "--vary",
                           "v_imp=1", "--out", "x.csv", "--executor", "bogus"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "--executor" in proc.stderr


def test_cli_executor_choices_are_the_executors():
    from stokes_cradle.runners.sweep.cli_commands import SWEEP_EXECUTORS
    from stokes_cradle.runners.sweep.executors import EXECUTORS

    assert SWEEP_EXECUTORS == EXECUTORS


def test_an_unstable_run_on_two_threads_says_what_it_says_alone():
    """The compiled MuJoCo loop steps with the GIL released (runners/engines/native/loader.py):
    MuJoCo's warning callback into Python, raised inside that loop by a state beyond its
    velocity limit, still works on two threads at once, and each run stops with the
    diagnostic of the run alone: two different unstable runs (sphere 2 thrown along x: its
    dof 6 blows up; sphere 1 along z: dof 2), each quoting its own MuJoCo warning, never
    the other thread's (the warnings are kept per thread, runners/engines/mujoco.py)."""
    import dataclasses
    import threading

    from stokes_cradle.runners.errors import RunUnstable
    from stokes_cradle.runners.rig.run_loop import run
    from stokes_cradle.scenes.catalog import resolve
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    release = resolve("wet-pair", "fig6.2", {})
    rig = rig_from_spec(release)
    first, second = rig.spheres
    rigs = {"x": dataclasses.replace(rig, spheres=(first, dataclasses.replace(second, velocity=(2e10, 0, 0)))),
            "z": dataclasses.replace(rig, spheres=(dataclasses.replace(first, velocity=(0, 0, 3e10)), second))}

    def message(which):
        with pytest.raises(RunUnstable) as info:
            run(release, "mujoco", rig=rigs[which])
        return str(info.value), info.value.where

    alone = {which: message(which) for which in rigs}
    assert all("MuJoCo went unstable" in text for text, _ in alone.values())
    assert alone["x"][0] != alone["z"][0]  # else a mix-up could not show
    said = {which: [] for which in rigs}

    def worker(which):
        for _ in range(12):
            said[which].append(message(which))

    threads = [threading.Thread(target=worker, args=(which,)) for which in rigs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert said == {which: [alone[which]] * 12 for which in rigs}


def test_rig_tasks_group_the_points_that_share_a_swing():
    """One task per release speed (its viscosities together), cut in pieces of
    SWING_PIECE points (the last one the rest) so every worker gets several; one point a
    task without sharing."""
    from stokes_cradle.runners.api import sweep_plan
    from stokes_cradle.runners.sweep.run import SWING_PIECE, plan_tasks

    grid, settings, options = sweep_plan("stokes-cradle", {"v_imp": [0.6, 1.2, 1.8], "mu": "5:30:20"}, "mujoco",
                                         "hmu_cs_tk", verify=False)
    tasks = plan_tasks(grid, set(), settings=settings, run_options=options, workers=2)
    assert sorted(i for t in tasks for i, _ in t["points"]) == list(range(60))
    assert all(len({v["v_imp"] for _, v in t["points"]}) == 1 for t in tasks)
    # 3 speeds x 20 viscosities in pieces of max(SWING_PIECE, ceil(60 / (4 x 2))) = 8
    assert SWING_PIECE == 8 and [len(t["points"]) for t in tasks] == [8, 8, 4] * 3
    alone = plan_tasks(grid, set(), settings=settings, run_options=options, workers=2, share_swing=False)
    assert [len(t["points"]) for t in alone] == [1] * 60


def test_a_pool_fork_server_preloads_what_its_workers_run():
    """The fork server of a local pool imports the run path and each engine's stepper once
    (runners/sweep/tasks.py preload_modules): every name it lists is importable, the run
    path comes first, and an engine brings its own stepper and the rig loop, no other."""
    import importlib

    from stokes_cradle.runners.sweep.tasks import RUN_PATH, preload_modules

    theory_only = preload_modules(("theory",))
    assert theory_only == list(RUN_PATH)
    mujoco = preload_modules(("theory", "mujoco-native"))
    assert mujoco[:len(RUN_PATH)] == list(RUN_PATH)
    assert "stokes_cradle.runners.engines.mujoco" in mujoco and "stokes_cradle.runners.engines.pybullet" not in mujoco
    both = preload_modules(("mujoco", "pybullet"))
    assert len(both) == len(set(both)) and "stokes_cradle.runners.engines.pybullet" in both
    for name in both:
        importlib.import_module(name)
