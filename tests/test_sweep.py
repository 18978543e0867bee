"""Sweeps: nothing computed is lost (SIGKILL part-way, then resume), executors agree
(in-process, local pool, Dask LocalCluster), failing points are recorded, the theory's
vectorised rows equal single runs, and regime boundaries found from a sweep agree with
the theory's bisection (Fig. 6.2 St*(theta0), Fig. 6.3 Ce* and St_n*)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import stokes_cradle as sc
from stokes_cradle.runners.sweep.journal import Journal, journal_path, read_journal
from stokes_cradle.runners.sweep.table import comparable, read_table

# a rig-engine sweep of short runs (about 25 ms each, released from rest on the strings)
ENGINE_SWEEP = ["wet-pair", "--engine", "mujoco", "--vary", "St=0.5:4:60:log", "--set", "mu=12"]


def _cradle(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "stokes_cradle.runners.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _same_rows(a, b):
    a, b = comparable(a), comparable(b)
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    import pandas.testing as pdt

    pdt.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_dtype=False)


def test_sigkill_part_way_then_rerun_gives_the_uninterrupted_rows(tmp_path):
    out = tmp_path / "killed.parquet"
    proc = _cradle("sweep", *ENGINE_SWEEP, "--out", str(out), "--workers", "1", "--quiet")
    journal = journal_path(out)
    deadline = time.time() + 60
    rows_at_kill = 0
    while time.time() < deadline and proc.poll() is None:
        _, rows, _ = read_journal(journal)
        if len(rows) >= 8:
            proc.send_signal(signal.SIGKILL)
            break
        time.sleep(0.01)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, "the sweep finished before it could be killed: make it longer"
    _, rows, _ = read_journal(journal)
    rows_at_kill = len(rows)
    assert 8 <= rows_at_kill < 60 and not out.exists()
    # the same command again (in-process) computes only the missing rows
    df = sc.sweep("wet-pair", {"St": "0.5:4:60:log"}, engine="mujoco", mu="12", out=out, workers=1)
    report = df.attrs["report"][0]
    assert f"{rows_at_kill} already there, {60 - rows_at_kill} computed now" in report
    assert not journal.exists()
    again = read_table(out)
    assert len(again) == 60 and not again.duplicated(["point", "engine"]).any()
    # an uninterrupted run of the same sweep gives the same rows (timing columns aside)
    ref = sc.sweep("wet-pair", {"St": "0.5:4:60:log"}, engine="mujoco", mu="12", workers=1)
    _same_rows(again, ref)
    # a rerun of the finished sweep computes nothing; a different sweep may not overwrite it
    df = sc.sweep("wet-pair", {"St": "0.5:4:60:log"}, engine="mujoco", mu="12", out=out, workers=1)
    assert "60 already there, 0 computed now" in df.attrs["report"][0]
    with pytest.raises(sc.UsageError, match="different sweep.*--force"):
        sc.sweep("wet-pair", {"St": "0.5:4:3:log"}, out=out)
    df = sc.sweep("wet-pair", {"St": "0.5:4:3:log"}, out=out, force=True)
    assert len(read_table(out)) == 3


def test_a_torn_journal_line_is_dropped_and_cut_before_appending(tmp_path):
    out = tmp_path / "t.csv"
    j = Journal(out, "abc", {"scene": "x"})
    j.append([{"point": 0, "engine": "theory", "e_w": 0.5}])
    j.close()
    with open(journal_path(out), "ab") as fh:
        fh.write(b'{"point": 1, "engine": "the')  # a write cut by SIGKILL
    header, rows, _ = read_journal(journal_path(out))
    assert header["sweep_id"] == "abc" and [r["point"] for r in rows] == [0]
    j = Journal(out, "abc", {"scene": "x"})
    j.append([{"point": 1, "engine": "theory", "e_w": 0.25}])
    j.close()
    lines = journal_path(out).read_text().splitlines()
    assert [json.loads(ln).get("point") for ln in lines[1:]] == [0, 1]
    with pytest.raises(sc.UsageError, match="different sweep"):
        Journal(out, "other", {"scene": "y"})


def test_pool_and_dask_localcluster_give_the_same_rows():
    pytest.importorskip("distributed")
    vary = {"St": "0.5:4:6:log", "x0": "300e-6,420e-6"}
    kw = dict(engine="theory,mujoco", preset="fig6.2")
    inline = sc.sweep("wet-pair", vary, workers=1, **kw)
    pool = sc.sweep("wet-pair", vary, workers=2, **kw)
    assert "pool (2 workers)" in pool.attrs["report"][0]
    _same_rows(inline, pool)
    dask = sc.sweep("wet-pair", vary, workers=2, dask="local", **kw)
    # the LocalCluster's scheduler (and dashboard, if bokeh is installed) on the loopback only
    report = dask.attrs["report"][0]
    assert "dask (LocalCluster tcp://127.0.0.1:" in report and "2 workers" in report, report
    assert "dashboard" not in report or "dashboard 127.0.0.1:" in report
    _same_rows(pool, dask)


def test_failing_points_are_recorded_and_the_sweep_goes_on(tmp_path):
    # x0 below the roughness x_b is refused for that point only
    df = sc.sweep("wet-pair", {"x0": [0.5e-6, 420e-6], "St": [1.0, 3.0]}, workers=1)
    bad = df[df["x0"] == 0.5e-6]
    assert set(bad["status"]) == {"invalid"} and bad["error"].str.contains("x0=5e-07").all()
    assert set(df[df["x0"] == 420e-6]["status"]) == {"ok"}
    # a rig run that goes unstable (a 1 ms fixed step jumps through the film: its event band
    # opened past the jump check, event_tolerance 0.9, so the step is not retried shorter) is
    # recorded with its diagnostic and the partial result; the stable point still runs
    df = sc.sweep("wet-pair", {"St": [3.0]}, engine="mujoco,theory", dt_policy="fixed", dt=1e-3, workers=1,
                  numerics={"event_tolerance": 0.9})
    rig = df[df["engine"] == "mujoco"].iloc[0]
    assert rig["status"] == "unstable" and "jumped through the film" in rig["error"]
    assert df[df["engine"] == "theory"].iloc[0]["status"] == "ok"


def test_bad_axes_are_one_line_errors():
    for args, text in ((["--vary", "St=1:2"], "START:STOP:N"), (["--vary", "mu=-1,2"], "mu=-1"),
                       (["--vary", "St=1:2:3", "--vary", "v_imp=1,2"], "St and v_imp"),
                       (["--vary", "nope=1,2"], "unknown parameter")):
        p = _cradle("sweep", "wet-pair", *args, "--out", "/tmp/never-written.csv")
        out, err = p.communicate(timeout=60)
        assert p.returncode == 2 and text in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1


def test_theory_rows_are_the_single_runs():
    """The vectorised theory paths give the single run's answer point by point: the same
    closed form (wet pair) and series (Stokes's cradle) exactly; the batch integrator of
    the oblique scenes as its single-lane run (lanes are independent)."""
    from stokes_cradle.runners.theory.oblique import oblique_theory

    df = sc.sweep("wet-pair", {"St": [0.8, 1.5, 6.0], "mu": [5.0, 12.0]}, preset="fig6.2", workers=1)
    for _, row in df.iterrows():
        r = sc.run("wet-pair", preset="fig6.2", St=row["St"], mu=row["mu"])
        assert row["outcome"] == r.outcome and row["e_w"] == r.restitution["12"]["e_w"]
        assert row["v2x"] == r.velocities["sphere_2"][0] and row["Ca"] == r.numbers["Ca"]
    df = sc.sweep("stokes-cradle", {"v_imp": [0.6, 1.2, 1.38, 1.6]}, preset="hmu_cs_tk", workers=1)
    for _, row in df.iterrows():
        r = sc.run("stokes-cradle", preset="hmu_cs_tk", v_imp=row["v_imp"])
        assert (row["outcome"], row["e_w12"], row["e_w23"], row["steps"]) == (
            r.outcome, r.restitution["12"]["e_w"], r.restitution["23"]["e_w"], r.steps)
    # (St_n 0.25 at 60 deg is v_imp 9.1 m/s; 0.3 would be 10.9 m/s, outside v_imp's range)
    df = sc.sweep("oblique-free", {"St": [0.05, 0.25], "theta0": [30.0, 60.0]}, preset="fig6.3", workers=1)
    for _, row in df.iterrows():
        r = oblique_theory(sc.resolve("oblique-free", "fig6.3", St=row["St"], theta0=row["theta0"]),
                           method="batch", eta=0.02)
        assert row["outcome"] == r.outcome
        # lanes of one batch vs one lane: the same arithmetic up to SIMD round-off
        assert row["e_n"] == pytest.approx(r.restitution["12"]["e_n"], rel=1e-9, abs=1e-12)
        assert row["theta_R"] == pytest.approx(r.restitution["12"]["theta_R_deg"], rel=1e-9)


def _bracket(st, outcome):
    """(last sticking, first separating) along rising St."""
    order = np.argsort(st)
    st, sep = np.asarray(st)[order], np.isin(np.asarray(outcome)[order], ("SRS", "B"))
    k = int(np.argmax(sep))
    assert sep[k] and not sep[:k].any() and sep[k:].all(), "one stick -> separate transition expected"
    return st[k - 1], st[k]


def test_fig_6_2_boundary_from_a_sweep_is_the_bisected_st_star():
    angles = [0.0, 15.0, 30.0, 45.0, 65.0]
    df = sc.sweep("oblique-pendulum", {"theta0": angles, "St": "0.05:3:36:log"}, preset="fig6.2", workers=1)
    st_star = sc.critical_stokes("oblique-pendulum", angles, preset="fig6.2")
    for th, star in zip(angles, st_star):
        g = df[df["theta0"] == th]
        lo, hi = _bracket(g["St"].to_numpy(), g["outcome"].to_numpy())
        # the bisection (same integrator, 14 halvings) lies in the sweep's cell
        assert lo < star <= hi, (th, lo, star, hi)


def test_fig_6_3_boundaries_from_a_sweep_are_the_bisected_ce_star_and_st_n_star():
    df = sc.sweep("oblique-free", {"theta0": [0.0, 60.0], "St": "0.01:0.3:30:log"}, preset="fig6.3", workers=1)
    g = df[df["theta0"] == 60.0]
    order = np.argsort(g["St"].to_numpy())
    ce, out = g["Ce"].to_numpy()[order], g["outcome"].to_numpy()[order]
    k = int(np.argmax(out == "SRS"))
    assert set(out[:k]) == {"S"}, "S below Ce*, then SRS"
    ce_star = sc.critical_centrifugal(60.0)
    assert ce[k - 1] < ce_star <= ce[k], (ce[k - 1], ce_star, ce[k])
    g = df[df["theta0"] == 0.0]
    lo, hi = _bracket(g["St"].to_numpy(), g["outcome"].to_numpy())
    assert lo < sc.critical_stokes("oblique-free", 0.0, preset="fig6.3") <= hi


def test_kernel_option_gives_the_same_rows(tmp_path):
    """`sweep(..., kernel=)` (`cradle sweep --kernel`): both loops give identical rows on a
    rig engine with our physics, and a -native baseline beside it still runs (it ignores
    the option: nothing of ours to compile)."""
    rows = {}
    for kernel in ("python", "compiled"):
        df = sc.sweep("stokes-cradle", {"v_imp": "1.2:1.5:3"}, engine="mujoco,mujoco-native", verify=False,
                      kernel=kernel, out=tmp_path / f"{kernel}.parquet", workers=1, progress=False)
        assert (df["status"] == "ok").all(), df["error"].dropna().tolist()
        rows[kernel] = df.drop(columns=["wall_s"]).reset_index(drop=True)
    assert rows["python"].equals(rows["compiled"])


def test_a_failed_theory_batch_is_said_in_the_report(monkeypatch):
    """When the vectorised theory batch raises, the sweep computes its points one at a time
    (same rows) and says so in the report; nothing of it reaches the table."""
    import stokes_cradle as sc
    from stokes_cradle.runners.sweep import theory_batch

    axes = {"St": "0.5:4:8"}  # 8 points: tasks of 2 (a quarter of the points per worker)
    plain = sc.sweep("wet-pair", axes, workers=1)
    batch = theory_batch.theory_results

    def fails_in_batches(scene, specs):
        if len(specs) > 1:
            raise FloatingPointError("a made-up failure of the vectorised path")
        return batch(scene, specs)

    monkeypatch.setattr(theory_batch, "theory_results", fails_in_batches)
    df = sc.sweep("wet-pair", axes, workers=1)
    lines = df.attrs["report"]
    assert any("vectorised batch failed for 8 points (FloatingPointError: a made-up failure" in s for s in lines), lines
    assert "batch_retried" not in df.columns
    assert list(df["e_w"]) == list(plain["e_w"]) and list(df["outcome"]) == list(plain["outcome"])
    assert not any("vectorised" in s for s in plain.attrs["report"])


def test_sweep_takes_tol_and_budget_as_run_does():
    """tol and budget mean the same in sweep as in run: a number, a mapping or the text of
    --tol / --budget; the same tolerance as a mapping or as its text is the same sweep (one
    number for all keeps the identity such sweeps always had); a bad one is the same
    one-line error as run's, before any point is computed."""
    import stokes_cradle as sc

    def sweep_id(**kw):
        return sc.sweep("wet-pair", {"St": [1.0, 2.0]}, workers=1, **kw).attrs["sweep_id"]

    named = {sweep_id(tol={"v": 0.02, "e": 0.01, "theta_R": 0.02}, budget={"levels": 3}),
             sweep_id(tol="v=0.02,e=0.01,theta_R=0.02", budget="levels=3")}
    assert len(named) == 1
    assert sweep_id(tol=0.02) == sweep_id(tol="0.02") != sweep_id()
    for bad in ({"tol": "v=fast"}, {"budget": "levels=two"}):
        with pytest.raises(sc.ParameterError) as run_err:
            sc.run("wet-pair", engine="mujoco", **bad)
        with pytest.raises(sc.ParameterError) as sweep_err:
            sc.sweep("wet-pair", {"St": [1.0]}, engine="mujoco", workers=1, **bad)
        assert str(sweep_err.value) == str(run_err.value)


def test_vary_takes_the_command_line_texts_in_python_too(tmp_path):
    """sc.sweep's ``vary`` as ['NAME=SPEC', ...] (the texts --vary takes) gives the table of
    the {name: spec} form, row for row (the theory's closed form: the same inputs give the
    same numbers); a form that names no parameter is one UsageError, not a traceback."""
    import stokes_cradle as sc
    from stokes_cradle.scenes.params import UsageError

    as_dict = sc.sweep("wet-pair", {"St": "1,4"}, out=tmp_path / "a.csv", progress=False)
    as_texts = sc.sweep("wet-pair", ["St=1,4"], out=tmp_path / "b.csv", progress=False)
    assert list(as_dict["e_w"]) == list(as_texts["e_w"]) and len(as_texts) == 2
    for bad in ([3], ["St"], 7):
        with pytest.raises(UsageError, match="vary: .* is not a parameter and its values"):
            sc.sweep("wet-pair", bad, out=tmp_path / "c.csv", progress=False)
