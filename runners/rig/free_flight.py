"""The run loop's free-flight fast path (:func:`coast`) and its state checks in one pass
(:func:`state_ok`).

Until the first pair engages, most of a release run's steps (~500 of ~550) are a
pendulum swing at which the full loop (:mod:`.run_loop`) would do nothing but the pairs'
bookkeeping and a zero-force coarse step; :func:`coast` takes exactly those, with the
same arithmetic, so the steps, their lengths and every result are the full loop's (tests
compare the two bit for bit).  A logged run never coasts.
"""
from __future__ import annotations

import math

from stokes_cradle.runners.rig import outcomes
from stokes_cradle.runners.rig.dt_policy import ENGAGE_TOL, DtPolicy
from stokes_cradle.runners.rig.pair_physics import PairPhysics


def state_ok(st, halves, e_max) -> bool:
    """Every position finite and the kinetic energy finite and within ``e_max``: the loop's
    state checks in one pass (when False the loop re-runs them one by one, to say why).
    ``halves``: (M/2, I/2) per body; the energy is :func:`kinetic_energy`'s, to the bit (a
    finite position sum that overflows only sends the loop to the one-by-one checks)."""
    e = 0.0
    s = 0.0
    for (hM, hI), p, (u0, u1, u2), (w0, w1, w2) in zip(halves, st.positions, st.velocities, st.angular_velocities):
        s += p[0] + p[1] + p[2]
        e += hM * (u0 * u0 + u1 * u1 + u2 * u2) + hI * (w0 * w0 + w1 * w1 + w2 * w2)
    return math.isfinite(s) and math.isfinite(e) and e <= e_max


class FreeFlight:
    """Constants of the free-flight fast path (:func:`coast`) of one run."""

    def __init__(self, phys: PairPhysics, policy: DtPolicy, stepper, masses, inertias, e_max, t_max, max_steps,
                 settle_args):
        s = policy.s
        self.phys = phys
        self.rts = phys.rt
        self.fixed = policy.fixed
        self.dt = s.dt_fixed if policy.fixed else s.dt_coarse
        self.dt_coarse = s.dt_coarse
        # how far ahead (s) a pair's approach must stay clear of its range or touch: the step
        # the adaptive policy would shorten (its own rules); on fixed steps, which no rule
        # shortens, the step would cross an event the loop locates (docs/physics.md 9.6), so
        # twice the step, a margin for the closing acceleration of the zero-force step
        self.reach = 2.0 * s.dt_fixed if policy.fixed else s.dt_coarse
        self.usable = policy.fixed or self.dt >= s.dt_min
        self.stepper = stepper
        self.halves, self.e_max = tuple((0.5 * M, 0.5 * I) for M, I in zip(masses, inertias)), e_max
        self.t_max, self.max_steps = t_max, max_steps
        self.settle_args = settle_args
        self.zero = [0.0] * (6 * phys.n)
        pairs = []
        for pm, rt in zip(phys.models, phys.rt):
            if pm.kind == "wet":
                kind = 0
            elif pm.kind == "dry":
                kind = 1
            elif pm.kind == "hard":
                kind = 2
            else:  # a kind the fast path does not know: never coast
                self.usable = False
                kind = -1
            pairs.append((pm.i, pm.j, pm.Ri, pm.Rj, kind, pm.x_range * (1.0 + 1e-5),
                          pm.x_range * (1.0 + ENGAGE_TOL), pm.x_range, pm.x_max,
                          pm.x_rupture if pm.bridge else -math.inf, s.hard_overlap * pm.Ri, rt, pm.m))
        self.pairs = tuple(pairs)
        self.watch = tuple((rt, p[5] if p[4] == 0 else 0.0) for rt, p in zip(phys.rt, pairs))

    def alive(self) -> bool:
        """Worth trying the fast path?  Never again once a pair has engaged (for good); not
        while a pair was inside its range at the last state the loop saw (e.g. the bridged
        Stokes's-cradle targets, which feel their film from the start).  Only a heuristic:
        :func:`coast` itself decides, state by state, what may be coasted."""
        if not self.usable:
            return False
        for rt, x_in in self.watch:
            if rt.engaged:
                self.usable = False
                return False
            if rt.x <= x_in:
                return False
        return True


def coast(c: FreeFlight, st, steps: int):
    """Free-flight fast path: step on from state ``st`` while every pair is far outside its
    interaction range and nothing but the engine happens; returns (steps taken, the state
    reached, an engine exception or None).

    A state is coasted only when the full loop would provably do nothing at it but the
    per-pair bookkeeping and one engine step with zero forces: the state checks pass, no
    pair is engaged, every pair is outside its range (wet: beyond x_range, so no film event
    and no lubrication over the step, x - v_n dt >= x_max, no bridge force; dry: apart;
    hard: apart), the dt policy would choose the coarse step (the same rules: wet
    (x - x_range)/v_n >= dt, dry not touching within it, hard max(x, overlap)/v_n >= dt), the
    outcome is not settled, and the time and step limits are not reached.  Then it does what
    the loop would: the bookkeeping of :meth:`PairPhysics.transitions` (x_prev, x, v_n, g,
    v_prev, x_min), the zero forces of :meth:`PairPhysics.forces_flat` (F_n, F_t, F_c,
    Fn_prev, the step length), and the step.  At the first state that fails a condition it
    returns *before* touching anything, and the full loop takes that state as usual; so the
    steps, their lengths and every result are those of the full loop (checked bit for bit
    by tests/test_mujoco_units.py).

    Over 80 lines: the per-step hot path, inlined on purpose (a call per pair and step costs
    more than the engine step); its conditions are exactly the full loop's, listed above."""
    phys = c.phys
    stepper = c.stepper
    step, state = stepper.step, stepper.state
    halves, e_max = c.halves, c.e_max
    t_max, max_steps = c.t_max, c.max_steps
    scene, settle_speed, beta_stop, strings = c.settle_args
    settled_fn = outcomes.settled
    dt, reach = c.dt, c.reach
    pairs = c.pairs
    sqrt = math.sqrt
    n = 0
    pushed = False
    while True:
        t = st.time
        if t >= t_max or steps + n >= max_steps or not state_ok(st, halves, e_max):
            break
        P, U = st.positions, st.velocities
        kin = []
        for i, j, Ri, Rj, kind, x_tol, x_eng, xr, X, x_rup, hov, rt, m in pairs:  # (none engaged: alive())
            ri, rj, ui, uj = P[i], P[j], U[i], U[j]
            dx, dy, dz = rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]
            dist = sqrt(dx * dx + dy * dy + dz * dz)
            nx, ny, nz = dx / dist, dy / dist, dz / dist
            v = -((uj[0] - ui[0]) * nx + (uj[1] - ui[1]) * ny + (uj[2] - ui[2]) * nz)
            x = dist - Ri - Rj
            if kind == 0:  # wet
                if not (x > x_tol and x > x_eng and x >= X and x > x_rup):
                    break
                if v > 0.0 and (x - v * dt < X or (x - xr) / v < reach):
                    break
            elif kind == 1:  # dry
                if not x >= 0.0 or (v > 0.0 and x < v * reach):
                    break
            else:  # hard
                if not x > 0.0 or (v > 0.0 and max(x / v, hov / v) < reach):
                    break
            kin.append((x, (nx, ny, nz), v, None))
        else:
            if settled_fn(scene, phys, kin, settle_speed, beta_stop, strings) is not None:
                break
            dt_prev = phys.dt_prev
            for (x, _n, v, _u), p in zip(kin, pairs):
                rt = p[11]
                rt.x_prev = rt.x
                rt.x = x
                rt.v_n = v
                v_prev = rt.v_prev
                if v_prev is not None and dt_prev > 0.0:
                    rt.g = (v - v_prev) / dt_prev + rt.Fn_prev / p[12]
                rt.v_prev = v
                if x < rt.x_min:
                    rt.x_min = x
            if not pushed:  # what forces_flat would set and push (unchanged while coasting)
                for p in pairs:
                    rt = p[11]
                    rt.F_n = rt.F_t = rt.F_c = 0.0
                    rt.Fn_prev = 0.0
                phys.dt_prev = dt
                stepper.push_flat(c.zero)
                pushed = True
            try:
                step(dt)
            except Exception as exc:
                return n, st, exc
            n += 1
            st = state()
            continue
        break
    return n, st, None
