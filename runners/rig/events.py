"""Film and contact events located in time: a step that would carry a pair across a change
of its film or contact state is rejected and retried shorter, so that it lands on the
earliest such event (docs/physics.md section 9).

Why: near a transition of the Stokes's cradle two pairs reach their rebound gaps within a
fraction of a step of each other; if a step carries both across, which one rebounds first
(and so the outcome) depends on the step.  Located, every event happens at its own time,
in its physical order, and the answer does not depend on the step.

**Event functions** (guards), one per pair and kind, positive before the event; taken in
the state the pair is in at the start of the step (after that instant's rebounds):

=========  ==========================================  =====================================
kind       event                                       g (m, or m/s), scale of the band
=========  ==========================================  =====================================
entry      film (or bridge) contact, not yet engaged   x - x_range (1 + 1e-5);  tol x_range
rebound    the rebound gap x_reb(v_n) (any film state,  x - x_reb(max(v_n, 0));  tol x_reb
           eq. 3.4 / x_r / x_b)
exit       film end or bridge rupture x_f (rebound or   x_f - x;  tol x_f
           agglomerated: the separation; an oblique
           pair's rotating-frame step locates its own)
arrest     approach speed down to arrest_fraction v0   v_n - v_arrest;  ARREST_BAND v_arrest
           (head-on pairs)
touch      dry contact (overlap past the release        x + xi_rel;  TOUCH_BAND tol xi_max
           overlap xi_rel of a dented plastic pair)
release    dry separation at xi = xi_rel (0 for the     -x - xi_rel;  tol xi_max
           elastic and visco-elastic laws)
hard       hard-sphere touch                           x;  hard_overlap R
=========  ==========================================  =====================================

with tol = ``NumericalSettings.event_tolerance`` and xi_max the law's overlap scale at the
impact speed.  v_n is the pair's physical speed at the trial state (the engine's half-step
speed less the lubrication lag, runners/rig/lubrication.py; a turning pair's is the step
end's, runners/rig/rotating_frame.py), x_reb is taken at that speed.  The label-only
changes (a rebound that stops, a stuck pair closing again, a fresh approach) change no
force and are not located.

**Root finding.**  G(dt) = min over the guards of g/scale.  A step is accepted when
G >= -1: no event was crossed by more than its band (and if G is in [-1, 0] the earliest
event was landed on: the next state's film logic fires it, together with every other
pair whose guard is inside its band: simultaneous within tolerance, see
runners/rig/impulses.py).  Otherwise the engine is restored to the step's start
(``Stepper.restore``) and dt is found by the Illinois variant of regula falsi on
G + 1/2 over [0, dt]: superlinear, a few retries per event.  If it does not converge
within ``MAX_TRIALS`` the longest trial that crossed nothing is taken (the next step goes
on from there), or, if none, the last trial (the film logic's own jump check then
judges it).
"""
from __future__ import annotations

import math

from stokes_cradle.runners.rig.dt_policy import ENGAGE_TOL
from stokes_cradle.runners.rig.film import AGGLOMERATED, APPROACH, REBOUND, TOUCH_BAND, rebound_gap_of

ENTRY, REB, EXIT, ARREST, TOUCH, RELEASE, HARD = range(7)
#: band of the arrest event, in v_arrest (a label threshold: a loose band is enough)
ARREST_BAND = 0.25
#: trial steps per located event before giving up (Illinois converges in ~3-8)
MAX_TRIALS = 40


class EventGuards:
    """The event functions of one run (module docstring) and the trial-step root finder."""

    def __init__(self, phys, settings):
        self.phys = phys
        self.tol = float(settings.event_tolerance)
        self.hard_overlap = float(settings.hard_overlap)
        self.dry_scale = []
        self.laws = phys.laws
        for pm, law in zip(phys.models, phys.laws):
            if law is not None:
                self.dry_scale.append(max(law.overlap_scale(pm.law_params, max(phys.v_ref, 1e-6)), 1e-12))
            else:
                self.dry_scale.append(0.0)
        #: counters for the result record
        self.rejected = 0
        self.located = 0
        self.unlocated = 0

    # ------------------------------------------------------------------ guards
    def start(self, kin: list, vstar: list | None) -> tuple[list, float]:
        """The active guards at the start of a step, [(k, kind, scale, constant)], and the
        smallest scaled value G0 (> 0).  ``vstar``: the approach speeds after this
        instant's impulses (None: the kinematics' own)."""
        phys = self.phys
        tol = self.tol
        va = phys.v_arrest
        out = []
        G0 = math.inf
        for k, (pm, rt, kn) in enumerate(zip(phys.models, phys.rt, kin)):
            x = kn[0]
            v = vstar[k] if vstar is not None else kn[2]
            kind = pm.kind
            if kind == "wet":
                if not rt.engaged:
                    b = pm.x_range * (1.0 + ENGAGE_TOL)
                    if x > b:
                        if v > 0.0:
                            sc = tol * pm.x_range
                            out.append((k, ENTRY, sc, b))
                            G0 = min(G0, (x - b) / sc)
                        continue
                    if v <= va:
                        # inside its range but not closing faster than the arrest speed (the
                        # bridged targets at rest): the film logic leaves it alone (FilmStates)
                        continue
                xr = rebound_gap_of(pm, rt, v if v > 0.0 else 0.0)[0]  # cached: the dt policy asked too
                film = rt.film
                if x > xr:
                    sc = tol * max(xr, 1e-3 * pm.x0)
                    out.append((k, REB, sc, 0.0))
                    G0 = min(G0, (x - xr) / sc)
                if not rt.engaged:
                    continue
                # (an engaged oblique pair is advanced in its rotating frame, whose step finds
                # its own crossing of x_f, runners/rig/rotating_frame.py; its arrest is a label)
                if (film is REBOUND or film is AGGLOMERATED) and x < pm.x_f and not pm.tangential:
                    sc = tol * pm.x_f
                    out.append((k, EXIT, sc, pm.x_f))
                    G0 = min(G0, (pm.x_f - x) / sc)
                if film is APPROACH and v > va > 0.0 and not pm.tangential:
                    sc = ARREST_BAND * va
                    out.append((k, ARREST, sc, va))
                    G0 = min(G0, (v - va) / sc)
            elif kind == "dry":
                law = self.laws[k]
                xr = law.release_overlap(rt.dry_state, pm.law_params)
                sc = tol * self.dry_scale[k]
                if rt.contact:
                    if -x > xr:
                        out.append((k, RELEASE, sc, xr))
                        G0 = min(G0, (-x - xr) / sc)
                elif x + xr > 0.0:
                    sc *= TOUCH_BAND  # a touch starts the contact clock of its neighbours too
                    out.append((k, TOUCH, sc, xr))
                    G0 = min(G0, (x + xr) / sc)
            elif kind == "hard":
                if x > 0.0:
                    sc = self.hard_overlap * pm.Ri
                    out.append((k, HARD, sc, 0.0))
                    G0 = min(G0, x / sc)
        return out, G0

    def _through_a_film(self, kin1: list) -> bool:
        return any(kin1[k][0] <= 0.0 for k, *_rest in self.phys.lubricated_pairs)

    def trial_speeds(self, kin0: list, kin1: list, st1) -> list:
        """Every pair's physical approach speed at a trial state (as the film logic will
        read it there: FilmStates.transitions), nothing stored."""
        phys = self.phys
        v = [kn[2] for kn in kin1]
        if phys.lubricated_pairs:
            lags = phys.half_step_lags(kin1, pending=True)
            for k, lag in enumerate(lags):
                if lag:
                    v[k] -= lag
        return v

    def value(self, guards: list, kin0: list, kin1: list, st1) -> float:
        """G at a trial state: the smallest scaled guard (< 0: that event was crossed).
        -inf where a speed guard needs the films' speeds and a film's gap is at or below
        zero there: the trial went through that film (no lubrication speed exists at x <= 0,
        eq. 2.6's log diverges), so the step is too long and the root finder shortens it."""
        models, rts = self.phys.models, self.phys.rt
        G = math.inf
        v = None
        for k, kind, sc, c in guards:
            x = kin1[k][0]
            if (kind == REB or kind == ARREST) and v is None and self._through_a_film(kin1):
                return -math.inf
            if kind == REB:
                if v is None:
                    v = self.trial_speeds(kin0, kin1, st1)
                vk = v[k]
                # through the pair's one-entry cache: the film logic asks for the same speed
                # at this state once the step is accepted
                g = (x - rebound_gap_of(models[k], rts[k], vk if vk > 0.0 else 0.0)[0]) / sc
            elif kind == ENTRY or kind == HARD:
                g = (x - c) / sc
            elif kind == EXIT:
                g = (c - x) / sc
            elif kind == ARREST:
                if v is None:
                    v = self.trial_speeds(kin0, kin1, st1)
                g = (v[k] - c) / sc
            elif kind == TOUCH:
                g = (x + c) / sc
            else:  # RELEASE
                g = (-x - c) / sc
            if g < G:
                G = g
        return G

    # ------------------------------------------------------------------ root finding
    def locate(self, trial, guards: list, G0: float, dt0: float, G1: float, kin0: list):
        """Find the step that lands on the earliest event.  ``trial(dt)`` restores the
        engine, steps it by dt and returns (state, kinematics); (dt0, G1) is the rejected
        first trial.  Returns (dt, state, kinematics) of the accepted trial, the engine
        left in that state.  (The compiled loop restates it in
        runners/engines/native/cradle_locate.c for MuJoCo: change both together.)"""
        a, fa = 0.0, G0 + 0.5
        b, fb = dt0, G1 + 0.5
        safe = 0.0  # longest trial that crossed nothing (G >= 0)
        last = None
        for _ in range(MAX_TRIALS):
            c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
            lo, hi = (a, b) if a < b else (b, a)
            if not (lo < c < hi):
                c = 0.5 * (a + b)
            self.rejected += 1
            st1, kin1 = trial(c)
            G = self.value(guards, kin0, kin1, st1)
            last = (c, st1, kin1)
            if -1.0 <= G <= 0.0:
                self.located += 1
                return last
            if G > 0.0 and c > safe:
                safe = c
            fc = G + 0.5
            if (fc > 0.0) == (fb > 0.0):
                fa *= 0.5  # Illinois: the retained end's value halved
            else:
                a, fa = b, fb
            b, fb = c, fc
            if abs(b - a) <= 1e-15 * dt0:
                break
        self.unlocated += 1
        if safe > 0.0:
            if last[0] != safe:
                self.rejected += 1
                st1, kin1 = trial(safe)
                return safe, st1, kin1
        return last
