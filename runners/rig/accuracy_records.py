"""The ``accuracy`` record every RunResult carries (:data:`RECORD_FIELDS`) and the records
of the runs whose error is not estimated by refined twins: the theory's, a native-contact
baseline's, an unverified rig run's.  Split from :mod:`.accuracy` so that a theory run
imports none of the rig's step machinery (start-up, issue 22)."""
from __future__ import annotations

from typing import Any

#: what the ``accuracy`` record of a RunResult holds (every engine fills the same keys;
#: sweeps flatten it to columns acc.<key>[.<subkey>], runners/sweep/table.py)
RECORD_FIELDS = {
    "method": "how the estimate was made: 'refined twin runs', 'closed form', 'ODE integrator', "
              "'native engine contacts', 'not estimated'",
    "estimated": "True when the errors below were measured on this run",
    "converged": "True: every estimate within its tolerance, outcome stable, settled, possible, events "
                 "resolved; False: not; None: not checked",
    "velocity_error": "estimated error of the reported velocities, largest over spheres and components, "
                      "as a fraction of v_imp (-)",
    "restitution_error": "largest estimated error of the reported restitution coefficients (absolute, -)",
    "theta_R_error_deg": "largest estimated error of the reported theta_R (deg), None without theta_R",
    "theta_R_rel_error": "the same as a fraction of |theta_R| (-)",
    "per_pair": "per pair {'e_w'|'e_n'|'e'|'e_norm'|...: error (-), 'theta_R_deg': error (deg)}",
    "outcome_stable": "the outcome word (and settled flag) of the last two levels agree",
    "settled": "the reported run's outcome settled before the time limit",
    "tol": "the tolerance the run had to meet: velocity (fraction of v_imp), restitution (absolute), "
           "theta_R (relative; floor theta_R_floor_deg)",
    "order": "observed order per quantity from the last three levels (None with two)",
    "asymptotic": "False if a quantity's levels are not (yet) a converging sequence",
    "levels": "each level run: level, outcome, settled, steps and its settings (numerics); deterministic",
    "reported_level": "the level whose result is reported (the finest run)",
    "numerics": "the --numerics/--dt settings that reproduce the reported run with --no-verify",
    "cost": "totals over every level: runs, steps, wall_s (s), level_wall_s (s, per level, each its own run's), "
            "twin_thread (level 1 stepped on a second thread while level 0 ran), log_rerun_wall_s (s, with a log); "
            "the only timing in the record",
    "diagnostic": "when not converged: {quantity, pair, t (s), cause, where, estimate, tol}",
    "impossible": "why the reported outcome cannot be the physics (e.g. S with a gap that never entered "
                  "the film), or None",
    "unresolved_order": "the first instant where two pairs' nearly simultaneous rebounds were not resolved in "
                        "time at the reported level ({t, pair, other, overshoot}), or None",
    "note": "free text (theory, native baselines, not estimated)",
    "integrator": "the theory's ODE integrator and its tolerance (ODE-based theories only; None otherwise)",
}


def blank_record(**values) -> dict[str, Any]:
    """A record with every key of :data:`RECORD_FIELDS` (None, or {} for per_pair), then
    ``values``: every engine's record has the same keys."""
    rec: dict[str, Any] = {k: None for k in RECORD_FIELDS}
    rec["per_pair"] = {}
    rec.update(values)
    return rec


def unverified_accuracy(why: str = "verification off (--no-verify / verify=False)") -> dict[str, Any]:
    """The record of a rig run whose error was not estimated."""
    return blank_record(method="not estimated", estimated=False, note=why)


def native_accuracy() -> dict[str, Any]:
    """The record of a native-contact baseline (the engine's own sphere contacts)."""
    rec = unverified_accuracy("native baseline: the engine's own contact model replaces our laws; its error "
                              "is that of the model (against the laws and the theory), not estimated")
    rec["method"] = "native engine contacts"
    return rec


def theory_accuracy(result) -> dict[str, Any]:
    """The theory's record: the closed forms are exact (round-off); the ODE-based theories
    give their integrator and tolerance."""
    scene, extra = result.scene, result.extra
    closed = (scene in ("wet-pair", "stokes-cradle", "wet-wall")
              or (scene == "newtons-cradle" and result.params.get("law") == "hard"))
    if closed:
        how = {"wet-pair": "closed form of the reduced wet normal equations (docs/physics.md section 4)",
               "stokes-cradle": "series of closed-form binary wet collisions (docs/physics.md section 5)",
               "wet-wall": "closed form of the wet pair with a = R, m = M (docs/physics.md section 12)",
               "newtons-cradle": "hard-sphere series, eqs 2.2-2.4"}[scene]
        return blank_record(method="closed form", estimated=True, converged=True, velocity_error=0.0,
                            restitution_error=0.0, outcome_stable=True, settled=True, note=f"exact to round-off: {how}")
    if scene == "newtons-cradle":
        integ = {"name": "DOP853 (scipy solve_ivp) with contact events", "rtol": extra.get("rtol")}
    elif extra.get("method") == "batch":
        integ = {"name": "vectorised exponential integrator", "eta": extra.get("eta")}
    else:
        integ = {"name": "LSODA (scipy solve_ivp) with event location", "rtol": extra.get("rtol", 1e-8)}
    return blank_record(method="ODE integrator", estimated=False, integrator=integ,
                        note="the reduced equations integrated to the integrator's tolerance (not an error estimate)")
