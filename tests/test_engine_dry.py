"""Dry Newton's cradle on the engines (ch. 2): the seven soft laws of forces/dry.py injected
every step (overlap xi = -x, history committed on accepted steps), the hard-sphere law as
an instantaneous chain of binary collisions, against the theory's simultaneous 1-D
integration (:func:`stokes_cradle.runners.theory.newtons.cradle_velocities`, strings ignored there;
the engine carries them, ~1e-3 N against ~1e3 N contact forces) and against LAMMPS.

LAMMPS references (issue 9: ``pair granular``, chrome, 0.6 m/s, touching targets,
dt 1e-9 s; printed to 7 decimals, so +-5e-8 m/s): the theory agrees with them to 4e-8
(Hertz) and 1e-7 (KK) of v_imp.
"""
import dataclasses

import pytest

import stokes_cradle as sc

from stokes_cradle.forces.dry_names import DRY_LAW_NAMES
from stokes_cradle.forces.hard_sphere import hard_sphere_chain
from stokes_cradle.runners.rig.dt_policy import NumericalSettings
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.runners.theory.newtons import cradle_velocities
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec

V = 0.5
#: (V1, V2, V3) m/s, LAMMPS, chrome at 0.6 m/s, touching targets (issue 9)
LAMMPS = {"hertz": (-0.0425714, 0.0458418, 0.5967296), "kk": (-0.0401559, 0.0493664, 0.5907895)}
#: the printed precision of the LAMMPS values, as a fraction of 0.6 m/s
LAMMPS_DIGITS = 5e-8 / 0.6


def _spec(law="hertz", gap=0.0, **over):
    return resolve("newtons-cradle", None, dict({"law": law, "gap_23": gap, "start": "contact", "v_imp": V}, **over))


def _V(r):
    return [r.velocities[f"sphere_{i}"][0] for i in (1, 2, 3)]


def test_two_ball_hertz_exchange():
    """Elastic Hertz, equal masses: the striker stops and the target leaves at v
    (both within 0.2 % of v: 50 steps per contact time, measured error ~1e-4)."""
    spec = _spec()
    rig = rig_from_spec(spec)
    two = dataclasses.replace(rig, spheres=rig.spheres[:2], strings=tuple(s for s in rig.strings if s.sphere < 2),
                              pairs=((0, 1),))
    r = run(spec, "mujoco", rig=two)
    v1, v2 = r.velocities["sphere_1"][0], r.velocities["sphere_2"][0]
    # the elastic exchange is exact for equal masses; 50 steps per contact time resolve it
    # to 1e-4 v (measured); 5e-4 catches a contact that loses 0.1 % of the energy
    assert abs(v1) < 5e-4 * V and v2 == pytest.approx(V, rel=5e-4)
    assert r.restitution["12"]["e"] == pytest.approx(1.0, abs=5e-4)


def test_striker_reverses_with_touching_targets_not_with_gapped():
    touching = run(_spec(gap=0.0), "mujoco")
    gapped = run(_spec(gap=1e-4), "mujoco")
    assert touching.outcome == "striker_reverses" and _V(touching)[0] < -0.05 * V
    assert gapped.outcome != "striker_reverses" and _V(gapped)[0] > -1e-3 * V
    assert _V(gapped)[2] == pytest.approx(V, rel=2e-3)  # gapped: two binary exchanges


@pytest.mark.parametrize("gap", [0.0, 1e-4])
@pytest.mark.parametrize("law", DRY_LAW_NAMES)
def test_velocities_match_simultaneous_theory(law, gap):
    """V1, V2, V3 within 1e-3 of v_imp of the theory's simultaneous integration (which
    agrees with LAMMPS to 1e-7 v_imp), touching and 0.1 mm-gapped targets, at the default
    policy (50 steps per contact time; first pass: the striker's catch-up of the middle
    sphere after ~s is not waited for on either side).  Measured <= 1.7e-4 v_imp since dry
    contacts end at separation (5.8e-4 before, LSD gapped); V1 and V2 of touching targets
    are ~0.04 v_imp, so the bound is 2.5 % of the striker's reversal (the old 0.02 v_imp let
    a 50 % error pass)."""
    r = run(_spec(law, gap=gap), "mujoco")
    Vt = cradle_velocities(law, "chrome", V, gap, max_flight_time=0.01)
    for a, b in zip(_V(r), Vt):
        assert a == pytest.approx(b, abs=1e-3 * V)
    assert r.extra["settled"] and r.steps < 400


@pytest.mark.parametrize("law", ["hertz", "kk"])
def test_verified_cradle_matches_lammps(law):
    """Chrome at 0.6 m/s, touching targets, verified to 1e-3 of v_imp and 1e-3 in each
    restitution: within the run's own error estimate of LAMMPS (plus the 7 printed digits
    of the LAMMPS values), so the estimate is honest here too (measured at 1e-4 of v_imp,
    level 8: Hertz 5e-8, KK 1e-7 v_imp from LAMMPS, the LAMMPS values' own digits)."""
    r = sc.run("newtons-cradle", engine="mujoco", law=law, gap_23=0.0, start="contact", v_imp=0.6,
               tol="v=1e-3,e=1e-3")
    a = r.accuracy
    assert a["converged"] and r.outcome == "striker_reverses"
    err = max(abs(x - y) for x, y in zip(_V(r), LAMMPS[law])) / 0.6
    assert err <= a["velocity_error"] + LAMMPS_DIGITS + 2e-6
    assert a["velocity_error"] <= 1e-3


def test_elastic_hertz_cradle_conserves_energy():
    """Hertz is elastic (no dissipation, Table 2.1): the kinetic energy after the pass is
    the striker's before it, to the resolution of the contact.  At the default 50 steps
    per contact the energy changes by 7e-6 of it (measured; 4e-5 before the velocity-Verlet
    dry kicks); a verified run (1e-4 of v_imp) keeps the change below the bound its
    velocity estimate implies, 2 sum|V_i|/v E, plus the strings' and gravity's work over
    the 0.2 ms pass (~1e-8)."""
    spec = _spec("hertz", v_imp=0.6)
    default = run(spec, "mujoco")
    ke = lambda r: sum(v * v for v in _V(r)) / 0.6 ** 2  # noqa: E731  (equal masses)
    assert abs(ke(default) - 1.0) < 5e-5
    r = sc.run("newtons-cradle", engine="mujoco", law="hertz", gap_23=0.0, start="contact", v_imp=0.6,
               tol="v=1e-4,e=1e-2")
    bound = 2.0 * sum(abs(v) for v in _V(r)) / 0.6 * r.accuracy["velocity_error"] + 1e-7
    assert abs(ke(r) - 1.0) <= bound <= 2.3e-4  # bound <= 2 (sum|V|/v) tol: measured change 1e-8


def test_gapped_hertz_matches_theory():
    r = run(_spec("hertz", gap=1e-4), "mujoco")
    Vt = cradle_velocities("hertz", "chrome", V, 1e-4, max_flight_time=0.01)
    for a, b in zip(_V(r), Vt):
        assert a == pytest.approx(b, abs=1e-4 * V)  # elastic, binary: measured 3e-6 v_imp


def test_hard_sphere_chain():
    """law 'hard': impulses at touch, the chain of binary collisions resolved within the
    instant (eqs 2.2-2.4): equal to the hard-sphere series to round-off (1e-9 v)."""
    spec = _spec("hard")
    r = run(spec, "mujoco")
    u, _ = hard_sphere_chain([V, 0.0, 0.0], spec.sphere_mass, spec.e_dry)
    for a, b in zip(_V(r), u):
        assert a == pytest.approx(b, abs=1e-9)


def test_contact_resolution_converges():
    """Doubling the steps per contact changes V by less than 5e-4 v (the default 50 steps
    per estimated contact time is converged to that)."""
    a = _V(run(_spec("kk"), "mujoco"))
    b = _V(run(_spec("kk"), "mujoco", settings=NumericalSettings(contact_steps=100)))
    assert max(abs(x - y) for x, y in zip(a, b)) < 5e-4 * V
