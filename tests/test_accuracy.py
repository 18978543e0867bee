"""The accuracy record of every run (runners/rig/accuracy.py): its shape, the options that
set it (tol, budget, verify), the theory's and the native baselines' records, and the
estimate's arithmetic (Roache's grid convergence index).  That the estimate bounds the
true error on the hard cases is tests/test_hard_cases.py's job."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.rig import accuracy as acc
from stokes_cradle.runners.rig.dt_policy import NumericalSettings



def test_tolerance_syntax():
    assert acc.parse_tolerance(None) == acc.Tolerance(0.01, 0.01, 0.01)
    assert acc.parse_tolerance("0.002") == acc.Tolerance(0.002, 0.002, 0.002)
    assert acc.parse_tolerance(0.05).theta_R == 0.05
    t = acc.parse_tolerance("v=0.01, e=0.005,theta_R=0.02")
    assert (t.velocity, t.restitution, t.theta_R) == (0.01, 0.005, 0.02)
    assert acc.parse_tolerance({"velocity": 0.1}).velocity == 0.1
    for bad in ("0", "-1", "v=abc", "x=0.1", "v=0.1,", "nan"):
        with pytest.raises(sc.ParameterError):
            acc.parse_tolerance(bad)
    # theta_R: relative, with a floor for angles near zero (head-on pairs)
    assert t.theta_tol_deg(100.0) == pytest.approx(2.0) and t.theta_tol_deg(0.0) == t.theta_R_floor_deg


def test_budget_syntax():
    b = acc.parse_budget("levels=3,steps=1e5,wall=12.5")
    assert (b.levels, b.steps, b.wall_s) == (3, 100000, 12.5)
    for bad in ("levels=0", "steps=1.5", "wall=-1", "nope=1", "levels"):
        with pytest.raises(sc.ParameterError):
            acc.parse_budget(bad)


def test_refined_levels_halve_every_resolution_setting():
    s = acc.refined(None, 2)
    d = NumericalSettings()
    assert s.gap_fraction == d.gap_fraction / 4 and s.rotation_step == d.rotation_step / 4
    assert s.dt_free == d.dt_free / 4 and s.contact_steps == 4 * d.contact_steps and s.film_steps == 4 * d.film_steps
    assert s.rebound_window == d.rebound_window / 4 and s.landing_overshoot == d.landing_overshoot / 4
    f = acc.refined(NumericalSettings(policy="fixed", dt=2e-5), 3)
    assert f.policy == "fixed" and f.dt == pytest.approx(2.5e-6)
    assert acc.refined(d, 0) is d


def test_estimate_is_roaches_grid_convergence_index():
    """Two levels: F_s = 3 at the formal order 1 (E = 3 d); three levels in the asymptotic
    range: F_s = 1.25 at the observed order, clamped to the formal one; a jump of the
    previous difference (order > formal + 1) restarts at the two-level rule; a sequence
    that does not converge (order < P_MIN) gets E ~ 5 d and says so."""
    assert acc.estimate([1e-3], 1.0) == (pytest.approx(3e-3), None, True)
    E, p, ok = acc.estimate([4e-3, 2e-3], 1.0)  # order 1 exactly: E = 1.25 d/(2 - 1)
    assert p == pytest.approx(1.0) and E == pytest.approx(2.5e-3) and ok
    E, p, ok = acc.estimate([8e-3, 2e-3], 1.0)  # order 2 observed, clamped to 1
    assert p == pytest.approx(2.0) and E == pytest.approx(2.5e-3)
    E, p, ok = acc.estimate([1e-1, 1e-4], 1.0)  # a branch jump before: two-level rule
    assert E == pytest.approx(3e-4) and p > 2
    E, p, ok = acc.estimate([1e-3, 1.2e-3], 1.0)  # growing: not converging
    assert not ok and E == pytest.approx(1.25 * 1.2e-3 / (2 ** acc.P_MIN - 1))
    assert acc.estimate([1e-3, 0.0], 1.0)[0] == 0.0


def test_engine_record_shape_and_json():
    """A verified rig run: every documented key, JSON-clean, levels 0 and 1 at least, the
    finest level reported, the totals add up."""
    r = sc.run("wet-pair", engine="mujoco", St=2)
    a = r.accuracy
    assert set(acc.RECORD_FIELDS) == set(a) and a["diagnostic"] is None and a["method"] == "refined twin runs" and a["estimated"]
    assert a["converged"] is True and a["outcome_stable"] and a["settled"]
    assert len(a["levels"]) >= 2 and a["reported_level"] == len(a["levels"]) - 1
    assert a["levels"][-1]["steps"] == r.steps
    assert a["cost"]["steps"] == sum(lv["steps"] for lv in a["levels"]) and a["cost"]["runs"] == len(a["levels"])
    assert 0.0 <= a["velocity_error"] <= 0.01 and a["per_pair"]["12"]["e_w"] <= 0.01
    assert a["theta_R_error_deg"] is None  # head-on: no rotation angle
    d = json.loads(r.to_json())
    assert d["accuracy"]["tol"] == {"velocity": 0.01, "restitution": 0.01, "theta_R": 0.01, "theta_R_floor_deg": 0.1}
    # the reported numerics reproduce the reported run exactly (runs are deterministic)
    again = sc.run("wet-pair", engine="mujoco", St=2, numerics=a["numerics"], verify=False)
    assert again.velocities == r.velocities and again.steps == r.steps


def test_no_verify_theory_and_native_records():
    r = sc.run("wet-pair", engine="mujoco", St=2, verify=False)
    assert set(acc.RECORD_FIELDS) == set(r.accuracy) and r.accuracy["estimated"] is False and r.accuracy["converged"] is None
    assert r.accuracy["method"] == "not estimated"
    th = sc.run("wet-pair", St=2)
    assert th.accuracy["method"] == "closed form" and th.accuracy["velocity_error"] == 0.0
    assert sc.run("stokes-cradle", preset="hmu_cs_tk").accuracy["method"] == "closed form"
    ode = sc.run("oblique-free", preset="fig6.3").accuracy
    assert ode["method"] == "ODE integrator" and ode["integrator"]["rtol"] == 1e-8 and ode["velocity_error"] is None
    assert sc.run("newtons-cradle").accuracy["integrator"]["rtol"] == 1e-10
    with pytest.warns(UserWarning, match="native baseline"):
        nat = sc.run("wet-pair", engine="mujoco-native", tol=0.1)
    assert nat.accuracy["method"] == "native engine contacts" and not nat.accuracy["estimated"]


def test_a_run_that_misses_its_tolerance_says_not_converged():
    """hmu_cs_tk at 1.38 m/s asked for 1e-4 of v_imp with a budget of one refinement: the
    default and its twin differ by far more (~1e-3 v_imp once on the right branch), so the
    run says converged False, names the quantity, a pair, a time and the cause, and the
    summary says NOT CONVERGED with the estimate."""
    from stokes_cradle.runners.report import summary

    r = sc.run("stokes-cradle", engine="mujoco", preset="hmu_cs_tk", v_imp=1.38, tol="v=1e-4", budget="levels=1")
    a = r.accuracy
    assert a["converged"] is False and a["reported_level"] == 1 and len(a["levels"]) == 2
    assert a["velocity_error"] > 1e-4
    diag = a["diagnostic"]
    assert diag["pair"] in ("12", "23") and math.isfinite(diag["t"]) and 0.0 < diag["t"] <= r.sim_time
    assert "level budget 1 spent" in diag["cause"] and diag["estimate"] > diag["tol"]
    text = summary(r)
    assert "NOT CONVERGED" in text and "velocities +-" in text


def test_cli_tol_budget_no_verify():
    def cradle(*args):
        return subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", *args], capture_output=True, text=True)

    out = cradle("run", "wet-pair", "--engine", "mujoco", "--set", "St=2", "--tol", "v=0.02,e=0.02", "--json")
    d = json.loads(out.stdout)
    assert out.returncode == 0 and d["accuracy"]["tol"]["velocity"] == 0.02 and d["accuracy"]["converged"]
    out = cradle("run", "wet-pair", "--engine", "mujoco", "--set", "St=2", "--no-verify")
    assert out.returncode == 0 and "accuracy     not estimated" in out.stdout
    for args, word in ((("--tol", "v=zero"), "tolerance v=zero"), (("--budget", "levels=0"), "levels=0")):
        bad = cradle("run", "wet-pair", "--engine", "mujoco", *args)
        assert bad.returncode == 2 and word in bad.stderr and "Traceback" not in bad.stderr
