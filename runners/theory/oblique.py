"""Reduced-order theory of an oblique wet collision of two equal spheres, on pendulum
strings (``oblique-pendulum``, ch. 5 and 6.3) or free with a capillary bridge
(``oblique-free``, ch. 6.4).  docs/physics.md section 6.

State (x, v_n, beta, omega, xi): surface gap, approach speed (positive closing), doublet
rotation angle, doublet spin, sphere spin.  With d the centre distance:

    dx/dt     = -v_n
    m dv_n/dt = -F_L(x, v_n) + F_Sn(beta) + F_c(x) - f_M m d omega^2          (eq. 5.9)
    dbeta/dt  = omega                                                        (eq. 5.10)
    m d domega/dt = F_t + F_St(beta) + 2 f_M m v_n omega                     (eq. 5.11)
    (16/5) m a^2 dxi/dt = -lever F_t                                         (eq. 5.12)

F_L = 6 pi mu a^2 v_n/x (1 - x/x0)^2 (eq. 5.4, zero beyond x0), F_t = -8 pi mu a^2
ln(2a/x_log) (omega - xi) (Table 6.1), F_Sn, F_St eqs 5.6-5.7 (:mod:`stokes_cradle.forces.strings`),
F_c the Mikami bridge (Table 6.1, corrected, :mod:`stokes_cradle.forces.capillary`).

Geometry (our choice, documented): ``geometry='exact'`` (default) uses the true centre
distance d = 4a + x in the centrifugal term and the rotational inertia, and applies the
film's tangential force at the gap mid-plane (lever d/2 on each sphere).  Then, with no
strings, the total angular momentum m d^2 omega + (32/5) m a^2 xi - i.e. the doublet
inertia m a^2[(x/a + 4)^2 + 32/5] of ch. 6.5 once xi = omega - is conserved exactly and the
energy balance closes (kinetic energy changes only by lubrication dissipation and the
capillary work); this is what makes e_n > 1 possible (ch. 6.5).  ``geometry='contact'``
is the source's printed form, d = 4a and lever 2a (eqs 5.9-5.12), which conserves both
only to O(x/a).  f_M = 1 (first principles).

``published_factors`` (a clearly labelled *reproduction* option, not first principles):
f_M = 2 (sphere mass M = 2m in the centrifugal and Coriolis terms), the printed capillary
prefactor 4 pi a sigma, and the printed contact geometry.  docs/physics.md section 11 explains why this is probably what the source's code did; it reproduces the
published St*(theta0) and Ce*.

Start: x = x0, v_n = v0 cos(theta0), omega = v0 sin(theta0)/d0, xi = 0.  Rebound at the
largest of x_gt (current v_n, ``x_gt_form``), x_r (if ``elastohydro``) and x_b: v_n ->
-e_dry v_n (section 3).  Stop: separated when x reaches x_sep on the way out (x0 on
strings, the rupture distance 2a V*^(1/3) free); stuck when the pair is arrested
(|v_n| <= arrest_fraction * v_n0 while the non-viscous forces hold it together, i.e. the
"v_n and its rate reach zero" rule of ch. 5.4.3), when beta reaches 180 deg (strings
cross) or when omega reverses.  Outcomes: S (stick), SRS (separate without any rebound
criterion met: centrifugal), B (separate after a rebound).

Other [open] choices made here: the tangential slip is u_t = 4a (omega - xi), zero for
rigid rotation of the doublet (an engine reading the contact-point velocities sees
d omega - 4a xi, which differs by x omega); F_t acts for every gap below x_sep (it keeps the
dumbbell locked while the bridge stretches, as ch. 6.5's inertia argument needs), while
F_L acts inside x0 only; theta_R (eq. 5.16) is the rotation up to the stop (to the bridge
rupture, in the free case); the 180 deg rule applies only with strings; lab velocities
keep the centre of mass at v_imp/2 along x (the string forces on the two spheres cancel
and the reduced model does not follow the pair's swing as a whole).

Two integrators: ``solve_ivp`` (LSODA with event location; the reference) and a
vectorised exponential-midpoint integrator (:func:`simulate_batch`) that runs many
collisions at once, with the stiff lubrication decay and the tangential spin-up treated
exactly over each step and a per-lane adaptive step.  Threshold searches
(:func:`critical_stokes`, :func:`critical_centrifugal`) bisect with the batch integrator
over all angles at once.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from stokes_cradle.forces import capillary
from stokes_cradle.forces.capillary import bridge_force
from stokes_cradle.forces.lubrication import normal_resistance, tangential_resistance
from stokes_cradle.forces.rebound import elastohydrodynamic_gap, glass_transition_gap
from stokes_cradle.forces.numbers import capillary_number, centrifugal_number, doublet_spin, reynolds_number, stokes_number
from stokes_cradle.forces.strings import G, string_forces
from stokes_cradle.runners.result import RunResult
from stokes_cradle.scenes.params import ParameterError


def solve_ivp(*args, **kwargs):
    """:func:`scipy.integrate.solve_ivp`, imported on first use: scipy.integrate costs
    0.5-0.8 s of import that a run which never integrates should not pay (issue 12)."""
    from scipy.integrate import solve_ivp as _solve_ivp

    return _solve_ivp(*args, **kwargs)


OUTCOMES = {0: "running", 1: "S", 2: "SRS", 3: "B", 4: "undecided"}
_S, _SRS, _B, _UND = 1, 2, 3, 4


@dataclass(frozen=True)
class ObliqueParams:
    """Physical and model inputs of the reduced oblique theory (SI).  Build with
    :meth:`from_spec`; vary with :meth:`replace` (e.g. double m alone for Ce* sensitivity).

    a, m: reduced radius (m) and mass (kg); mu (Pa s); x0: film thickness = film end x_max
    (m); x_b (m); p_gt (Pa); e_dry (-); E, nu: for x_r (None = criterion off); strings:
    string tension on; l (m), g (m/s^2); capillary: bridge on; sigma (N/m); volume_star
    (-); contact_angle (rad); x_sep: separation gap (m); rho_l (kg/m^3); x_gt_form,
    tangential_gap ('frozen'/'instantaneous'), published_factors, geometry
    ('exact'/'contact'), tangential (False switches F_t off: conservation checks only),
    arrest_fraction (-).
    """

    a: float
    m: float
    mu: float
    x0: float
    x_b: float
    p_gt: float
    e_dry: float
    E: float | None = None
    nu: float | None = None
    strings: bool = False
    l: float = 1.0
    g: float = G
    capillary: bool = False
    sigma: float = 0.02
    volume_star: float = 0.1
    contact_angle: float = 0.0
    x_sep: float | None = None
    rho_l: float = 970.0
    x_gt_form: str = "exact"
    tangential_gap: str = "frozen"
    published_factors: bool = False
    geometry: str = "exact"
    tangential: bool = True
    arrest_fraction: float = 0.01
    scene: str = "oblique-pendulum"

    def replace(self, **changes) -> "ObliqueParams":
        return dataclasses.replace(self, **changes)

    @property
    def separation_gap(self) -> float:
        """x_sep (m): x0 with strings/no bridge; the rupture distance with a bridge."""
        if self.x_sep is not None:
            return self.x_sep
        if self.capillary:
            return float(capillary.rupture_distance(self.a, self.volume_star))
        return self.x0

    @property
    def exact(self) -> bool:
        return self.geometry == "exact" and not self.published_factors

    @property
    def mass_factor(self) -> float:
        """f_M: 2 (sphere mass) with published_factors, else 1."""
        return 2.0 if self.published_factors else 1.0

    @classmethod
    def from_spec(cls, spec, **overrides) -> "ObliqueParams":
        """Read an ``oblique-pendulum`` or ``oblique-free`` :class:`SceneSpec`."""
        if spec.scene not in ("oblique-pendulum", "oblique-free"):
            raise ParameterError(
                f"parameter scene={spec.scene!r} is not allowed: expected one of oblique-pendulum, oblique-free"
            )
        free = spec.scene == "oblique-free"
        mat = spec.material
        eh = bool(spec.get("elastohydro", False))
        kw = dict(
            a=spec.a, m=spec.m, mu=float(spec["mu"]), x0=float(spec["x0"]), x_b=float(spec["x_b"]),
            p_gt=float(spec["p_gt"]), e_dry=spec.e_dry,
            E=mat.E if eh else None, nu=mat.nu if eh else None,
            strings=(not free) and bool(spec.get("strings", True)),
            l=float(spec.get("string_length") or 1.0),
            capillary=free, sigma=float(spec["sigma"]),
            volume_star=float(spec.get("bridge_volume") or 0.1),
            contact_angle=math.radians(float(spec.get("contact_angle") or 0.0)),
            rho_l=float(spec["rho_l"]), x_gt_form=spec["x_gt_form"],
            tangential_gap=spec["tangential_gap"], published_factors=bool(spec["published_factors"]),
            geometry=spec.get("geometry") or "exact",
            arrest_fraction=float(spec["arrest_fraction"]), scene=spec.scene,
        )
        kw.update(overrides)
        return cls(**kw)


def _as_params(spec_or_params, **overrides) -> ObliqueParams:
    if isinstance(spec_or_params, ObliqueParams):
        return spec_or_params.replace(**overrides) if overrides else spec_or_params
    return ObliqueParams.from_spec(spec_or_params, **overrides)


def speed_from_normal_stokes(p: ObliqueParams, St_n, theta0_rad):
    """v0 = St_n 6 pi mu a^2 / (m cos(theta0)) (m/s), eq. 5.1."""
    return np.asarray(St_n) * 6.0 * np.pi * p.mu * p.a**2 / (p.m * np.cos(theta0_rad))


def speed_from_centrifugal(p: ObliqueParams, Ce, theta0_rad):
    """v0 from Ce = m w0^2/sigma, w0 = v0 sin(theta0)/(4a) (eq. 6.1) (m/s)."""
    return 4.0 * p.a * np.sqrt(np.asarray(Ce) * p.sigma / p.m) / np.sin(theta0_rad)


# --------------------------------------------------------------------------------------
# Force model (vectorised over lanes; also used with 0-d arrays by the reference path)
# --------------------------------------------------------------------------------------
class _Model:
    """Constants and the force evaluation shared by both integrators; every force comes
    from the pure kernels in ``forces/`` (lubrication, rebound, capillary, strings)."""

    def __init__(self, p: ObliqueParams):
        self.p = p
        self.fM = p.mass_factor
        self.exact = p.exact
        self.Is = 16.0 / 5.0 * p.m * p.a**2  # sphere inertia (2/5) M R^2, M = 2m, R = 2a
        self.ct4_frozen = 4.0 * p.a * float(tangential_resistance(p.mu, p.a, p.x0))
        self.x_sep = p.separation_gap

    def d(self, x):
        """Centre distance: 4a + x (exact) or 4a (the source's contact geometry)."""
        return 4.0 * self.p.a + x if self.exact else 4.0 * self.p.a + 0.0 * x

    def resistance(self, x):
        """k = c(x)/m (1/s), eq. 5.4 coefficient, zero beyond x0 (stokes_cradle.forces.lubrication)."""
        return normal_resistance(self.p.mu, self.p.a, x, self.p.x0) / self.p.m

    def attraction(self, x, beta):
        """(F_Sn + F_c)/m (m/s^2) and F_St (N)."""
        p = self.p
        acc = 0.0 * x
        Fst = 0.0 * x
        if p.strings:
            Fsn, Fst = string_forces(beta, p.m, p.a, p.l, p.g)
            acc = acc + Fsn / p.m
        if p.capillary:
            acc = acc + bridge_force(x, p.a, p.sigma, p.volume_star, p.contact_angle,
                                     published=p.published_factors) / p.m
        return acc, Fst

    def tangential_coef(self, x):
        """ct4 = 4a * 2 pi mu a ln(2a/x_log) (N s): F_t = -ct4 (omega - xi) (Table 6.1)."""
        p = self.p
        if not p.tangential:
            return 0.0 * x
        if p.tangential_gap == "instantaneous":
            return 4.0 * p.a * tangential_resistance(p.mu, p.a, np.clip(x, 1e-12, None))
        return self.ct4_frozen + 0.0 * x

    def rebound_gap(self, v):
        """Largest of x_gt(v), x_r(v) (if E, nu), x_b with the current approach speed (m)."""
        p = self.p
        out = np.maximum(glass_transition_gap(p.mu, p.a, v, p.x0, p.p_gt, p.x_gt_form), p.x_b)
        if p.E is not None and p.nu is not None:
            out = np.maximum(out, elastohydrodynamic_gap(p.mu, p.a, v, p.E, p.nu))
        return out

    def coefficients(self, x, v, beta, om, xi):
        """Split of the right-hand side used by the exponential integrator:
        dv/dt = -k v + g;  A domega/dt = -ct4 s + Fslow;  B dxi/dt = ct4 s, s = omega - xi.
        Returns k, g, A = m d, B = I_s/lever, ct4, Fslow."""
        p = self.p
        d = self.d(x)
        k = self.resistance(x)
        acc, Fst = self.attraction(x, beta)
        g = acc - self.fM * d * om * om
        A = p.m * d
        lever = 0.5 * d if self.exact else 2.0 * p.a
        B = self.Is / lever
        ct4 = self.tangential_coef(x)
        Fslow = Fst + 2.0 * self.fM * p.m * v * om
        return k, g, A, B, ct4, Fslow

    def rhs(self, t, y):
        x, v, beta, om, xi = y
        k, g, A, B, ct4, Fslow = self.coefficients(x, v, beta, om, xi)
        s = om - xi
        return [-v, -k * v + g, om, (-ct4 * s + Fslow) / A, ct4 * s / B]


# --------------------------------------------------------------------------------------
# Reference path: scipy solve_ivp with event location
# --------------------------------------------------------------------------------------
def integrate_ivp(p: ObliqueParams, v0: float, theta0_rad: float, *, rtol=1e-8, t_max=None,
                  method="LSODA", dense=False):
    """One collision with ``solve_ivp`` (the reference).  Returns a dict with outcome,
    final state (x, v_n, beta, omega, xi), time, rebounds, events, nfev; with ``dense`` the
    solution segments too."""
    model = _Model(p)
    d0 = float(model.d(p.x0))
    vn0 = v0 * math.cos(theta0_rad)
    om0 = v0 * math.sin(theta0_rad) / d0
    y = np.array([p.x0, vn0, 0.0, om0, 0.0])
    t_max = _default_t_max(p, vn0, om0) if t_max is None else t_max
    atol = np.array([p.x0 * 1e-10, max(vn0, 1e-12) * 1e-10, 1e-10, max(om0, vn0 / d0) * 1e-10,
                     max(om0, vn0 / d0) * 1e-10])
    gscale = vn0**2 / p.x0
    fa = p.arrest_fraction

    def ev_rebound(t, y):
        return y[0] - float(model.rebound_gap(y[1]))
    ev_rebound.terminal, ev_rebound.direction = True, -1

    def ev_sep(t, y):
        return y[0] - model.x_sep
    ev_sep.terminal, ev_sep.direction = True, 1

    def ev_omega(t, y):
        return y[3] if om0 > 0 else 1.0
    ev_omega.terminal, ev_omega.direction = True, -1

    def ev_beta(t, y):
        return y[2] - math.pi if p.strings else -1.0
    ev_beta.terminal, ev_beta.direction = True, 1

    def ev_arrest(t, y):
        _, g, *_ = model.coefficients(*y)
        return max(abs(y[1]) / (fa * vn0) - 1.0, -float(g) / gscale)
    ev_arrest.terminal, ev_arrest.direction = True, -1

    events = [ev_rebound, ev_sep, ev_omega, ev_beta, ev_arrest]
    t0, nfev, rebounds, log, segments = 0.0, 0, 0, [], []
    outcome = _UND
    while True:
        if y[1] > 0 and y[0] <= float(model.rebound_gap(y[1])):
            # already inside the rebound gap (e.g. the small-gap x_gt exceeds x0 at high
            # speed): rebound at once, as the batch integrator does
            rebounds += 1
            log.append({"t": t0, "pair": "12", "event": "rebound", "x": y[0], "v_n": y[1]})
            y = y.copy()
            y[1] = -p.e_dry * y[1]
            continue
        sol = solve_ivp(model.rhs, (t0, t_max), y, method=method, rtol=rtol, atol=atol,
                        events=events, dense_output=dense)
        nfev += sol.nfev
        if dense:
            segments.append(sol.sol)
        hit = [i for i, te in enumerate(sol.t_events) if len(te)]
        if not hit:
            y, t0 = sol.y[:, -1], sol.t[-1]
            break
        i = min(hit, key=lambda j: sol.t_events[j][0])
        t0, y = sol.t_events[i][0], sol.y_events[i][0].copy()
        if i == 0:  # rebound criterion: v_n -> -e_dry v_n
            rebounds += 1
            log.append({"t": t0, "pair": "12", "event": "rebound", "x": y[0], "v_n": y[1]})
            y[1] = -p.e_dry * y[1]
            continue
        outcome = {1: (_B if rebounds else _SRS), 2: _S, 3: _S, 4: _S}[i]
        log.append({"t": t0, "pair": "12", "event": ["", "separated", "omega_reversed", "strings_crossed",
                                                     "arrested"][i]})
        break
    return {"outcome": outcome, "state": y, "t": t0, "rebounds": rebounds, "events": log,
            "nfev": nfev, "vn0": vn0, "om0": om0, "segments": segments}


def _default_t_max(p, vn0, om0):
    """Simulated-time cap (s): 10 string periods on strings, else 1e6 film crossing times."""
    if p.strings:
        return 20.0 * math.pi * math.sqrt(p.l / p.g)
    return 1e6 * p.x0 / max(vn0, 1e-12) + (1e3 / om0 if om0 > 0 else 0.0)


# --------------------------------------------------------------------------------------
# Fast path: vectorised exponential-midpoint integrator over many collisions
# --------------------------------------------------------------------------------------
def _phi1(z):
    z = np.asarray(z, dtype=float)
    small = z < 1e-6
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 - 0.5 * z, -np.expm1(-zs) / zs)


def _phi2(z):
    z = np.asarray(z, dtype=float)
    small = z < 1e-4
    zs = np.where(small, 1.0, z)
    return np.where(small, 0.5 - z / 6.0, (np.expm1(-zs) + zs) / (zs * zs))


def _advance(model, y0, coef, h, om_mid):
    """Advance lanes from y0 over h with frozen coefficients (exact for the frozen linear
    parts: lubrication decay of v_n and tangential spin-up)."""
    x, v, beta, om, xi = y0
    k, g, A, B, ct4, Fslow = coef
    kh = k * h
    r = g - k * v
    v1 = v + h * _phi1(kh) * r
    x1 = x - (h * v + h * h * _phi2(kh) * r)
    # tangential: zero mode z = A om + B xi driven by Fslow; slip s relaxes at kt
    s = om - xi
    kt = ct4 * (1.0 / A + 1.0 / B)
    s1 = s + h * _phi1(kt * h) * (Fslow / A - kt * s)
    z1 = A * om + B * xi + h * Fslow
    om1 = (z1 + B * s1) / (A + B)
    xi1 = om1 - s1
    beta1 = beta + h * om_mid
    return (x1, v1, beta1, om1, xi1)


def simulate_batch(p: ObliqueParams, v0, theta0_rad, *, eta=0.02, t_max=None, max_steps=400000,
                   return_state=False):
    """Run many collisions at once (arrays of v0 (m/s) and theta0 (rad), broadcast).

    Exponential midpoint rule with a per-lane adaptive step: x changes by at most a
    fraction ``eta`` per step, beta by at most ``eta`` rad, omega by at most ``eta`` of its
    initial value; lubrication decay and tangential spin-up are integrated exactly with
    frozen coefficients, so the step is not limited by their stiffness.  Events (rebound,
    separation, omega reversal) are located by linear interpolation inside the step.
    Returns a dict of arrays: outcome (codes of OUTCOMES), e_n, theta_R (rad), t, rebounds,
    steps (total), and with ``return_state`` the final (x, v_n, beta, omega, xi)."""
    model = _Model(p)
    v0, th = np.broadcast_arrays(np.asarray(v0, dtype=float), np.asarray(theta0_rad, dtype=float))
    shape = v0.shape
    v0, th = v0.ravel().copy(), th.ravel().copy()
    n = v0.size
    d0 = model.d(p.x0 + 0.0 * v0)
    vn0 = v0 * np.cos(th)
    om0 = v0 * np.sin(th) / d0
    y = [np.full(n, p.x0), vn0.copy(), np.zeros(n), om0.copy(), np.zeros(n)]
    t = np.zeros(n)
    outcome = np.zeros(n, dtype=int)
    rebounds = np.zeros(n, dtype=int)
    if t_max is None:
        t_max_arr = np.array([_default_t_max(p, a, b) for a, b in zip(vn0, om0)])
    else:
        t_max_arr = np.full(n, float(t_max))
    fa = p.arrest_fraction
    x_sep = model.x_sep
    strings = p.strings
    om_ref = np.where(om0 > 0, om0, 1.0)
    ia = np.arange(n)
    ya = [c[ia] for c in y]
    ta, vn0a, om0a, omrefa, tmaxa = t[ia], vn0[ia], om0[ia], om_ref[ia], t_max_arr[ia]
    reba = rebounds[ia]
    steps = 0
    for _ in range(max_steps):
        if ia.size == 0:
            break
        x, v, beta, om, xi = ya
        coef = model.coefficients(x, v, beta, om, xi)
        k, g, A, B, ct4, Fslow = coef
        # arrest: slow and held together by the non-viscous forces
        fin = np.zeros(ia.size, dtype=int)
        fin[(np.abs(v) <= fa * vn0a) & (g >= 0.0)] = _S
        # step size
        eps = 1e-300
        absg = np.abs(g) + eps
        hx_v = eta * x / (np.abs(v) + eps)
        hx_g = np.maximum(eta * x * k / absg, np.sqrt(2.0 * eta * x / absg))
        h = np.minimum(hx_v, hx_g)
        if strings:  # the string forces depend on beta: resolve it (nothing else does)
            h = np.minimum(h, 0.02 / (np.abs(om) + eps))
        om_rate = np.abs(Fslow) / (A + B) + eps
        h = np.minimum(h, eta * omrefa / om_rate)
        h = np.minimum(h, np.maximum(tmaxa - ta, 0.0) + 1e-300)
        # midpoint stage
        ym = _advance(model, ya, coef, 0.5 * h, om)
        coef_m = model.coefficients(*ym)
        y1 = list(_advance(model, ya, coef_m, h, ym[3]))
        t1 = ta + h
        steps += 1
        # events inside the step (linear interpolation for location)
        f0 = x - model.rebound_gap(v)
        f1 = y1[0] - model.rebound_gap(y1[1])
        reb = (v > 0) & (f1 <= 0.0) & (fin == 0)
        if reb.any():
            lam = np.clip(f0[reb] / (f0[reb] - f1[reb]), 0.0, 1.0)
            for j in range(5):
                y1[j][reb] = ya[j][reb] + lam * (y1[j][reb] - ya[j][reb])
            t1[reb] = ta[reb] + lam * h[reb]
            y1[1][reb] = -p.e_dry * y1[1][reb]
            reba = reba + reb
        sep = (y1[0] >= x_sep) & (y1[1] < 0) & (fin == 0) & ~reb
        if sep.any():
            lam = np.clip((x_sep - x[sep]) / (y1[0][sep] - x[sep]), 0.0, 1.0)
            for j in range(5):
                y1[j][sep] = ya[j][sep] + lam * (y1[j][sep] - ya[j][sep])
            t1[sep] = ta[sep] + lam * h[sep]
            fin[sep] = np.where(reba[sep] > 0, _B, _SRS)
        stick = (fin == 0) & (om0a > 0) & (y1[3] < 0)
        if strings:
            stick |= (fin == 0) & (y1[2] >= math.pi)
        fin[stick] = _S
        fin[(fin == 0) & (t1 >= tmaxa)] = _UND
        # arrested lanes keep the state at the start of the step
        arrested = fin == _S
        arrested &= ~stick
        for j in range(5):
            y1[j][arrested] = ya[j][arrested]
        t1[arrested] = ta[arrested]
        ya, ta = y1, t1
        done = fin > 0
        if done.any():
            idx = ia[done]
            for j in range(5):
                y[j][idx] = ya[j][done]
            t[idx] = ta[done]
            outcome[idx] = fin[done]
            rebounds[idx] = reba[done]
            keep = ~done
            ia = ia[keep]
            ya = [c[keep] for c in ya]
            ta, vn0a, om0a, omrefa, tmaxa, reba = ta[keep], vn0a[keep], om0a[keep], omrefa[keep], tmaxa[keep], reba[keep]
    if ia.size:  # out of steps
        for j in range(5):
            y[j][ia] = ya[j]
        t[ia] = ta
        outcome[ia] = _UND
        rebounds[ia] = reba
    separated = (outcome == _SRS) | (outcome == _B)
    e_n = np.where(separated, -y[1] / vn0, 0.0)
    out = {"outcome": outcome.reshape(shape), "e_n": e_n.reshape(shape), "theta_R": y[2].reshape(shape),
           "t": t.reshape(shape), "rebounds": rebounds.reshape(shape), "steps": steps}
    if return_state:
        out["state"] = [c.reshape(shape) for c in y]
    return out


# --------------------------------------------------------------------------------------
# Scene entry point
# --------------------------------------------------------------------------------------
def _lab_velocities(model, v_imp, theta0, state):
    """Per-sphere lab velocities (m/s, 3-vectors) from the doublet state: striker i along
    +x at v_imp before impact, target j at rest, n0 = (cos theta0, sin theta0, 0) from i to
    j.  The centre of mass keeps v_imp/2 along x (the string forces on the two spheres are
    equal and opposite; the reduced model does not follow the pair's swing as a whole)."""
    x, v, beta, om, xi = (float(s) for s in state)
    ang = theta0 + beta
    n = np.array([math.cos(ang), math.sin(ang), 0.0])
    tvec = np.array([-math.sin(ang), math.cos(ang), 0.0])
    w = -v * n + float(model.d(x)) * om * tvec  # u_j - u_i
    vcm = np.array([0.5 * v_imp, 0.0, 0.0])
    return (vcm - 0.5 * w).tolist(), (vcm + 0.5 * w).tolist(), n


def oblique_theory(spec, *, method="ivp", rtol=1e-8, eta=0.01, **param_overrides) -> RunResult:
    """Run the reduced oblique theory for an ``oblique-pendulum`` or ``oblique-free`` spec.

    method: 'ivp' (solve_ivp LSODA with events, the reference) or 'batch' (the vectorised
    exponential integrator with one lane).  ``param_overrides`` replace fields of
    :class:`ObliqueParams` (e.g. geometry='contact').  Restitution '12': e_n (eq. 5.15,
    0 when stuck) and theta_R_deg (eq. 5.16, the rotation at the stop; meaningful for SRS
    and B); velocities of sphere_1 (striker) and sphere_2 (target) at the stop; spins
    (rad/s about z) in extra.
    """
    t_wall = time.perf_counter()
    p = ObliqueParams.from_spec(spec, **param_overrides)
    model = _Model(p)
    v0 = spec.v_imp
    th = spec.theta0_rad
    if method == "ivp":
        r = integrate_ivp(p, v0, th, rtol=rtol)
        outcome, state, t_end, rebounds, events, steps = (r["outcome"], r["state"], r["t"], r["rebounds"],
                                                          r["events"], r["nfev"])
        vn0 = r["vn0"]
    elif method == "batch":
        r = simulate_batch(p, np.array([v0]), np.array([th]), eta=eta, return_state=True)
        outcome, t_end, rebounds = int(r["outcome"][0]), float(r["t"][0]), int(r["rebounds"][0])
        state = [c[0] for c in r["state"]]
        events, steps = [{"t": t_end, "pair": "12", "event": OUTCOMES[outcome]}], r["steps"]
        vn0 = v0 * math.cos(th)
    else:
        raise ParameterError(f"parameter method={method!r} is not allowed: expected one of ivp, batch")
    name = OUTCOMES[outcome]
    u1, u2, n_f = _lab_velocities(model, v0, th, state)
    separated = outcome in (_SRS, _B)
    e_n = -float(state[1]) / vn0 if separated else 0.0
    w0 = float(doublet_spin(v0, th, p.a))
    numbers = {
        "St_n": float(stokes_number(p.m, vn0, p.mu, p.a)),
        "St": float(stokes_number(p.m, v0, p.mu, p.a)),
        "Ca": float(capillary_number(p.mu, p.a, vn0, p.sigma, p.x0)),
        "Re": float(reynolds_number(p.rho_l, vn0, p.x0, p.mu)),
        "Ce": float(centrifugal_number(p.m, w0, p.sigma)),
    }
    return RunResult(
        scene=spec.scene, engine="theory", outcome=name if name != "undecided" else "undecided",
        params=dict(spec.values), preset=spec.preset, numbers=numbers,
        velocities={"sphere_1": u1, "sphere_2": u2},
        restitution={"12": {"e_n": e_n, "theta_R_deg": math.degrees(float(state[2]))}},
        events=events, interactions=list(spec.interactions), steps=int(steps), sim_time=float(t_end),
        wall_s=time.perf_counter() - t_wall,
        extra={"method": method, "rebounds": int(rebounds), "x_end": float(state[0]),
               "v_n_end": float(state[1]), "omega_end": float(state[3]), "xi_end": float(state[4]),
               "spins_z": [float(state[4]), float(state[4])], "n_final": n_f.tolist(),
               "geometry": "contact" if not p.exact else "exact",
               "published_factors": p.published_factors, "x_sep": model.x_sep},
    )


# --------------------------------------------------------------------------------------
# Threshold searches (vectorised bisection over angles)
# --------------------------------------------------------------------------------------
def _outcomes(p, v0, th, method, eta):
    if method == "batch":
        return simulate_batch(p, v0, th, eta=eta)["outcome"]
    if method == "ivp":
        v0, th = np.broadcast_arrays(np.asarray(v0, dtype=float), np.asarray(th, dtype=float))
        return np.array([integrate_ivp(p, float(a), float(b))["outcome"]
                         for a, b in zip(v0.ravel(), th.ravel())]).reshape(v0.shape)
    raise ParameterError(f"parameter method={method!r} is not allowed: expected one of ivp, batch")


def _separated(out):
    return (out == _SRS) | (out == _B)


def _bisect(p, theta0_deg, lo, hi, speed, steps, method, eta, upper=None):
    """Geometric bisection of the stick -> separate transition at each angle; NaN where
    [lo, hi] does not bracket it, or (with ``upper``) where the separating side's outcome
    at the end is not ``upper``."""
    th = np.radians(np.atleast_1d(np.asarray(theta0_deg, dtype=float)))
    lo = np.full(th.shape, float(lo))
    hi = np.full(th.shape, float(hi))
    ok = ~_separated(_outcomes(p, speed(p, lo, th), th, method, eta)) & _separated(
        _outcomes(p, speed(p, hi, th), th, method, eta))
    out_hi = None
    for _ in range(steps):
        mid = np.sqrt(lo * hi)
        out = _outcomes(p, speed(p, mid, th), th, method, eta)
        sep = _separated(out)
        hi = np.where(sep, mid, hi)
        lo = np.where(sep, lo, mid)
        out_hi = out if out_hi is None else np.where(sep, out, out_hi)
    if upper is not None:
        if out_hi is None:
            out_hi = _outcomes(p, speed(p, hi, th), th, method, eta)
        ok &= out_hi == upper
    return np.where(ok, np.sqrt(lo * hi), np.nan)


def critical_stokes(spec_or_params, theta0=0.0, *, lo=0.01, hi=10.0, steps=10, method="batch", eta=0.02,
                    **overrides):
    """St*(theta0): the smallest normal Stokes number St_n = m v0 cos(theta0)/(6 pi mu a^2)
    at which the pair separates (SRS or B) instead of sticking, by geometric bisection
    in [lo, hi] (resolution (hi/lo)^(2^-steps)).  theta0 in degrees, scalar or array
    (all angles bisected at once).  NaN where [lo, hi] does not bracket the transition.
    Head-on (theta0 = 0) this is St_n* (ch. 5.5.1, Fig. 6.2; Fig. 6.3 for the free pair)."""
    p = _as_params(spec_or_params, **overrides)
    res = _bisect(p, theta0, lo, hi, speed_from_normal_stokes, steps, method, eta)
    return float(res[0]) if np.ndim(theta0) == 0 else res


def critical_centrifugal(spec_or_params, theta0=60.0, *, lo=0.5, hi=50.0, steps=10, method="batch", eta=0.02,
                         **overrides):
    """Ce*(theta0) of the free pair (ch. 6.5, eq. 6.1, Fig. 6.3): the centrifugal number
    Ce = m w0^2/sigma, w0 = v0 sin(theta0)/(4a), above which an oblique collision with
    St_n < St_n* no longer sticks but separates by centrifugal force (S -> SRS), found by
    geometric bisection in [lo, hi] at fixed theta0 (degrees, scalar or array).  Use angles
    large enough that St_n at the transition is below St_n* (the source's inset of
    Fig. 6.3b: "only centrifugal forces facilitate rebound"); 45-75 deg for Fig. 6.3.
    NaN where the first separating outcome is a bounce (B): that boundary is St_n*, not
    Ce* (e.g. 45 deg with a doubled, where St_n* itself drops to 0.022)."""
    p = _as_params(spec_or_params, **overrides)
    res = _bisect(p, theta0, lo, hi, speed_from_centrifugal, steps, method, eta, upper=_SRS)
    return float(res[0]) if np.ndim(theta0) == 0 else res


def benchmark_collisions(spec_or_params, n=200, *, St_range=(0.1, 2.5), theta_range=(0.0, 70.0), seed=0,
                         eta=0.02, rtol=1e-8, n_ivp=None):
    """Collisions per second of the vectorised integrator (all ``n`` at once) against a
    plain per-point solve_ivp loop (over ``n_ivp`` of the same points, default all), in one
    run, with their agreement: dict(batch_per_s, ivp_per_s, speedup, outcome_agreement,
    max_abs_de_n)."""
    p = _as_params(spec_or_params)
    rng = np.random.default_rng(seed)
    St = rng.uniform(*St_range, n)
    th = np.radians(rng.uniform(*theta_range, n))
    v0 = speed_from_normal_stokes(p, St, th)
    t = time.perf_counter()
    b = simulate_batch(p, v0, th, eta=eta)
    t_b = time.perf_counter() - t
    n_ivp = n if n_ivp is None else n_ivp
    t = time.perf_counter()
    ref = [integrate_ivp(p, float(a), float(c), rtol=rtol) for a, c in zip(v0[:n_ivp], th[:n_ivp])]
    t_i = time.perf_counter() - t
    out_i = np.array([r["outcome"] for r in ref])
    e_i = np.array([-r["state"][1] / r["vn0"] if r["outcome"] in (_SRS, _B) else 0.0 for r in ref])
    same = out_i == b["outcome"][:n_ivp]
    return {"n": n, "batch_per_s": n / t_b, "ivp_per_s": n_ivp / t_i, "speedup": (n / t_b) / (n_ivp / t_i),
            "outcome_agreement": float(np.mean(same)),
            "max_abs_de_n": float(np.max(np.abs(e_i - b["e_n"][:n_ivp])[same])) if same.any() else float("nan")}
