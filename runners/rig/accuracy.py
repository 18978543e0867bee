"""The error of every engine run, measured: twin runs at refined policies and the refine loop.

A rig run's answer (sphere velocities, each pair's restitution coefficients, the rotation
angle theta_R of oblique pairs, the outcome word) depends on its numerical policy.  This
module measures that dependence on every run and attaches it to the result as
``RunResult.accuracy`` (the record is described in :data:`RECORD_FIELDS`).

**Levels.**  Level k is the run's policy refined by 2**k in every resolution setting of
:class:`~stokes_cradle.runners.rig.dt_policy.NumericalSettings` (:func:`refined`): the
adaptive policy's ``gap_fraction``, ``rotation_step``, ``dt_free`` (and ``dt`` if given),
``rebound_window``, ``landing_overshoot``, ``hard_overlap`` (and ``event_tolerance``)
halved, ``contact_steps`` and ``film_steps`` doubled per level; the fixed policy's ``dt``
halved.  Level 0 is the policy the user asked for (the defaults, or ``--numerics``/``--dt``).

**Estimate** (Roache's grid convergence index, Roache 1994, J. Fluids Eng. 116:405; the
standard estimate of the discretisation error from a sequence of refined solutions).  For
each observable Q with levels Q_0 .. Q_k and successive differences d_j = |Q_j - Q_{j-1}|
(for the velocities the largest over every sphere and component), the error of the
finest level Q_k is estimated as

    E = F_s d_k / (2**p - 1),

- two levels (or when the previous difference is not part of a smooth sequence, see
  below): p = the formal order p_f of the quantity's discretisation (:data:`FORMAL_ORDER`,
  first order today) and the safety factor F_s = 3 (Roache's two-grid value);
- three or more levels: the observed order p = log2(d_{k-1}/d_k), clamped to at most p_f
  (an observed order above the formal one is luck, not a promise), and F_s = 1.25
  (Roache's three-grid value).  An observed order above p_f + 1 means the previous step
  changed branch (e.g. two nearly simultaneous rebounds swapped order, docs/physics.md
  section 9): the sequence restarts and the two-level rule applies.  Below
  :data:`P_MIN` the sequence is not converging (yet): p = P_MIN is used (E ~ 5 d_k) and
  the record says ``asymptotic: false``.

No estimate is reported below :data:`RESOLUTION` (2 %) of its tolerance: levels that agree
to 1e-7 do not show that the error is 1e-7.  For p_f = 1, E is 3 d_k from two levels and at
least 1.25 d_k from three; the true error of Q_k is d_k/(2**p - 1) when the error behaves
like C h**p, so E bounds it for every order p >= 0.42 (two levels) and with a margin of
1.25 once the order is measured (tests/test_hard_cases.py checks E against tight
references on the hard cases).

**Refine loop** (:func:`verified_run`).  Levels 0 and 1 always run (the twin); while an
estimate misses its tolerance (:class:`Tolerance`), the outcome word or the settled flag
differs between the last two levels, the finest level did not settle, its outcome is
impossible (:func:`impossible_outcome`: a pair said to stick that never entered its film),
or it left two nearly simultaneous rebounds unresolved in time (:func:`unresolved_order`:
the order in which they fire can pick the branch, and two levels that both misorder them
agree with each other), the next level runs, until the tolerance is met or the
:class:`Budget` (levels, total engine steps, total wall time; the next level is predicted
to cost twice the last) is spent.  The
reported result is the finest level's, with the estimate; a run that missed says
``converged: false`` and names the quantity, the pair, the time and the cause.  A refined
level that goes unstable (e.g. its step limit) ends the loop with that as the cause.
"""
from __future__ import annotations

import math
import re
import time
from dataclasses import fields
from typing import Any, Callable

from stokes_cradle.runners.rig.accuracy_options import (  # noqa: F401  (the options live there)
    Budget, Tolerance, parse_budget, parse_tolerance)
from stokes_cradle.runners.rig.accuracy_records import (  # noqa: F401  (the records live there)
    RECORD_FIELDS, blank_record, native_accuracy, theory_accuracy, unverified_accuracy)
from stokes_cradle.runners.rig.dt_policy import NumericalSettings
from stokes_cradle.runners.errors import ParameterError, RunUnstable

#: formal order of each observable in the level refinement (first order: the adaptive
#: policy's gap, film and rotation steps; docs/physics.md section 9)
FORMAL_ORDER = {"velocity": 1.0, "restitution": 1.0, "theta_R": 1.0}
#: below this observed order a sequence of levels counts as not (yet) converging
P_MIN = 0.3
#: Roache's safety factors: two levels (assumed order), three or more (observed order)
SAFETY_TWO, SAFETY_THREE = 3.0, 1.25
#: differences below this (relative to v_imp, or absolute for coefficients) are round-off
ROUND_OFF = 1e-12
#: the estimate's resolution: no estimate is reported below this fraction of its tolerance
#: (levels that agree to 1e-7 do not show that the error is 1e-7: the adaptive steps'
#: event landings make the differences between levels irregular at that scale)
RESOLUTION = 0.02



# ------------------------------------------------------------------ levels
#: the resolution settings of the adaptive policy: halved per level / doubled per level
#: (those that this version of NumericalSettings has)
HALVED = ("gap_fraction", "rotation_step", "dt_free", "landing_overshoot", "hard_overlap", "rebound_window",
          "event_tolerance")
DOUBLED = ("contact_steps", "film_steps")


def refined(settings: NumericalSettings | None, level: int, max_steps: int | None = None) -> NumericalSettings:
    """The policy of ``level``: ``settings`` (None = defaults) refined by 2**level in every
    resolution setting (:data:`HALVED`, :data:`DOUBLED`, the fixed or free-flight ``dt``),
    with ``max_steps`` raised by the same factor (:func:`refined_steps`), or ``max_steps``
    if given (level >= 1: one settings object made, not two)."""
    s = NumericalSettings() if settings is None else settings
    if level == 0:
        return s
    f = 2.0 ** -level
    steps = refined_steps(s, level) if max_steps is None else max_steps
    if s.policy == "fixed":
        return s.with_(max_steps=steps, **_in_range({"dt": s.dt_fixed * f}))
    changes = {n: getattr(s, n) * f for n in HALVED if n in _FIELD_NAMES}
    changes.update({n: getattr(s, n) / f for n in DOUBLED if n in _FIELD_NAMES})
    if s.dt is not None:
        changes["dt"] = s.dt * f
    return s.with_(max_steps=steps, **_in_range(changes))


def refined_steps(settings: NumericalSettings, level: int) -> int:
    """The step cap of ``level`` (:func:`refined`): ``max_steps`` raised by 2**level, at most
    1e10 (the end of its allowed range)."""
    return settings.max_steps if level == 0 else int(min(settings.max_steps / 2.0 ** -level, 1e10))


#: the fields of NumericalSettings, and (name, default value) of each in field order
_FIELD_NAMES = frozenset(f.name for f in fields(NumericalSettings))
_DEFAULT_VALUES = tuple((f.name, getattr(NumericalSettings(), f.name)) for f in fields(NumericalSettings))


def _in_range(changes: dict) -> dict:
    """Refined settings kept inside their allowed ranges (runners/rig/budget.py, where this
    version has it): a setting at the end of its range stays there (e.g. rebound_window's
    1e-3 from level 8 on, gap_fraction's 1e-4 from level 10)."""
    try:
        from stokes_cradle.runners.rig.budget import NUMERIC_RANGES
    except ImportError:
        return changes
    out = {}
    for name, value in changes.items():
        lo, hi, _unit = NUMERIC_RANGES.get(name, (-math.inf, math.inf, ""))
        out[name] = min(max(value, lo), hi)
    return out


def numerics_of(settings: NumericalSettings, max_steps: int | None = None) -> dict[str, Any]:
    """The settings that differ from the defaults (what --numerics/--dt/--dt-policy give);
    ``max_steps``: read as the step cap instead of ``settings.max_steps`` (the numerics of
    ``settings.with_(max_steps=max_steps)``, without making it)."""
    out = {}
    for name, default in _DEFAULT_VALUES:
        value = max_steps if name == "max_steps" and max_steps is not None else getattr(settings, name)
        if value != default:
            out[name] = value
    return out


# ------------------------------------------------------------------ the estimate
def estimate(diffs: list[float], formal: float) -> tuple[float, float | None, bool]:
    """(E, observed order or None, asymptotic) for the successive differences ``diffs``
    (d_1 .. d_k, finest last) of one observable (module docstring)."""
    dk = diffs[-1]
    if not math.isfinite(dk):
        return math.inf, None, False
    if dk <= ROUND_OFF:
        return dk, None, True
    two_level = SAFETY_TWO * dk / (2.0 ** formal - 1.0)
    if len(diffs) < 2 or not diffs[-2] > ROUND_OFF or not math.isfinite(diffs[-2]):
        return two_level, None, True
    p = math.log2(diffs[-2] / dk)
    if p > formal + 1.0:  # the previous refinement jumped branch: restart the sequence
        return two_level, p, True
    if p >= P_MIN:
        return SAFETY_THREE * dk / (2.0 ** min(p, formal) - 1.0), p, True
    return SAFETY_THREE * dk / (2.0 ** P_MIN - 1.0), p, False


def _observables(r, v_ref: float) -> dict[str, Any]:
    """The quantities compared across levels: velocity vectors, coefficients, theta_R."""
    coeffs, thetas = {}, {}
    for pair, rec in r.restitution.items():
        for key, value in rec.items():
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                continue
            (thetas if key == "theta_R_deg" else coeffs)[(pair, key)] = float(value)
    vel = {name: [float(c) for c in v] for name, v in r.velocities.items()}
    return {"v": vel, "c": coeffs, "t": thetas, "v_ref": v_ref}


def _vdiff(a: dict, b: dict, v_ref: float) -> float:
    if set(a) != set(b):
        return math.inf
    return max((abs(x - y) for k in a for x, y in zip(a[k], b[k])), default=0.0) / v_ref


def _sdiff(a: dict, b: dict, key) -> float:
    if key not in a or key not in b:
        return math.inf
    d = abs(a[key] - b[key])
    return d if math.isfinite(d) else math.inf


def assess(results: list, v_ref: float, tol: Tolerance) -> dict[str, Any]:
    """The estimate for the finest of ``results`` (levels 0..k, k >= 1) against ``tol``:
    a partial accuracy record (errors, per_pair, order, asymptotic, outcome_stable,
    settled, converged, worst: (ratio, quantity, pair))."""
    obs = [_observables(r, v_ref) for r in results]
    order: dict[str, float | None] = {}
    asymptotic = True
    worst = (0.0, None, None)

    def seq(fn):
        return [fn(obs[j - 1], obs[j]) for j in range(1, len(obs))]

    E_v, p, ok = estimate(seq(lambda a, b: _vdiff(a["v"], b["v"], v_ref)), FORMAL_ORDER["velocity"])
    E_v = max(E_v, RESOLUTION * tol.velocity)
    order["velocity"], asymptotic = p, asymptotic and ok
    if E_v / tol.velocity > worst[0]:
        worst = (E_v / tol.velocity, "velocity", None)
    per_pair: dict[str, dict[str, float]] = {}
    E_c = 0.0
    last = obs[-1]
    for key in sorted(set(last["c"]) | set(obs[-2]["c"])):
        E, p, ok = estimate(seq(lambda a, b: _sdiff(a["c"], b["c"], key)), FORMAL_ORDER["restitution"])
        E = max(E, RESOLUTION * tol.restitution)
        pair, name = key
        per_pair.setdefault(pair, {})[name] = E
        order[f"{name}_{pair}"], asymptotic = p, asymptotic and ok
        E_c = max(E_c, E)
        if E / tol.restitution > worst[0]:
            worst = (E / tol.restitution, name, pair)
    E_t, E_t_rel = None, None
    for key in sorted(set(last["t"]) | set(obs[-2]["t"])):
        E, p, ok = estimate(seq(lambda a, b: _sdiff(a["t"], b["t"], key)), FORMAL_ORDER["theta_R"])
        pair = key[0]
        theta = last["t"].get(key, 0.0)
        E = max(E, RESOLUTION * tol.theta_tol_deg(theta))
        per_pair.setdefault(pair, {})["theta_R_deg"] = E
        order[f"theta_R_{pair}"], asymptotic = p, asymptotic and ok
        rel = E / max(abs(theta), 1e-300)
        if E_t is None or E > E_t:
            E_t, E_t_rel = E, rel
        ratio = E / tol.theta_tol_deg(theta)
        if ratio > worst[0]:
            worst = (ratio, "theta_R_deg", pair)
    fine, coarse = results[-1], results[-2]
    settled = fine.extra.get("settled") is not False
    stable = fine.outcome == coarse.outcome and settled == (coarse.extra.get("settled") is not False)
    unresolved = unresolved_order(fine.events)
    impossible = impossible_outcome(fine)
    converged = bool(worst[0] <= 1.0 and stable and settled and unresolved is None and impossible is None)
    return {"unresolved_order": unresolved, "impossible": impossible,
            "velocity_error": E_v, "restitution_error": E_c, "theta_R_error_deg": E_t,
            "theta_R_rel_error": E_t_rel, "per_pair": per_pair, "order": order, "asymptotic": asymptotic,
            "outcome_stable": stable, "settled": settled, "converged": converged, "worst": worst}


_REBOUND_AT = re.compile(r"at x=([-+0-9.eE]+) m \(x_reb=([-+0-9.eE]+) m\)")
#: a pair's own rebound this far past its rebound gap (fraction of it) was crossed inside a
#: step, not landed on (the adaptive policy lands 1e-4 past, finer at finer levels)
OVERSHOOT_TOL = 1e-3


def unresolved_order(events: list) -> dict | None:
    """The first instant at which a pair's own rebound overshot its rebound gap by more
    than :data:`OVERSHOOT_TOL` (it was crossed somewhere inside the step) while another pair
    rebounded in the same instant: which of the two nearly simultaneous rebounds came
    first is then not resolved, and the answer may depend on it (the Stokes's cradle's
    wrong branch, docs/physics.md section 9).  Returns {'t', 'pair', 'other', 'overshoot'}
    or None; reads the run loop's event details ("at x=.. m (x_reb=.. m)", "after a
    neighbour's impulse" for driven rebounds) and finds nothing in other formats."""
    by_t: dict[float, list] = {}
    for ev in events:
        if ev.get("event") == "rebound":
            by_t.setdefault(ev.get("t"), []).append(ev)
    for t in sorted(k for k in by_t if isinstance(k, (int, float))):
        evs = by_t[t]
        if len({e.get("pair") for e in evs}) < 2:
            continue
        for ev in evs:
            detail = str(ev.get("detail", ""))
            m = _REBOUND_AT.search(detail)
            if m is None or "neighbour" in detail:
                continue
            x, x_reb = float(m.group(1)), float(m.group(2))
            over = (x_reb - x) / x_reb if x_reb > 0.0 else 0.0
            if over > OVERSHOOT_TOL:
                other = next(e.get("pair") for e in evs if e.get("pair") != ev.get("pair"))
                return {"t": t, "pair": ev.get("pair"), "other": other, "overshoot": over}
    return None


#: outcome words that say the (first) pair stuck in its film, by scene
_STUCK_WORDS = {"oblique-pendulum": "S", "oblique-free": "S", "wet-pair": "stick", "wet-wall": "stick"}


def impossible_outcome(result) -> str | None:
    """A reason why ``result``'s outcome cannot be the physics, or None: a pair said to
    stick (S, stick) whose gap never closed below the film thickness x0 at which it entered
    its film (``extra.pairs['12'].x_min``) cannot have been held by the film; a coarse step
    that carries a grazing pair straight back out of its film leaves such a record."""
    word = _STUCK_WORDS.get(result.scene)
    x0 = result.params.get("x0")
    pair = (result.extra.get("pairs") or {}).get("12") or {}
    x_min = pair.get("x_min")
    if word is None or result.outcome != word:
        return None
    if not isinstance(x0, (int, float)) or not isinstance(x_min, (int, float)):
        return None
    if x_min >= x0 * (1.0 - 1e-6):
        return (f"outcome {word} but pair 12 never closed below its film thickness x0 = {x0:.4g} m "
                f"(smallest gap {x_min:.6g} m): the step carried it through its film")
    return None


def _first_difference(coarse, fine) -> dict | None:
    """The first event (pair, kind) of ``fine`` that ``coarse`` does not have at the same
    place in its event list: where two levels part."""
    a = [(e.get("pair"), e.get("event")) for e in coarse.events]
    for i, ev in enumerate(fine.events):
        if i >= len(a) or a[i] != (ev.get("pair"), ev.get("event")):
            return ev
    return None


def _diagnostic(results, a: dict, tol: Tolerance, stop: str | None) -> dict[str, Any]:
    """Quantity, pair, time and cause of a verified run that did not converge."""
    fine, coarse = results[-1], results[-2]
    ratio, quantity, pair = a["worst"]
    parted = _first_difference(coarse, fine)
    u = a["unresolved_order"]
    order_note = None if u is None else (
        f"pair {u['pair']} crossed its rebound gap inside a step ({100 * u['overshoot']:.2g} % past it) while pair "
        f"{u['other']} rebounded in the same instant: which came first is not resolved")
    if a.get("impossible") and a["settled"] and a["outcome_stable"]:
        quantity, pair, parted = "outcome", "12", None
        cause, order_note = a["impossible"], order_note
    elif u is not None and a["settled"] and a["outcome_stable"] and ratio <= 1.0:
        quantity, pair, parted = "event order", u["pair"], None
        cause, order_note = order_note, None
        t_event = u["t"]
    elif not a["settled"]:
        cause = (f"stopped at the time limit t = {fine.sim_time:.6g} s before the outcome settled "
                 "(raise --numerics t_window=S)")
        quantity = "outcome"
    elif not a["outcome_stable"]:
        cause = (f"the outcome changes under refinement ({coarse.outcome} at level {len(results) - 2}, "
                 f"{fine.outcome} at level {len(results) - 1}): the levels take different branches")
        quantity = "outcome"
    else:
        p = a["order"].get("velocity" if quantity == "velocity" else
                           (f"theta_R_{pair}" if quantity == "theta_R_deg" else f"{quantity}_{pair}"))
        how = f"observed order {p:.2f}" if p is not None else "order not yet observed"
        cause = f"estimated error {ratio:.3g} times its tolerance ({how})"
    if order_note:
        cause += f"; {order_note}"
    if stop:
        cause += f"; {stop}"
    if pair is None and parted is not None:
        pair = parted.get("pair")
    if pair is None and a["per_pair"]:  # velocities: the pair whose coefficients are least converged
        pair = max(a["per_pair"], key=lambda q: max(
            (e / (tol.theta_tol_deg(fine.restitution.get(q, {}).get("theta_R_deg", 0.0)) if k == "theta_R_deg"
                  else tol.restitution) for k, e in a["per_pair"][q].items()), default=0.0))
    if quantity == "event order":
        t, where = t_event, "in the reported level's event log"
    elif parted is not None:
        t = parted.get("t")
        where = f"levels part at pair {parted.get('pair')} {parted.get('event')}"
    else:
        evs = [e for e in fine.events if pair is None or e.get("pair") == pair]
        t = evs[-1].get("t") if evs else fine.sim_time
        where = "the levels have the same events"
    est = {"velocity": a["velocity_error"], "theta_R_deg": a["theta_R_error_deg"]}.get(
        quantity, (a["per_pair"].get(pair, {}) if pair else {}).get(quantity))
    limit = {"velocity": tol.velocity, "theta_R_deg": None}.get(quantity, tol.restitution)
    if quantity == "theta_R_deg":
        theta = fine.restitution.get(pair, {}).get("theta_R_deg", 0.0)
        limit = tol.theta_tol_deg(theta)
    if quantity in ("outcome", "event order"):
        est = limit = None
    return {"quantity": quantity, "pair": pair, "t": t, "cause": cause, "where": where,
            "estimate": est, "tol": limit}


# ------------------------------------------------------------------ the refine loop
def verified_run(spec, run_level: Callable[[NumericalSettings], Any], settings: NumericalSettings | None,
                 tol: Tolerance | None = None, budget: Budget | None = None, *, twin_thread: bool = False):
    """Run ``run_level(settings_of_level)`` at levels 0, 1, ... until the estimate meets
    ``tol`` or ``budget`` is spent (module docstring); returns the finest level's RunResult
    with its ``accuracy`` record.  An unstable level 0 raises as an unverified run would;
    an unstable refined level ends the loop (its cause in the diagnostic).  ``twin_thread``:
    level 1 is stepped on a second thread while level 0 runs (``run_level`` must then be
    safe to call from two threads; :mod:`.twin_thread`): the same results and record but
    the wall times."""
    tol = Tolerance() if tol is None else tol
    budget = Budget() if budget is None else budget
    base = NumericalSettings() if settings is None else settings
    v_ref = float(spec.v_imp)
    t0 = time.perf_counter()
    results, levels, walls, stop = [], [], [], None
    steps_total = 0
    a: dict[str, Any] | None = None
    early, twin_used = None, False
    if twin_thread and budget.levels >= 1 and budget.steps - base.max_steps >= 1:
        from stokes_cradle.runners.rig.twin_thread import EarlyTwin

        early = EarlyTwin(run_level, refined(base, 1), budget.steps - base.max_steps)
    for level in range(budget.levels + 1):
        # (level >= 1: the step cap is what the budget has left, at most the level's own)
        s = refined(base, level, None if level == 0 else
                    max(1, min(refined_steps(base, level), budget.steps - steps_total)))
        if level >= 2:
            spent = time.perf_counter() - t0
            if steps_total + 2 * results[-1].steps > budget.steps:
                stop = f"step budget {budget.steps} spent (level {level} would take ~{2 * results[-1].steps} steps)"
                break
            if spent + 2.0 * walls[-1] > budget.wall_s:
                stop = f"wall budget {budget.wall_s:g} s spent (level {level} would take ~{2 * walls[-1]:.3g} s)"
                break
        w = time.perf_counter()
        own_wall = None
        try:
            if level == 1 and early is not None:
                r, own_wall, twin_used = early.take(s)
            else:
                r = run_level(s)
        except ParameterError as exc:  # a refined level the run refuses up front (e.g. its step budget)
            if level == 0:
                raise
            stop = f"level {level} refused: {exc}"
            break
        except RunUnstable as exc:
            if level == 0:
                raise
            stop = f"level {level} stopped: {exc}"
            steps_total += exc.result.steps
            levels.append({"level": level, "outcome": "unstable", "settled": False, "steps": exc.result.steps,
                           "numerics": numerics_of(s, base.max_steps)})
            walls.append(time.perf_counter() - w)
            break
        results.append(r)
        steps_total += r.steps
        levels.append({"level": level, "outcome": r.outcome, "settled": r.extra.get("settled") is not False,
                       "steps": r.steps, "numerics": numerics_of(s, base.max_steps)})
        walls.append(time.perf_counter() - w if own_wall is None else own_wall)
        if level >= 1:
            a = assess(results, v_ref, tol)
            if a["converged"]:
                break
            if not levels[-1]["settled"] and not levels[-2]["settled"]:
                stop = "refining does not cure a time limit: both last levels stopped there"
                break
    else:
        stop = f"level budget {budget.levels} spent"
    fine = results[-1]
    fine.accuracy = _record(results, levels, walls, steps_total, a, stop, tol, base, t0)
    fine.accuracy["cost"]["twin_thread"] = twin_used
    return fine


def _record(results, levels, walls, steps_total, a, stop, tol, base, t0) -> dict[str, Any]:
    """The accuracy record of a verified run (:data:`RECORD_FIELDS`) from its levels' results,
    the last estimate ``a`` (None if level 1 never ran) and why the loop stopped."""
    fine = results[-1]
    rec = blank_record(method="refined twin runs", estimated=a is not None)
    if a is None:  # level 1 never ran (its level went unstable at once)
        rec.update(converged=False, settled=fine.extra.get("settled") is not False, order={},
                   diagnostic={"quantity": None, "pair": None, "t": None, "cause": stop, "where": "",
                               "estimate": None, "tol": None})
    else:
        worst = a.pop("worst")
        rec.update(a)
        if not a["converged"]:
            rec["diagnostic"] = _diagnostic(results, dict(a, worst=worst), tol, stop)
    rec.update(tol={"velocity": tol.velocity, "restitution": tol.restitution, "theta_R": tol.theta_R,
                    "theta_R_floor_deg": tol.theta_R_floor_deg},
               levels=levels, reported_level=len(results) - 1,
               numerics=dict(levels[len(results) - 1]["numerics"]),  # (the reported level's, as numerics_of gives it)
               cost={"runs": len(levels), "steps": steps_total, "wall_s": time.perf_counter() - t0,
                     "level_wall_s": walls},
               note="the finest level is reported; the error is that of the numerics against the converged rig "
                    "answer, not of the rig against the theory")
    return rec
