"""References and errors of the work-precision bench
(:mod:`stokes_cradle.runners.bench.work_precision`).

A reference is the converged answer a case's runs are measured against
(:mod:`stokes_cradle.runners.bench.wp_cases` says which per case), with its own
uncertainty, measured where it is computed:

- closed form (the free wet pair, docs/physics.md section 4): exact to its bisection's
  round-off; uncertainty 0;
- theory at a tight tolerance: oblique solve_ivp at rtol 1e-12 (checked against 1e-11),
  the dry chain at rtol 1e-13 (checked against 1e-12); uncertainty = the difference;
- a tight rig run: MuJoCo with every resolution setting at 2**-8 of its default (checked
  against 2**-7; ``--quick`` 2**-6 against 2**-5); uncertainty = the difference, which for
  a first-order sequence is the reference's own error.

Errors of a run (:func:`errors`): velocities as the largest |u - u_ref| over spheres and
the compared components, over the impact speed v_imp (-); the case's restitution
coefficient (e_w, e_n or e_norm), largest absolute difference over pairs (-); theta_R of
oblique pairs (deg); and whether the outcome word equals the reference's.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from stokes_cradle.runners.bench.wp_cases import REFERENCE_H, Case, scaled

#: theory tolerances of the tight references and of their checks
OBLIQUE_RTOL = (1e-12, 1e-11)
CHAIN_RTOL = (1e-13, 1e-12)


@dataclass
class Reference:
    """A converged answer: outcome, velocities (m/s), restitution, the impact speed it is
    normalised by (m/s), how it was made, its uncertainty per error kind ('velocity' as a
    fraction of v_imp, 'e' absolute, 'theta_R' in deg), and its cost (s of CPU)."""

    source: str
    outcome: str
    velocities: dict
    restitution: dict
    v_imp: float
    uncertainty: dict = field(default_factory=dict)
    cost_s: float = 0.0
    steps: int = 0


def _timed(fn):
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def errors(result, ref: Reference, case: Case) -> dict:
    """The run's errors against ``ref``: err_velocity (fraction of v_imp), err_e (the
    case's coefficient, absolute), err_theta_R (deg; None for head-on scenes), outcome_ok."""
    axes = case.axes if case.axes is not None else (0, 1, 2)
    dv = 0.0
    for name, u_ref in ref.velocities.items():
        u = result.velocities.get(name)
        if u is None:
            return {"err_velocity": math.nan, "err_e": math.nan, "err_theta_R": math.nan, "outcome_ok": False}
        dv = max(dv, max(abs(float(u[k]) - float(u_ref[k])) for k in axes))
    de, dth = 0.0, None
    for pair, rec in ref.restitution.items():
        got = result.restitution.get(pair, {})
        if case.e_key in rec:
            de = max(de, abs(float(got.get(case.e_key, math.nan)) - float(rec[case.e_key])))
        if "theta_R_deg" in rec:
            d = abs(float(got.get("theta_R_deg", math.nan)) - float(rec["theta_R_deg"]))
            dth = d if dth is None else max(dth, d)
    return {"err_velocity": dv / ref.v_imp, "err_e": de, "err_theta_R": dth,
            "outcome_ok": result.outcome == ref.outcome}


def _uncertainty(a, b, case: Case) -> dict:
    """The difference of two reference runs, per error kind."""
    tmp = Reference("check", b.outcome, b.velocities, b.restitution, 1.0)
    e = errors(a, tmp, case)
    return {"velocity": e["err_velocity"], "e": e["err_e"], "theta_R": e["err_theta_R"],
            "outcome_stable": a.outcome == b.outcome}


def _scrub(values: dict) -> dict:
    return {n: [float(c) for c in u] for n, u in values.items()}


def _ref_from(result, source, v_imp, unc, cost, steps=0) -> Reference:
    return Reference(source, result.outcome, _scrub(result.velocities),
                     {p: {k: float(v) for k, v in rec.items() if isinstance(v, (int, float))}
                      for p, rec in result.restitution.items()}, v_imp, unc, cost, steps)


def theory_reference(case: Case, spec) -> Reference:
    """The theory at its tight tolerance (the reference of the theory's own ladders)."""
    v_imp = float(spec.v_imp)
    if case.scene == "wet-pair":
        from stokes_cradle.runners.theory import run_theory

        r, cost = _timed(lambda: run_theory(spec))
        return _ref_from(r, "closed form (docs/physics.md section 4)", v_imp,
                         {"velocity": 0.0, "e": 0.0, "theta_R": None, "outcome_stable": True}, cost)
    if case.scene.startswith("oblique"):
        from stokes_cradle.runners.theory.oblique import oblique_theory

        tight, check = OBLIQUE_RTOL
        r, cost = _timed(lambda: oblique_theory(spec, method="ivp", rtol=tight))
        c = oblique_theory(spec, method="ivp", rtol=check)
        return _ref_from(r, f"theory, solve_ivp rtol {tight:g} (checked at {check:g})", v_imp,
                         _uncertainty(r, c, case), cost, r.steps)
    if case.scene == "newtons-cradle":
        from stokes_cradle.runners.theory.newtons import newtons_cradle_theory

        tight, check = CHAIN_RTOL
        r, cost = _timed(lambda: newtons_cradle_theory(spec, rtol=tight))
        c = newtons_cradle_theory(spec, rtol=check)
        return _ref_from(r, f"theory, three-body chain rtol {tight:g} (checked at {check:g})", v_imp,
                         _uncertainty(r, c, case), cost)
    raise ValueError(f"no tight theory reference for scene {case.scene}")


def rig_reference(case: Case, spec, quick: bool = False) -> Reference:
    """A tight MuJoCo run (the policy scaled by 2**-8, checked at 2**-7; quick 2**-6 / 2**-5)."""
    from stokes_cradle.runners.rig.run_loop import run as run_rig

    h, h_check = (REFERENCE_H[0] * 4, REFERENCE_H[1] * 4) if quick else REFERENCE_H
    r, cost = _timed(lambda: run_rig(spec, "mujoco", scaled(h)))
    c = run_rig(spec, "mujoco", scaled(h_check))
    return _ref_from(r, f"mujoco, every tolerance x 2^{round(math.log2(h))} (checked at 2^{round(math.log2(h_check))})",
                     float(spec.v_imp), _uncertainty(r, c, case), cost, r.steps)


def reference(case: Case, spec, quick: bool = False) -> Reference:
    """The reference of the case's engine runs (its ``reference`` kind)."""
    if case.reference == "rig":
        return rig_reference(case, spec, quick)
    return theory_reference(case, spec)


def published_check(case: Case, ref: Reference) -> str | None:
    """The reference against the case's published values (e.g. LAMMPS), as a text line."""
    if not case.published:
        return None
    d = max(abs(ref.velocities[n][0] - v) for n, v in case.published.items()) / ref.v_imp
    return (f"reference vs LAMMPS (pair granular, dt 1e-9 s; issue 9; printed to 7 digits): "
            f"max |dV| = {d:.1e} v_imp")
