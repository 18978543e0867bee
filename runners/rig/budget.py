"""What a rig run may be asked to do, checked before it starts: the allowed range of
every numerical setting, a fixed step the strings can carry, and the step budget.

Ranges (:data:`NUMERIC_RANGES`, in :mod:`stokes_cradle.runners.rig.settings` and handed on
here): every field of :class:`~stokes_cradle.runners.rig.settings.NumericalSettings` has a
declared range (with its unit), so ``--numerics gap_fraction=1e-300`` is refused in one
line like a scene parameter out of range.

Fixed step and strings: semi-implicit Euler is unstable on the strings' stretch mode for
w dt > 2 (:data:`stokes_cradle.runners.rig.dt_policy.STRING_OMEGA_DT`); a fixed step past
that is refused (the adaptive policy caps its free-flight step itself); so is a fixed step
past omega dt = 2 of a dry contact (:mod:`.contact_stability`).

Budget (:func:`minimum_steps`): a *lower bound* on the steps the run needs, from what is
certain before it starts, compared with ``max_steps`` (:func:`check_step_budget`):

- the swing to first contact, t_first (the rig's quarter period, 0 for a start at
  contact), at the fixed step or the free-flight step (capped by the strings);
- the striker pair's film (wet pairs): from the first-contact gap x0 the pair must at least
  travel to where pure lubrication has taken half its speed, v0 - K I(x, x0; x_max) = v0/2
  (docs/physics.md section 4), or to the rebound gap at v0 if that comes first; half that
  distance (for the strings and gravity, which pure lubrication leaves out) at no more than
  the impact speed (plus what a capillary bridge can add) takes at least D/V.  The
  adaptive policy covers it in steps no longer than its film cap x_range/(film_steps
  v_ref) and moves the gap by at most gap_fraction of the distance to the roughness x_b per
  step (no step below dt_min);
- a dry striker pair (Newton's cradle): half the estimated contact time, at the fixed step
  or at contact_steps per contact time.

A run whose lower bound exceeds ``max_steps`` could only end at the step limit: it is
refused up front with one line naming the setting (or the parameters) that make it long,
the steps it implies and what would fit.
"""
from __future__ import annotations

import math

from stokes_cradle.runners.rig.dt_policy import NumericalSettings, STRING_OMEGA_DT, string_mode_omega, \
    string_step_limit
from stokes_cradle.runners.rig.contact_stability import check_fixed_contact_step
from stokes_cradle.runners.rig.film import rebound_gap
from stokes_cradle.runners.rig.lubrication import film_integral
from stokes_cradle.runners.rig.settings import (  # noqa: F401 - handed on (their old home)
    NUMERIC_RANGES, allowed_text, check_ranges, numerics_table)
from stokes_cradle.scenes.params import ParameterError

def check_fixed_step(settings: NumericalSettings, rig) -> None:
    """A fixed step past the stability limit w dt = 2 of the strings' stretch mode."""
    if settings.policy != "fixed" or not rig.strings:
        return
    w = string_mode_omega(rig)
    dt = settings.dt_fixed
    if w * dt > 2.0:
        raise ParameterError(
            f"option --dt={dt:g} s is not allowed with the fixed policy on these strings: semi-implicit Euler "
            f"is unstable for omega dt > 2 on their stretch mode (omega={w:.4g} rad/s, period "
            f"{2 * math.pi / w:.3g} s): allowed range up to {2.0 / w:.3g} s (resolved: up to "
            f"{STRING_OMEGA_DT / w:.3g} s), or --dt-policy adaptive")


def _film_distance(pm, x0: float, v0: float, ceiling: bool = False) -> float:
    """Lower bound of the gap the striker pair must close before anything can settle (m):
    half the distance from x0 to the larger of the rebound gap at v0 and the gap where
    pure lubrication has halved v0 (module docstring).  ``ceiling``: the largest value it
    can take, half the distance to the rebound gap, without the bisection."""
    X = pm.x_max
    x_reb = rebound_gap(pm, v0)[0]
    if x0 <= x_reb:
        return 0.0
    if ceiling:
        return 0.5 * (x0 - x_reb)
    target = 0.5 * v0 / pm.K if pm.K > 0.0 else math.inf
    if film_integral(x_reb, x0, X) <= target:
        x_end = x_reb
    else:
        lo, hi = x_reb, x0  # I(x, x0) decreases with x: bisection for I = target
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if film_integral(mid, x0, X) > target:
                lo = mid
            else:
                hi = mid
        x_end = hi
    return 0.5 * (x0 - x_end)


def _geometric_steps(r0: float, r1: float, f: float, c: float) -> float:
    """Fewest steps that reduce a distance from r0 to r1 when each step removes at most
    max(f r, c) of the current distance r (the gap rule, with the dt_min floor c)."""
    if r1 >= r0:
        return 0.0
    split = c / f if f > 0.0 else math.inf
    n = 0.0
    if r0 > split:
        n += math.log(r0 / max(r1, split)) / -math.log1p(-f)
    if r1 < split and c > 0.0:
        n += (min(split, r0) - r1) / c
    return n


def minimum_steps(spec, rig, models, settings: NumericalSettings, v_ref: float, ceiling: bool = False) -> dict:
    """Lower bounds of the steps of each phase (module docstring): {'swing', 'film',
    'contact', 'total'} plus what sets them ('dt_swing', 't_first', 'film_knob').
    ``ceiling``: the film's distance D at its largest (:func:`_film_distance`), so the counts
    are at least the lower bounds' (each grows with D), for less work."""
    from stokes_cradle.runners.rig.capillary import bridge_work

    fixed = settings.policy == "fixed"
    t_first = float(rig.meta.get("t_first_contact", 0.0) or 0.0)
    t_limit = settings.t_max if settings.t_max is not None else t_first + settings.window(spec.scene)
    dt_swing = settings.dt_fixed if fixed else min(settings.dt_coarse, string_step_limit(rig))
    out = {"t_first": t_first, "t_limit": t_limit, "dt_swing": dt_swing, "swing": min(t_first, t_limit) / dt_swing,
           "film": 0.0, "contact": 0.0, "film_knob": ""}
    t_left = max(t_limit - t_first, 0.0)
    pm = models[0] if models else None
    if pm is not None and pm.kind == "wet" and t_left > 0.0:
        x0 = float(rig.meta.get("contact_gaps", {}).get((pm.i, pm.j), pm.x0))
        D = _film_distance(pm, min(x0, pm.x_max), v_ref, ceiling)
        V = math.sqrt(v_ref * v_ref + 2.0 * bridge_work(pm) / pm.m)
        T = min(D / V, t_left) if V > 0.0 else 0.0
        if fixed:
            out["film"] = T / settings.dt_fixed
            out["film_knob"] = "dt"
        else:
            cap = max(min(pm.x_range / (settings.film_steps * v_ref), dt_swing), settings.dt_min)
            by_cap = T / cap
            x_reb = rebound_gap(pm, v_ref)[0]
            r0 = min(x0, pm.x_max) - pm.x_b
            r1 = max(min(x0, pm.x_max) - 2.0 * D, (1.0 + settings.rebound_window) * x_reb) - pm.x_b
            by_gap = _geometric_steps(r0, r1, settings.gap_fraction, V * settings.dt_min)
            out["film"] = max(by_cap, by_gap)
            out["film_knob"] = "film_steps" if by_cap >= by_gap else "gap_fraction"
    elif pm is not None and pm.kind == "dry" and t_left > 0.0 and pm.t_contact > 0.0:
        t_c = min(0.5 * pm.t_contact, t_left)
        out["contact"] = t_c / (settings.dt_fixed if fixed else
                                max(pm.t_contact / settings.contact_steps, settings.dt_min))
    out["total"] = out["swing"] + out["film"] + out["contact"]
    return out


def check_step_budget(spec, rig, models, settings: NumericalSettings, v_ref: float, injected: bool = True) -> None:
    """Ranges, the fixed step against the strings (and against our dry contacts when
    ``injected``: not on a native-contact baseline, whose engine computes its own), and
    :func:`minimum_steps` against ``max_steps``: a run that could only end at the step
    limit is refused up front with one line naming what makes it long and what would fit."""
    check_ranges(settings)
    check_fixed_step(settings, rig)
    if injected:
        check_fixed_contact_step(settings, models, v_ref)
    cap = settings.max_steps
    # the counts at the film distance's ceiling are no smaller (every count grows with D, and
    # rounding keeps the order): if they fit, the lower bounds fit, and the bisection is saved
    if minimum_steps(spec, rig, models, settings, v_ref, ceiling=True)["total"] <= cap:
        return
    est = minimum_steps(spec, rig, models, settings, v_ref)
    n = est["total"]
    if n <= cap:
        return
    fixed = settings.policy == "fixed"
    phases = []
    if est["swing"] >= 1.0:
        phases.append(f"{min(est['t_first'], n * est['dt_swing']):.3g} s of swing to first contact at steps of "
                      f"{est['dt_swing']:.3g} s: {est['swing']:.3g}")
    if est["film"] >= 1.0:
        phases.append(f"the first pair's film: {est['film']:.3g}")
    if est["contact"] >= 1.0:
        phases.append(f"the first dry contact: {est['contact']:.3g}")
    # the advice must work: at a fixed step the whole window t_limit / dt is a sure count;
    # the adaptive policy's lower bound gets a margin
    sure = est["t_limit"] / settings.dt_fixed + 2.0 if fixed else 1.2 * n
    steps_hi = NUMERIC_RANGES["max_steps"][1]
    raise_to = f", or --numerics max_steps={_round_up(sure)}" if sure <= steps_hi else ""
    dominant = max(("swing", "film", "contact"), key=lambda k: est[k])
    if fixed:
        what = f"option --dt={settings.dt_fixed:g} s (fixed policy)"
        fit = (f"--dt from {_up3(est['t_limit'] / (cap - 2))} s (the whole {est['t_limit']:.3g} s window then fits "
               "max_steps)")
    elif dominant == "swing":
        limit = string_step_limit(rig)
        if est["dt_swing"] == limit and limit < settings.dt_coarse:
            w = string_mode_omega(rig)
            k = float(spec.get("string_stiffness") or 0.0)
            what = (f"parameters radius={spec.radius:g} m and string_stiffness={k:g} N/m (string period "
                    f"{2 * math.pi / w:.3g} s, so a stable step of at most {limit:.3g} s, omega dt <= {STRING_OMEGA_DT:g})")
            # 0.8: a margin for the film, which the swing's count leaves out
            fit = (f"string_stiffness up to about {0.8 * k * (cap / n) ** 2:.2g} N/m, or radius from about "
                   f"{1.2 * spec.radius * (n / cap) ** (2.0 / 3.0):.2g} m")
        else:
            name = "option --dt" if settings.dt is not None else "numerical setting dt_free"
            what = f"{name}={settings.dt_coarse:g} s (the free-flight step)"
            fit = f"{name.split()[-1]} from {settings.dt_coarse * est['swing'] / max(cap - est['film'] - est['contact'], 1.0):.3g} s"
    elif dominant == "film":
        what = (f"numerical settings gap_fraction={settings.gap_fraction:g}, film_steps={settings.film_steps:g} "
                f"and dt_min={settings.dt_min:g} s")
        fit = "a coarser gap_fraction or film_steps, or a larger dt_min"
    else:
        what = f"numerical setting contact_steps={settings.contact_steps:g}"
        fit = f"contact_steps up to {settings.contact_steps * cap / n:.3g}"
    raise ParameterError(
        f"{what} {'imply' if what.startswith(('parameters', 'numerical settings')) else 'implies'} at least {n:.3g} "
        f"steps ({'; '.join(phases)}), above max_steps={cap}: allowed: {fit}{raise_to}")


def _up3(x: float) -> str:
    """x rounded up to three significant digits (so the value printed still fits)."""
    e = 10.0 ** (math.floor(math.log10(x)) - 2)
    return f"{math.ceil(x / e * (1 - 1e-12)) * e:.3g}"


def _round_up(x: float) -> str:
    """x rounded up to two significant digits, as a plain integer string."""
    if x < 100:
        return str(int(math.ceil(x)))
    e = 10 ** (int(math.floor(math.log10(x))) - 1)
    return str(int(math.ceil(x / e) * e))
