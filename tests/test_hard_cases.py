"""The hard cases (issue 9 item 4): every case converged within its tolerance by the
accuracy mechanism (runners/rig/accuracy.py) or stopped with a diagnostic naming the pair,
the time and the cause; never NaN, never a silent engine reset; and the estimate honest:
the true error of the reported answer, measured against a tight reference, within the
estimate.

References (never the default run's own output):
- tight-policy runs stored in tests/data/self_convergence_references.json, written by
  tests/data/make_references.py (MuJoCo at levels 2**6-2**9 finer than the default
  policy; ``u`` is the reference's own error bound, the difference of its two finest
  levels);
- the theory inside the test where the rig converges to it (closed-form wet pairs);
- the LAMMPS values of issue 9 for the dry cradle (``pair granular``, dt 1e-9 s).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines.registry import make_stepper
from stokes_cradle.scenes.rig_builder import rig_from_spec

REFS = json.loads((Path(__file__).parent / "data" / "self_convergence_references.json").read_text())["cases"]

#: how far the estimate may fall short of the true error (1: the estimate is a bound).
#: The references' own error ``u`` is added to the allowance (it is 2**-4 or less of
#: what the verified runs report).
HONESTY = 1.0


def _vel_error(r, ref_vel, v_ref):
    assert set(r.velocities) == set(ref_vel)
    return max(abs(x - y) for k in ref_vel for x, y in zip(r.velocities[k], ref_vel[k])) / v_ref


def _finite(r):
    assert r.outcome != "unstable"
    for v in r.velocities.values():
        assert all(math.isfinite(c) for c in v)
    for rec in r.restitution.values():
        assert all(math.isfinite(c) for c in rec.values() if isinstance(c, (int, float)))


def check_against_reference(r, ref_case, *, honesty=HONESTY):
    """The verified run ``r`` against its stored tight reference: finite; if converged, the
    reference's outcome and every reported quantity within its tolerance of the reference;
    always, the true error within ``honesty`` times the estimate (plus the reference's own
    error); if not converged, a diagnostic with pair, time and cause.  Returns the true
    velocity error (fraction of v_imp)."""
    _finite(r)
    a = r.accuracy
    ref, u = ref_case["reference"], ref_case["u"]
    assert ref_case["outcome_stable"], "the reference's two finest levels disagree: remake it"
    v_ref = float(sc.resolve(ref_case["scene"], ref_case["preset"], **ref_case["values"]).v_imp)
    true_v = _vel_error(r, ref["velocities"], v_ref)
    tol = a["tol"]
    if a["converged"]:
        assert r.outcome == ref["outcome"]
        assert true_v <= tol["velocity"] + u["velocity"]
    else:
        d = a["diagnostic"]
        assert d["pair"] and math.isfinite(d["t"]) and d["cause"]
    if r.outcome != ref["outcome"]:
        assert not a["converged"]
        return true_v
    assert true_v <= honesty * a["velocity_error"] + u["velocity"], (true_v, a["velocity_error"])
    for pair, rec in ref["restitution"].items():
        for key, value in rec.items():
            err = abs(r.restitution[pair][key] - value)
            est = a["per_pair"][pair][key]
            assert err <= honesty * est + u[f"{key}_{pair}"], (pair, key, err, est)
            if a["converged"]:
                allowed = (max(tol["theta_R"] * abs(value), tol["theta_R_floor_deg"]) if key == "theta_R_deg"
                           else tol["restitution"])
                assert err <= allowed + u[f"{key}_{pair}"]
    return true_v


def _run_case(name, engine="mujoco", **kw):
    case = REFS[name]
    return sc.run(case["scene"], engine=engine, preset=case["preset"], numerics=case.get("numerics"),
                  **case["values"], **kw), case


# ------------------------------------------------------------------ Stokes's cradle transitions
SWEEP = [n for n in REFS if n.startswith(("hmu_cs_tk_", "lmu_cs_tn_"))]


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("name", SWEEP)
def test_stokes_cradle_through_its_transitions(name, engine):
    """hmu_cs_tk every 0.04 m/s over 1.0-1.6 and lmu_cs_tn over 0.4-1.0 (Table 3.2
    presets released on their strings): the default policy lands on a wrong branch at
    1.28-1.48 m/s (V1 off by 6-7 % of v_imp: the two nearly simultaneous rebounds fire in
    the wrong order); the verified run must see it, refine, and end within 1 % of v_imp of
    the tight reference with an honest estimate.  PyBullet takes the same steps as MuJoCo
    (to ~1e-8 v_imp), so the MuJoCo reference serves both."""
    r, case = _run_case(name, engine)
    check_against_reference(r, case)
    assert r.accuracy["converged"], r.accuracy["diagnostic"]


def test_the_readme_example_at_1_38_m_s():
    """hmu_cs_tk at 1.38 m/s (README and `make demo`): the default policy gave V1 = 0.283
    m/s against the converged 0.372 (issue 9: the 2-3 pair's rebound fired before the 1-2
    pair's inside one step).  With events located in time the default is on the converged
    branch (within 1e-3 v_imp of the tight reference), and the verified run confirms it
    with its twin: converged at level 1, its estimate bounding the true error."""
    r, case = _run_case("hmu_cs_tk_1.38", verify=False)
    ref = case["reference"]
    assert r.outcome == ref["outcome"] == "FS"
    assert _vel_error(r, ref["velocities"], 1.38) < 1e-3 + case["u"]["velocity"]
    v, _ = _run_case("hmu_cs_tk_1.38")
    assert v.accuracy["converged"] and v.accuracy["reported_level"] == 1
    check_against_reference(v, case)


# ------------------------------------------------------------------ pairs that stick, turn and separate
@pytest.mark.parametrize("name", ["srs_free30", "srs_free60", "srs_pend40"])
def test_srs_rotation_angle(name):
    """The three SRS cases of issue 9 (theta_R at the default step: -59 %, -19 %, -8.4 %):
    verified within a budget of 4 refinements (2**4 = 16x the default), the run must
    converge (theta_R within 1 %; all three do at level 1, measured), and its estimate bounds
    the true error against the self-convergence reference (levels 2**6-2**7 finer, on the
    second-order rotating-frame step).  A run that did not converge fails here."""
    r, case = _run_case(name, budget="levels=4")
    a = r.accuracy
    assert a["converged"], f"{name} did not converge within 4 refinements: {a.get('diagnostic')}"
    check_against_reference(r, case)
    assert r.outcome == "SRS" and a["theta_R_error_deg"] is not None


# ------------------------------------------------------------------ films, viscosities, St*
def _theory(scene, **values):
    return sc.run(scene, **values)


#: the converged rig against the closed form of the wet pair, along the line of centres
#: (the closed form's axis): the rig carries strings and gravity through the collision, the
#: closed form does not (docs/physics.md section 8).  e_w: measured <= 2.3e-5 (1.01 St*);
#: the velocities: the strings' impulse over the collision moves the pair's mean velocity
#: by up to 1.8e-4 of v_imp (1e-3 Pa s; 7e-5 at 99 Pa s), which no refinement removes
RIG_VS_CLOSED_FORM = 1e-4
STRING_IMPULSE = 3e-4
#: a stuck pair's velocities are read once its relative speed is below 1e-3 v_imp (the
#: settle rule: 0.1 of the 1 % arrest fraction), so they may differ by that much
SETTLE_SPREAD = 1e-3


@pytest.mark.parametrize("values", [
    {"x0": 8e-6, "x_b": 0.2e-6},                 # an 8 um film on 0.2 um roughness, v_imp 0.1 m/s
    {"x0": 8e-6, "x_b": 0.2e-6, "St": 3.0},
    {"mu": 99.0},                                 # sticks
    {"mu": 1e-3},                                 # nearly dry
], ids=["film8", "film8_St3", "mu99", "mu1e-3"])
def test_wet_pair_extremes_against_the_closed_form(values):
    """The closed form (docs/physics.md section 4) at the impact speed the swing delivered
    (measured at film contact, within 1e-3 of v_imp): outcome, e_w and the velocities
    along the line of centres within the verified run's estimate plus the rig-vs-closed-
    form difference; a stuck pair moves at the closed form's common speed within the
    settle rule's spread."""
    r = sc.run("wet-pair", engine="mujoco", **values)
    _finite(r)
    a = r.accuracy
    u0 = r.extra["striker_speed"]
    th = _theory("wet-pair", **{k: v for k, v in values.items() if k != "St"}, v_imp=u0)
    assert a["converged"] and r.outcome == th.outcome
    assert abs(r.restitution["12"]["e_w"] - th.restitution["12"]["e_w"]) <= a["per_pair"]["12"]["e_w"] + RIG_VS_CLOSED_FORM
    ux = [r.velocities[k][0] for k in ("sphere_1", "sphere_2")]
    ux_th = [th.velocities[k][0] for k in ("sphere_1", "sphere_2")]
    allowed = (a["velocity_error"] + STRING_IMPULSE) * u0
    if r.outcome == "stick":
        assert abs(sum(ux) - sum(ux_th)) / 2 <= allowed and abs(ux[1] - ux[0]) <= SETTLE_SPREAD * u0
    else:
        assert max(abs(x - y) for x, y in zip(ux, ux_th)) <= allowed


@pytest.mark.parametrize("factor", [0.99, 1.01])
def test_wet_pair_within_one_percent_of_the_critical_stokes_number(factor):
    """St* of the head-on wet pair (closed form, docs/physics.md section 4; Fig. 6.2's
    1.4): at 0.99 St* the pair sticks, at 1.01 St* it bounces with the closed form's small
    e_w (steep there: de_w/dSt ~ 2.9), which the rig lands within its estimate."""
    St_star = _theory("wet-pair").extra["St_star"]
    th = _theory("wet-pair", St=factor * St_star)
    r = sc.run("wet-pair", engine="mujoco", St=factor * St_star)
    assert r.accuracy["converged"] and r.outcome == th.outcome == ("stick" if factor < 1 else "bounce")
    assert abs(r.restitution["12"]["e_w"] - th.restitution["12"]["e_w"]) <= (
        r.accuracy["per_pair"]["12"]["e_w"] + RIG_VS_CLOSED_FORM)


def test_stokes_cradle_at_99_pa_s_sticks_with_the_momentum_of_the_striker():
    """99 Pa s: fully agglomerated (theory FA); the three spheres move at v_imp/3
    (momentum; the strings' impulse over the ~5 ms collision is ~1e-4 of it) and differ
    by less than the settle threshold (|v_n| < 1e-3 v_imp, 0.1 of the arrest fraction)."""
    r = sc.run("stokes-cradle", engine="mujoco", mu=99.0)
    _finite(r)
    v = float(sc.resolve("stokes-cradle", None, mu=99.0).v_imp)
    a = r.accuracy
    assert a["converged"] and r.outcome == "FA" == _theory("stokes-cradle", mu=99.0).outcome
    ux = [r.velocities[f"sphere_{i}"][0] for i in (1, 2, 3)]
    assert abs(sum(ux) / 3 - v / 3) <= a["velocity_error"] * v + 3e-4 * v
    assert max(ux) - min(ux) <= 1e-3 * v


def test_stokes_cradle_at_1e_3_pa_s():
    r, case = _run_case("stokes_mu1e-3")
    check_against_reference(r, case)
    assert r.accuracy["converged"] and r.outcome == _theory("stokes-cradle", mu=1e-3).outcome


# ------------------------------------------------------------------ grazing impacts
@pytest.mark.parametrize("name", ["pend85", "pend89", "free85", "free89"])
def test_grazing_oblique_impacts(name):
    """theta0 of 85 and 89 deg, on strings and free: e_n > 1 (ch. 6.5) at 89 deg free;
    converged within tolerance against the tight reference, the estimate honest."""
    r, case = _run_case(name)
    check_against_reference(r, case)
    assert r.accuracy["converged"], r.accuracy["diagnostic"]


# ------------------------------------------------------------------ stiff dry contacts, long swings
#: LAMMPS, chrome, 0.6 m/s, touching targets, Hertz (issue 9), and its printed precision
LAMMPS_HERTZ = (-0.0425714, 0.0458418, 0.5967296)


def test_stiff_hertz_at_the_coarsest_fixed_step():
    """Chrome Hertz (contact time 86 us at 0.6 m/s) with fixed steps.  The explicit contact
    force is stable for omega dt <= 2 of the stiffest contact mode: omega^2 <= 2 k/m for
    the middle sphere touching both neighbours (Gershgorin), k = dF/dxi at the estimated
    maximum overlap, so 3.02e-5 s is the coarsest allowed step; 3e-5 s, about three steps
    per contact, runs and its verified run sees its twin differ and halves the step until
    the velocities are within 1 % of v_imp of LAMMPS, with an honest estimate (measured:
    level 6, dt 4.7e-7 s, 571 steps in all, 1e-5 v_imp from LAMMPS).  Coarser
    fixed steps (1e-4 s: the touch is located, so the contact starts at zero overlap and
    the next step overshoots) are refused up front in one line naming --dt and the limit,
    never a result with impossible physics."""
    r = sc.run("newtons-cradle", engine="mujoco", law="hertz", v_imp=0.6, start="contact",
               dt_policy="fixed", dt=3e-5)
    _finite(r)
    a = r.accuracy
    err = max(abs(r.velocities[f"sphere_{i + 1}"][0] - LAMMPS_HERTZ[i]) for i in range(3)) / 0.6
    assert a["converged"] and r.outcome == "striker_reverses" and a["reported_level"] >= 3
    assert err <= a["velocity_error"] + 1e-7 and err <= 0.01
    default = sc.run("newtons-cradle", engine="mujoco", law="hertz", v_imp=0.6, start="contact",
                     dt_policy="fixed", dt=3e-5, verify=False)
    # three steps per contact: off LAMMPS by more than the 1 % asked (so it must refine)
    assert max(abs(default.velocities[f"sphere_{i + 1}"][0] - LAMMPS_HERTZ[i]) for i in range(3)) / 0.6 > 0.02
    for dt in (1e-4, 2e-4):
        with pytest.raises(sc.ParameterError, match=r"--dt=0\.000[12] s .*omega dt > 2.*up to 3\.02e-05 s"):
            sc.run("newtons-cradle", engine="mujoco", law="hertz", v_imp=0.6, start="contact",
                   dt_policy="fixed", dt=dt)


def _energy(rig, st):
    """Kinetic + gravitational + string energy (J) of the rig's spheres at state ``st``."""
    g = rig.gravity
    e = 0.0
    for sp, p, u, w in zip(rig.spheres, st.positions, st.velocities, st.angular_velocities):
        e += 0.5 * sp.mass * sum(c * c for c in u) + 0.5 * sp.inertia * sum(c * c for c in w)
        e -= sp.mass * sum(gi * pi for gi, pi in zip(g, p))
    for s in rig.strings:
        d = math.dist(st.positions[s.sphere], s.pivot)
        if d > s.length:
            e += 0.5 * s.stiffness * (d - s.length) ** 2
    return e


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_twenty_seconds_of_free_swinging(engine):
    """The wet-pair rig's striker released on its V strings and left to swing for 20 s
    (ten periods, through the target: sphere contacts are off and nothing is injected):
    the energy drifts by less than 1e-3 of the swing energy at the 1 ms free-flight step
    (measured 7e-4, both engines) and the drift is first order in the step (semi-implicit
    Euler): halving the step halves it."""
    spec = sc.resolve("wet-pair")
    rig = rig_from_spec(spec)
    e_swing = 0.5 * rig.spheres[0].mass * spec.v_imp ** 2
    drifts = []
    for dt in (1e-3, 5e-4):
        stepper, _ = make_stepper(engine, rig)
        zero = [(0.0, 0.0, 0.0)] * len(rig.spheres)
        stepper.push(zero, zero)
        e0 = _energy(rig, stepper.state())
        stepper.step_many(dt, int(round(20.0 / dt)))
        st = stepper.state()
        stepper.close()
        assert st.time == pytest.approx(20.0)
        drifts.append(abs(_energy(rig, st) - e0) / e_swing)
    assert drifts[0] < 1e-3
    assert 1.7 < drifts[0] / drifts[1] < 2.3


# ------------------------------------------------------------------ strings off
def test_oblique_pair_with_strings_off():
    """An oblique pendulum pair with its strings cut (theta0 30 deg): the doublet turns
    slowly and separates (SRS, theory) about 1.7 s after contact.  The default window (4 s
    for this case) lets it: converged against the tight reference.  Given only 1.2 s, the
    verified run says NOT CONVERGED, naming the time limit as the cause, and does not
    refine in vain (two levels)."""
    case = REFS["strings_off"]  # (made with t_window 3 s: the answer is the separation's, not the window's)
    r = sc.run("oblique-pendulum", engine="mujoco", strings="off", theta0=30.0)
    check_against_reference(r, case)
    assert r.accuracy["converged"] and r.outcome == "SRS"
    assert r.outcome == _theory("oblique-pendulum", strings="off", theta0=30.0).outcome
    short = sc.run("oblique-pendulum", engine="mujoco", strings="off", theta0=30.0, numerics={"t_window": 1.2})
    a = short.accuracy
    assert not a["converged"] and len(a["levels"]) == 2 and "t_window" in a["diagnostic"]["cause"]
    assert a["diagnostic"]["pair"] == "12" and math.isfinite(a["diagnostic"]["t"])
