"""Dry contacts on the rig engines (issue 9 item 6): a contact ends at separation (not when
the force turns attractive) and is logged; its duration is reported as the theory does
(t12, t23); velocities and durations converge at second order in contact_steps; the
energy lost per contact matches the law's own; the dry cradle agrees with LAMMPS.

References: the theory's simultaneous three-body integration
(runners/theory/newtons.py, DOP853 at rtol 1e-10, strings ignored; it agrees with LAMMPS
to 1e-7 v_imp and 0.01 us), the laws' closed forms (forces/dry_elastic.py, dry_plastic.py), and LAMMPS ``pair
granular`` (chrome, 0.6 m/s, touching targets, dt 1e-9 s: issue 9).
"""
import math

import pytest

from stokes_cradle.forces.dry import dry_law
from stokes_cradle.runners.rig.dt_policy import NumericalSettings
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.runners.theory import run_theory
from stokes_cradle.runners.theory.newtons import integrate_chain
from stokes_cradle.scenes.catalog import resolve

V = 0.6
#: LAMMPS pair granular, chrome, 0.6 m/s, touching targets, dt 1e-9 s (issue 9): V (m/s), t12, t23 (s)
LAMMPS = {"hertz": ((-0.0425714, 0.0458418, 0.5967296), 99.08e-6, 131.79e-6),
          "kk": ((-0.0401559, 0.0493664, 0.5907895), 96.20e-6, 127.21e-6)}


def _spec(law, gap=0.0, **over):
    return resolve("newtons-cradle", None, dict({"law": law, "gap_23": gap, "v_imp": V, "start": "contact"}, **over))


def _V(r):
    return [r.velocities[f"sphere_{i}"][0] for i in (1, 2, 3)]


def _err(r, th):
    """(max |dV|/v_imp, |dt12|, |dt23|) against the theory."""
    dv = max(abs(a - b) for a, b in zip(_V(r), _V(th))) / V
    return dv, abs(r.extra["t12"] - th.extra["t12"]), abs(r.extra["t23"] - th.extra["t23"])


def test_a_dry_contact_ends_at_separation_not_at_attraction():
    """Lee-Herrmann, touching targets: the dashpot makes the force attractive for the last
    ~1 us of each contact (k xi^1.5 < gamma3 m |dxi| below xi ~ 0.6 um).  Each contact is
    logged from touch to separation and lasts what the theory's does (to xi = 0) within
    0.05 us (measured 0.02-0.03 us at the default 50 steps per contact); ending at the
    force's sign change would cut about a microsecond off."""
    spec = _spec("lh")
    r = run(spec, "mujoco")
    th = run_theory(spec)
    kinds = [(e["pair"], e["event"]) for e in r.events]
    for pair in ("12", "23"):
        assert kinds.index((pair, "contact")) < kinds.index((pair, "separated"))
    assert r.extra["t12"] == pytest.approx(th.extra["t12"], abs=5e-8)
    assert r.extra["t23"] == pytest.approx(th.extra["t23"], abs=5e-8)
    assert r.extra["t123"] == pytest.approx(th.extra["t123"], abs=5e-8)
    assert r.extra["settled"] and r.outcome == th.outcome == "striker_reverses"


@pytest.mark.parametrize("law", ["hertz", "lh"])
def test_velocities_and_contact_durations_converge_at_second_order(law):
    """contact_steps 25, 50, 100, touching targets: the errors of V and of t12, t23 against
    the theory fall by ~4 per doubling (velocity Verlet with the dashpot at the integer-
    time speed, both ends of every contact landed on): observed order >= 1.7 on each
    halving (measured 1.8-2.1), and at 100 steps V within 1e-4 v_imp, t12 and t23 within
    0.02 us.  (Before: LH stuck at 1.2e-4 v_imp from 200 to 800 steps, the contact ended
    at the force's sign change.)"""
    spec = _spec(law)
    th = run_theory(spec)
    errs = [_err(run(spec, "mujoco", NumericalSettings(contact_steps=cs)), th) for cs in (25, 50, 100)]
    for q in range(3):
        for a, b in zip(errs[:-1], errs[1:]):
            assert math.log2(a[q] / b[q]) >= 1.7, (law, q, errs)
    dv, d12, d23 = errs[-1]
    assert dv < 1e-4 and d12 < 2e-8 and d23 < 2e-8


def _binary_reference(law, spec):
    """e of one binary contact at V: the closed form where the law has one, else the
    theory's two-body integration (DOP853, rtol 1e-10)."""
    L = dry_law(law)
    M = spec.sphere_mass
    params = L.parameters(spec.material.name, spec.radius, M / 2.0)
    e = L.closed_form_restitution(params, V)
    if e is None:
        e = integrate_chain(L, params, [M, M], [V, 0.0], [0.0]).contacts[0].restitution
    return e


@pytest.mark.parametrize("law", ["lsd", "kk", "lh", "wbce", "wbve"])
def test_energy_lost_per_contact_matches_the_law(law):
    """Targets 1 mm apart, so the striker's first contact is binary: its 1 - e (restitution
    from the relative normal speeds at touch and at separation) within 0.5 % of the law's
    own at the default settings (measured: LSD 0.03 %, KK 0.39 %, LH 0.08 %, WBCE 0.06 %,
    WBVE 0.10 %; before, 4.1 % low for LSD and 2.9 % for KK)."""
    spec = _spec(law, gap=1e-3)
    r = run(spec, "mujoco")
    e_ref = _binary_reference(law, spec)
    e = r.restitution["12"]["e"]
    assert abs((1.0 - e) - (1.0 - e_ref)) <= 5e-3 * (1.0 - e_ref)


@pytest.mark.parametrize("law", ["hertz", "kk"])
def test_dry_cradle_agrees_with_lammps(law):
    """Default settings, released on the strings: V within 3e-4 v_imp of LAMMPS (measured
    1.4-1.7e-4: the second-order error of 50 steps per contact; the strings and gravity,
    which LAMMPS and the theory leave out, move V by ~1e-6) and t12, t23 within 0.05 us
    (measured 0.02-0.03 us; LAMMPS prints them to 0.01 us)."""
    r = run(resolve("newtons-cradle", None, {"law": law, "v_imp": V}), "mujoco")
    V_ref, t12, t23 = LAMMPS[law]
    assert max(abs(a - b) for a, b in zip(_V(r), V_ref)) < 3e-4 * V
    assert r.extra["t12"] == pytest.approx(t12, abs=5e-8)
    assert r.extra["t23"] == pytest.approx(t23, abs=5e-8)
