"""The compiled loop's data layout on the Python side: ctypes mirrors of the structs of
cradle.h, and the packing of a run's pair models and runtimes into them and back
(docs/compiled-loop.md, "data layout").

Every derived constant the C code needs (6 pi mu a^2, 1/Mi + 1/Mj, the tangential range,
the dry laws' coefficients) is computed here from the Python objects, with the Python
loop's own expressions, so its rounding is the Python loop's.  :data:`LAYOUT` and the
struct sizes must match the library's (``cr_layout``, ``cr_sizeof_*``), else the loader
refuses it (an out-of-date build).
"""
from __future__ import annotations

import ctypes as C

from stokes_cradle.runners.rig.film import AGGLOMERATED, APPROACH, REBOUND, SEPARATED
from stokes_cradle.runners.rig.lubrication import _PI6

LAYOUT = 2
MAX_BODIES = 8
MAX_PAIRS = 8
LOG_PAIR = 7  # per pair in a log row: x, v_n, F_n, F_t, beta, omega, F_c

KINDS = {"wet": 0, "dry": 1, "hard": 2}
FILMS = (APPROACH, REBOUND, SEPARATED, AGGLOMERATED)
FILM_CODE = {f: k for k, f in enumerate(FILMS)}
CRITERIA = ("roughness", "glass_transition", "elastohydrodynamic")
CRIT_CODE = {c: k for k, c in enumerate(CRITERIA)}
#: dry law -> (code, the coefficients in cr_dry_force's order)
DRY_PARAMS = {
    "hertz": (0, ("k",)),
    "lsd": (1, ("kn", "gamma")),
    "kk": (2, ("k", "gamma2")),
    "lh": (3, ("k", "gamma")),
    "wbce": (4, ("kL", "kU")),
    "wbve": (5, ("kL", "S")),
    "thornton": (6, ("k", "xi_y", "F_y", "k_p")),
}
#: why the compiled loop handed back to Python (cradle.h)
REASONS = ("budget", "state", "gap", "event", "settled", "time", "steps", "unstable", "unsupported")

_I, _D = C.c_int32, C.c_double
_V3 = _D * 3


def _ints(*names):
    return [(n, _I) for n in names]


def _doubles(*names):
    return [(n, _D) for n in names]


class Pair(C.Structure):
    _fields_ = (_ints("i", "j", "kind", "law", "lubrication", "tangential", "tangential_frozen", "bridge",
                      "x_gt_exact", "elastic", "published_capillary", "history")
                + _doubles("Ri", "Rj", "Mi", "Mj", "Ii", "Ij", "a", "m", "e_dry", "mu", "x0", "x_f", "x_max", "p_gt",
                           "x_b", "E", "nu", "K", "sigma", "volume_star", "contact_angle", "x_rupture", "t_contact",
                           "x_range", "x_tangential", "inv_mass_sum", "c6")
                + [("lp", _D * 8)])


class Rt(C.Structure):
    _fields_ = (_ints("film", "engaged", "stuck", "bounced", "contact", "has_v_prev", "has_n_prev", "crit")
                + _doubles("x", "x_prev", "v_n", "v_prev", "g", "Fn_prev", "x_min", "x_reb", "F_n", "F_t", "F_c",
                           "beta", "omega", "omega0", "v_in")
                + [("n_prev", _V3)] + _doubles("dry_state", "dry_pending") + _ints("has_slip", "pad")
                + [("slip_us", _V3), ("slip_J", _V3)] + _doubles("slip_W", "slip_h") + [("Ft_i", _V3)])


class String(C.Structure):
    _fields_ = _ints("sphere", "pad") + _doubles("px", "py", "pz", "L", "k")


class State(C.Structure):
    _fields_ = [("t", _D), ("pos", _V3 * MAX_BODIES), ("vel", _V3 * MAX_BODIES), ("ang", _V3 * MAX_BODIES)]


#: offsets of a State seen as a flat array of doubles
STATE_DOUBLES = 1 + 9 * MAX_BODIES
POS0, VEL0, ANG0 = 1, 1 + 3 * MAX_BODIES, 1 + 6 * MAX_BODIES


class Kin(C.Structure):
    _fields_ = [("x", _D), ("n", _V3), ("v", _D), ("ut", _V3)]


class Run(C.Structure):
    _fields_ = (_ints("n_bodies", "n_pairs", "scene", "strings", "fixed", "coupled", "bridged", "logging",
                      "reason", "bad_pair", "scaled", "log_cap", "log_n", "n_strings")
                + _doubles("dt_fixed", "dt_coarse", "gap_fraction", "rebound_window", "landing_overshoot",
                           "film_steps", "rotation_step", "contact_steps", "hard_overlap", "dt_min",
                           "v_ref", "v_arrest", "arrest_g_tol", "e_max", "t_max", "settle_speed", "beta_stop")
                + [("max_steps", C.c_int64), ("steps", C.c_int64), ("dt_prev", _D),
                   ("halves", (_D * 2) * MAX_BODIES)]
                + _doubles("lu", "vu", "wu", "tu", "fu", "tqu", "t", "tm", "dt_cur", "dtm", "t_expected", "dt_failed")
                + [("m", C.c_void_p), ("d", C.c_void_p), ("mj_step", C.c_void_p),
                   ("pair", Pair * MAX_PAIRS), ("rt", Rt * MAX_PAIRS), ("st", State), ("kin", Kin * MAX_PAIRS),
                   ("forces", _D * (6 * MAX_BODIES)), ("pb_strings", String * (2 * MAX_BODIES)),
                   ("applied", _D * (6 * MAX_BODIES)), ("dt", _D), ("log_rows", C.POINTER(_D))])


def sizes() -> dict:
    """Struct sizes on this side (the loader compares them with the library's)."""
    return {"run": C.sizeof(Run), "pair": C.sizeof(Pair), "rt": C.sizeof(Rt), "state": C.sizeof(State)}


def supported(models) -> str | None:
    """Why the compiled loop cannot take these pairs, or None."""
    if len(models) > MAX_PAIRS:
        return f"{len(models)} pairs (the compiled loop takes up to {MAX_PAIRS})"
    for pm in models:
        if pm.kind not in KINDS:
            return f"pair kind {pm.kind!r}"
        if pm.kind == "dry" and pm.law not in DRY_PARAMS:
            return f"dry law {pm.law!r}"
    return None


def pack_pair(pm, law) -> Pair:
    """cr_pair of a PairModel (``law``: its DryLaw or None)."""
    p = Pair()
    p.i, p.j, p.kind = pm.i, pm.j, KINDS[pm.kind]
    p.lubrication, p.tangential, p.bridge = bool(pm.lubrication), bool(pm.tangential), bool(pm.bridge)
    p.tangential_frozen = pm.tangential_gap == "frozen"
    p.x_gt_exact = pm.x_gt_form == "exact"
    p.elastic = pm.E is not None
    p.published_capillary = bool(pm.published_capillary)
    for name in ("Ri", "Rj", "Mi", "Mj", "Ii", "Ij", "a", "m", "e_dry", "mu", "x0", "x_f", "x_max", "p_gt", "x_b", "K",
                 "sigma", "volume_star", "contact_angle", "x_rupture", "t_contact", "x_range"):
        setattr(p, name, float(getattr(pm, name)))
    p.E = float(pm.E) if pm.E is not None else 0.0
    p.nu = float(pm.nu) if pm.nu is not None else 0.0
    p.x_tangential = pm.x_tangential
    p.inv_mass_sum = pm.inv_mass_sum
    p.c6 = _PI6 * pm.mu * pm.a * pm.a  # as PairPhysics._lub_pairs
    p.law = -1
    p.history = 0
    if pm.kind == "dry":
        code, names = DRY_PARAMS[pm.law]
        p.law = code
        p.history = bool(law.history)
        for k, name in enumerate(names):
            p.lp[k] = float(pm.law_params[name])
    return p


def _v3(dst, src) -> None:
    dst[0], dst[1], dst[2] = src


def pack_rt(rt, c: Rt) -> None:
    """PairRuntime -> cr_rt (the fields the quiet step reads or writes)."""
    c.film = FILM_CODE[rt.film]
    c.engaged, c.stuck, c.bounced, c.contact = rt.engaged, rt.stuck, rt.bounced, rt.contact
    c.has_v_prev = rt.v_prev is not None
    c.v_prev = rt.v_prev if rt.v_prev is not None else 0.0
    c.has_n_prev = rt.n_prev is not None
    if rt.n_prev is not None:
        _v3(c.n_prev, rt.n_prev)
    c.crit = CRIT_CODE.get(rt.criterion, -1)
    c.x, c.x_prev, c.v_n, c.g, c.Fn_prev, c.x_min, c.x_reb = rt.x, rt.x_prev, rt.v_n, rt.g, rt.Fn_prev, rt.x_min, rt.x_reb
    c.F_n, c.F_t, c.F_c, c.beta, c.omega, c.omega0, c.v_in = rt.F_n, rt.F_t, rt.F_c, rt.beta, rt.omega, rt.omega0, rt.v_in
    c.dry_state = rt.dry_state[0] if rt.dry_state else 0.0
    c.dry_pending = rt.dry_pending[0] if rt.dry_pending else 0.0
    slip = rt.slip
    c.has_slip = slip is not None
    if slip is not None:  # (u_s, impulse on i, W, dt) of the last tangential step
        _v3(c.slip_us, slip[0])
        _v3(c.slip_J, slip[1])
        c.slip_W, c.slip_h = slip[2], slip[3]
    _v3(c.Ft_i, rt.Ft_i)


def unpack_rt(c: Rt, rt, history: bool, tangential: bool) -> None:
    """cr_rt -> PairRuntime (the fields the quiet step may have written)."""
    rt.film = FILMS[c.film]
    if c.crit >= 0:
        rt.criterion = CRITERIA[c.crit]
    rt.x, rt.x_prev, rt.v_n, rt.g, rt.Fn_prev, rt.x_min, rt.x_reb = c.x, c.x_prev, c.v_n, c.g, c.Fn_prev, c.x_min, c.x_reb
    rt.F_n, rt.F_t, rt.F_c, rt.beta, rt.omega = c.F_n, c.F_t, c.F_c, c.beta, c.omega
    rt.v_prev = c.v_prev if c.has_v_prev else None
    if c.has_n_prev:
        rt.n_prev = (c.n_prev[0], c.n_prev[1], c.n_prev[2])
    if tangential:
        rt.slip = (((c.slip_us[0], c.slip_us[1], c.slip_us[2]), (c.slip_J[0], c.slip_J[1], c.slip_J[2]), c.slip_W,
                    c.slip_h) if c.has_slip else None)
        rt.Ft_i = (c.Ft_i[0], c.Ft_i[1], c.Ft_i[2])
    if history:
        rt.dry_state, rt.dry_pending = (c.dry_state,), (c.dry_pending,)
