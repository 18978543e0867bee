"""Rebound impulses of one instant: simultaneous rebounds solved together, then the chain
of binary collisions they start (docs/physics.md sections 3-4; Donahue 2011, eqs 2.2-2.4
and ch. 3.4.5).

**Simultaneous rebounds.**  The run loop lands every step on the earliest film event
(runners/rig/events.py), so two pairs rebound at the same state only when their events
fall within the same tolerance band (``event_tolerance``): simultaneous to that
precision.  Such a set S is resolved by one rule that does not depend on the order of the
pairs: the impulses J_S >= 0 that give every pair of S its dry restitution at once,

    A_SS J_S = (1 + e_dry) v_n,S,     A_pq = sum over shared spheres b of (G_pb . G_qb)/M_b

(A the pairs' inverse-mass (Delassus) matrix, :func:`~.lubrication.coupling_matrix`; after
it every pair of S leaves with v_n' = -e_dry v_n).  A pair whose J would come out negative
(it would have to be pulled) is dropped from S and the rest re-solved (the complementarity
condition of a simultaneous inelastic impact); a dropped pair is checked again in the next
round.  For a single pair this is J = m (1 + e_dry) v_n, the binary collision.

**Chain.**  The impulses can make a neighbour approach faster than its rebound gap allows
(the bridged Stokes's-cradle targets at 10 um, touching hard spheres); such pairs rebound
in the same instant from their post-impulse speeds, all those of one round together by the
same rule, and so on until no pair in contact is approaching (the theory's series of
binary collisions, within one step).  :class:`ReboundImpulses` is one of the parts of
:class:`stokes_cradle.runners.rig.pair_physics.PairPhysics` (a mixin).
"""
from __future__ import annotations

from stokes_cradle.runners.rig.film import AGGLOMERATED, REBOUND, SEPARATED, rebound_gap_of
from stokes_cradle.runners.rig.lubrication import coupling_matrix


def simultaneous_impulses(models, kin, ks: list, speeds: list) -> list:
    """J >= 0 (N s) of the pairs ``ks`` rebounding at one instant from approach speeds
    ``speeds`` (m/s): A_SS J = (1 + e_dry) v_n,S on the active set (module docstring).
    Pairs dropped from the set get 0."""
    active = list(range(len(ks)))
    J = [0.0] * len(ks)
    while active:
        sub = [ks[a] for a in active]
        b = [(1.0 + models[k].e_dry) * speeds[a] for a, k in zip(active, sub)]
        if len(sub) == 1:
            sol = [b[0] * models[sub[0]].m]
        else:
            A = coupling_matrix(models, kin, sub)
            if len(sub) == 2:
                det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
                sol = [(A[1][1] * b[0] - A[0][1] * b[1]) / det, (A[0][0] * b[1] - A[1][0] * b[0]) / det]
            else:
                import numpy as np

                sol = [float(v) for v in np.linalg.solve(np.array(A), np.array(b))]
        worst = min(range(len(sol)), key=lambda a: sol[a])
        if sol[worst] >= 0.0:
            for a, val in zip(active, sol):
                J[a] = val
            return J
        active.pop(worst)  # it would have to be pulled: not part of the simultaneous set
    return J


def body_velocity_changes(models, kin, J, n_bodies: int) -> list:
    """The velocity change (m/s, 3 per body) of every body from the normal impulses ``J``
    (N s per pair, positive pushes the pair apart) along each pair's normal ``kin[k][1]``:
    du_i -= J n/M_i, du_j += J n/M_j, summed in pair order (pairs with no impulse skipped)."""
    du = [[0.0, 0.0, 0.0] for _ in range(n_bodies)]
    for k, pm in enumerate(models):
        Jk = J[k]
        if Jk:
            n = kin[k][1]
            for c in range(3):
                du[pm.i][c] -= Jk * n[c] / pm.Mi
                du[pm.j][c] += Jk * n[c] / pm.Mj
    return du


class ReboundImpulses:
    """Post-impulse speeds and the impulse chain (see the module docstring)."""

    def post_impulse_speeds(self, kin: list, impulses: list) -> list:
        """Approach speed of every pair after the normal impulses ``impulses`` (m/s)."""
        du = body_velocity_changes(self.models, kin, impulses, self.n)
        out = []
        for k, pm in enumerate(self.models):
            n = kin[k][1]
            di, dj = du[pm.i], du[pm.j]
            rt = self.rt[k]
            v0 = rt.v_n if pm.tangential and rt.n_prev is not None else kin[k][2]
            out.append(v0 - ((dj[0] - di[0]) * n[0] + (dj[1] - di[1]) * n[1] + (dj[2] - di[2]) * n[2]))
        return out

    def _resolve_simultaneous(self, kin, impulses, fired: list) -> None:
        """Replace the binary impulses m (1 + e) v_n of the pairs ``fired`` at this state
        (their transitions set them) by the simultaneous solve of those that share spheres
        (module docstring).  Order-independent: the set and the solve do not depend on
        the pairs' labels."""
        if len(fired) < 2:
            return
        speeds = [impulses[k] / (self.models[k].m * (1.0 + self.models[k].e_dry)) for k in fired]
        J = simultaneous_impulses(self.models, kin, fired, speeds)
        for k, Jk in zip(fired, J):
            impulses[k] = Jk

    def _chain(self, t, kin, U, events, impulses, max_rounds=200):
        """Resolve the impulses of one instant as a chain of binary collisions: an impulse
        on one pair can make a neighbour approach faster than its rebound gap allows (the
        bridged Stokes's-cradle targets at 10 um, touching hard spheres); such pairs
        rebound in the same instant from their post-impulse speeds v_n*, every pair of one
        round together (:func:`simultaneous_impulses`), and so on until no pair in contact
        is approaching (eqs 2.2-2.4 series; the theory's sequence of binary collisions,
        here within one step)."""
        for _ in range(max_rounds):
            vstar = self.post_impulse_speeds(kin, impulses)
            due = []
            for k, pm in enumerate(self.models):
                v = vstar[k]
                if v <= 0.0:
                    continue
                x = kin[k][0]
                rt = self.rt[k]
                if pm.kind == "wet":
                    if rt.film is SEPARATED or rt.film is AGGLOMERATED and x >= pm.x_f:
                        continue
                    if not rt.engaged and not x < pm.x_range:
                        continue
                    x_reb, crit = rebound_gap_of(pm, rt, v)
                    if x > x_reb:
                        continue
                    due.append((k, v, x_reb, crit))
                elif pm.kind == "hard":
                    if x > 0.0:
                        continue
                    due.append((k, v, 0.0, ""))
            if not due:
                return
            J = simultaneous_impulses(self.models, kin, [d[0] for d in due], [d[1] for d in due])
            for (k, v, x_reb, crit), Jk in zip(due, J):
                if Jk <= 0.0:
                    continue  # dropped from this round's set; checked again in the next
                pm, rt = self.models[k], self.rt[k]
                x = kin[k][0]
                if not rt.engaged:
                    self._engage(rt, t, kin[k][1], v, U, pm)
                if pm.kind == "wet":
                    rt.x_reb, rt.criterion = x_reb, crit
                    rt.v_reb = v
                    events.append((pm.name, "rebound", f"{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), "
                                   f"v_n={v:.6g} m/s after a neighbour's impulse"))
                else:
                    events.append((pm.name, "rebound", f"hard-sphere collision, v_n={v:.6g} m/s after a neighbour's impulse"))
                impulses[k] += Jk
                rt.film = REBOUND if pm.kind == "wet" else SEPARATED
                rt.bounced = True
                rt.n_rebounds += 1
        raise RuntimeError(f"impulse chain did not settle in {max_rounds} rounds at t={t:.9g} s")
