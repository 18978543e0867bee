"""Time-step policies of the run loop and their settings (docs/architecture.md, numerical
design points).

The settings they read, :class:`NumericalSettings`, live in
:mod:`stokes_cradle.runners.rig.settings` (light: a theory run checks them without importing
the pair physics) and are handed on from here.  Two policies:

``fixed``: every step is ``dt_fixed``.

``adaptive`` (default): coarse in free flight, fine only while a pair interacts.  The step
is the smallest of ``dt_free`` and, for every pair, a limit chosen from its gap x, approach
speed v_n (after this step's rebound impulses) and stiffness:

- *wet pair approaching* (v_n > 0): the gap change per step is at most ``gap_fraction``
  f of the remaining distance to the rebound gap x_reb (current v_n),
  ``dt <= f (x - x_reb) / v_n``: the gap approaches x_reb geometrically and no step can
  jump through the film; once within ``rebound_window`` w x_reb of it, one step lands the
  pair just past x_reb (by 5e-5 x_reb): its length is the landing distance over the exact
  end speed w_end = v_n - K I(x - delta, x; x_max) (docs/physics.md section 4), which is what the
  lubrication injection then realises.  The rebound point is then within 1e-4 x_reb of
  the theory's, which is what near-critical impacts need (e_w is steep there).  A pair
  driven by a neighbour or the strings (measured closing acceleration g > 0 beyond its
  own injected force) has its steps shortened to cover the same distance with g;  Outside the interaction range (film end, or rupture
  distance of a bridge) the pair takes the step that lands it on the range,
  ``(x - x_range)/v_n``, so free flight stays coarse right up to film contact and the
  impact speed is measured at first contact;
- *wet pair receding or slow inside its range*: ``dt <= f x / |v_n|`` (the resistance
  c ~ 1/x changes by at most ~f per step), and ``dt <= x_range / (film_steps v_ref)``
  (``v_ref`` the impact speed) once the pair has been engaged, so slow phases in the film
  (a stuck pair, a slowly separating one) are still resolved against the film (a bridged
  pair at rest before it is hit takes no fine steps: the pair that hits it does);
- *rotating pair* (tangential lubrication, turning: omega d > ``TURNING`` v_ref): the line
  of centres turns by at most ``rotation_step`` rad per step, which replaces the
  ``film_steps`` cap (the pair is advanced in its rotating frame,
  :mod:`stokes_cradle.runners.rig.rotating_frame`, second order in the step and with the
  lubrication exact over the gap traversed: its slow phases need no film cap);
- *explicit attraction* (capillary bridge): ``dt <= sqrt(2 f max(x, x_b) / |a_n|)``, a_n the
  bridge's relative acceleration F_c(x)/m at the current gap (so the first step in the film
  already knows it);
- *dry contact* (a law of :mod:`stokes_cradle.forces.dry`): ``contact_steps`` steps per estimated binary
  contact time t_c (the law's ``contact_time_scale`` at the impact speed), while the pair
  overlaps and loads/unloads, or will touch within a coarse step (then it may first take
  the step that lands it on contact, x/v_n);
- *hard-sphere pair*: land on contact (x/v_n), overlapping by at most ``hard_overlap`` R.

Lubrication itself never limits the step: it is injected by exact decay (stable at any
dt, :mod:`stokes_cradle.runners.rig.pair_physics`); the gap rules above are for accuracy and for catching the
rebound gap.  ``dt_min`` is a floor against a pathological zero step.
"""
from __future__ import annotations

import math
from dataclasses import replace

from stokes_cradle.runners.rig.capillary import bridge_force
from stokes_cradle.runners.rig.film import SEPARATED, TURNING, rebound_gap_of
from stokes_cradle.runners.rig.lubrication import film_integral
from stokes_cradle.runners.rig.pair_physics import PairPhysics
from stokes_cradle.runners.rig.settings import NumericalSettings, fixed  # noqa: F401 - handed on (their old home)
from stokes_cradle.scenes.params import ParameterError

#: a pair within this fraction of its interaction range counts as in it (landing round-off)
ENGAGE_TOL = 1e-5
#: TURNING (runners/rig/film.py): a tangential pair turns when omega d > TURNING v_ref


def _cover(dist: float, v: float, g: float) -> float:
    """Step that moves a gap by ``dist`` at closing speed v and closing acceleration g >= 0
    under semi-implicit Euler (v dt + g dt^2 = dist)."""
    if g <= 0.0:
        return dist / v
    return 2.0 * dist / (v + math.sqrt(v * v + 4.0 * g * dist))


class DtPolicy:
    """Chooses the next step from the pair kinematics (see the module docstring)."""

    def __init__(self, settings: NumericalSettings, phys: PairPhysics, native: bool = False):
        self.s = settings
        self.phys = phys
        self.native = native
        self.fixed = settings.policy == "fixed"
        self.last_reason = ""

    def choose(self, kin: list, vstar: list | None = None) -> float:
        """The next step (s) from the pairs' kinematics ``kin`` and post-impulse approach
        speeds ``vstar``.  Over 80 lines: the per-step hot path, inlined on purpose (every pair's step limit in
        one pass over plain floats; a call per rule and pair would cost more than the engine
        step)."""
        s = self.s
        if self.fixed:
            return s.dt_fixed
        dt = s.dt_coarse
        if self.native:
            return dt
        f = s.gap_fraction
        phys = self.phys
        v_ref = phys.v_ref if phys.v_ref > 0.0 else 1.0
        for k, (pm, rt, kn) in enumerate(zip(phys.models, phys.rt, kin)):
            x, n, v, u_t = kn
            if vstar is not None:
                v = vstar[k]
            kind = pm.kind
            if kind == "wet":
                xr = pm.x_range
                if v > 0.0 and x > xr * (1.0 + ENGAGE_TOL):
                    # outside the range: land on the film (or bridge) boundary (the rules
                    # below would give way to this anyway)
                    d = (x - xr) / v
                elif v > 0.0:
                    x_reb = rebound_gap_of(pm, rt, v)[0]  # with the post-impulse speed
                    rem = x - x_reb
                    window = s.rebound_window * x_reb
                    # driven pairs (a neighbour pushing, strings): the measured closing
                    # acceleration g >= 0 that our own injection does not explain
                    g = rt.g if rt.g > 0.0 else 0.0
                    if rem <= 0.0:  # already inside: the next step's check rebounds it
                        d = s.landing_overshoot * x_reb / v
                    elif rem > window or x >= pm.x_max:
                        d = _cover(f * rem, v, g)
                    else:
                        # land just past the rebound gap: the exact end speed over the
                        # landing distance (pure lubrication) fixes the step
                        delta = rem + s.landing_overshoot * x_reb
                        if delta >= x:
                            delta = 0.5 * (x + rem)
                        w_end = v - pm.K * film_integral(x - delta, x, pm.x_max)
                        d = _cover(delta, w_end, g) if w_end > 0.0 else _cover(f * window, v, g)
                elif x < xr and v < 0.0:
                    d = -f * x / v
                else:
                    d = math.inf
                if x < xr and rt.engaged:
                    om = abs(rt.omega) if pm.tangential else 0.0
                    if om * (x + pm.Ri + pm.Rj) > TURNING * v_ref:
                        # a turning pair, advanced in its rotating frame (exponential
                        # midpoint, exact lubrication: runners/rig/rotating_frame.py): the
                        # turn per step bounds its step instead of the film cap
                        cap = s.rotation_step / om
                    else:
                        cap = xr / (s.film_steps * v_ref)
                    if cap < d:
                        d = cap
                    if pm.bridge and rt.film is not SEPARATED:
                        # the bridge's pull at this gap (known before the first step; the
                        # force of the last step lags by one)
                        Fc = bridge_force(pm, x)
                        if Fc > 0.0:
                            da = math.sqrt(2.0 * f * max(x, pm.x_b) * pm.m / Fc)
                            if da < d:
                                d = da
            elif kind == "dry":
                t_step = pm.t_contact / s.contact_steps
                if x < 0.0:
                    d = t_step if (v > 1e-6 * v_ref or v < -1e-6 * v_ref or -x > 1e-9 * pm.Ri) else math.inf
                elif v > 0.0 and x < v * s.dt_coarse:
                    d = max(x / v, t_step)
                else:
                    d = math.inf
                if rt.out_pending and t_step < d:
                    d = t_step  # the step that delivers a released contact's last half kick
            elif kind == "hard":
                if v > 0.0:
                    d = max(x / v, s.hard_overlap * pm.Ri / v)
                else:
                    d = math.inf
            else:
                d = math.inf
            if d < dt:
                dt = d
        if dt < s.dt_min:
            dt = s.dt_min
        return dt



# ---------------------------------------------------------------- the strings' stretch mode
#: omega dt per step allowed for the strings' stretch mode (-).  Semi-implicit Euler (the
#: engines' integrator) maps a harmonic mode by [[1 - (w dt)^2, dt], [-w^2 dt, 1]], whose
#: eigenvalues stay on the unit circle only for w dt <= 2: beyond it the mode grows
#: geometrically (the "runaway kinetic energy" of small spheres or stiff strings at the
#: 1 ms free-flight step).  We take a tenth of that limit, w dt <= 0.2 (>= 31 steps per
#: string period), which is what the validated default rig runs at (1 ms on 1.2 kN/m V
#: strings with 12.7 mm chrome spheres: w dt = 0.19, 33 steps per period), so default runs
#: are unchanged.
STRING_OMEGA_DT = 0.2


def string_mode_omega(rig) -> float:
    """Largest angular frequency (rad/s) of a sphere's stretch mode on its strings,
    w = sqrt(sum of the stiffnesses k of the sphere's strings / M) (an upper bound: a V of
    two strings at half-angle alpha has n k cos^2(alpha) along its arm); 0 without strings."""
    stiffness = [0.0] * len(rig.spheres)
    for st in rig.strings:
        stiffness[st.sphere] += float(st.stiffness)
    return max((math.sqrt(k / sp.mass) for k, sp in zip(stiffness, rig.spheres) if k > 0.0), default=0.0)


def string_step_limit(rig) -> float:
    """The largest step (s) the strings allow: STRING_OMEGA_DT / w (inf without strings)."""
    w = string_mode_omega(rig)
    return STRING_OMEGA_DT / w if w > 0.0 else math.inf


def with_string_step_limit(settings: NumericalSettings, rig) -> NumericalSettings:
    """The adaptive policy's settings with its free-flight step capped by
    :func:`string_step_limit` (unchanged when the cap does not bind, or for the fixed
    policy, whose step is the user's: the run loop refuses a fixed step past the
    stability limit w dt = 2 up front, :mod:`stokes_cradle.runners.rig.budget`)."""
    if settings.policy != "adaptive":
        return settings
    limit = string_step_limit(rig)
    if settings.dt_coarse <= limit:
        return settings
    return replace(settings, dt=None, dt_free=limit)
