"""Binary wet normal collision in closed form, vectorised over impact speeds
(docs/physics.md section 4; ch. 3.4.2-3.4.4, 5.4.1, 5.4.4).

The pair (reduced radius ``a``, reduced mass ``m``) meets at gap ``x0`` with approach speed
``v0`` through a film of maximum thickness ``x_max``.  Lubrication (eq. 3.3, Kantak &
Davis) F_L = 6 pi mu a^2 v_n / x (1 - x/x_max)^2 depends on x only once divided by v_n, so

    dv_n/dx = K (1/x)(1 - x/x_max)^2,   K = 6 pi mu a^2 / m   (m/s),

and both legs integrate in closed form with I(x1, x2; X) (stokes_cradle.forces.lubrication):

* approach:  v_n(x) = v0 - K I(x, x0; x_max), from x0 down to the rebound gap;
* rebound at the first (largest) gap where one criterion is met with the *current* v_n:
  glass transition p0(x, v_n) >= p_gt (eq. 3.10/5.13), elastohydrodynamic x <= x_r(v_n)
  (eq. 5.14, ch. 5 form), roughness x <= x_b;  the pair sticks on approach if v_n reaches 0
  first;
* at rebound v_n -> -e_dry v_n (ch. 3.4.2);
* rebound leg with outbound resistance:  u(x) = e_dry v_reb - K I(x_reb, x; x_max) up to
  x_f (the film ends at x_max: no resistance beyond it);  separated with u(x_f), or
  agglomerated if u reaches 0 first.

Rebound gap as a root.  Each speed-dependent criterion "x <= L(v_n(x))" is written as
h(x) <= 0 with h convex on (0, x_max]:

* glass transition, exact root:  h = dp x^2 - 3 mu a v(x) (1 - (x/X)^2)   (dp = p_gt - p_atm)
* glass transition, small gap:   h = dp x^2 - 3 mu a v(x)
* elastohydrodynamic:            h = x^(5/2) - C v(x),  C = 6 pi Theta mu a^(3/2) / sqrt(2)

since h'(x) = (increasing in x) - (positive, decreasing in x) because v(x) increases and
v'(x) = K (1-x/X)^2 / x decreases with x.  h > 0 where v = 0, so a convex h has either no
root or two; the one met first on approach is the larger.  We find the minimum of h as
the root of the monotone h' by a safeguarded Newton in ln x (bracketed, bisection when a
Newton step would leave the bracket: the convexity argument needs only that the minimum
is bracketed), then the root on the increasing branch [x_min, x0] by Newton from x0
(monotone, no overshoot on a convex function).  Everything is plain numpy over the speed
array, in passes of :data:`CHUNK` speeds whose temporaries stay in the cache (issue 12:
~1e6 collisions per CPU second at 1e5-1e6 speeds, 3-5x the single-pass bisection of
before, which is kept as :func:`wet_normal_collision_reference`; results identical,
tests/test_wet_normal_fast.py; `cradle bench` section a).

General masses: ``m`` may be an array broadcasting with ``v0`` (the Stokes's cradle's
rigid-agglomerate reading needs pairs of unequal bodies); every other parameter is a scalar.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from stokes_cradle.forces.lubrication import P_ATM, lubrication_integral, velocity_change_scale
from stokes_cradle.forces.film_variants import capped_rebound_speed, check_cavitation_pressure
from stokes_cradle.forces.rebound import elastic_parameter, glass_transition_gap
from stokes_cradle.forces.wet_normal_inverse import inverse_criterion
from stokes_cradle.forces.errors import ParameterError

#: criterion codes returned in :attr:`WetNormalOutcome.criterion`
CRITERIA = ("none", "glass_transition", "elastohydrodynamic", "roughness")
NONE, GLASS, ELASTO, ROUGH = range(4)
_CRITERIA_OBJECTS = np.asarray(CRITERIA, dtype=object)
_OUTCOME_WORDS = np.asarray(("stick", "bounce"))

_BISECT_MIN = 36  # reference finder: bisection steps in ln x for the minimum, 27.6 / 2^36 = 4e-10
_NEWTON = 80  # Newton cap for the root: quadratic convergence in ~5-8 steps, linear (halving) at a double root
_MIN_ITERS = 100  # cap of the safeguarded Newton for the minimum (a bisection step at worst: 36 + Newton)
_MIN_TOL = 1e-12  # convergence of the minimum in ln x (the bisection reached 4e-10)
#: points per pass of the closed form: a pass makes ~40 temporary arrays, which at 4096
#: points (32 KiB each) stay in the cache; whole 1e6-point arrays did not (issue 12: 2.4-3.9x)
CHUNK = 4096
#: the same for the one-mass inverse path (forces/wet_normal_inverse.py), whose passes make
#: fewer temporaries
INVERSE_CHUNK = 8192


@dataclass
class WetNormalOutcome:
    """Arrays (one entry per impact speed) describing binary wet normal collisions.

    bounce: True if the pair separates at x_f; e_w: separation speed at x_f over v0 (0 when
    stuck); x_rebound: gap at rebound (m, NaN if stuck on approach); v_rebound: approach
    speed at rebound (m/s, NaN if stuck on approach); criterion: index into CRITERIA;
    stuck_on_approach: stuck before any rebound gap; St: m v0 / (6 pi mu a^2);
    u_f: separation speed at x_f (m/s, <= 0 when agglomerated on rebound).
    """

    v0: np.ndarray
    bounce: np.ndarray
    e_w: np.ndarray
    x_rebound: np.ndarray
    v_rebound: np.ndarray
    criterion: np.ndarray
    stuck_on_approach: np.ndarray
    St: np.ndarray
    u_f: np.ndarray

    @property
    def outcome(self) -> np.ndarray:
        """'bounce' / 'stick' per speed."""
        return _OUTCOME_WORDS.take(np.asarray(self.bounce).astype(np.int8))

    @property
    def criterion_name(self) -> np.ndarray:
        return _CRITERIA_OBJECTS.take(self.criterion)


def _check(name, value, lo, unit, allow_inf=False):
    value = float(value)
    bad = np.isnan(value) or (np.isinf(value) and not (allow_inf and value > 0))
    if bad or value <= lo:
        raise ParameterError(f"parameter {name}={value!r} is not allowed: expected > {lo:g} {unit}"
                             + (" (inf allowed)" if allow_inf else ""))
    return value


def approach_speed(x, v0, K, x0, x_max):
    """v_n(x) = v0 - K I(x, x0; x_max) on the approach leg (m/s), docs/physics.md section 4."""
    return v0 - K * lubrication_integral(x, x0, x_max)




def _convex_minimum(hpd, x0, sel, x_guess):
    """Minimum x_min of a convex h on (x0 1e-12, x0] where h'(x0) > 0: the root of the
    increasing h' by a safeguarded Newton in t = ln x: Newton on g(t) = h'(e^t),
    g'(t) = x h''(x), inside the bracket [lo, hi] with g(lo) < 0 <= g(hi), and a bisection
    step whenever the Newton step would leave the bracket.  The bracket only shrinks and
    always holds the root of the monotone h', so the convexity argument of
    :func:`_convex_largest_root` is untouched; from ``x_guess`` (the small-gap balance of
    the two terms of h', per point) Newton gets there in ~4-6 evaluations instead of 36
    bisections.  ``hpd(x, sel) -> (h', h'')``."""
    lo = np.full(sel.shape, np.log(x0 * 1e-12))
    hi = np.full(sel.shape, np.log(x0))
    t = np.clip(np.log(x_guess), lo, hi)
    active = np.arange(sel.size)
    for _ in range(_MIN_ITERS):
        ta, sa = t[active], sel[active]
        xa = np.exp(ta)
        g, gp = hpd(xa, sa)
        neg = g < 0.0
        la = np.where(neg, ta, lo[active])
        ha = np.where(neg, hi[active], ta)
        lo[active], hi[active] = la, ha
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = ta - g / (xa * gp)
        inside = (tn >= la) & (tn <= ha)
        done = inside & (np.abs(tn - ta) <= _MIN_TOL)
        tn = np.where(inside, tn, 0.5 * (la + ha))
        t[active] = tn
        keep = ~done & (ha - la > _MIN_TOL)
        active = active[keep]
        if active.size == 0:
            break
    return np.exp(t)


def _bisect_minimum(hp, x0, sel):
    """The reference finder of the minimum (before issue 12): 36 bisections of h' in ln x."""
    lo = np.full(sel.shape, np.log(x0 * 1e-12))
    hi = np.full(sel.shape, np.log(x0))
    for _ in range(_BISECT_MIN):  # hp increasing: hp(lo) < 0 < hp(hi)
        mid = 0.5 * (lo + hi)
        neg = hp(np.exp(mid), sel) < 0.0
        lo = np.where(neg, mid, lo)
        hi = np.where(neg, hi, mid)
    return np.exp(0.5 * (lo + hi))


def _convex_largest_root(hhp, hpd, x0, n, bisect=False, x_guess=None):
    """Largest root in (0, x0] of a convex h, or NaN where h > 0 throughout, for ``n``
    points; ``hhp(x, sel) -> (h, h')``, ``hpd(x, sel) -> (h', h'')`` on the points ``sel``.

    h(x0) <= 0 -> x0 (criterion met at first contact).  Otherwise: h'(x0) <= 0 means h is
    decreasing up to x0 and has no root; else locate the minimum x_min (h' = 0:
    :func:`_convex_minimum`, or the reference bisection with ``bisect``), and where
    h(x_min) <= 0 run Newton from x0 - on the increasing branch of a convex function,
    Newton from the right of the root decreases monotonically to it and never overshoots
    (the tangent lies below h).
    """
    root = np.full(n, np.nan)
    idx = np.arange(n)
    x_top = np.full(n, float(x0))
    h0, hp0 = hhp(x_top, idx)
    root[h0 <= 0.0] = x0
    todo = (h0 > 0.0) & (hp0 > 0.0)
    if not todo.any():
        return root
    sel = idx[todo]
    if bisect:
        x_min = _bisect_minimum(lambda x, s: hhp(x, s)[1], x0, sel)
    else:
        x_min = _convex_minimum(hpd, x0, sel, x_guess(sel))
    # an error d in x_min changes h(x_min) by O(d^2) only (hp = 0 there): the existence
    # test is as sharp as the tolerance of the root itself
    has = hhp(x_min, sel)[0] <= 0.0
    sel = sel[has]
    if sel.size == 0:
        return root
    x = np.full(sel.shape, float(x0))
    x_floor = x_min[has]
    active = np.arange(sel.size)
    for _ in range(_NEWTON):
        xa, sa = x[active], sel[active]
        ha, hpa = hhp(xa, sa)
        step = ha / hpa
        new = np.maximum(xa - step, x_floor[active])  # the floor only guards round-off
        x[active] = new
        keep = np.abs(step) > 1e-14 * new
        active = active[keep]
        if active.size == 0:
            break
    root[sel] = x
    return root


def wet_normal_collision(
    v0,
    *,
    mu,
    a,
    m,
    x0,
    x_max=None,
    x_f=None,
    e_dry,
    x_b,
    p_gt=None,
    E=None,
    nu=None,
    x_gt_form="exact",
    rebound_speed="current",
    outbound=True,
    p_atm=P_ATM,
    p_cav=-np.inf,
) -> WetNormalOutcome:
    """Closed-form binary wet normal collision for an array of impact speeds ``v0`` (m/s).

    mu (Pa s) viscosity; a (m) reduced radius; m (kg) reduced mass (scalar or broadcasting
    with v0); x0 (m) gap at first film contact; x_max (m) film thickness in eq. 3.3/3.4
    (default x0; np.inf = immersed spheres); x_f (m) where the rebound leg ends (default
    x_max, or x0 when x_max is infinite; resistance stops at x_max anyway); e_dry (-) dry restitution at rebound;
    x_b (m) roughness; p_gt (Pa) glass-transition pressure (None: criterion off);
    E (Pa), nu (-) for the elastohydrodynamic length (None: off); x_gt_form 'exact'
    (eq. 3.10, default) or 'small_gap' (ch. 6); rebound_speed 'current' (criteria with the
    current v_n, default, docs/physics.md section 4) or 'impact' (with v0, the ch. 3 eq. 3.11
    reading; wrong per docs/physics.md section 4, kept to show its effect); outbound False drops the
    rebound-leg resistance (the Ennis-type limit); p_cav (Pa, absolute) the film's pressure
    limit on separation (-inf, default: the full film; docs/physics.md section 4.10,
    :func:`stokes_cradle.forces.film_variants.capped_rebound_speed`).

    The speeds are solved in passes of :data:`CHUNK` points (cache-sized temporaries), the
    minimum of each criterion by a safeguarded Newton (:func:`_convex_minimum`).
    """
    v0f, Kf, shape, cfg = _prepare(v0, mu=mu, a=a, m=m, x0=x0, x_max=x_max, x_f=x_f, e_dry=e_dry, x_b=x_b,
                                   p_gt=p_gt, E=E, nu=nu, x_gt_form=x_gt_form, rebound_speed=rebound_speed,
                                   outbound=outbound, p_atm=p_atm, p_cav=p_cav)
    n = v0f.size
    cfg["inverse"] = inverse_criteria(cfg)
    chunk = CHUNK if cfg["inverse"] is None else INVERSE_CHUNK
    if n <= chunk:
        parts = _solve(v0f, Kf, cfg, bisect=False)
    else:
        parts = tuple(np.empty(n, dtype=dt) for dt in (float, int, float, float))
        for s in range(0, n, chunk):
            for whole, piece in zip(parts, _solve(v0f[s:s + chunk], Kf[s:s + chunk], cfg, bisect=False)):
                whole[s:s + chunk] = piece
    return _outcome(v0f, Kf, shape, *parts)


def wet_normal_collision_reference(v0, **params) -> WetNormalOutcome:
    """:func:`wet_normal_collision` as it was before issue 12 - every speed in one pass,
    the minimum by 36 bisections - kept as the reference the tests compare the chunked,
    Newton path with (tests/test_wet_pair_theory.py)."""
    v0f, Kf, shape, cfg = _prepare(v0, **params)
    return _outcome(v0f, Kf, shape, *_solve(v0f, Kf, cfg, bisect=True))


def _prepare(v0, *, mu, a, m, x0, x_max=None, x_f=None, e_dry, x_b, p_gt=None, E=None, nu=None,
             x_gt_form="exact", rebound_speed="current", outbound=True, p_atm=P_ATM, p_cav=-np.inf):
    """Check the inputs; (v0 flat, K flat, the shape, the scalar constants of a pass)."""
    v0 = np.asarray(v0, dtype=float)
    if np.any(~np.isfinite(v0)) or np.any(v0 <= 0.0):
        bad = v0[~(np.isfinite(v0) & (v0 > 0.0))].ravel()[0]
        raise ParameterError(f"parameter v0={bad!r} is not allowed: expected > 0 m/s (impact speed)")
    mu = _check("mu", mu, 0.0, "Pa s")
    a = _check("a", a, 0.0, "m")
    x0 = _check("x0", x0, 0.0, "m")
    x_b = _check("x_b", x_b, 0.0, "m")
    x_max = x0 if x_max is None else _check("x_max", x_max, 0.0, "m", allow_inf=True)
    if x_max < x0:
        raise ParameterError(f"parameter x_max={x_max!r} is not allowed: expected >= x0={x0:g} m")
    if x_f is None:  # the film's end; immersed spheres (x_max = inf) separate back at x0
        x_f = x_max if np.isfinite(x_max) else x0
    else:
        x_f = _check("x_f", x_f, 0.0, "m")
    e_dry = float(e_dry)
    if not 0.0 <= e_dry <= 1.0:
        raise ParameterError(f"parameter e_dry={e_dry!r} is not allowed: expected 0 to 1 (-)")
    if rebound_speed not in ("current", "impact"):
        raise ParameterError(f"parameter rebound_speed={rebound_speed!r} is not allowed: expected one of current, impact")
    if x_gt_form not in ("exact", "small_gap"):
        raise ParameterError(f"parameter x_gt_form={x_gt_form!r} is not allowed: expected one of exact, small_gap")
    m_arr = np.asarray(m, dtype=float)
    if np.any(m_arr <= 0.0):
        raise ParameterError(f"parameter m={m!r} is not allowed: expected > 0 kg (reduced mass)")
    if p_gt is not None and rebound_speed == "current" and float(p_gt) - p_atm <= 0.0:
        raise ParameterError(f"parameter p_gt={p_gt!r} is not allowed: expected > p_atm={p_atm:g} Pa")
    one_mass = m_arr.size == 1
    v0, m_arr = np.broadcast_arrays(v0, m_arr)
    shape = v0.shape
    K = velocity_change_scale(mu, a, m_arr)  # (m/s) per unit of I
    cfg = dict(mu=mu, a=a, x0=x0, X=x_max, x_f=x_f, e_dry=e_dry, x_b=x_b, p_gt=p_gt,
               elastic=E is not None and nu is not None, E=E, nu=nu, x_gt_form=x_gt_form,
               rebound_speed=rebound_speed, outbound=outbound, p_atm=p_atm,
               p_cav=check_cavitation_pressure(p_cav, p_atm),
               K_one=float(velocity_change_scale(mu, a, float(m_arr.ravel()[0]))) if one_mass and v0.size else None)
    return v0.ravel(), np.ascontiguousarray(K, dtype=float).ravel(), shape, cfg


def _solve(v0f, Kf, cfg, bisect):
    """One pass over the speeds ``v0f`` (K per speed ``Kf``): (x_reb, criterion code,
    v_reb, u_f) arrays (module docstring).

    Over 80 lines: the closed-form wet collision of docs/physics.md section 4 vectorised
    over the impact speeds: every rebound criterion's candidate gap and the choice among
    them, on the same arrays."""
    mu, a, x0, X, x_b = cfg["mu"], cfg["a"], cfg["x0"], cfg["X"], cfg["x_b"]
    p_gt, p_atm = cfg["p_gt"], cfg["p_atm"]
    n = v0f.size
    inv_X2 = 0.0 if np.isinf(X) else 1.0 / X**2

    def v_of(x, sel):
        return v0f[sel] - Kf[sel] * lubrication_integral(x, x0, X)

    def dv_of(x, sel):
        frac = 1.0 - x / X
        return Kf[sel] * frac * frac / x

    def lub(x, sel):
        """v, v' and v'' = -K (1 - x^2/X^2)/x^2 at x (the last from d/dx of (1-x/X)^2/x)."""
        return v_of(x, sel), dv_of(x, sel), -Kf[sel] * (1.0 - x * x * inv_X2) / (x * x)

    K_all = Kf if cfg.get("K_one") is None else cfg["K_one"]  # one mass: the same K for every speed

    def v_all(x):
        return v0f - K_all * lubrication_integral(x, x0, X)

    candidates = []  # (code, gap array)
    if cfg.get("inverse") is not None and not bisect:  # one mass: the inverse of the threshold speed
        candidates = [(code, crit.gaps(v0f)) for code, crit in cfg["inverse"]]
    elif cfg["rebound_speed"] == "impact":
        # criteria frozen at the impact speed: gap is explicit, valid if reached with v > 0
        if p_gt is not None:
            form = cfg["x_gt_form"] if np.isfinite(X) else "small_gap"  # the exact root tends to it
            g = np.minimum(glass_transition_gap(mu, a, v0f, X, p_gt, form, p_atm), x0)
            candidates.append((GLASS, g))
        if cfg["elastic"]:
            C = 6.0 * np.pi * elastic_parameter(cfg["E"], cfg["nu"]) * mu * a**1.5 / np.sqrt(2.0)
            candidates.append((ELASTO, np.minimum((C * v0f) ** 0.4, x0)))
        candidates = [(c, np.where(v_all(g) > 0.0, g, np.nan)) for c, g in candidates]
    else:
        if p_gt is not None:
            dp = float(p_gt) - p_atm
            c3 = 3.0 * mu * a
            if cfg["x_gt_form"] == "exact":
                def hhp(x, sel):
                    v, dv = v_of(x, sel), dv_of(x, sel)
                    return (dp * x * x - c3 * v * (1.0 - x * x * inv_X2),
                            2.0 * x * (dp + c3 * v * inv_X2) - c3 * dv * (1.0 - x * x * inv_X2))

                def hpd(x, sel):
                    v, dv, ddv = lub(x, sel)
                    s = 1.0 - x * x * inv_X2
                    return (2.0 * x * (dp + c3 * v * inv_X2) - c3 * dv * s,
                            2.0 * (dp + c3 * v * inv_X2) + 4.0 * x * c3 * dv * inv_X2 - c3 * ddv * s)
            else:
                def hhp(x, sel):
                    return dp * x * x - c3 * v_of(x, sel), 2.0 * dp * x - c3 * dv_of(x, sel)

                def hpd(x, sel):
                    _, dv, ddv = lub(x, sel)
                    return 2.0 * dp * x - c3 * dv, 2.0 * dp - c3 * ddv
            candidates.append((GLASS, _convex_largest_root(
                hhp, hpd, x0, n, bisect, lambda sel: np.sqrt(c3 * Kf[sel] / (2.0 * dp)))))
        if cfg["elastic"]:
            C = 6.0 * np.pi * elastic_parameter(cfg["E"], cfg["nu"]) * mu * a**1.5 / np.sqrt(2.0)

            def hhr(x, sel):
                return x**2.5 - C * v_of(x, sel), 2.5 * x**1.5 - C * dv_of(x, sel)

            def hpdr(x, sel):
                _, dv, ddv = lub(x, sel)
                return 2.5 * x**1.5 - C * dv, 3.75 * np.sqrt(x) - C * ddv
            candidates.append((ELASTO, _convex_largest_root(
                hhr, hpdr, x0, n, bisect, lambda sel: (C * Kf[sel] / 2.5) ** 0.4)))
    # roughness: reached with v > 0
    xb_ok = v_all(min(x_b, x0)) > 0.0
    candidates.append((ROUGH, np.where(xb_ok, min(x_b, x0), np.nan)))

    x_reb = np.full(n, np.nan)
    crit = np.zeros(n, dtype=int)
    for code, gap in candidates:  # the largest valid gap is met first on approach
        take = np.isfinite(gap) & ~(gap <= x_reb)
        x_reb = np.where(take, gap, x_reb)
        crit = np.where(take, code, crit)
    rebounds = np.isfinite(x_reb)
    xr_safe = np.where(rebounds, x_reb, x0)
    v_reb = np.where(rebounds, v_all(xr_safe), np.nan)

    u = cfg["e_dry"] * np.where(rebounds, v_reb, 0.0)
    x_end = min(cfg["x_f"], X)
    if cfg["outbound"] and cfg["p_cav"] > -np.inf and np.isfinite(X):
        # the tensile limit of the film (docs/physics.md section 4.10): C = 2 pi a dp/m = K dp/(3 mu a)
        cap_per_mass = Kf * (p_atm - cfg["p_cav"]) / (3.0 * mu * a)
        u_f = np.where(rebounds, capped_rebound_speed(u, xr_safe, x_end, X, Kf, cap_per_mass), 0.0)
        return x_reb, crit, v_reb, u_f
    if cfg["outbound"]:
        loss = Kf * np.where(x_end > xr_safe, lubrication_integral(xr_safe, np.maximum(x_end, xr_safe), X), 0.0)
    else:
        loss = 0.0
    u_f = np.where(rebounds, u - loss, 0.0)
    return x_reb, crit, v_reb, u_f


def inverse_criteria(cfg) -> list | None:
    """(code, :class:`~stokes_cradle.forces.wet_normal_inverse.InverseCriterion`) of every
    speed-dependent criterion when all speeds share one K and the criteria use the current
    v_n (else None: the per-speed Newton of :func:`_convex_largest_root`).  Glass
    transition: G = dp x^2 / (3 mu a (1 - x^2/X^2)) + K I (the exact root; without the
    bracket, small gap); elastohydrodynamic: G = x^(5/2)/C + K I (forces/wet_normal_inverse.py)."""
    K = cfg.get("K_one")
    if K is None or cfg["rebound_speed"] != "current":
        return None
    mu, a, x0, X = cfg["mu"], cfg["a"], cfg["x0"], cfg["X"]
    out = []
    if cfg["p_gt"] is not None:
        dp = float(cfg["p_gt"]) - cfg["p_atm"]
        kind = "glass_exact" if cfg["x_gt_form"] == "exact" and np.isfinite(X) else "glass_small"
        out.append((GLASS, inverse_criterion(kind, dp / (3.0 * mu * a), K, x0, X)))
    if cfg["elastic"]:
        C = 6.0 * np.pi * elastic_parameter(cfg["E"], cfg["nu"]) * mu * a**1.5 / np.sqrt(2.0)
        out.append((ELASTO, inverse_criterion("elastic", float(1.0 / C), K, x0, X)))
    return out


def _outcome(v0f, Kf, shape, x_reb, crit, v_reb, u_f) -> WetNormalOutcome:
    rebounds = np.isfinite(x_reb)
    bounce = rebounds & (u_f > 0.0)
    e_w = np.where(bounce, u_f / v0f, 0.0)
    St = v0f / Kf
    r = lambda arr: np.asarray(arr).reshape(shape)  # noqa: E731
    return WetNormalOutcome(
        v0=r(v0f), bounce=r(bounce), e_w=r(e_w), x_rebound=r(x_reb), v_rebound=r(v_reb),
        criterion=r(crit), stuck_on_approach=r(~rebounds), St=r(St), u_f=r(u_f),
    )


def ennis_critical_stokes(x0, x_b):
    """St_c = ln(x0/x_b): the simplest closed form (Ennis-type, ch. 3.5/5.4.4, docs/physics.md
    section 3 [fix: eq. 3.15 is garbled]) - rebound only at x_b, no outbound loss, immersed
    (x_max -> inf)."""
    return np.log(x0 / x_b)


def ennis_restitution(St, x0, x_b, e_dry):
    """e_w = e_dry (1 - St_c/St) for St > St_c, else 0 (stick), St_c = ln(x0/x_b)."""
    St = np.asarray(St, dtype=float)
    return np.where(St > ennis_critical_stokes(x0, x_b), e_dry * (1.0 - ennis_critical_stokes(x0, x_b) / St), 0.0)


def critical_speed(*, v_lo=1e-6, v_hi=10.0, rel_tol=1e-10, points=65, **params):
    """Smallest impact speed v* (m/s) at which the pair bounces (the critical Stokes number
    times K), by multisection on the closed form: each pass evaluates ``points`` speeds
    (log-spaced in the first pass, then linear) and keeps the cell where the outcome turns
    from stick to bounce.  ``params`` are the keyword arguments of
    :func:`wet_normal_collision` (scalar ``m``).  Assumes one stick -> bounce transition
    in [v_lo, v_hi] (true for the normal pair: a faster pair reaches a smaller gap with more
    speed left); returns NaN if it bounces at v_lo or never bounces by v_hi.  The answer is
    kept per parameter set (scalars; the last 64), so a second call for the same pair is free.
    """
    params.update(v_lo=v_lo, v_hi=v_hi, rel_tol=rel_tol, points=points)
    try:
        key = tuple(sorted(params.items()))
        hash(key)
    except TypeError:  # an array parameter: not kept
        return _critical_speed(**params)
    return _critical_speed_kept(key)


@functools.lru_cache(maxsize=64)
def _critical_speed_kept(key: tuple) -> float:
    return _critical_speed(**dict(key))


def _critical_speed(*, v_lo, v_hi, rel_tol, points, **params) -> float:
    """The multisection of :func:`critical_speed`."""
    grid = np.geomspace(v_lo, v_hi, points)
    for n in range(64):
        b = wet_normal_collision(grid, **params).bounce
        if n == 0 and (b[0] or not b[-1]):
            return float("nan")
        k = max(int(np.argmax(b)), 1)  # first bounce
        lo, hi = grid[k - 1], grid[k]
        if hi - lo <= rel_tol * hi:
            return float(0.5 * (lo + hi))
        grid = np.linspace(lo, hi, points)
    return float(0.5 * (grid[0] + grid[-1]))


def critical_stokes(**params):
    """St* = m v* / (6 pi mu a^2): :func:`critical_speed` in Stokes-number terms."""
    v_star = critical_speed(**params)
    return float(v_star / velocity_change_scale(params["mu"], params["a"], params["m"]))
