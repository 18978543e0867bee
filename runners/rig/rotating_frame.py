"""Rotation-aware integration of a wet pair that turns inside its film or bridge, on the
rig engines (docs/physics.md sections 6, 7 and 9.4; Donahue 2011, ch. 5.4, eqs 5.9-5.12).

Why: the engines integrate the bodies with semi-implicit Euler in Cartesian coordinates.
A pair turning at omega moves along the chord of its arc, a growth of the centre distance
by (u_t dt)^2/(2d) per step, and its tangential velocity projected on the next step's
normal becomes a spurious radial velocity omega^2 d dt.  In free flight that is the
centrifugal motion, right to first order; inside a stiff film (decay rate k = c(x)/m,
k dt ~ 1-40 on the Fig. 6.3 beads) the film acts on the velocity before the move and
never resists it, so the pair creeps out of its film k dt/2 to k dt times too fast and
separates too early: theta_R was first order in the step with a large constant (-59 % at
the default step for the Fig. 6.3 beads at St_n 0.1, 30 deg).

What: after the engine step, every engaged turning pair (:class:`TurningPair`) keeps what
the engine integrates right: its centre of mass (position and velocity: strings, gravity),
both spins, and its orbital angular momentum L = m r x w about the centre of mass (changed
only by the tangential lubrication, whose torques the spins take up exactly, and by the
strings).  Its *radial* motion and its *turn* are advanced here, in the rotating pair
frame, with the exponential midpoint rule (the scheme of the theory's batch integrator,
:func:`stokes_cradle.runners.theory.oblique_batch._advance`):

    dx/dt = -v_n,   dv_n/dt = -k(x) v_n + g(x, t)                            (eq. 5.9)
    g = F_c(x)/m - |L|^2/(m^2 d^3) - a_ext . n                               (m/s^2, + closing)
    dphi/dt = |L|/(m d^2)                                                    (eq. 5.10)

k(x) = 6 pi mu a^2 (1 - x/x_max)^2/(m x) (eq. 5.4, zero beyond x_max); F_c the capillary
bridge (Table 6.1, zero beyond rupture); d = Ri + Rj + x; |L|^2/(m^2 d^3) = omega^2 d the
centrifugal acceleration (L from the engine, so the Coriolis coupling of eq. 5.11,
d(m d^2 omega)/dt = torque, is exact); a_ext the relative acceleration the engine gave the
pair besides ours (the strings' F_Sn and F_St of eqs 5.6-5.7 on a pendulum; 0 free),
measured from the step (the engine holds it at its start value), extrapolated linearly to
mid-step and taken in the mid-step frame, for its normal part and for its torque on L.

- midpoint stage: half a step with the coefficients at the start; full step with k and g
  at the midpoint gap and L at mid-step, (L0 + L1)/2: x1 exact for frozen coefficients;
- the end state on the exact identity v1 = v0 + int g dt - K [F(x0) - F(x1)] (F' = k/K,
  since dx/dt = -v_n): the lubrication exact over the gap traversed, as the head-on
  injection (docs/physics.md sec. 9.1), g by the midpoint rule.  *Gap-first* (x1 of the
  step, v1 from the identity) where the identity is well conditioned; an error dx of x1
  moves v1 by k(x1) dx, and where the film is stiff at the step's end (k(x1) h > 3) or
  the identity's v1 is far from the step's (:data:`STIFF_END`, :data:`IDENTITY_MISMATCH`)
  *speed-first* (:meth:`TurningPair._speed_first`): v1 from the exponential integrator
  with the film's gap dependence (L-stable: a driven stiff film relaxes the speed to the
  creep speed g/k(x1)) and x1 from the identity (an error dv of v1 moves x1 by dv/k).
  Gap-first alone took a slow turning pair pulled in by its bridge (oblique-free, v_imp
  1e-3 m/s, 30 deg) from 8.7e-4 to 1.6 m/s in its first step (0.9 ms): the drive g h =
  1.7 m/s and the film's K [F(x0) - F(x1)] cancel in the identity, and the frozen step
  left x1 at 6.5 um where the creep reaches 3.7 um (speed-first: 3.75 um, 1.36e-3 m/s;
  LSODA 3.70 um, 1.31e-3 m/s);
- the turn dphi = dt |L_mid|/(m d0 d1), about the axis of L1.

Then the relative position is put on the arc, r = d1 R(dphi) n0, and the relative velocity
is rebuilt in that frame, w = -v_n1 n1 + (L1 x n1)/(m d1) (so m r x w = L1), and the two
bodies are placed about their centre of mass: the free pair's linear momentum and angular
momentum (centre of mass, L1 and the spins kept) are conserved to round-off.  Rebound
impulses of the step (:mod:`.film`) enter as the start value of v_n, so bounces follow the
same path.  The step that carries the gap across the separation gap x_f also returns the
state at the crossing (:meth:`TurningPair.crossing`).  The radial lubrication and bridge
forces of such a pair are not pushed into the engine (they act here); its tangential
lubrication is (:func:`stokes_cradle.runners.rig.tangential.tangential_lubrication`).

Second order in the step: observed order 2.0 for theta_R (tests/test_rotating_frame.py);
the low-speed bridged and driven pairs stay stable and stick like the theory
(tests/test_rotating_frame.py, test_slow_and_driven_pairs_stick_like_the_theory).
The per-step path is plain Python floats (a numpy call on a 3-vector costs more than the
engine step).
"""
from __future__ import annotations

import math

from stokes_cradle.forces.capillary import mikami_coefficients
from stokes_cradle.runners.rig.lubrication import film_integral

_ZERO = (0.0, 0.0, 0.0)


def film_rate(pm, x: float) -> float:
    """k(x) = c(x)/m = K (1 - x/x_max)^2/x (1/s), zero outside the film (eq. 5.4)."""
    X = pm.x_max
    if x >= X or not pm.lubrication:
        return 0.0
    if x <= 0.0:
        return math.inf
    f = 1.0 - x / X
    return pm.K * f * f / x


def _advance(x: float, v: float, k: float, g: float, h: float) -> tuple[float, float]:
    """Gap x (m) and approach speed v (m/s) after h (s) under dv/dt = -k v + g, dx/dt = -v
    with k (1/s) and g (m/s^2) frozen: exact (phi_1 = (1 - e^-z)/z, phi_2 = (e^-z - 1 + z)/z^2)."""
    z = k * h
    if z < 1e-4:
        p1, p2 = 1.0 - 0.5 * z, 0.5 - z / 6.0
    else:
        e = math.expm1(-z)
        p1, p2 = -e / z, (e + z) / (z * z)
    r = g - k * v
    return x - (h * v + h * h * p2 * r), v + h * p1 * r


def gap_from_film_integral(x0: float, S: float, X: float) -> float | None:
    """The gap x1 with S(x0 -> x1) = S (S = I(x1, x0; X) closing, -I(x0, x1; X) opening;
    I of docs/physics.md section 4): F(x1) = F(x0) - S with F(x) = ln x - 2x/X + x^2/(2X^2)
    (F' = (1 - x/X)^2/x).  F is increasing and concave in u = ln x (dF/du = (1 - x/X)^2),
    so Newton in u from u = c (left of the root, since F(x) >= ln x - 3/2) converges
    monotonically.  None when x1 would be at or beyond the
    film's end X (where F stops growing; from x0 > X, S counts the film part only)."""
    if x0 > X:
        x0 = X
    c = math.log(x0) - 2.0 * x0 / X + 0.5 * (x0 / X) ** 2 - S
    if c >= -1.5 + math.log(X):  # F(X) = ln X - 3/2: at or beyond the film's end
        return None
    u = c
    for _ in range(100):
        x = math.exp(u)
        q = 1.0 - x / X
        f = u - 2.0 * x / X + 0.5 * (x / X) ** 2 - c
        d = q * q
        if f >= 0.0 or d <= 0.0:
            break
        du = -f / d
        u += du
        if du <= 1e-15 * (1.0 + abs(u)):
            break
    x = math.exp(u)
    return x if x < X else None


#: the speed-first end state (:meth:`TurningPair._speed_first`) is taken when the film at
#: the step's end relaxes the speed by more than this many e-folds over the step,
#: k(x1) h > STIFF_END (the end speed then remembers e^-3 = 5 % of the start speed and is
#: set by the film and the drive at the end of the step) ...
STIFF_END = 3.0
#: ... or when the identity corrects the exponential step's end speed by more than this
#: fraction of the step's speed scale max(|v0|, |v1|) (the frozen coefficients did not
#: resolve the film's variation over the step, and the identity amplifies the gap's error
#: by k: measured <= 0.07 on every step of the SRS cases of tests/test_rotating_frame.py).
#: Both from 1184 single steps of the default beads against LSODA (x0 0.3-7.5 um, v0
#: 1e-4 to 0.1 m/s either way, h 0.1 us to 0.1 ms, drives -3e4 to 1e4 m/s^2): with the
#: switch 99 % of them end within 7 % of the speed scale and the worst within 15 %
#: (gap-first alone: 2.2e2 and 2.3e2 times it; speed-first alone changes the SRS exits);
#: STIFF_END 2-4 and IDENTITY_MISMATCH 0.2-0.5 do the same.
IDENTITY_MISMATCH = 0.25


class TurningPair:
    """The rotating-frame step of one pair (module docstring), with the pair's constants:
    radii sum ``Rs`` (m), masses, reduced mass ``m`` (kg), film K (m/s) and x_max (m), the
    capillary bridge F_c = pref (exp(A x/(2a) + B) + C) out to rupture (Table 6.1, the
    kernel of :func:`stokes_cradle.forces.capillary.bridge_force_scalar`), the separation
    gap x_f (m)."""

    def __init__(self, pm):
        self.pm = pm
        self.Rs = pm.Ri + pm.Rj
        self.m, self.Mi, self.Mj = pm.m, pm.Mi, pm.Mj
        self.fi, self.fj = pm.Mj / (pm.Mi + pm.Mj), pm.Mi / (pm.Mi + pm.Mj)
        self.K, self.X = (pm.K, pm.x_max) if pm.lubrication else (0.0, 0.0)
        self.x_f = pm.x_f
        self.bridge = pm.bridge
        if pm.bridge:
            A, B, C = (float(c) for c in mikami_coefficients(pm.volume_star, pm.contact_angle))
            pref = (4.0 if pm.published_capillary else 2.0) * math.pi * pm.a * pm.sigma
            self.bA, self.bB, self.bC, self.bpref = A / (2.0 * pm.a), B, C, pref / pm.m
            self.x_rup = 2.0 * pm.a * pm.volume_star ** (1.0 / 3.0)

    def rate(self, x: float) -> float:
        """k(x) (1/s), :func:`film_rate`."""
        X = self.X
        if x >= X:
            return 0.0
        if x <= 0.0:
            return math.inf
        f = 1.0 - x / X
        return self.K * f * f / x

    def closing(self, x: float, L2: float, a_n: float) -> float:
        """g (m/s^2, + closes the gap): the bridge's F_c/m, minus the centrifugal
        |L|^2/(m^2 d^3) (``L2`` = |L|^2), minus the external relative acceleration along n."""
        d = x + self.Rs
        m = self.m
        g = -L2 / (m * m * d * d * d) - a_n
        if self.bridge and x <= self.x_rup:
            g += self.bpref * (math.exp(self.bA * (x if x > 0.0 else 0.0) + self.bB) + self.bC)
        return g

    def advance(self, x0: float, v0: float, L2_0: float, L2_m: float, a_n: float, h: float):
        """One exponential-midpoint step of the radial motion and the turn: from gap ``x0``
        (m) and approach speed ``v0`` (m/s, after this step's rebound impulse) over ``h``
        (s), with |L|^2 = ``L2_0`` at the start and ``L2_m`` at mid-step and the external
        normal acceleration ``a_n`` (m/s^2, + opening) at mid-step.  Returns (x1, v1, turn
        (rad), g at the midpoint).

        The end state lies on the exact identity v1 = v0 + h g - K S(x0 -> x1) (S the film
        integral over the gap traversed, module docstring), reached through the better
        conditioned of its two variables: gap-first (the frozen step's gap, the speed from
        the identity; an error dx of the gap moves the speed by k(x1) dx) unless the step
        is stiff at its end or the identity's speed is far from the exponential step's
        (:data:`STIFF_END`, :data:`IDENTITY_MISMATCH`); then speed-first
        (:meth:`_speed_first`: a speed error dv moves the gap by dv/k(x1))."""
        xm, _ = _advance(x0, v0, self.rate(x0), self.closing(x0, L2_0, a_n), 0.5 * h)
        if xm <= 0.0:  # a step far too long for the film: keep the midpoint inside it
            xm = 0.5 * x0
        gm = self.closing(xm, L2_m, a_n)
        x1, v1 = _advance(x0, v0, self.rate(xm), gm, h)
        K, X = self.K, self.X
        if K and (x1 < X or x0 < X):
            if x1 > 0.0:
                # the end speed from the exact identity v1 = v0 + int g dt - K [F(x0) - F(x1)]
                # (F' = k/K: dv/dt + k v = g with dx/dt = -v): the lubrication exact over
                # the gap traversed, the rest by the midpoint rule
                if x1 < x0:
                    v_id = v0 + h * gm - K * film_integral(x1, x0, X)
                else:
                    v_id = v0 + h * gm + K * film_integral(x0, x1, X)
                scale = abs(v0) if abs(v0) > abs(v1) else abs(v1)
                stiff = self.rate(x1) * h > STIFF_END or abs(v_id - v1) > IDENTITY_MISMATCH * scale
            else:  # the frozen step went through contact: the film cannot be crossed
                v_id, stiff = v1, True
            out = self._speed_first(x0, v0, x1 if x1 > 0.0 else xm, L2_0, L2_m, a_n, h) if stiff else None
            if out is not None:
                x1, v1, gm = out
            else:
                v1 = v_id
        return x1, v1, h * math.sqrt(L2_m) / (self.m * (self.Rs + x0) * (self.Rs + x1)), gm

    def _speed_first(self, x0: float, v0: float, x1: float, L2_0: float, L2_m: float, a_n: float, h: float):
        """The speed-first end state of a step (:meth:`advance`), from the first guess ``x1``
        of the end gap (m): the end speed of the exponential integrator with the film's gap
        dependence, and the end gap from the identity (S = I of docs/physics.md sec. 4):

            v1 = v0 e^-zm + h phi_1(z*) g(x*, t*),   zm = k(x_mid) h,  z* = k(x*) h
            S(x0 -> x1) = (v0 + h g(x_mid) - v1)/K,   x_mid = (x0 + x1)/2

        The start speed decays with the film at mid-gap (the midpoint rule for int k dt);
        the drive enters through the kernel e^-k(h-s) of dv/dt = -k v + g, whose mean age
        at the end of the step is lag = h (1/z - 1/(e^z - 1)): g/k are taken at the gap
        and time that far before the end, x* = x1 + (x0 - x1) lag/h (x linear in time),
        L^2 interpolated to that time.  lag -> h/2 for z -> 0 (the exponential midpoint
        rule: second order) and -> 1/k for z -> oo: the end speed is then the creep speed
        g/k at the end gap, which a driven stiff film (a bridge pulling a slow pair in,
        the strings pulling a stuck one out) relaxes to.  |v1| <= |v0| + |g(x*)|/k(x*)
        whatever the step (L-stable), and an error of v1 moves x1 only by error/k(x1).
        Both depend weakly on x1 (d v1/d x1 ~ v1/x1 << k): a few passes converge.

        Returns (x1, v1, g(x_mid)), or None when the identity puts the pair at or beyond
        the film's end (there k = 0: the gap-first step is exact)."""
        K, X = self.K, self.X
        rate, closing = self.rate, self.closing
        zs = rate(x1) * h
        gm = 0.0
        v1 = v0
        for _ in range(12):
            lag = 1.0 / zs + math.exp(-zs) / math.expm1(-zs) if zs > 1e-4 else 0.5 - zs / 12.0
            xs = x1 + (x0 - x1) * lag
            zs_new = rate(xs) * h
            L2s = L2_0 + 2.0 * (1.0 - lag) * (L2_m - L2_0)
            e = math.expm1(-zs_new)
            xb = 0.5 * (x0 + x1)
            p1 = 1.0 - 0.5 * zs_new if zs_new < 1e-4 else -e / zs_new
            v1 = v0 * math.exp(-rate(xb) * h) + h * p1 * closing(xs, L2s, a_n)
            gm = closing(xb, L2_m, a_n)
            x_new = gap_from_film_integral(x0, (v0 + h * gm - v1) / K, X)
            if x_new is None:
                return None
            done = abs(x_new - x1) <= 1e-12 * x_new and abs(zs_new - zs) <= 1e-9 * zs_new
            x1, zs = x_new, zs_new
            if done:
                break
        return x1, v1, gm

    def crossing(self, x0: float, v0: float, L0: tuple, L1: tuple, a_n: float, h: float):
        """The instant in the step at which the gap reaches x_f (the full step ends beyond
        it): the sub-step tau (s) whose :meth:`advance` from the same start, with L
        interpolated linearly in time, ends at x_f (secant rule, bracketed).  Returns
        (tau, v_n, turn) there."""
        target = self.x_f
        L2_0 = L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2]
        lo, hi, f_lo = 0.0, h, x0 - target
        out = self.advance(x0, v0, L2_0, _norm2_mid(L0, L1, 0.5), a_n, h)
        f_hi = out[0] - target
        if f_hi <= 0.0:
            return h, out[1], out[2]
        tau = h
        for _ in range(60):
            t_new = lo + (hi - lo) * f_lo / (f_lo - f_hi)
            tau = t_new if lo < t_new < hi else 0.5 * (lo + hi)
            out = self.advance(x0, v0, L2_0, _norm2_mid(L0, L1, 0.5 * tau / h), a_n, tau)
            r = out[0] - target
            if abs(r) <= 1e-12 * target or hi - lo <= 1e-15 * h:
                break
            if r > 0.0:
                hi, f_hi = tau, r
            else:
                lo, f_lo = tau, r
        return tau, out[1], out[2]

    def step(self, rt, s0, s1, x0: float, n0, v0: float, dt: float, separating: bool):
        """The rotating-frame step of the pair from its bodies' states ``s0`` (before) and
        ``s1`` (the engine's, after), each (p_i, p_j, u_i, u_j); ``x0``, ``n0`` the start
        gap and normal, ``v0`` the post-impulse approach speed, ``dt`` (s).  Keeps in
        ``rt`` the external acceleration (``rt.a_ext``) for the next step's extrapolation.
        Returns (p_i, p_j, u_i, u_j) after the step, v_n1, g at mid-step, and the crossing
        of x_f when ``separating`` and the step passes it, else None: (turn, n, u_j - u_i,
        (u_i, u_j), time from the start) at the crossing."""
        m = self.m
        pi0, pj0, ui0, uj0 = s0
        pi1, pj1, ui1, uj1 = s1
        r0 = (pj0[0] - pi0[0], pj0[1] - pi0[1], pj0[2] - pi0[2])
        w0 = (uj0[0] - ui0[0], uj0[1] - ui0[1], uj0[2] - ui0[2])
        w1 = (uj1[0] - ui1[0], uj1[1] - ui1[1], uj1[2] - ui1[2])
        # what the engine did to the pair's relative motion besides us (no normal force
        # pushed; the tangential lubrication F_t on i known): the strings' pull, gravity
        # differences (m/s^2), held over the step at its start value by the engine; taken
        # here at mid-step (linear extrapolation from the last step) and in the mid-step
        # frame (r0 turned by half the step's turn), so that its normal part and its
        # torque on the orbit are second order in the step
        F = rt.Ft_i
        inv = 1.0 / dt
        a = ((w1[0] - w0[0]) * inv + F[0] / m, (w1[1] - w0[1]) * inv + F[1] / m, (w1[2] - w0[2]) * inv + F[2] / m)
        prev = rt.a_ext
        rt.a_ext = (a, dt)
        if prev is not None:
            # a - (last step's a) spans the last step; extrapolate over half this step, but
            # never further than one last step (a step that grew a lot, e.g. at arrest)
            c = 0.5 * dt / prev[1]
            if c > 1.0:
                c = 1.0
            pa = prev[0]
            am = (a[0] + c * (a[0] - pa[0]), a[1] + c * (a[1] - pa[1]), a[2] + c * (a[2] - pa[2]))
        else:
            am = a
        # orbital angular momentum about the centre of mass before the step, and after it
        # as the engine has it (the torques of F_t and of a at r0)
        L0 = _cross(r0, w0, m)
        L1 = _cross(r0, w1, m)
        d0 = self.Rs + x0
        half = 0.5 * dt * math.sqrt(_norm2_mid(L0, L1, 0.5)) / (m * d0 * d0)
        n_m, _, r_m = self.on_arc(n0, L1, x0 - 0.5 * dt * v0, 0.0, half)
        a_n = am[0] * n_m[0] + am[1] * n_m[1] + am[2] * n_m[2]
        # the external torque at mid-step instead of the engine's at r0
        tm, t0 = _cross(r_m, am, m), _cross(r0, a, m)
        L1 = (L1[0] + dt * (tm[0] - t0[0]), L1[1] + dt * (tm[1] - t0[1]), L1[2] + dt * (tm[2] - t0[2]))
        L2_0 = L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2]
        x1, v1, turn, g_mid = self.advance(x0, v0, L2_0, _norm2_mid(L0, L1, 0.5), a_n, dt)
        Mi, Mj, fi, fj = self.Mi, self.Mj, self.fi, self.fj
        M = Mi + Mj
        Vc = ((Mi * ui1[0] + Mj * uj1[0]) / M, (Mi * ui1[1] + Mj * uj1[1]) / M, (Mi * ui1[2] + Mj * uj1[2]) / M)
        cross = None
        if separating and x1 >= self.x_f > x0:
            # the pair separates in this step: its state at the crossing of x_f
            tau, v_c, turn_c = self.crossing(x0, v0, L0, L1, a_n, dt)
            f = tau / dt
            L_c = (L0[0] + f * (L1[0] - L0[0]), L0[1] + f * (L1[1] - L0[1]), L0[2] + f * (L1[2] - L0[2]))
            n_c, w_c, _ = self.on_arc(n0, L_c, self.x_f, v_c, turn_c)
            V0 = ((Mi * ui0[0] + Mj * uj0[0]) / M, (Mi * ui0[1] + Mj * uj0[1]) / M, (Mi * ui0[2] + Mj * uj0[2]) / M)
            V_c = (V0[0] + f * (Vc[0] - V0[0]), V0[1] + f * (Vc[1] - V0[1]), V0[2] + f * (Vc[2] - V0[2]))
            u_c = ((V_c[0] - fi * w_c[0], V_c[1] - fi * w_c[1], V_c[2] - fi * w_c[2]),
                   (V_c[0] + fj * w_c[0], V_c[1] + fj * w_c[1], V_c[2] + fj * w_c[2]))
            cross = (turn_c, n_c, w_c, u_c, tau)
        _, w, r = self.on_arc(n0, L1, x1, v1, turn)
        Rc = ((Mi * pi1[0] + Mj * pj1[0]) / M, (Mi * pi1[1] + Mj * pj1[1]) / M, (Mi * pi1[2] + Mj * pj1[2]) / M)
        out = ((Rc[0] - fi * r[0], Rc[1] - fi * r[1], Rc[2] - fi * r[2]),
               (Rc[0] + fj * r[0], Rc[1] + fj * r[1], Rc[2] + fj * r[2]),
               (Vc[0] - fi * w[0], Vc[1] - fi * w[1], Vc[2] - fi * w[2]),
               (Vc[0] + fj * w[0], Vc[1] + fj * w[1], Vc[2] + fj * w[2]))
        return out, v1, g_mid, cross

    def on_arc(self, n0, L, x: float, v_n: float, turn: float):
        """The normal n0 turned by ``turn`` (rad) about ``L`` (n0 first made normal to L: it
        is to round-off, or to the second order of an external torque's tilt), and the
        relative velocity w = -v_n n + (L x n)/(m d) and position r = d n at gap ``x``
        (so m r x w = L exactly).  Returns (n, w, r)."""
        Ln = math.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2])
        if Ln > 0.0:
            ex, ey, ez = L[0] / Ln, L[1] / Ln, L[2] / Ln
            p = n0[0] * ex + n0[1] * ey + n0[2] * ez
            nx, ny, nz = n0[0] - p * ex, n0[1] - p * ey, n0[2] - p * ez
            q = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx * q, ny * q, nz * q
            c, s = math.cos(turn), math.sin(turn)
            tx, ty, tz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx
            n = (c * nx + s * tx, c * ny + s * ty, c * nz + s * tz)
        else:
            n = n0
        d = self.Rs + x
        q = 1.0 / (self.m * d)
        w = (-v_n * n[0] + q * (L[1] * n[2] - L[2] * n[1]),
             -v_n * n[1] + q * (L[2] * n[0] - L[0] * n[2]),
             -v_n * n[2] + q * (L[0] * n[1] - L[1] * n[0]))
        return n, w, (d * n[0], d * n[1], d * n[2])


def _cross(r, w, m):
    """m r x w (kg m^2/s for a position and a velocity)."""
    return (m * (r[1] * w[2] - r[2] * w[1]), m * (r[2] * w[0] - r[0] * w[2]), m * (r[0] * w[1] - r[1] * w[0]))


def _norm2_mid(L0, L1, f):
    """|L0 + f (L1 - L0)|^2."""
    x = L0[0] + f * (L1[0] - L0[0])
    y = L0[1] + f * (L1[1] - L0[1])
    z = L0[2] + f * (L1[2] - L0[2])
    return x * x + y * y + z * z
