"""The compiled loop's data layout on the Python side: ctypes mirrors of the structs of
cradle.h, and the packing of a run's pair models and runtimes into them and back
(docs/compiled-loop.md, "data layout").

Every derived constant the C code needs (6 pi mu a^2, 1/Mi + 1/Mj, the tangential range,
the dry laws' coefficients, the turning pair's constants) is computed here from the Python
objects, with the Python loop's own expressions, so its rounding is the Python loop's.
A pair's runtime (``cr_rt``) is all doubles, so it is packed with one slice assignment and
read back with one slice (:func:`pack_rt`, :func:`unpack_rt`).  :data:`LAYOUT` and the
struct sizes must match the library's (``cr_layout``, ``cr_sizeof_*``), else the loader
refuses it (an out-of-date build).
"""
from __future__ import annotations

import math

import ctypes as C

from stokes_cradle.runners.rig.film import AGGLOMERATED, APPROACH, REBOUND, SEPARATED
from stokes_cradle.runners.rig.lubrication import SIX_PI

LAYOUT = 5
MAX_BODIES = 8
MAX_PAIRS = 8
MAX_GUARDS = 3 * MAX_PAIRS
MAX_CACHE = 8
LOG_PAIR = 7  # per pair in a log row: x, v_n, F_n, F_t, beta, omega, F_c
EV_CAP, EV_DOUBLES = 64, 16  # events fired in C per advance, doubles per event (cradle.h CR_EV_*)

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
REASONS = ("budget", "state", "gap", "event", "settled", "time", "steps", "unstable", "unsupported", "crossed")
BUDGET, UNSTABLE = 0, 7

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
                + [("lp", _D * 8)]
                + _doubles("dry_scale", "touch_band", "tp_Rs", "tp_m", "tp_Mi", "tp_Mj", "tp_fi", "tp_fj", "tp_K",
                           "tp_X", "tp_x_f", "tp_bA", "tp_bB", "tp_bC", "tp_bpref", "tp_x_rup")
                + _ints("tp_bridge", "lub_index"))


#: cr_rt, field by field (all doubles; (name, width))
RT_FIELDS = (
    ("film", 1), ("engaged", 1), ("stuck", 1), ("bounced", 1), ("contact", 1),
    ("has_v_prev", 1), ("v_prev", 1), ("has_n_prev", 1), ("n_prev", 3), ("crit", 1),
    ("x", 1), ("x_prev", 1), ("v_n", 1), ("g", 1), ("Fn_prev", 1), ("x_min", 1), ("x_reb", 1),
    ("F_n", 1), ("F_t", 1), ("F_c", 1), ("beta", 1), ("omega", 1), ("omega0", 1), ("v_in", 1),
    ("dry_state", 1), ("dry_pending", 1),
    ("has_slip", 1), ("slip_us", 3), ("slip_J", 3), ("slip_W", 1), ("slip_h", 1), ("Ft_i", 3),
    ("has_x_half", 1), ("x_half", 1), ("has_x_half_pending", 1), ("x_half_pending", 1), ("lag", 1), ("J_half", 1),
    ("has_n_half", 1), ("n_half", 3),
    ("dry_on", 1), ("dry_on_pending", 1), ("out_pending", 1), ("has_t_rest", 1), ("t_rest", 1),
    ("has_a_ext", 1), ("a_ext", 3), ("a_ext_h", 1),
    ("has_cross_next", 1), ("cross_next", 14),
)
RT_DOUBLES = sum(w for _, w in RT_FIELDS)


class Rt(C.Structure):
    _fields_ = [(name, _D if w == 1 else _D * w) for name, w in RT_FIELDS]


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
                      "reason", "bad_pair", "scaled", "log_cap", "log_n", "n_strings", "spins", "n_lub",
                      "coast_on", "coast_usable", "head_on_checked", "head_on_valid", "s_hold", "n_cache", "n_guards",
                      "n_rot", "n_set", "coasting", "has_snap", "resume")
                + [("set_body", _I * (2 * MAX_PAIRS)), ("cache_mask", _I * MAX_CACHE), ("guard_k", _I * MAX_GUARDS),
                   ("guard_kind", _I * MAX_GUARDS), ("rot", _I * MAX_PAIRS)]
                + _doubles("dt_fixed", "dt_coarse", "gap_fraction", "rebound_window", "landing_overshoot",
                           "film_steps", "rotation_step", "contact_steps", "hard_overlap", "dt_min",
                           "v_ref", "v_arrest", "arrest_g_tol", "ev_tol", "rebound_tolerance",
                           "e_max", "t_max", "settle_speed", "beta_stop")
                + [("max_steps", C.c_int64), ("steps", C.c_int64), ("dt_prev", _D), ("dt_accepted", _D),
                   ("halves", (_D * 2) * MAX_BODIES), ("head_on_A", _D * (MAX_PAIRS * MAX_PAIRS)),
                   ("cache_A", (_D * 4) * MAX_CACHE), ("guard_sc", _D * MAX_GUARDS), ("guard_c", _D * MAX_GUARDS)]
                + _doubles("lu", "vu", "wu", "tu", "fu", "tqu", "t", "tm", "dt_cur", "dtm", "t_expected", "dt_failed")
                + [("m", C.c_void_p), ("d", C.c_void_p), ("mj_step", C.c_void_p),
                   ("pair", Pair * MAX_PAIRS), ("rt", Rt * MAX_PAIRS), ("rt_backup", Rt * MAX_PAIRS),
                   ("st", State), ("st1", State), ("kin", Kin * MAX_PAIRS), ("kin1", Kin * MAX_PAIRS),
                   ("vstar", _D * MAX_PAIRS), ("imp", _D * MAX_PAIRS), ("vpost", _D * MAX_PAIRS), ("hit", _I),
                   ("pad3", _I), ("forces", _D * (6 * MAX_BODIES)), ("pb_strings", String * (2 * MAX_BODIES)),
                   ("applied", _D * (6 * MAX_BODIES)), ("dt", _D),
                   ("snap_qpos", _D * (7 * MAX_BODIES)), ("snap_qvel", _D * (6 * MAX_BODIES)), ("snap_tm", _D),
                   ("snap_t", _D), ("backup_dt_prev", _D), ("backup_dt_accepted", _D)]
                + _ints("backup_s_hold", "backup_head_on_checked", "log_row", "rg_init")
                + [("rg_has", _I * MAX_PAIRS), ("rg_crit", _I * MAX_PAIRS), ("rg_v", _D * MAX_PAIRS),
                   ("rg_x", _D * MAX_PAIRS), ("rg_el", _D * MAX_PAIRS), ("log_rows", C.POINTER(_D))]
                # r5-locate: the located step in C (cradle_locate.c)
                + _ints("locate_on", "loc_hit", "loc_max_trials", "loc_pad")
                + [("loc_rejected", C.c_int64), ("loc_located", C.c_int64), ("loc_unlocated", C.c_int64),
                   ("loc_steps", C.c_int64), ("loc_G0", _D), ("loc_G1", _D), ("rt_retry", Rt * MAX_PAIRS)]
                # end r5-locate
                # r5-events: the events fired in C (cradle_fire.c; fired.py replays them)
                + _ints("fire_on", "ev_n", "ev_mark", "ev_pad")
                + [("ev", (_D * EV_DOUBLES) * EV_CAP)])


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
        if getattr(pm, "tension_cap", math.inf) != math.inf:
            return ("the film's tensile limit p_cav (docs/physics.md section 4.10; set by the parameter p_cav or by "
                    "model=calibrated's fitted values) is in the Python loop only")
    return None


def pack_pair(pm, law, dry_scale: float = 0.0, touch_band: float = 0.0, lub_index: int = -1) -> Pair:
    """cr_pair of a PairModel (``law``: its DryLaw or None; ``dry_scale``: the event guards'
    overlap scale, ``touch_band``: PairPhysics.touch_band; ``lub_index``: the pair's place in
    PairPhysics._lub_pairs)."""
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
    p.c6 = SIX_PI * pm.mu * pm.a * pm.a  # as PairPhysics._lub_pairs
    p.law = -1
    p.history = 0
    if pm.kind == "dry":
        code, names = DRY_PARAMS[pm.law]
        p.law = code
        p.history = bool(law.history)
        for k, name in enumerate(names):
            p.lp[k] = float(pm.law_params[name])
    p.dry_scale, p.touch_band, p.lub_index = dry_scale, touch_band, lub_index
    if pm.tangential and pm.kind == "wet":
        from stokes_cradle.runners.rig.rotating_frame import TurningPair

        tp = TurningPair(pm)
        p.tp_Rs, p.tp_m, p.tp_Mi, p.tp_Mj, p.tp_fi, p.tp_fj = tp.Rs, tp.m, tp.Mi, tp.Mj, tp.fi, tp.fj
        p.tp_K, p.tp_X, p.tp_x_f, p.tp_bridge = tp.K, tp.X, tp.x_f, bool(tp.bridge)
        if tp.bridge:
            p.tp_bA, p.tp_bB, p.tp_bC, p.tp_bpref, p.tp_x_rup = tp.bA, tp.bB, tp.bC, tp.bpref, tp.x_rup
    return p


_Z3 = (0.0, 0.0, 0.0)
_NO_SLIP = (0.0,) * 9
_NO_CROSS = (0.0,) * 15


def rt_values(rt) -> list:
    """PairRuntime -> the cr_rt doubles (:data:`RT_FIELDS` order)."""
    vp, np_, sl, xh, xhp, nh, tr, ae, cn = (rt.v_prev, rt.n_prev, rt.slip, rt.x_half, rt.x_half_pending, rt.n_half,
                                           rt.t_rest, rt.a_ext, rt.cross_next)
    ds, dp = rt.dry_state, rt.dry_pending
    out = [FILM_CODE[rt.film], rt.engaged, rt.stuck, rt.bounced, rt.contact,
           vp is not None, 0.0 if vp is None else vp, np_ is not None]
    out += _Z3 if np_ is None else np_
    out += (CRIT_CODE.get(rt.criterion, -1), rt.x, rt.x_prev, rt.v_n, rt.g, rt.Fn_prev, rt.x_min, rt.x_reb,
            rt.F_n, rt.F_t, rt.F_c, rt.beta, rt.omega, rt.omega0, rt.v_in,
            ds[0] if ds else 0.0, dp[0] if dp else 0.0)
    if sl is None:
        out += _NO_SLIP
    else:
        out.append(1.0)
        out += sl[0]
        out += sl[1]
        out += (sl[2], sl[3])
    out += rt.Ft_i
    out += (xh is not None, 0.0 if xh is None else xh, xhp is not None, 0.0 if xhp is None else xhp, rt.lag, rt.J_half,
            nh is not None)
    out += _Z3 if nh is None else nh
    out += (rt.dry_on, rt.dry_on_pending, rt.out_pending, tr is not None, 0.0 if tr is None else tr)
    if ae is None:
        out += (0.0, 0.0, 0.0, 0.0, 0.0)
    else:
        out.append(1.0)
        out += ae[0]
        out.append(ae[1])
    if cn is None:
        out += _NO_CROSS
    else:
        turn, n_c, w_c, (ui, uj), t_c = cn
        out.append(1.0)
        out.append(turn)
        out += n_c
        out += w_c
        out += ui
        out += uj
        out.append(t_c)
    return out


def unpack_rt(v, rt, kind: str, history: bool, tangential: bool, lub: bool) -> None:
    """cr_rt doubles ``v`` (a list, :data:`RT_FIELDS` order) -> the PairRuntime fields a step
    of the compiled loop may have written."""
    rt.film = FILMS[int(v[0])]
    if v[7]:
        rt.n_prev = (v[8], v[9], v[10])
    crit = int(v[11])
    if crit >= 0:
        rt.criterion = CRITERIA[crit]
    rt.v_prev = v[6] if v[5] else None
    (rt.x, rt.x_prev, rt.v_n, rt.g, rt.Fn_prev, rt.x_min, rt.x_reb, rt.F_n, rt.F_t, rt.F_c, rt.beta,
     rt.omega) = v[12:24]
    if kind == "dry":
        if history:
            rt.dry_state, rt.dry_pending = (v[26],), (v[27],)
        rt.dry_on, rt.dry_on_pending = bool(v[50]), bool(v[51])
        rt.t_rest = v[54] if v[53] else None
    if tangential:
        rt.slip = ((tuple(v[29:32]), tuple(v[32:35]), v[35], v[36]) if v[28] else None)
        rt.Ft_i = tuple(v[37:40])
        rt.a_ext = ((tuple(v[56:59]), v[59]) if v[55] else None)
        rt.cross_next = (((v[61], tuple(v[62:65]), tuple(v[65:68]), (tuple(v[68:71]), tuple(v[71:74])), v[74]))
                         if v[60] else None)
    if lub:
        rt.x_half = v[41] if v[40] else None
        rt.x_half_pending = v[43] if v[42] else None
        rt.lag, rt.J_half = v[44], v[45]
        rt.n_half = (v[47], v[48], v[49]) if v[46] else None


def pack_rt(rt, c: Rt) -> None:
    """PairRuntime -> one cr_rt struct (tests)."""
    buf = (C.c_double * RT_DOUBLES).from_buffer(c)
    buf[:] = rt_values(rt)


def unpack_rt_struct(c: Rt, rt, kind: str, history: bool, tangential: bool, lub: bool) -> None:
    """One cr_rt struct -> PairRuntime (tests)."""
    unpack_rt((C.c_double * RT_DOUBLES).from_buffer(c)[:], rt, kind, history, tangential, lub)


def log_row_length(n_bodies: int, n_pairs: int, spins: bool) -> int:
    """Doubles per log row (cradle.h)."""
    return 1 + 3 * n_bodies * (2 if spins else 1) + LOG_PAIR * n_pairs


def _check_offsets() -> None:
    """The hard-coded offsets of :func:`unpack_rt` against :data:`RT_FIELDS` (import time)."""
    off, at = 0, {}
    for name, w in RT_FIELDS:
        at[name] = off
        off += w
    want = {"n_prev": 8, "crit": 11, "x": 12, "omega": 23, "dry_state": 26, "has_slip": 28, "Ft_i": 37,
            "has_x_half": 40, "lag": 44, "n_half": 47, "dry_on": 50, "t_rest": 54, "has_a_ext": 55, "a_ext_h": 59,
            "has_cross_next": 60, "cross_next": 61}
    assert all(at[k] == v for k, v in want.items()) and off == 75, at


_check_offsets()
