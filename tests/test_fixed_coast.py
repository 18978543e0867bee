"""Fixed steps and the free-flight fast path: a dry touch is located on every path.

Under the fixed policy no step rule shortens the step before a touch, so the fast path
(:func:`stokes_cradle.runners.rig.free_flight.coast`, and its C mirror) must stop coasting
while a step could cross a touch; the loop's event guards then locate it, as they do in a
logged run (which never coasts).  Before this, an unlogged Python run coasted across the
touch and started the contact at a deep overlap: Newton's cradle (LSD, 3.2e-5 s) gave
v_3 = 0.5286 m/s instead of 0.5228 m/s, and Hertz from contact (3e-5 s, v_imp 0.6 m/s)
gave v_3 = 0.751 m/s, more than v_imp, with energy created.  Each case is run four ways
(Python and compiled loop, logged and unlogged) and the whole results compared with ``==``.
"""
from __future__ import annotations

import pytest

import stokes_cradle as sc
from run_record import run_record



def _four_ways(tmp_path, **kw):
    runs = {}
    for kernel in ("python", "compiled"):
        for logged in (False, True):
            log = {"log": str(tmp_path / f"{kernel}.rrd")} if logged else {}
            runs[kernel, logged] = sc.run("newtons-cradle", engine="mujoco", dt_policy="fixed", verify=False,
                                          kernel=kernel, **log, **kw)
    assert runs["compiled", False].extra["kernel"]["loop"] == "compiled"
    return runs


# (case, its parameters): the coarsest fixed steps allowed (contact_stability: omega dt <= 2
# of the stiffest contact mode), from release (the swing is coasted up to the touch) and
# from contact (the first step would cross the touch at once)
CASES = {
    "lsd-release-3.2e-5": {"law": "lsd", "dt": 3.2e-5},
    "hertz-contact-3e-5": {"law": "hertz", "v_imp": 0.6, "start": "contact", "dt": 3e-5},
}


@pytest.mark.parametrize("case", list(CASES))
def test_python_compiled_logged_unlogged_agree(case, tmp_path):
    runs = _four_ways(tmp_path, **CASES[case])
    ref = run_record(runs["python", True])
    for key, r in runs.items():
        assert run_record(r) == ref, key
    r = runs["python", False]
    # every touch and separation located: 2 touches (1-2, then 2-3 of the touching targets,
    # which start at zero gap and are not crossed) and their separations
    assert r.extra["events_located"] >= 2 and r.extra["events_unlocated"] == 0
    # momentum along the line is conserved by the contact forces (equal masses: the sum of
    # the three x velocities is v_imp, less what the strings give in the few ms after
    # release from contact: measured < 0.3 % of v_imp at these steps; 1 % allowed)
    v_imp = CASES[case].get("v_imp", 0.5)
    p = sum(r.velocities[f"sphere_{i + 1}"][0] for i in range(3))
    assert abs(p - v_imp) <= 0.01 * v_imp
    if CASES[case]["law"] == "hertz":
        # elastic Hertz creates no energy once the touch is located (measured E/E_0 = 0.965
        # at 3e-5 s; the old unlogged Python run, its touch crossed: 1.57).  LSD at 3.2e-5 s
        # (two steps per contact) still gains 9.5 %: stable, not accurate (a verified run
        # refines), so it is not asserted here
        e = sum(r.velocities[f"sphere_{i + 1}"][0] ** 2 for i in range(3)) / v_imp ** 2
        assert e <= 1.0


def test_too_stiff_fixed_step_is_refused_in_one_line():
    """LSD chrome at 3e-4 s: omega = sqrt(kn/m) = 4.3e4 rad/s, omega dt = 13 (the middle
    sphere's mode sqrt(2) higher): the located touch then runs away (23 J from 0.008 J).
    Refused before the run, naming --dt and the stable limit 2/(sqrt(2) omega) = 3.28e-5 s;
    the CLI exits 2 with that line."""
    with pytest.raises(sc.ParameterError, match=r"--dt=0\.0003 s .*lsd.*omega dt > 2.*up to 3\.28e-05 s"):
        sc.run("newtons-cradle", engine="mujoco", law="lsd", dt_policy="fixed", dt=3e-4, verify=False)


def test_native_baseline_is_not_refused():
    """The refusal is about our explicit contact force: a native-contact baseline (MuJoCo's
    own sphere contacts, nothing of ours injected) runs at the same step."""
    r = sc.run("newtons-cradle", engine="mujoco-native", law="lsd", dt_policy="fixed", dt=3e-4, verify=False)
    assert r.steps > 0 and r.extra["kernel"]["loop"] == "python"
