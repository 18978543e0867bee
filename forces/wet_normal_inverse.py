"""The rebound gap of a wet pair of one reduced mass, as the inverse of a threshold speed
(docs/physics.md section 4; Donahue 2011, ch. 3.4.3-3.4.4 and 5.4.4): the fast path of
:func:`stokes_cradle.forces.wet_normal.wet_normal_collision` when every speed shares one
``K = 6 pi mu a^2 / m`` (``sc.wet_pair_restitution``, regime maps of one pair).

On the approach leg v_n(x) = v0 - K I(x, x0; X) (eq. 3.3 integrated), and each
speed-dependent rebound criterion is "x <= L(v_n(x))", written h(x) = A(x) - B(x) v_n(x)
<= 0 with B > 0 on (0, x0]:

* glass transition, exact root (eq. 3.10/5.13): A = dp x^2, B = 3 mu a (1 - x^2/X^2);
* glass transition, small gap:                   A = dp x^2, B = 3 mu a;
* elastohydrodynamic (eq. 5.14):                 A = x^(5/2), B = C = 6 pi Theta mu a^(3/2)/sqrt(2).

Because v0 enters v_n(x) additively, h(x) <= 0 is v0 >= G(x) with the *threshold speed*

    G(x) = A(x)/B(x) + K I(x, x0; X)   (m/s),

the impact speed at which the criterion is met exactly at gap x; G does not depend on v0.
h is convex in x for every v0 (forces/wet_normal.py), so each sublevel set {G <= v0} is
one interval: G falls to one minimum G(x*) and rises again up to x0.  Hence, per speed:
rebound at first film contact where v0 >= G(x0); no rebound gap where v0 < G(x*); else the
gap met first on approach (the largest root of h) is the root of G(x) = v0 on the rising
branch [x*, x0].  x* and a table of G on that branch (in t = ln x) are made once per pair
(scalars, kept for the next call); each speed then costs a table look-up and one or two Newton steps on h = 0
inside its table cell (the cell brackets the root: a step that would leave it bisects),
with the rare speeds whose second step is not yet at round-off (near x*, where G' -> 0)
iterated on alone.  The roots agree with the per-speed Newton of the general path to
round-off (tests/test_wet_normal_fast.py).
"""
from __future__ import annotations

import functools
import math

import numpy as np

#: table nodes in ln x on the rising branch [x*, x0]: the linear look-up is then within
#: ~1e-8 of the root (median 5e-9 on the default pair), and one Newton step reaches
#: round-off (error ~ c d^2)
NODES = 16384
#: a first Newton step larger than this (relative) takes a second (~20 % of the speeds)
ONE_STEP = 1e-9
#: a second Newton step larger than this (relative) sends the speed to the iterated finish
SETTLED_STEP = 1e-9
#: 1 - x/X of the extra table nodes near the film's edge X for the exact glass transition
EDGE_GAPS = np.geomspace(1e-3, 1e-15, 49)
#: the iterated finish stops at this relative step (the general path's Newton stop)
FINAL_STEP = 1e-14
_FINISH_ITERS = 100
#: the minimum of G located to this width in t = ln x
MIN_WIDTH = 1e-12
#: the bracket searched for the minimum of G: (x0 1e-12, x0], as the general path's
_LOW = 1e-12


class ThresholdSpeed:
    """G(x) = A/B + K I(x, x0; X) of one criterion (module docstring) and dG/dln x.

    ``kind`` 'glass_exact' | 'glass_small' | 'elastic'; ``coef``: dp/(3 mu a) (1/(m s)) for
    the glass transition, 1/C (m^-3/2 s^... : x^(5/2)/C is a speed) for the
    elastohydrodynamic criterion; K (m/s); x0, X (m; X may be inf)."""

    def __init__(self, kind: str, coef: float, K: float, x0: float, X: float):
        self.kind, self.coef, self.K, self.x0 = kind, float(coef), float(K), float(x0)
        self.inv_X = 0.0 if math.isinf(X) else 1.0 / X
        self.t0 = math.log(x0)
        #: the exact glass transition on a fresh film (x0 = X): B(x0) = 0, G(x0) = inf
        self.edge = kind == "glass_exact" and x0 >= X

    def ratio(self, x):
        """A/B (m/s) and x d(A/B)/dx (m/s)."""
        if self.kind == "elastic":
            r = self.coef * x * x * np.sqrt(x)
            return r, 2.5 * r
        r = self.coef * x * x
        if self.kind == "glass_small":
            return r, 2.0 * r
        s = 1.0 - x * x * (self.inv_X * self.inv_X)
        r = r / s
        return r, 2.0 * r / s

    def of_t(self, t):
        """(G, dG/dt) at t = ln x; works on floats and arrays."""
        x = np.exp(t)
        r, xdr = self.ratio(x)
        iX = self.inv_X
        d = self.x0 - x
        integral = (self.t0 - t) - 2.0 * d * iX + 0.5 * d * (self.x0 + x) * (iX * iX)
        f = 1.0 - x * iX
        return r + self.K * integral, xdr - self.K * f * f

    def residual(self, x, v0):
        """h/B_0 = coef A(x) - s(x) v_n(x) (m/s, B_0 = 3 mu a or C: h of forces/wet_normal.py
        scaled, convex in x) and its x-derivative (1/s), s = 1 - x^2/X^2 for the exact glass
        transition (else 1); v_n = v0 - K I(x, x0; X), dv_n/dx = K (1 - x/X)^2 / x."""
        iX = self.inv_X
        d = self.x0 - x
        v = v0 - self.K * (np.log(self.x0 / x) - 2.0 * d * iX + 0.5 * d * (self.x0 + x) * (iX * iX))
        f = 1.0 - x * iX
        dv = self.K * f * f / x
        if self.kind == "elastic":
            sq = np.sqrt(x)
            return self.coef * x * x * sq - v, 2.5 * self.coef * x * sq - dv
        if self.kind == "glass_small":
            return self.coef * x * x - v, 2.0 * self.coef * x - dv
        s = 1.0 - x * x * (iX * iX)
        return self.coef * x * x - s * v, 2.0 * x * (self.coef + v * (iX * iX)) - s * dv

    def scalar(self, t: float) -> tuple[float, float]:
        """(G, dG/dt) at one t, in floats (inf at the film's edge of the glass transition)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            g, gp = self.of_t(np.float64(t))
        return float(g), float(gp)


def rising_branch(G: ThresholdSpeed):
    """(t_nodes, G_nodes, t_star, G_star) of the rising branch of G in t = ln x, or None
    when G falls all the way to x0 (no rising branch: a speed either meets the criterion at
    x0 or not at all).  x* where dG/dt changes sign (once, on a
    quasi-convex G; bisection in t to :data:`MIN_WIDTH`: an error d in t* moves G(t*) by
    O(d^2) only)."""
    t_lo, t_hi = math.log(G.x0 * _LOW), G.t0
    gp_hi = math.inf if G.edge else G.scalar(t_hi)[1]
    if not gp_hi > 0.0:
        return None
    if G.scalar(t_lo)[1] >= 0.0:
        t_star = t_lo
    else:
        lo, hi = t_lo, t_hi  # dG/dt(lo) < 0 < dG/dt(hi)
        while hi - lo > MIN_WIDTH:
            mid = 0.5 * (lo + hi)
            if G.scalar(mid)[1] < 0.0:
                lo = mid
            else:
                hi = mid
        t_star = 0.5 * (lo + hi)
    edge = G.edge
    if edge and t_star < t_hi + math.log1p(-EDGE_GAPS[0]):
        # G ~ dp X / (6 mu a (1 - x/X)) near the film's edge: nodes that close in on X
        # geometrically, so that a fast pair's gap close to X has a cell of its own size
        t_edge = t_hi + np.log1p(-EDGE_GAPS)
        t_nodes = np.concatenate([np.linspace(t_star, t_edge[0], NODES - EDGE_GAPS.size)[:-1], t_edge, [t_hi]])
    else:
        t_nodes = np.linspace(t_star, t_hi, NODES)
    with np.errstate(divide="ignore"):
        g_nodes = G.of_t(t_nodes)[0]
    g_nodes[0] = G.scalar(t_star)[0]
    if edge:
        g_nodes[-1] = math.inf  # B(X) = 0: the glass-transition gap is never X itself
    return t_nodes, np.maximum.accumulate(g_nodes), t_star, float(g_nodes[0])


class InverseCriterion:
    """One criterion's threshold speed G with what every speed shares, made once per
    parameter set (:func:`inverse_criterion` keeps the last few): G(x0), and the rising
    branch (:func:`rising_branch`) as a table of gaps x_k and G(x_k)."""

    def __init__(self, G: ThresholdSpeed):
        self.G = G
        self.g_x0 = math.inf if G.edge else G.scalar(G.t0)[0]
        branch = rising_branch(G)
        self.x_nodes, self.g_nodes, self.g_star = (None, None, math.inf) if branch is None else (
            np.exp(branch[0]), branch[1], branch[3])

    def gaps(self, v0: np.ndarray) -> np.ndarray:
        """The gap x (m) at which each speed of ``v0`` first meets the criterion on
        approach: x0 where v0 >= G(x0), NaN where v0 < min G, else the root of G = v0 on
        the rising branch: a look-up in the table, then a safeguarded Newton step on the
        convex h/B_0 inside the table cell that brackets the root, a second for the speeds
        whose first step was larger than :data:`ONE_STEP`, and the speeds whose second step
        is not yet at round-off iterated on alone (module docstring)."""
        G = self.G
        root = np.full(v0.size, np.nan)
        at_x0 = v0 >= self.g_x0
        root[at_x0] = G.x0
        todo = np.flatnonzero(~at_x0 & (v0 >= self.g_star))
        if todo.size == 0:
            return root
        v = v0[todo]
        x_nodes, g_nodes = self.x_nodes, self.g_nodes
        k = np.clip(np.searchsorted(g_nodes, v, side="left"), 1, g_nodes.size - 1)  # g[k-1] < v <= g[k]
        lo, hi = x_nodes[k - 1], x_nodes[k]
        g_lo, g_hi = g_nodes[k - 1], g_nodes[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            w = (v - g_lo) / (g_hi - g_lo)  # inf at the film's edge: w = 0, start at lo
        w = np.nan_to_num(w, nan=0.0, posinf=0.0)
        # the first cell starts at the minimum, where G - G* ~ (x - x*)^2: interpolate its root
        w = np.where(k == 1, np.sqrt(w), w)
        x = lo + w * (hi - lo)
        x, step, lo, hi = _newton(G, v, x, lo, hi)
        more = np.flatnonzero(np.abs(step) > ONE_STEP * x)  # the rest is at round-off: error ~ c step^2
        if more.size:
            xm, sm, lm, hm = _newton(G, v[more], x[more], lo[more], hi[more])
            late = np.flatnonzero(np.abs(sm) > SETTLED_STEP * xm)
            if late.size:
                xm[late] = _finish(G, v[more[late]], xm[late], lm[late], hm[late], sm[late])
            x[more] = xm
        root[todo] = x
        return root


@functools.lru_cache(maxsize=32)
def inverse_criterion(kind: str, coef: float, K: float, x0: float, X: float) -> InverseCriterion:
    """The :class:`InverseCriterion` of these scalars, kept for the next call with the same
    pair (the critical speed's multisection calls the closed form ~7 times per pair)."""
    return InverseCriterion(ThresholdSpeed(kind, coef, K, x0, X))


def _newton(G: ThresholdSpeed, v, x, lo, hi):
    """One safeguarded Newton step on R(x) = h/B_0 inside [lo, hi] (R(lo) <= 0 <= R(hi)):
    the bracket shrinks to the side the sign of R gives; a step that would leave it bisects.
    Returns (x, step, lo, hi)."""
    r, rp = G.residual(x, v)
    neg = r < 0.0
    lo = np.where(neg, x, lo)
    hi = np.where(neg, hi, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        xn = x - r / rp
    inside = (xn >= lo) & (xn <= hi)
    xn = np.where(inside, xn, 0.5 * (lo + hi))
    return xn, xn - x, lo, hi


def _finish(G: ThresholdSpeed, v, x, lo, hi, step):
    """The speeds whose Newton steps have not settled, iterated until the step is round-off
    (the general path's stop, 1e-14 x), or the bracket is, or a step no longer shrinks (the
    residual's round-off reached: the iterate steps back and forth by a few ulps; at a
    double root, x*, the steps halve and go on)."""
    active = np.arange(v.size)
    last = np.abs(step)
    for _ in range(_FINISH_ITERS):
        xa, sa, la, ha = _newton(G, v[active], x[active], lo[active], hi[active])
        x[active], lo[active], hi[active] = xa, la, ha
        sa = np.abs(sa)
        keep = (sa > FINAL_STEP * xa) & (ha - la > FINAL_STEP * xa) & (sa < 0.9 * last[active])
        last[active] = sa
        active = active[keep]
        if active.size == 0:
            break
    return x
