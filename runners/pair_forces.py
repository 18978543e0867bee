"""The pair physics of one step: film states, rebound impulses and the forces and torques
the run loop pushes into the engine (PHYSICS.md sections 2-5; ARCHITECTURE.md, numerical
design points).

Per step, for every pair of the rig (models from :mod:`runners.pair_model`):

1. **kinematics** (:func:`forces.geometry.pair_kinematics`): gap x, normal n (i -> j),
   approach speed v_n, tangential slip u_t at the gap mid-plane (item 6);
2. **film state** (:meth:`PairPhysics.transitions`): approach -> rebound when the gap
   reaches the rebound gap (largest of x_gt with the *current* v_n, x_r, x_b), rebound ->
   separated at x_f or agglomerated when v_n stops first (see :func:`_lub_stops`), the
   standard transitions of :func:`forces.rebound.next_film_state` plus two that a
   simultaneous time integration needs: an *arrested approach* (v_n dies before the rebound
   gap: stuck without rebound) and *separation after sticking* (an agglomerated pair pulled
   out to x_f, e.g. by centrifugal force: the SRS outcome);
3. **rebound impulse**: at rebound the normal relative velocity is reversed and scaled by
   e_dry, J = m (1 + e_dry) v_n along n, delivered as the force J/dt over the one step
   (equal and opposite on the two spheres, so momentum is conserved to round-off);
4. **lubrication** F_L = c(x) v_n, c = 6 pi mu a^2/x (1 - x/x_max)^2 (Kantak & Davis,
   ch. 3.4), injected with the exact exponential decay of the relative velocity over the
   step (:func:`forces.lubrication.exact_decay_force`): stable at any dt.  Two subtleties:
   the resistance is the one that makes the step's end speed exact over the gap the step
   actually traverses (:func:`lub_step_resistance`, the closed form of PHYSICS.md section 3;
   freezing c at the start of the step biases the velocity change to first order), and pairs that share a sphere (the Stokes's cradle
   chain while both films act) are decayed *together*: v' = expm(-A C dt) v with
   A = G M^-1 G^T the pairs' inverse-mass (Delassus) matrix and C = diag(c); per-pair
   decays applied independently overshoot the shared middle sphere (its velocity ends
   reversed for c dt/m >> 1).  For one pair expm(-A C dt) = exp(-c dt/m): exactly
   exact_decay_force.  An impulse on one pair that drives a neighbour into its rebound gap
   rebounds it in the same instant (:meth:`PairPhysics._chain`, the binary series);
5. **dry contact** (newtons-cradle): the registry law F(xi, dxi, state) with xi = -x,
   dxi = v_n, explicit, its history state committed only on accepted steps
   (:meth:`PairPhysics.commit`); the hard-sphere law is the rebound impulse at touch;
6. **tangential lubrication** F_t = -2 pi mu a ln(2a/x_log) u_s (Table 6.1, eq. 5.5 inner
   term), with the slip taken at the gap mid-plane and scaled to the contact radius,
   u_s = kappa [(u_j - u_i) - (l_i w_i + l_j w_j) x n]_t, l = R + x/2, kappa = (Ri+Rj)/d:
   for the doublet of PHYSICS.md section 5 this is exactly the theory's 4a (omega - xi),
   and it vanishes for a rigidly rotating pair (the contact-point velocities would give
   d omega - 4a xi, a spurious x omega).  The force acts at the mid-plane (torques l n x F
   on both spheres), so it conserves the pair's angular momentum exactly and only
   dissipates (power -c_t u_s.g_mid = -c_t (d/4a) |u_s|^2 for equal spheres); it acts out
   to the separation gap (film end, or the bridge's rupture, as in the theory), and is
   injected by exact decay of u_s with its inverse mass
   W = kappa (1/Mi + 1/Mj + l_i^2/Ii + l_j^2/Ij);
6b. **chord correction** of a spinning pair inside its film
   (:meth:`PairPhysics._chord_correction`): the engines' semi-implicit Euler moves a
   turning pair along its chord, a centre-distance growth (u_t dt)^2/(2d) per step that
   the stiff film never resists; an approach velocity that cancels it is given for one
   step and taken back (invisible to the film logic and to the reported velocities).
   It halves the rotation-angle error of sticking-then-separating pairs at the default
   step;
7. **capillary bridge** (oblique-free): the Mikami force out to rupture; inside the film
   solved together with the lubrication (:func:`lub_forced_end_speed`, exact over the
   traversed gap, so a creeping approach creeps at F_c/c); explicit outside it.

The per-step path is plain Python floats and tuples (a numpy call on a 3-vector costs more
than the engine step).  The scalar kernels below restate the formulas of
:mod:`forces.lubrication`, :mod:`forces.rebound` and :mod:`forces.capillary` for speed;
``tests/test_engine_numerics.py`` checks them equal to those references.
"""
from __future__ import annotations

import math
from typing import Sequence

from forces.capillary import bridge_force_scalar
from forces.lubrication import P_ATM
from forces.rebound import FilmState, next_film_state
from runners.pair_model import PairModel

APPROACH, REBOUND, SEPARATED, AGGLOMERATED = (
    FilmState.APPROACH, FilmState.REBOUND, FilmState.SEPARATED, FilmState.AGGLOMERATED)
TERMINAL = (SEPARATED, AGGLOMERATED)
_PI6 = 6.0 * math.pi


# ------------------------------------------------------------------ scalar kernels
def lub_resistance(mu: float, a: float, x: float, x_max: float) -> float:
    """c(x) = 6 pi mu a^2/x (1 - x/x_max)^2 (N s/m), zero for x >= x_max
    (= :func:`forces.lubrication.normal_resistance`, scalar)."""
    if x >= x_max:
        return 0.0
    f = 1.0 - x / x_max
    return _PI6 * mu * a * a / x * f * f


def decay_impulse(c: float, v: float, m: float, dt: float) -> float:
    """Impulse m v (1 - exp(-c dt/m)) (N s) of the exact decay of v under the linear
    resistance c over dt (= :func:`forces.lubrication.exact_decay_force` times dt)."""
    return -m * v * math.expm1(-c * dt / m)


def lub_integral(x1: float, x2: float, X: float) -> float:
    """I(x1, x2; X) = ln(x2/x1) - 2 (x2 - x1)/X + (x2^2 - x1^2)/(2 X^2) (PHYSICS.md 3)."""
    return math.log(x2 / x1) - 2.0 * (x2 - x1) / X + (x2 * x2 - x1 * x1) / (2.0 * X * X)


def _film_integral(x1: float, x2: float, X: float) -> float:
    """I over the part of [x1, x2] inside the film (x < X); 0 if none."""
    if x2 > X:
        x2 = X
    if x1 >= x2:
        return 0.0
    return lub_integral(x1, x2, X)


def lub_step_resistance(pm: PairModel, x: float, v: float, dt: float) -> float:
    """The lubrication resistance of one step (N s/m), to be injected by exact decay.

    Frozen at the start of the step, c(x) makes the decay v (1 - exp(-c dt/m)) too large
    by the factor (exp(k dt) - 1)/(k dt), k = c/m, against the exact change over the gap
    the step traverses, and k dt ~ f/St_local is not small late in a slow approach (f the
    gap fraction per step): a first-order error.  Instead we solve for the end-of-step
    speed w that is exact over the gap the engine's semi-implicit Euler step traverses
    (x -> x - w dt):  w = v - K I(x - w dt, x; X) on approach and
    |w| = |v| - K I(x, x + |w| dt; X) on rebound (PHYSICS.md 3: dv_n/dx depends on x only),
    and return c_eff = m ln(v/w)/dt, so that exact_decay_force(c_eff, v, m, dt) gives
    exactly that w (and stays stable at any dt: 0 < w/v <= 1).  With other forces
    present this is an operator split, accurate to the step.
    """
    return _lub_step_resistance(_PI6 * pm.mu * pm.a * pm.a, pm.m, pm.K, pm.x_max, x, v, dt)


def _lub_step_resistance(c6: float, m: float, K: float, X: float, x: float, v: float, dt: float) -> float:
    """:func:`lub_step_resistance` with the pair's constants passed in (c6 = 6 pi mu a^2,
    m, K, X = x_max) and :func:`lub_resistance` / :func:`_film_integral` inlined with the
    same arithmetic (the per-step path; identical results)."""
    log = math.log
    av = v if v > 0.0 else -v
    if av * dt <= 1e-14 * x or x >= X and v <= 0.0:
        if x < X:
            f = 1.0 - x / X
            return c6 / x * f * f
        return 0.0
    if v > 0.0:  # approach
        if x - av * dt >= X:
            return 0.0
        # h(s) = s - av + K I(x - s dt, x), convex increasing: Newton from the right
        lo, hi = 0.0, av
        # start from the midpoint estimate w = v/(1 + k(x_mid) dt): Newton then needs 1-2 steps
        if x < X:
            f = 1.0 - x / X
            k0 = c6 / x * f * f / m
        else:
            k0 = 0.0
        xm = x - 0.5 * av * dt / (1.0 + k0 * dt)
        if 0.0 < xm < X:
            f = 1.0 - xm / X
            km = c6 / xm * f * f / m
        else:
            km = k0
        s_ = av / (1.0 + km * dt)
        if s_ * dt < 1e-3 * x:  # midpoint estimate already exact to O((dx/x)^2) < 1e-6
            return m * math.log1p(km * dt) / dt
        x2 = x if x <= X else X  # the film part of [x1, x]
        X2 = 2.0 * X * X
        for _ in range(60):
            x1 = x - s_ * dt
            if x1 <= 0.0:
                hi = s_
                s_ = 0.5 * (lo + hi)
                continue
            I = log(x2 / x1) - 2.0 * (x2 - x1) / X + (x2 * x2 - x1 * x1) / X2 if x1 < x2 else 0.0
            h = s_ - av + K * I
            if h > 0.0:
                hi = s_
            else:
                lo = s_
            f = 1.0 - x1 / X if x1 < X else 0.0
            dh = 1.0 + K * dt * f * f / x1
            s_new = s_ - h / dh
            if not (lo < s_new < hi):
                s_new = 0.5 * (lo + hi)
            if abs(s_new - s_) <= 1e-12 * av:
                s_ = s_new
                break
            s_ = s_new
    else:
        # h(s) = s - av + K I(x, x + s dt), concave increasing: Newton from the left
        lo, hi = 0.0, av
        f = 1.0 - x / X  # x < X here
        k0 = c6 / x * f * f / m
        xm = x + 0.5 * av * dt / (1.0 + k0 * dt)
        if xm < X:
            f = 1.0 - xm / X
            km = c6 / xm * f * f / m
        else:
            km = 0.0
        s_ = av / (1.0 + km * dt)
        if s_ * dt < 1e-3 * x:
            return m * math.log1p(km * dt) / dt
        X2 = 2.0 * X * X
        for _ in range(60):
            x2 = x + s_ * dt
            xe = x2 if x2 <= X else X
            I = log(xe / x) - 2.0 * (xe - x) / X + (xe * xe - x * x) / X2 if x < xe else 0.0
            h = s_ - av + K * I
            if h > 0.0:
                hi = s_
            else:
                lo = s_
            f = 1.0 - x2 / X if x2 < X else 0.0
            dh = 1.0 + K * dt * f * f / x2
            s_new = s_ - h / dh
            if not (lo <= s_new <= hi):
                s_new = 0.5 * (lo + hi)
            if abs(s_new - s_) <= 1e-12 * av:
                s_ = s_new
                break
            s_ = s_new
    if s_ >= av:
        return 0.0
    if s_ <= 1e-300:
        return m * 745.0 / dt  # total arrest within the step (exp(-745) = 0)
    return m * math.log(av / s_) / dt


def lub_forced_end_speed(pm: PairModel, x: float, v: float, dt: float, a: float) -> float:
    """End-of-step approach speed w under lubrication plus a constant closing acceleration
    ``a`` (the capillary bridge, F_c/m), exact over the gap the step traverses:
    w = v + a dt - K I_signed(x -> x - w dt), with I_signed = +I(x - w dt, x) when the gap
    closes (w > 0) and -I(x, x - w dt) when it opens.  The left side minus the right is
    strictly increasing in w, so the root is unique; it lies between 0 and v + a dt.  In a
    creeping approach (c dt/m >> 1) it gives the creep speed F_c/c(x), where an explicit
    force added to an exponential decay would creep at ~a dt.
    """
    return _lub_forced_end_speed(pm.K, pm.x_max, x, v, dt, a)


def _lub_forced_end_speed(K: float, X: float, x: float, v: float, dt: float, a: float) -> float:
    """:func:`lub_forced_end_speed` with the pair's K and X = x_max passed in and the signed
    film integral inlined with the same arithmetic (the per-step path; identical results)."""
    log = math.log
    target = v + a * dt
    X2 = 2.0 * X * X
    xc = x if x <= X else X  # the film end of [x - w dt, x] when the gap closes
    lo, hi = (0.0, target) if target > 0.0 else (target, 0.0)
    if lo == hi:
        return 0.0
    w = 0.5 * (lo + hi)
    tol = 1e-13 * (abs(target) + 1e-300)
    for _ in range(200):
        x2 = x - w * dt
        # phi(w) = I_signed(x -> x2): +I(x2, x) closing, -I(x, x2) opening
        if w > 0.0:
            if x2 > 0.0:
                phi = log(xc / x2) - 2.0 * (xc - x2) / X + (xc * xc - x2 * x2) / X2 if x2 < xc else 0.0
            else:
                phi = math.inf
        elif w < 0.0:
            xe = x2 if x2 <= X else X
            phi = -(log(xe / x) - 2.0 * (xe - x) / X + (xe * xe - x * x) / X2 if x < xe else 0.0)
        else:
            phi = 0.0
        h = w - target + K * phi
        if h > 0.0:
            hi = w
        else:
            lo = w
        if 0.0 < x2 < X:
            f = 1.0 - x2 / X
            dh = 1.0 + K * dt * f * f / x2
            w_new = w - h / dh
        else:
            w_new = 0.5 * (lo + hi)
        if not (lo < w_new < hi):
            w_new = 0.5 * (lo + hi)
        if abs(w_new - w) <= tol:
            return w_new
        w = w_new
    return w


def rebound_gap(pm: PairModel, v_n: float) -> tuple[float, str]:
    """Largest of x_gt (current v_n, ``pm.x_gt_form``), x_r (if E, nu set) and x_b (m),
    with its criterion name (= :func:`forces.rebound.rebound_gap`, scalar)."""
    v = v_n if v_n > 0.0 else 0.0
    q = 3.0 * pm.mu * pm.a * v
    dp = pm.p_gt - P_ATM
    if pm.x_gt_form == "exact":
        X2 = pm.x_max * pm.x_max
        x_gt = math.sqrt(q * X2 / (dp * X2 + q)) if q > 0.0 else 0.0
    else:
        x_gt = math.sqrt(q / dp)
    best, crit = pm.x_b, "roughness"
    if x_gt > best:
        best, crit = x_gt, "glass_transition"
    if pm.E is not None:
        theta = 2.0 * (1.0 - pm.nu * pm.nu) / (math.pi * pm.E)
        x_r = (_PI6 * theta * pm.mu * pm.a**1.5 * v / math.sqrt(2.0)) ** 0.4
        if x_r > best:
            best, crit = x_r, "elastohydrodynamic"
    return best, crit


def rebound_gap_of(pm: PairModel, rt: "PairRuntime", v_n: float) -> tuple[float, str]:
    """:func:`rebound_gap` (pure), remembered per pair for the last speed: the film states
    and the dt policy ask for it with the same v_n in the same step."""
    if v_n == rt.rg_v:
        return rt.rg
    rt.rg = out = rebound_gap(pm, v_n)
    rt.rg_v = v_n
    return out


def bridge_force(pm: PairModel, x: float) -> float:
    """Capillary attraction F_c (N, positive pulls together), Mikami regression, zero
    beyond rupture: :func:`forces.capillary.bridge_force_scalar` (one kernel for the
    theory and the engines)."""
    if x > pm.x_rupture:
        return 0.0
    return bridge_force_scalar(x, pm.a, pm.sigma, pm.volume_star, pm.contact_angle, pm.published_capillary)


def kinetic_energy(masses: Sequence[float], inertias: Sequence[float], st) -> float:
    """Total kinetic energy (J) of the spheres in a BodyState."""
    e = 0.0
    for M, I, u, w in zip(masses, inertias, st.velocities, st.angular_velocities):
        e += 0.5 * M * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) + 0.5 * I * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    return e


# ------------------------------------------------------------------ runtime state
class PairRuntime:
    """Mutable per-pair state of a run (film state, history, what the outcome needs)."""

    __slots__ = ("film", "engaged", "stuck", "bounced", "n_rebounds", "v_in", "t_in", "n_in", "du_in",
                 "n_out", "du_out", "t_out", "x_reb", "criterion", "dry_state", "dry_pending",
                 "beta", "n_prev", "omega0", "omega", "contact", "x", "v_n", "F_n", "F_t", "F_c",
                 "p0", "x_min", "v_reb", "g", "v_prev", "Fn_prev", "x_prev", "jump", "rg_v", "rg",
                 "kick", "kick_pending", "kick_n")

    def __init__(self, dry_state=()):
        self.film = APPROACH
        self.engaged = False
        self.stuck = False
        self.bounced = False
        self.n_rebounds = 0
        self.v_in = 0.0
        self.t_in = None
        self.n_in = None
        self.du_in = None
        self.n_out = None
        self.du_out = None
        self.t_out = None
        self.x_reb = 0.0
        self.criterion = ""
        self.dry_state = dry_state
        self.dry_pending = dry_state
        self.beta = 0.0
        self.n_prev = None
        self.omega0 = 0.0
        self.omega = 0.0
        self.contact = False
        self.x = math.inf
        self.v_n = 0.0
        self.F_n = 0.0
        self.F_t = 0.0
        self.F_c = 0.0
        self.p0 = 0.0
        self.x_min = math.inf
        self.v_reb = 0.0
        self.g = 0.0  # non-injected relative normal acceleration (m/s^2, + = closing)
        self.v_prev = None
        self.Fn_prev = 0.0
        self.x_prev = math.inf
        self.jump = None  # (x before, x after, x_reb) of a step that jumped past the rebound gap
        self.rg_v = None  # rebound_gap(pm, rg_v) = rg, the last one computed (see rebound_gap_of)
        self.kick = 0.0  # chord-correction approach velocity carried by the bodies (m/s)
        self.kick_pending = 0.0
        self.kick_n = (0.0, 0.0, 0.0)
        self.rg = None


class PairPhysics:
    """All pair physics of one run.  ``v_ref`` (m/s) is the scene's impact speed: it sets
    the arrest threshold ``arrest_fraction * v_ref`` (PHYSICS.md section 5: v_n only decays
    towards zero, so "stopped" needs a threshold)."""

    def __init__(self, models: Sequence[PairModel], n_bodies: int, masses, inertias, v_ref: float,
                 arrest_fraction: float = 0.01, inject: bool = True, rebound_tolerance: float = 0.25):
        self.models = tuple(models)
        self.n = n_bodies
        self.M = tuple(masses)
        self.I = tuple(inertias)
        self.v_ref = float(v_ref)
        self.v_arrest = arrest_fraction * self.v_ref
        self.inject = inject
        #: a step that lands more than this fraction of x_reb past the rebound gap jumped
        #: through the film (the run loop stops with a diagnostic)
        self.rebound_tolerance = rebound_tolerance
        self._laws = []
        for pm in self.models:
            if pm.kind == "dry":
                from forces.dry import DRY_LAWS
                self._laws.append(DRY_LAWS[pm.law])
            else:
                self._laws.append(None)
        self.rt = [PairRuntime(law.initial_state() if law is not None else ()) for law in self._laws]
        # pairs that share a sphere (for the coupled lubrication decay)
        self._dt_prev = 0.0
        self._coupled = any(
            len({p.i, p.j} & {q.i, q.j}) > 0 for k, p in enumerate(self.models) for q in self.models[k + 1:]
        )
        # per-step constants (the hot path reads these tuples instead of model attributes)
        self._kin_pairs = tuple((pm.i, pm.j, pm.Ri, pm.Rj, pm.tangential) for pm in self.models)
        self._dry = tuple(rt for rt, law in zip(self.rt, self._laws) if law is not None)
        # forces_flat: (k, pm, rt, lubricated, c6, m, K, x_max) per pair
        self._lub_pairs = tuple((k, pm, rt, _PI6 * pm.mu * pm.a * pm.a, pm.m, pm.K, pm.x_max)
                                for k, (pm, rt) in enumerate(zip(self.models, self.rt))
                                if pm.kind == "wet" and pm.lubrication)
        self._bridged = any(pm.bridge for pm in self.models)
        self._tangential = tuple((k, rt) for k, (pm, rt) in enumerate(zip(self.models, self.rt)) if pm.tangential)
        self._pair_consts = tuple((k, pm, rt, law, 6 * pm.i, 6 * pm.j, pm.bridge, pm.tangential, pm.x_max)
                                  for k, (pm, rt, law) in enumerate(zip(self.models, self.rt, self._laws)))
        self._coupled_info: dict = {}
        #: set by transitions when a step jumped past a rebound gap (the loop then names the pair)
        self.jumped = False

    # ---------------------------------------------------------- kinematics
    def kinematics(self, st) -> list:
        """[(x, n, v_n, u_t)] per pair from a BodyState (:func:`forces.geometry.pair_kinematics`,
        inlined with the same arithmetic, so the values are identical).  ``u_t`` is computed
        only for pairs with tangential lubrication (the only ones that use it), else None."""
        P, U, W = st.positions, st.velocities, st.angular_velocities
        out = []
        app = out.append
        sqrt = math.sqrt
        for i, j, Ri, Rj, tang in self._kin_pairs:
            ri, rj, ui, uj = P[i], P[j], U[i], U[j]
            dx, dy, dz = rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]
            dist = sqrt(dx * dx + dy * dy + dz * dz)
            nx, ny, nz = dx / dist, dy / dist, dz / dist
            v_n = -((uj[0] - ui[0]) * nx + (uj[1] - ui[1]) * ny + (uj[2] - ui[2]) * nz)
            if tang:
                # slip at the gap mid-plane, scaled to the contact radius (module docstring,
                # item 6): u_s = kappa [dU - (li wi + lj wj) x n]_t, li = Ri + x/2,
                # kappa = (Ri + Rj)/d; zero for a rigidly rotating pair, 4a (omega - xi)
                # for the doublet of PHYSICS.md section 5
                wi, wj = W[i], W[j]
                half = 0.5 * (dist - Ri - Rj)
                li, lj = Ri + half, Rj + half
                sx = li * wi[0] + lj * wj[0]
                sy = li * wi[1] + lj * wj[1]
                sz = li * wi[2] + lj * wj[2]
                gx = (uj[0] - ui[0]) - (sy * nz - sz * ny)
                gy = (uj[1] - ui[1]) - (sz * nx - sx * nz)
                gz = (uj[2] - ui[2]) - (sx * ny - sy * nx)
                gn = gx * nx + gy * ny + gz * nz
                kap = (Ri + Rj) / dist
                u_t = (kap * (gx - gn * nx), kap * (gy - gn * ny), kap * (gz - gn * nz))
            else:
                u_t = None
            app((dist - Ri - Rj, (nx, ny, nz), v_n, u_t))
        return out

    # ---------------------------------------------------------- film states
    def transitions(self, t: float, kin: list, st) -> tuple[list, list]:
        """Advance every pair's film state from the kinematics at time t.

        Returns (events, impulses): events are (pair name, kind, detail) tuples; impulses
        the normal impulse J (N s, positive repulsive) per pair, 0 where none.
        """
        events = []
        impulses = [0.0] * len(self.models)
        U = st.velocities
        va = self.v_arrest
        inject = self.inject
        dt_prev = self._dt_prev
        sqrt = math.sqrt
        for k, (pm, rt, kn) in enumerate(zip(self.models, self.rt, kin)):
            x, n, v, u_t = kn
            tang = pm.tangential
            engaged = rt.engaged
            if tang and engaged and rt.n_prev is not None:
                # spinning pair: the engine's velocities belong to the step just taken
                # (semi-implicit Euler), i.e. to mid-step, where the line of centres was
                # n_mid; projected on the end-of-step n they carry a spurious outward
                # omega^2 d dt/2 (~1 % of v_n0 for the Fig. 6.3 beads), so the film
                # decisions use the mid-step normal
                p_ = rt.n_prev
                mx, my, mz = p_[0] + n[0], p_[1] + n[1], p_[2] + n[2]
                mn = sqrt(mx * mx + my * my + mz * mz)
                ui, uj = U[pm.i], U[pm.j]
                v = -((uj[0] - ui[0]) * mx + (uj[1] - ui[1]) * my + (uj[2] - ui[2]) * mz) / mn
            if tang:
                v -= rt.kick  # the chord correction's velocity is bookkeeping, not motion
            rt.x_prev = rt.x
            rt.x = x
            rt.v_n = v
            # dv_n/dt = -F_injected/m + g: g is what the bodies and strings do (centrifugal,
            # string pull, PHYSICS.md 5), measured from the last step (F_n excludes the bridge)
            v_prev = rt.v_prev
            if v_prev is not None and dt_prev > 0.0:
                rt.g = (v - v_prev) / dt_prev + rt.Fn_prev / pm.m
            rt.v_prev = v
            if x < rt.x_min:
                rt.x_min = x
            if tang and engaged:
                self._track_rotation(pm, rt, kn, st)
            if not inject:
                self._observe(pm, rt, k, x, n, v, U, events, t)
                continue
            kind = pm.kind
            if kind == "wet":
                if not engaged and not (x <= pm.x_range * (1.0 + 1e-5) and v > va):
                    continue  # outside the film, not yet engaged: nothing happens (_wet)
                self._wet(pm, rt, k, x, n, v, U, events, impulses, t, st)
            elif kind == "dry":
                if x < 0.0:
                    if not rt.contact:
                        rt.contact = True
                        if not engaged:
                            self._engage(rt, t, n, v, U, pm)
                        rt.film = REBOUND
                        events.append((pm.name, "contact", f"v_n={v:.6g} m/s"))
                elif rt.contact:
                    rt.contact = False
                    rt.film = SEPARATED
                    self._record_out(rt, t, n, U, pm)
                    events.append((pm.name, "separated", f"v_n={v:.6g} m/s"))
            else:  # hard: binary collision at touch (eqs 2.2-2.4)
                if x <= 0.0 and v > 0.0:
                    if not engaged:
                        self._engage(rt, t, n, v, U, pm)
                    impulses[k] = pm.m * (1.0 + pm.e_dry) * v
                    rt.film = SEPARATED
                    rt.bounced = True
                    rt.n_rebounds += 1
                    self._record_out(rt, t, n, U, pm, post=impulses[k])
                    events.append((pm.name, "rebound", f"hard-sphere collision, v_n={v:.6g} m/s"))
                if rt.film is SEPARATED and x > 0.0 and v > va:
                    rt.film = APPROACH
        if inject and any(impulses):
            self._chain(t, kin, U, events, impulses)
        return events, impulses

    def post_impulse_speeds(self, kin: list, impulses: list) -> list:
        """Approach speed of every pair after the normal impulses ``impulses`` (m/s)."""
        du = [[0.0, 0.0, 0.0] for _ in range(self.n)]
        for k, pm in enumerate(self.models):
            J = impulses[k]
            if J:
                n = kin[k][1]
                for c in range(3):
                    du[pm.i][c] -= J * n[c] / pm.Mi
                    du[pm.j][c] += J * n[c] / pm.Mj
        out = []
        for k, pm in enumerate(self.models):
            n = kin[k][1]
            di, dj = du[pm.i], du[pm.j]
            rt = self.rt[k]
            v0 = rt.v_n if pm.tangential and rt.n_prev is not None else kin[k][2]
            out.append(v0 - ((dj[0] - di[0]) * n[0] + (dj[1] - di[1]) * n[1] + (dj[2] - di[2]) * n[2]))
        return out

    def _chain(self, t, kin, U, events, impulses, max_rounds=200):
        """Resolve the impulses of one instant as a chain of binary collisions: an impulse
        on one pair can make a neighbour approach faster than its rebound gap allows (the
        bridged Stokes's-cradle targets at 10 um, touching hard spheres); such a pair
        rebounds in the same instant, with J = m (1 + e_dry) v_n* from its post-impulse
        speed v_n*, and so on until no pair in contact is approaching (eqs 2.2-2.4 series;
        the theory's sequence of binary collisions, here within one step)."""
        for _ in range(max_rounds):
            vstar = self.post_impulse_speeds(kin, impulses)
            hit = False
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
                    if not rt.engaged:
                        self._engage(rt, t, kin[k][1], v, U, pm)
                    rt.x_reb, rt.criterion = x_reb, crit
                    rt.v_reb = v
                    events.append((pm.name, "rebound", f"{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), "
                                   f"v_n={v:.6g} m/s after a neighbour's impulse"))
                elif pm.kind == "hard":
                    if x > 0.0:
                        continue
                    if not rt.engaged:
                        self._engage(rt, t, kin[k][1], v, U, pm)
                    events.append((pm.name, "rebound", f"hard-sphere collision, v_n={v:.6g} m/s after a neighbour's impulse"))
                else:
                    continue
                impulses[k] += pm.m * (1.0 + pm.e_dry) * v
                rt.film = REBOUND if pm.kind == "wet" else SEPARATED
                rt.bounced = True
                rt.n_rebounds += 1
                hit = True
            if not hit:
                return
        raise RuntimeError(f"impulse chain did not settle in {max_rounds} rounds at t={t:.9g} s")

    def _engage(self, rt, t, n, v, U, pm):
        rt.engaged = True
        rt.v_in = v
        rt.t_in = t
        rt.n_in = n
        ui, uj = U[pm.i], U[pm.j]
        rt.du_in = (uj[0] - ui[0], uj[1] - ui[1], uj[2] - ui[2])
        rt.n_prev = n

    def _record_out(self, rt, t, n, U, pm, post=0.0):
        """Relative velocity u_j - u_i and normal at separation (post: an impulse applied
        this step, added so the record is the post-collision value)."""
        ui, uj = U[pm.i], U[pm.j]
        s = post * (1.0 / pm.Mi + 1.0 / pm.Mj)
        rt.du_out = (uj[0] - ui[0] + s * n[0], uj[1] - ui[1] + s * n[1], uj[2] - ui[2] + s * n[2])
        rt.n_out = n
        rt.t_out = t

    def _track_rotation(self, pm, rt, kn, st):
        """Doublet rotation angle beta (unwrapped, rad) and spin omega (rad/s) about z."""
        n = kn[1]
        p = rt.n_prev
        rt.beta += math.atan2(p[0] * n[1] - p[1] * n[0], p[0] * n[0] + p[1] * n[1] + p[2] * n[2])
        rt.n_prev = n
        ui, uj = st.velocities[pm.i], st.velocities[pm.j]
        d = kn[0] + pm.Ri + pm.Rj
        rt.omega = (n[0] * (uj[1] - ui[1]) - n[1] * (uj[0] - ui[0])) / d

    def _observe(self, pm, rt, k, x, n, v, U, events, t):
        """Native-contact baseline: only watch touch and separation."""
        if x < 0.0 and not rt.contact:
            rt.contact = True
            if not rt.engaged:
                self._engage(rt, t, n, v, U, pm)
            rt.film = REBOUND
            events.append((pm.name, "contact", f"v_n={v:.6g} m/s (engine contact)"))
        elif x >= 0.0 and rt.contact:
            rt.contact = False
            rt.film = SEPARATED
            rt.bounced = True
            self._record_out(rt, t, n, U, pm)
            events.append((pm.name, "separated", f"v_n={v:.6g} m/s (engine contact)"))

    def _wet(self, pm, rt, k, x, n, v, U, events, impulses, t, st):
        va = self.v_arrest
        if not rt.engaged:
            if x <= pm.x_range * (1.0 + 1e-5) and v > va:  # round-off of the placed/landed gap
                self._engage(rt, t, n, v, U, pm)
                if pm.tangential:
                    rt.omega0 = rt.omega = (n[0] * rt.du_in[1] - n[1] * rt.du_in[0]) / (x + pm.Ri + pm.Rj)
                events.append((pm.name, "approach", f"film contact at x={x:.6g} m, v_n={v:.6g} m/s"))
            else:
                return
        film = rt.film
        if film is not APPROACH and v > 0.0 and x < pm.x_f:
            # a stuck, rebounding or separated pair closing again: the rebound criteria
            # hold in every state (asperities touch however slowly the gap closes)
            x_reb, crit = rebound_gap_of(pm, rt, v)
            if x <= x_reb:
                rt.x_reb, rt.criterion = x_reb, crit
                impulses[k] = pm.m * (1.0 + pm.e_dry) * v
                rt.film = REBOUND
                rt.bounced = True
                rt.n_rebounds += 1
                rt.v_reb = v
                events.append((pm.name, "rebound", f"{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), v_n={v:.6g} m/s "
                               f"(from {film.value})"))
                return
        if film is APPROACH:
            if v > 0.0:
                x_reb, crit = rebound_gap_of(pm, rt, v)
                rt.x_reb, rt.criterion = x_reb, crit
            else:
                x_reb = 0.0
            new = next_film_state(film, x, v, x_reb, pm.x_f) if v > 0.0 else film
            if new is REBOUND:
                if rt.x_prev > x_reb and x < (1.0 - self.rebound_tolerance) * x_reb:
                    rt.jump = (rt.x_prev, x, x_reb)
                    self.jumped = True
                J = pm.m * (1.0 + pm.e_dry) * v
                impulses[k] = J
                rt.film = REBOUND
                rt.bounced = True
                rt.n_rebounds += 1
                rt.v_reb = v
                events.append((pm.name, "rebound", f"{rt.criterion} at x={x:.6g} m (x_reb={x_reb:.6g} m), v_n={v:.6g} m/s"))
            elif v < va and self._lub_stops(pm, x, v, max(x_reb, pm.x_b)):
                rt.film = AGGLOMERATED
                rt.stuck = True
                events.append((pm.name, "agglomerated", f"approach arrested at x={x:.6g} m, v_n={v:.6g} m/s"))
        elif film is REBOUND:
            if x >= pm.x_f:
                rt.film = SEPARATED
                self._record_out(rt, t, n, U, pm)
                events.append((pm.name, "separated", f"at x={x:.6g} m, v_n={v:.6g} m/s"))
            elif v >= 0.0 or (v > -va and not pm.bridge and self._lub_stops(pm, x, -v, None)):
                rt.film = AGGLOMERATED
                rt.stuck = True
                events.append((pm.name, "agglomerated", f"rebound stopped at x={x:.6g} m, v_n={v:.6g} m/s"))
        elif film is AGGLOMERATED:
            if x >= pm.x_f:
                rt.film = SEPARATED
                self._record_out(rt, t, n, U, pm)
                events.append((pm.name, "separated", f"after sticking, at x={x:.6g} m, v_n={v:.6g} m/s"))
            elif v > va:
                rt.film = APPROACH
                events.append((pm.name, "approach", f"re-approach at x={x:.6g} m, v_n={v:.6g} m/s"))
        else:  # SEPARATED
            if v > va and x < pm.x_f:
                rt.film = APPROACH
                events.append((pm.name, "approach", f"fresh collision at x={x:.6g} m, v_n={v:.6g} m/s"))

    @staticmethod
    def _lub_stops(pm: PairModel, x: float, speed: float, x_target: float | None) -> bool:
        """Would lubrication alone stop the pair before it gets to ``x_target``?  On a leg of
        pure lubrication dv_n/dx depends on x only, so the speed it can remove between x
        and x_target is K I (PHYSICS.md section 3): approach (x_target < x) and rebound
        (x_target None: out to min(x_f, x_max)) alike."""
        if x <= 0.0 or x >= pm.x_max:
            return x_target is None and x < pm.x_f and speed <= 0.0
        if x_target is None:
            lo, hi = x, min(pm.x_f, pm.x_max)
        else:
            lo, hi = x_target, x
        if lo >= hi:
            return False
        return speed < pm.K * lub_integral(lo, hi, pm.x_max)

    # ---------------------------------------------------------- forces
    def forces(self, st, kin: list, dt: float, impulses: list) -> tuple[list, list]:
        """Forces and torques (N, N m) on every sphere for the step of length dt, as lists
        of 3-tuples (:meth:`forces_flat` regrouped)."""
        f = self.forces_flat(st, kin, dt, impulses)
        forces = [(f[6 * b], f[6 * b + 1], f[6 * b + 2]) for b in range(self.n)]
        torques = [(f[6 * b + 3], f[6 * b + 4], f[6 * b + 5]) for b in range(self.n)]
        return forces, torques

    def forces_flat(self, st, kin: list, dt: float, impulses: list, any_impulse: bool | None = None) -> list:
        """Forces and torques on every sphere for the step of length dt, as one flat list
        [fx, fy, fz, tx, ty, tz] per body in body order (N, N m): what
        :meth:`runners.stepper.Stepper.push_flat` takes.  ``any_impulse``: ``any(impulses)``
        if the caller knows it."""
        n_b = self.n
        out = [0.0] * (6 * n_b)
        if not self.inject:
            return out
        models, rts = self.models, self.rt
        self._dt_prev = dt
        inv_dt = 1.0 / dt
        if any_impulse is None:
            any_impulse = any(impulses)
        # normal impulses per pair (rebound + lubrication), then explicit normal forces
        J = list(impulses)
        # approach speeds (spinning pairs: at the mid-step normal, see transitions; the
        # stiff lubrication would otherwise "correct" the projection artefact into a real
        # inward drift of omega^2 d dt/2)
        vstar = [kn[2] for kn in kin]
        for k, rt in self._tangential:
            if rt.n_prev is not None:
                vstar[k] = rt.v_n
        if any_impulse:
            # velocity change of each body from the rebound impulses, then v_n* of all pairs
            du = [[0.0, 0.0, 0.0] for _ in range(n_b)]
            for k, pm in enumerate(models):
                Jk = impulses[k]
                if Jk:
                    n = kin[k][1]
                    for c in range(3):
                        du[pm.i][c] -= Jk * n[c] / pm.Mi
                        du[pm.j][c] += Jk * n[c] / pm.Mj
            for k, pm in enumerate(models):
                n = kin[k][1]
                di, dj = du[pm.i], du[pm.j]
                vstar[k] -= (dj[0] - di[0]) * n[0] + (dj[1] - di[1]) * n[1] + (dj[2] - di[2]) * n[2]
        # lubrication: the step-averaged resistance over the gap this step traverses
        for rt in rts:
            rt.F_n = rt.F_t = rt.F_c = 0.0
        act = []
        for k, pm, rt, c6, m, K, X in self._lub_pairs:
            x, v = kin[k][0], vstar[k]
            if x >= X and (v <= 0.0 or x - v * dt >= X):
                continue  # outside the film for the whole step (lub_step_resistance gives 0)
            c = _lub_step_resistance(c6, m, K, X, x, v, dt)
            if c > 0.0:
                act.append((k, c))
        # capillary bridge: integrated together with the lubrication decay (below)
        bridge_done = None
        if self._bridged:
            bridge_done = [False] * len(models)
            for k, pm in enumerate(models):
                if pm.bridge:
                    rts[k].F_c = bridge_force(pm, kin[k][0]) if rts[k].film is not SEPARATED else 0.0
        if act:
            if len(act) == 1 or not self._coupled:
                for k, c in act:
                    pm = models[k]
                    Fc = rts[k].F_c if pm.bridge else 0.0
                    if Fc > 0.0:
                        # lubrication and bridge together, exact over the traversed gap
                        w = _lub_forced_end_speed(pm.K, pm.x_max, kin[k][0], vstar[k], dt, Fc / pm.m)
                        J[k] += pm.m * (vstar[k] - w)
                        bridge_done[k] = True
                    else:
                        J[k] += decay_impulse(c, vstar[k], pm.m, dt)
            else:
                for k, Jk in _coupled_decay(models, kin, act, vstar, dt, self._coupled_info):
                    J[k] += Jk
        for k, pm, rt, law, bi, bj, bridge, tangential, X in self._pair_consts:
            x, n, v, u_t = kin[k]
            F = J[k] * inv_dt
            if law is not None:  # dry
                xi = -x
                if xi > 0.0:
                    Fd, new_state = law.force(xi, v, rt.dry_state, pm.law_params)
                    F += Fd
                    rt.dry_pending = new_state
                else:
                    rt.dry_pending = law.initial_state()
            if bridge_done is not None and bridge_done[k]:
                rt.F_n = F + rt.F_c  # the non-bridge part (for the g estimate)
            else:
                rt.F_n = F
                if bridge:
                    F -= rt.F_c
            rt.Fn_prev = rt.F_n
            if tangential:
                F += self._chord_correction(pm, rt, kin[k], st, x, dt) * inv_dt
            if F:
                ax, ay, az = F * n[0], F * n[1], F * n[2]
                out[bi] -= ax
                out[bi + 1] -= ay
                out[bi + 2] -= az
                out[bj] += ax
                out[bj + 1] += ay
                out[bj + 2] += az
            # tangential lubrication at the gap mid-plane, out to the separation gap (the
            # film's end, or the bridge's rupture: the bridge liquid shears too)
            if tangential and x < pm.x_tangential:
                ut = math.sqrt(u_t[0] * u_t[0] + u_t[1] * u_t[1] + u_t[2] * u_t[2])
                if ut > 0.0:
                    xl = pm.x0 if pm.tangential_gap == "frozen" else (x if x > 1e-3 * pm.x_b else 1e-3 * pm.x_b)
                    ct = 2.0 * math.pi * pm.mu * pm.a * math.log(2.0 * pm.a / xl)
                    Ri, Rj = pm.Ri, pm.Rj
                    li, lj = Ri + 0.5 * x, Rj + 0.5 * x
                    # inverse mass of the slip u_s under +-P at the mid-plane (module docstring)
                    Wt = (Ri + Rj) / (Ri + Rj + x) * (pm.inv_mass_sum + li * li / pm.Ii + lj * lj / pm.Ij)
                    Jt = ut * -math.expm1(-ct * Wt * dt) / Wt
                    s = Jt * inv_dt / ut  # force on i is +s u_s, on j -s u_s
                    rt.F_t = Jt * inv_dt
                    Fx, Fy, Fz = s * u_t[0], s * u_t[1], s * u_t[2]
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
        return out

    def _chord_correction(self, pm, rt, kn, st, x, dt) -> float:
        """Normal impulse (N s, + repulsive) that keeps a spinning pair's film from seeing the
        integrator's chord drift.

        The engines' semi-implicit Euler moves a pair that turns at omega along the chord:
        its centre distance grows by (u_t dt)^2/(2d) per step on top of the motion of its
        normal velocity.  In free flight that is the centrifugal displacement, right to
        first order; inside a stiff film it is not resisted (the lubrication acted on the
        velocity before the move), so it becomes a spurious separation of (c dt/m)/2 times
        the physical creep (m d omega^2/c per step).  While the pair is in its film we
        therefore give it the approach velocity chord/dt that cancels the drift, and take it
        back at the next step (the film logic subtracts it from the measured v_n first), so
        it moves the gap and nothing else.  Returns the impulse: remove last step's kick,
        add this step's."""
        J = pm.m * rt.kick  # take back the previous kick (it was an approach velocity)
        kick = 0.0
        if rt.engaged and x < pm.x_max and x > 0.0:
            n = kn[1]
            U = st.velocities
            ui, uj = U[pm.i], U[pm.j]
            gx, gy, gz = uj[0] - ui[0], uj[1] - ui[1], uj[2] - ui[2]
            gn = gx * n[0] + gy * n[1] + gz * n[2]
            ut2 = gx * gx + gy * gy + gz * gz - gn * gn
            d = x + pm.Ri + pm.Rj
            kick = 0.5 * ut2 * dt / d
            J -= pm.m * kick
            rt.kick_n = n
        rt.kick_pending = kick
        return J

    def physical_velocities(self, st) -> list:
        """The bodies' velocities without the chord corrections they still carry (what a
        result reports): each pending kick was an approach velocity of its pair along
        ``kick_n``, shared by the two bodies in inverse proportion to their masses."""
        U = [list(u) for u in st.velocities]
        for k, rt in self._tangential:
            if rt.kick:
                pm, n = self.models[k], rt.kick_n
                si, sj = pm.m * rt.kick / pm.Mi, pm.m * rt.kick / pm.Mj
                for c in range(3):
                    U[pm.i][c] -= si * n[c]
                    U[pm.j][c] += sj * n[c]
        return [tuple(u) for u in U]

    def commit(self) -> None:
        """Accept the step: the dry laws' history states computed for it become current,
        and so do the spinning pairs' chord-correction velocities."""
        for rt in self._dry:
            rt.dry_state = rt.dry_pending
        for _, rt in self._tangential:
            rt.kick = rt.kick_pending

    def pair_quantities(self) -> dict:
        """Per-pair quantities for :meth:`runners.runlog.RunLog.step` (only when logging)."""
        out = {}
        for pm, rt in zip(self.models, self.rt):
            q = {"gap": rt.x, "v_n": rt.v_n, "F_n": rt.F_n}
            if pm.kind == "wet" and rt.x > 0.0:
                xm = pm.x_max
                frac = 1.0 - (rt.x / xm) ** 2 if rt.x < xm else 0.0
                q["pressure"] = 3.0 * pm.mu * pm.a * rt.v_n / (rt.x * rt.x) * frac + P_ATM
            if pm.tangential:
                q.update(F_t=rt.F_t, beta=rt.beta, omega=rt.omega)
            if pm.bridge:
                q["F_c"] = rt.F_c
            out[pm.name] = q
        return out


def _coupled_decay(models, kin, act, vstar, dt, cache=None):
    """Exact decay of the coupled pairs: v' = expm(-A C dt) v, impulses J = A^-1 (v - v').

    A_pq = sum over shared bodies b of (G_pb . G_qb)/M_b with G_pb = +n_p for b = i_p and
    -n_p for b = j_p (v_n = (u_i - u_j) . n), so A_pp = 1/m_p.  Pairs that share no body
    with another active pair fall back to the one-pair decay.  Two coupled pairs use the
    closed-form 2x2 exponential (real positive eigenvalues: A C is similar to the SPD
    C^1/2 A C^1/2); larger groups use numpy.
    """
    if len(act) == 2:
        (p, cp), (q, cq) = act
        P_, Q_ = models[p], models[q]
        info = cache.get((p, q)) if cache is not None else None
        if info is None:
            shared = {P_.i, P_.j} & {Q_.i, Q_.j}
            if len(shared) == 1:
                b = shared.pop()
                info = (1, 1.0 if b == P_.i else -1.0, 1.0 if b == Q_.i else -1.0, P_.Mi if b == P_.i else P_.Mj)
            else:
                info = (len(shared), 0.0, 0.0, 0.0)
            if cache is not None:
                cache[(p, q)] = info
        n_shared, sp, sq, Mb = info
        if n_shared == 1:
            np_, nq = kin[p][1], kin[q][1]
            a12 = sp * sq / Mb * (np_[0] * nq[0] + np_[1] * nq[1] + np_[2] * nq[2])
            J1, J2 = _decay2(1.0 / P_.m, a12, 1.0 / Q_.m, cp, cq, vstar[p], vstar[q], dt)
            return [(p, J1), (q, J2)]
        if not n_shared:
            return [(p, decay_impulse(cp, vstar[p], P_.m, dt)), (q, decay_impulse(cq, vstar[q], Q_.m, dt))]
    ks = [k for k, _ in act]
    cs = {k: c for k, c in act}
    out = []
    # group by shared bodies (union-find over the few active pairs)
    groups: list[list[int]] = []
    for k in ks:
        bodies = {models[k].i, models[k].j}
        merged = [g for g in groups if any(bodies & {models[q].i, models[q].j} for q in g)]
        new = [k]
        for g in merged:
            groups.remove(g)
            new += g
        groups.append(new)
    for g in groups:
        if len(g) == 1:
            k = g[0]
            out.append((k, decay_impulse(cs[k], vstar[k], models[k].m, dt)))
            continue
        P = len(g)
        A = [[0.0] * P for _ in range(P)]
        for a_, p in enumerate(g):
            pp, npv = models[p], kin[p][1]
            for b_, q in enumerate(g):
                pq, nq = models[q], kin[q][1]
                s = 0.0
                for body, sp in ((pp.i, 1.0), (pp.j, -1.0)):
                    for body2, sq in ((pq.i, 1.0), (pq.j, -1.0)):
                        if body == body2:
                            M = pp.Mi if body == pp.i else pp.Mj
                            s += sp * sq / M
                A[a_][b_] = s * (npv[0] * nq[0] + npv[1] * nq[1] + npv[2] * nq[2])
        v = [vstar[p] for p in g]
        c = [cs[p] for p in g]
        if P == 2:
            J1, J2 = _decay2(A[0][0], A[0][1], A[1][1], c[0], c[1], v[0], v[1], dt)
            out += [(g[0], J1), (g[1], J2)]
        else:
            import numpy as np

            An = np.array(A)
            Cs = np.sqrt(np.array(c))
            S = Cs[:, None] * An * Cs[None, :]
            w, V = np.linalg.eigh(S)
            E = (V * np.exp(-w * dt)) @ V.T
            Phi = (E / Cs[:, None]) * Cs[None, :]  # C^-1/2 expm(-S dt) C^1/2 = expm(-A C dt)
            vv = np.array(v)
            Jv = np.linalg.solve(An, vv - Phi @ vv)
            out += [(p, float(Jp)) for p, Jp in zip(g, Jv)]
    return out


def _decay2(a11, a12, a22, c1, c2, v1, v2, dt):
    """Impulses (J1, J2) of the exact decay of two coupled pairs: symmetric A = [[a11, a12],
    [a12, a22]], C = diag(c1, c2); Phi = expm(-A C dt) in closed form (real eigenvalues
    mu +- q of B = A C), J = A^-1 (I - Phi) v."""
    b11, b12 = a11 * c1, a12 * c2
    b21, b22 = a12 * c1, a22 * c2
    mu_ = 0.5 * (b11 + b22)
    det = b11 * b22 - b12 * b21
    q = math.sqrt(max(mu_ * mu_ - det, 0.0))
    Es = math.exp(-(mu_ - q) * dt)
    Eb = math.exp(-(mu_ + q) * dt)
    ch = 0.5 * (Es + Eb)  # e^{-mu dt} cosh(q dt)
    sh = 0.5 * (Es - Eb) / q if q * dt > 1e-8 else dt * math.exp(-mu_ * dt)  # e^{-mu dt} sinh(q dt)/q
    # Phi = ch I - sh (B - mu I)
    p11 = ch - sh * (b11 - mu_)
    p12 = -sh * b12
    p21 = -sh * b21
    p22 = ch - sh * (b22 - mu_)
    d1 = v1 - (p11 * v1 + p12 * v2)
    d2 = v2 - (p21 * v1 + p22 * v2)
    detA = a11 * a22 - a12 * a12
    return (a22 * d1 - a12 * d2) / detA, (-a12 * d1 + a11 * d2) / detA
