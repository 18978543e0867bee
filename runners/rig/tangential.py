"""Tangential lubrication and the rotation of a wet pair on the rig engines
(docs/physics.md sections 6 and 9; Donahue 2011, Table 6.1, eq. 5.5 inner term).

F_t = -2 pi mu a ln(2a/x_log) u_s, with the slip taken at the gap mid-plane and scaled to
the contact radius, u_s = kappa [(u_j - u_i) - (l_i w_i + l_j w_j) x n]_t, l = R + x/2,
kappa = (Ri+Rj)/d: for the doublet of the reduced equations this is exactly the theory's
4a (omega - xi), and it vanishes for a rigidly rotating pair.  The force acts at the
mid-plane (torques l n x F on both spheres), so it conserves the pair's angular momentum
exactly and only dissipates; it acts out to the separation gap (the film's end, or the
bridge's rupture), and is injected by exact decay of u_s with its inverse mass
W = kappa (1/Mi + 1/Mj + l_i^2/Ii + l_j^2/Ij) (:func:`tangential_lubrication`).

**Rotation-aware integration** (:meth:`RotatingPairs.after_step`, the scheme in
:mod:`.rotating_frame`): after every engine step an engaged turning pair's radial motion
and turn are advanced in the rotating pair frame (exponential midpoint, second order; its
end speed taken from the L-stable exponential integrator where the film is stiff at the
step's end, so a creep driven by the bridge or the strings stays at its creep speed) and
the two bodies put back on the arc about their centre of mass, momenta kept.

**Separation instant**: in the step in which a stuck or rebounding pair's gap crosses the
separation gap x_f (the film's end, or the bridge's rupture, where the bridge force drops
to zero), the rotating-frame step finds the crossing (:func:`.rotating_frame.crossing`):
theta_R, the exit normal and relative velocity of e_n (eq. 5.15) and the velocities the
result reports are the crossing's, not the step end's.

:class:`RotatingPairs` is one of the parts of
:class:`stokes_cradle.runners.rig.pair_physics.PairPhysics` (a mixin).
"""
from __future__ import annotations

import math

from stokes_cradle.runners.engines.stepper import BodyState
from stokes_cradle.runners.rig.film import AGGLOMERATED, REBOUND, SEPARATED, TURNING
from stokes_cradle.runners.rig.rotating_frame import TurningPair

#: film states a pair separates from when its gap reaches x_f (:mod:`.film`)
_SEPARATING = (REBOUND, AGGLOMERATED)
_ZERO = (0.0, 0.0, 0.0)


def tangential_lubrication(pm, rt, x: float, n, u_t, dt: float, inv_dt: float, out: list, bi: int, bj: int):
    """Add the tangential lubrication of pair ``pm`` over a step of ``dt`` (s) to the flat
    force list ``out`` (forces at offsets ``bi``/``bj`` of bodies i and j, torques at +3);
    sets ``rt.F_t`` (N) and returns the force on body i (N; j gets its opposite).  Acts out
    to ``pm.x_tangential`` (the separation gap).

    The mid-plane slip u_s (``u_t``, m/s) obeys du_s/dt = -k_t u_s + D with
    k_t = c_t W (c_t = 2 pi mu a ln(2a/x_log), N s/m; W the slip's inverse mass) and D the
    rate at which everything else changes the slip (the pair's turn and the Coriolis
    change of omega as the gap opens, the strings), measured over the last step
    (``rt.slip``) and held: the impulse is c_t times the integral of u_s over the step,
    u_s0 (1 - e^-z)/W + c_t D dt^2 phi_2(z), z = k_t dt, exact for constant k_t and D (the
    drive term makes the spin-up second order in the step where the slip is driven, e.g.
    while the bridge pulls the pair out and omega falls)."""
    if x >= pm.x_tangential:
        rt.slip = None
        return _ZERO
    xl = pm.x0 if pm.tangential_gap == "frozen" else (x if x > 1e-3 * pm.x_b else 1e-3 * pm.x_b)
    ct = 2.0 * math.pi * pm.mu * pm.a * math.log(2.0 * pm.a / xl)
    Ri, Rj = pm.Ri, pm.Rj
    li, lj = Ri + 0.5 * x, Rj + 0.5 * x
    # inverse mass of the slip u_s under +-P at the mid-plane (module docstring)
    Wt = (Ri + Rj) / (Ri + Rj + x) * (pm.inv_mass_sum + li * li / pm.Ii + lj * lj / pm.Ij)
    z = ct * Wt * dt
    e1 = -math.expm1(-z) / Wt
    Jx, Jy, Jz = e1 * u_t[0], e1 * u_t[1], e1 * u_t[2]
    prev = rt.slip
    if prev is not None:
        # the drive D of the slip over the last step: its change less what our impulse did
        us0, J0, W0, h0 = prev
        q = ct * dt * dt * ((math.expm1(-z) + z) / (z * z) if z > 1e-4 else 0.5 - z / 6.0) / h0
        Dx = u_t[0] - us0[0] + W0 * J0[0]
        Dy = u_t[1] - us0[1] + W0 * J0[1]
        Dz = u_t[2] - us0[2] + W0 * J0[2]
        Dn = Dx * n[0] + Dy * n[1] + Dz * n[2]  # tangential part only
        Jx += q * (Dx - Dn * n[0])
        Jy += q * (Dy - Dn * n[1])
        Jz += q * (Dz - Dn * n[2])
    rt.slip = (u_t, (Jx, Jy, Jz), Wt, dt)
    Fx, Fy, Fz = Jx * inv_dt, Jy * inv_dt, Jz * inv_dt  # force on i; on j the opposite
    rt.F_t = math.sqrt(Fx * Fx + Fy * Fy + Fz * Fz)
    out[bi] += Fx
    out[bi + 1] += Fy
    out[bi + 2] += Fz
    out[bj] -= Fx
    out[bj + 1] -= Fy
    out[bj + 2] -= Fz
    # torques: (li n) x F_i on i, (-lj n) x F_j on j with F_j = -F_i: both (l n) x F_i
    cx = n[1] * Fz - n[2] * Fy
    cy = n[2] * Fx - n[0] * Fz
    cz = n[0] * Fy - n[1] * Fx
    out[bi + 3] += li * cx
    out[bi + 4] += li * cy
    out[bi + 5] += li * cz
    out[bj + 3] += lj * cx
    out[bj + 4] += lj * cy
    out[bj + 5] += lj * cz
    return (Fx, Fy, Fz)


class RotatingPairs:
    """Rotation tracking, the rotating-frame step and the separation instant of turning
    pairs (module docstring)."""

    def _track_rotation(self, pm, rt, kn, st):
        """Doublet rotation angle beta (unwrapped, rad) and spin omega (rad/s) about z; in
        the step that carried the gap across x_f out of a stuck or rebounding film, beta is
        taken at the crossing that :meth:`after_step` found (and the crossing kept for
        :meth:`_record_out` and :meth:`physical_velocities`)."""
        n = kn[1]
        p = rt.n_prev
        cross = rt.cross_next
        rt.cross_next = None
        if cross is not None and kn[0] >= pm.x_f and rt.film in _SEPARATING:
            rt.cross = cross
            rt.beta += cross[0]
        else:
            rt.beta += math.atan2(p[0] * n[1] - p[1] * n[0], p[0] * n[0] + p[1] * n[1] + p[2] * n[2])
        rt.n_prev = n
        ui, uj = st.velocities[pm.i], st.velocities[pm.j]
        d = kn[0] + pm.Ri + pm.Rj
        rt.omega = (n[0] * (uj[1] - ui[1]) - n[1] * (uj[0] - ui[0])) / d

    def _record_out(self, rt, t, n, U, pm, post=0.0):
        """Normal and relative velocity u_j - u_i at separation (eq. 5.15): at the crossing
        of x_f when the last step found one (:meth:`_track_rotation`), else at this state
        (``post``: a rebound impulse of this step, added so the record is the
        post-collision value)."""
        cross = rt.cross if pm.tangential else None
        if cross is None or post:
            super()._record_out(rt, t, n, U, pm, post)
            return
        _, n_c, du_c, _, t_c = cross
        rt.n_out, rt.du_out, rt.t_out = n_c, du_c, t_c

    def physical_velocities(self, st) -> list:
        """The bodies' velocities a result reports: those of the state, except for a turning
        pair that separated in the last step: its two bodies' velocities at the crossing
        of x_f (as :meth:`_record_out`)."""
        U = list(st.velocities)
        for k, rt in self._tangential:
            cross = rt.cross
            if cross is not None and rt.film is SEPARATED and rt.t_out == cross[4]:
                pm = self.models[k]
                U[pm.i], U[pm.j] = cross[3]
        return U

    # ---------------------------------------------------------- rotating-frame step
    def _rotating(self, pm, rt) -> bool:
        """Is this pair advanced in its rotating frame over the next step?  Engaged turning
        pairs (omega d > TURNING v_ref, as the dt policy's rotation rule), until they
        separate (then nothing acts on them); a pair that does not turn (head-on) keeps the
        staggered normal forces of runners/rig/staggered.py."""
        if not (self.inject and rt.engaged and rt.film is not SEPARATED):
            return False
        return abs(rt.omega) * (rt.x + pm.Ri + pm.Rj) > TURNING * self.v_ref

    def after_step(self, st0, st1, dt: float, stepper):
        """Advance every pair marked by :meth:`forces_flat` for the step ``st0 -> st1`` of
        length ``dt`` (s) in its rotating frame (:meth:`.rotating_frame.TurningPair.step`),
        put its bodies there (``stepper.set_linear_state``) and return the corrected state
        (``st1`` itself when no pair turns)."""
        rot = self._rot_step
        if not rot:
            return st1
        kin, vstar = self._rot_kin, self._rot_vstar
        P0, U0 = st0.positions, st0.velocities
        P1, U1 = list(st1.positions), list(st1.velocities)
        turning = self._turning
        for k in rot:
            tp = turning.get(k)
            if tp is None:
                tp = turning[k] = TurningPair(self.models[k])
            rt = self.rt[k]
            i, j = tp.pm.i, tp.pm.j
            x0, n0, _, _ = kin[k]
            v0 = vstar[k]
            (pi, pj, ui, uj), v1, g_mid, cross = tp.step(
                rt, (P0[i], P0[j], U0[i], U0[j]), (P1[i], P1[j], U1[i], U1[j]), x0, n0, v0, dt,
                rt.film in _SEPARATING)
            if cross is not None:
                rt.cross_next = cross[:4] + (st0.time + cross[4],)
            P1[i], P1[j], U1[i], U1[j] = pi, pj, ui, uj
            stepper.set_linear_state(i, pi, ui)
            stepper.set_linear_state(j, pj, uj)
            # the injected-equivalent normal force, so that the next step's estimate of
            # the non-injected closing acceleration (FilmStates.transitions) is g_mid
            rt.F_n = rt.Fn_prev = tp.m * (g_mid - (v1 - rt.v_prev) / dt)
        return BodyState(st1.time, P1, U1, st1.angular_velocities)
