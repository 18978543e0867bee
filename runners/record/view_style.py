"""How a run looks in the Rerun viewer: one colour per pair and per sphere (the same in
every panel), the units and scales of the time series, the film / bridge drawn between
the spheres and its state, the result as a table.

- **Colours** (Okabe & Ito 2008, distinguishable under the common colour-vision
  deficiencies): spheres 1, 2, 3 sky blue, vermillion, bluish green; pairs 12, 23, 13
  blue, orange, reddish purple.  A pair's forces share its colour: F_n full, F_t lighter,
  F_c darker.
- **Scales**: the gap spans decades (mm of swing down to the nm of a rebound gap), so it
  is plotted as ``log10(h / 1 um)`` (0 = 1 um, 3 = 1 mm, -2 = 10 nm); the axis pressure
  goes from suction (< 0, down to the cavitation limit) to GPa at the glass transition, so
  it is plotted symmetric-log, ``sign(p) log10(1 + |p| / 1 Pa)`` (9.7 = 5 GPa, -5 = -100
  kPa); the series' names say so.  Forces are shown in the SI prefix that suits the scene
  (:func:`force_unit`: N for 12.7 mm steel, uN for 0.1 mm beads), speeds in m/s.
- **Film / bridge** (:func:`film_geometry`): between the surfaces of a pair that is in
  film contact, a cylinder along the line of centres, as long as the gap and as wide as
  the wetted zone: two spheres of radii R_i, R_j at surface gap h are a distance
  h + r^2 / (2 R*) apart at radius r from the axis (R* = R_i R_j / (R_i + R_j)), so the
  liquid that bridges the film end x_f wets out to r = sqrt(2 R* (x_f - h)).  Its colour
  is the film's state (:data:`FILM_STATES`): intact, rebounding, glass transition reached
  (the rebound's criterion), held (agglomerated), ruptured (not drawn).
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

SPHERE_COLORS = ((86, 180, 233), (213, 94, 0), (0, 158, 115), (240, 228, 66), (204, 121, 167), (0, 114, 178))
PAIR_COLORS = {"12": (0, 114, 178), "23": (230, 159, 0), "13": (204, 121, 167), "34": (0, 158, 115),
               "45": (86, 180, 233)}
#: film states: name -> (RGBA colour, shown in 3-D)
FILM_STATES = {
    "film intact": ((86, 180, 233, 150), True),
    "rebounding": ((230, 159, 0, 170), True),
    "glass transition reached": ((213, 94, 0, 200), True),
    "held (agglomerated)": ((204, 121, 167, 170), True),
    "dry contact": ((120, 120, 120, 170), True),
    "ruptured": ((160, 160, 160, 0), False),
    "apart": ((160, 160, 160, 0), False),
}
#: gap plotted as log10(h / GAP_REF_M)
GAP_REF_M = 1e-6
#: pressure plotted as sign(p) log10(1 + |p| / PRESSURE_REF_PA)
PRESSURE_REF_PA = 1.0
_PREFIXES = ((1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))


def sphere_color(i: int) -> tuple[int, int, int]:
    return SPHERE_COLORS[i % len(SPHERE_COLORS)]


def pair_color(pair: str, quantity: str = "") -> tuple[int, int, int]:
    """The pair's colour; F_t and xi lighter, F_c darker (the same hue in one panel)."""
    base = PAIR_COLORS.get(pair)
    if base is None:
        base = SPHERE_COLORS[sum(map(ord, pair)) % len(SPHERE_COLORS)]
    if quantity in ("F_t", "xi"):
        return tuple(int(c + 0.45 * (255 - c)) for c in base)
    if quantity == "F_c":
        return tuple(int(0.6 * c) for c in base)
    return base


def si_prefix(scale: float) -> tuple[float, str]:
    """(factor, prefix) so that ``scale * factor`` lies in [1, 1000): 2e-5 -> (1e6, 'µ')."""
    scale = abs(float(scale))
    if not math.isfinite(scale) or scale == 0.0:
        return 1.0, ""
    for value, prefix in _PREFIXES:
        if scale >= value:
            return 1.0 / value, prefix
    return 1e9, "n"


def force_unit(mass: float | None, speed: float | None, film: float | None) -> tuple[float, str]:
    """(factor, unit) for the forces of a run: the prefix of m v^2 / x_f, the force that
    stops a sphere of mass m (kg) from v (m/s) over the film x_f (m) -- the order of the
    lubrication peak."""
    try:
        estimate = float(mass) * float(speed) ** 2 / float(film)
    except (TypeError, ValueError, ZeroDivisionError):
        return 1.0, "N"
    factor, prefix = si_prefix(estimate)
    return factor, f"{prefix}N"


def transform(quantity: str, values: np.ndarray, force_factor: float = 1.0) -> np.ndarray:
    """The plotted values of a pair quantity (module docstring: log gap, symlog pressure,
    prefixed forces)."""
    v = np.asarray(values, dtype=np.float64)
    if quantity == "gap":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(v > 0, np.log10(np.where(v > 0, v, 1.0) / GAP_REF_M), np.nan)
    if quantity == "pressure":
        return np.sign(v) * np.log10(1.0 + np.abs(v) / PRESSURE_REF_PA)
    if quantity in ("F_n", "F_t", "F_c"):
        return v * force_factor
    return v


def series_name(pair: str, quantity: str, force_label: str = "N") -> str:
    """The legend text of a pair series, saying its transform and unit."""
    names = {"gap": f"{pair} gap, log10(h / 1 µm)", "pressure": f"{pair} pressure, sign(p) log10(1 + |p| / 1 Pa)",
             "v_n": f"{pair} v_n (m/s)", "F_n": f"{pair} F_n ({force_label})", "F_t": f"{pair} F_t ({force_label})",
             "F_c": f"{pair} F_c ({force_label})", "beta": f"{pair} beta (rad)", "omega": f"{pair} omega (rad/s)",
             "xi": f"{pair} xi (rad/s)"}
    return names.get(quantity, f"{pair} {quantity}")


def film_state_after(kind: str, detail: str, scene: str, current: str | None) -> str | None:
    """A pair's film state after an event ``kind`` (``detail`` names a rebound's criterion)."""
    if kind == "approach":
        return "film intact"
    if kind == "rebound":
        return "glass transition reached" if "glass" in (detail or "") else "rebounding"
    if kind == "agglomerated":
        return "held (agglomerated)"
    if kind == "separated":
        return "apart" if scene == "newtons-cradle" else "ruptured"
    if kind == "contact" and scene == "newtons-cradle":
        return "dry contact"
    return current


#: film state -> the short words of its 3-D tag
FILM_TAGS = {"film intact": "intact", "rebounding": "rebounding", "glass transition reached": "glass transition",
             "held (agglomerated)": "held", "dry contact": "in dry contact", "ruptured": "RUPTURED",
             "apart": "apart"}


def film_tag(pair: str, state: str) -> str:
    """The words of a pair's film state in the 3-D view: "12 bridge RUPTURED" (in
    capitals), "12 in dry contact" / "12 apart" for a dry pair."""
    words = FILM_TAGS.get(state, state)
    return f"{pair} {words}" if state in ("dry contact", "apart") else f"{pair} bridge {words}"


def sphere_label_offsets(frames: np.ndarray, radii: Sequence[float], planar: bool) -> np.ndarray:
    """Where each sphere's name goes, from its centre (m; (F, N, 3) for centres ``frames``
    (F, N, 3)): 1.35 R above it (z up) for head-on scenes, seen side-on; for the oblique
    scenes, seen from above, 1.4 R out from the spheres' mean centre in the horizontal
    plane (so the name is never drawn on either sphere as the pair turns)."""
    r = np.asarray(radii, dtype=float)[None, :, None]
    up = np.zeros_like(frames)
    up[..., 2] = 1.0
    if not planar or frames.shape[1] < 2:
        return 1.35 * r * up
    out = frames - frames.mean(axis=1, keepdims=True)
    out[..., 2] = 0.0
    norm = np.linalg.norm(out, axis=2, keepdims=True)
    direction = np.where(norm > 0, out / np.where(norm > 0, norm, 1.0), up)
    return 1.4 * r * direction


def film_tag_offsets(ci: np.ndarray, cj: np.ndarray, radius: float, planar: bool, k: int) -> np.ndarray:
    """Where a pair's film-state words go, from the middle of its gap (m, (F, 3)): below
    the line (z down, 1.3 R, or 1.85 R for every second pair so neighbouring pairs' words
    do not overlap) for head-on scenes seen side-on; for the oblique scenes, seen from
    above, 1.3 R sideways from the line of centres in the horizontal plane, on the side
    towards the viewer (-y), clear of both spheres (1.6 R from either centre)."""
    n = len(ci)
    if not planar:
        return np.tile([0.0, 0.0, -(1.3 + 0.55 * (k % 2)) * radius], (n, 1))
    d = cj - ci
    side = np.stack((-d[:, 1], d[:, 0], np.zeros(n)), axis=1)  # horizontal, normal to the line
    side *= np.where(side[:, 1:2] > 0, -1.0, 1.0)               # towards -y
    norm = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(norm > 0, side / np.where(norm > 0, norm, 1.0), np.array([0.0, -1.0, 0.0]))
    return 1.3 * radius * side


def state_at(history: Sequence[tuple[float, str]], t: np.ndarray) -> list[str | None]:
    """The state of one pair at each time ``t`` from its (time, state) history."""
    if not history:
        return [None] * len(t)
    times = np.array([h[0] for h in history])
    k = np.searchsorted(times, np.asarray(t, dtype=float), side="right") - 1
    return [history[i][1] if i >= 0 else None for i in k]


def _quaternion_z_to(u: np.ndarray) -> np.ndarray:
    """xyzw quaternions turning +z onto the unit vectors ``u`` (F, 3)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(np.broadcast_to(z, u.shape), u)
    dot = np.clip(u @ z, -1.0, 1.0)
    q = np.concatenate((axis, (1.0 + dot)[:, None]), axis=1)
    flip = (1.0 + dot) < 1e-12  # u = -z: half a turn about x
    q[flip] = (1.0, 0.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def film_geometry(ci: np.ndarray, cj: np.ndarray, ri: float, rj: float, x_f: float | None,
                  states: Sequence[str | None]) -> dict[str, Any]:
    """Cylinders (centres, lengths, radii, quaternions, colours, labels) of one pair's film
    over F frames (module docstring); a frame whose state is not drawn gets radius 0."""
    d = cj - ci
    dist = np.linalg.norm(d, axis=1)
    u = d / np.where(dist > 0, dist, 1.0)[:, None]
    gap = dist - ri - rj
    si, sj = ci + ri * u, cj - rj * u
    r_star = ri * rj / (ri + rj)
    extent = float(x_f) if x_f else 0.0
    radius = np.sqrt(2.0 * r_star * np.clip(extent - np.maximum(gap, 0.0), 0.0, None))
    radius = np.maximum(radius, 0.02 * r_star) if extent else radius
    colors, labels = [], []
    for k, state in enumerate(states):
        color, shown = FILM_STATES.get(state or "", ((0, 0, 0, 0), False))
        if not shown:
            radius[k] = 0.0
        colors.append(color)
        labels.append(state or "")
    return {"centers": 0.5 * (si + sj), "lengths": np.maximum(gap, 1e-3 * extent if extent else 0.0),
            "radii": radius, "quaternions": _quaternion_z_to(u), "colors": colors, "labels": labels}


def result_markdown(record: Mapping[str, Any], story: str = "") -> str:
    """The run's result as a markdown table (the viewer's result tab): outcome, what
    happened in plain words (``story``: :func:`stokes_cradle.runners.record.view_story.story_markdown`),
    the restitution coefficients, the dimensionless numbers, final velocities, cost."""
    def g(v, digits=4):
        if isinstance(v, float):
            return f"{v:.{digits}g}"
        return "-" if v is None else str(v)

    lines = [f"## {record.get('scene', '')} on {record.get('engine', '')}: **{record.get('outcome', '')}**", ""]
    if record.get("reason"):
        lines += [f"*{record['reason']}*", ""]
    if story:
        lines += [story, "### Result", ""]
    rest = record.get("restitution") or {}
    if rest:
        keys = sorted({k for r in rest.values() for k in (r or {})})
        lines += ["| pair | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
        lines += [f"| {p} | " + " | ".join(g((r or {}).get(k)) for k in keys) + " |" for p, r in rest.items()]
        lines.append("")
    numbers = record.get("numbers") or {}
    if numbers:
        lines += ["| " + " | ".join(numbers) + " |", "|" + "---|" * len(numbers),
                  "| " + " | ".join(g(v) for v in numbers.values()) + " |", ""]
    vel = record.get("velocities") or {}
    if vel:
        lines += ["| sphere | v_x (m/s) | v_y (m/s) | v_z (m/s) |", "|---|---|---|---|"]
        for name, v in vel.items():
            v = list(v or [None] * 3) + [None] * 3
            lines.append(f"| {name} | {g(v[0])} | {g(v[1])} | {g(v[2])} |")
        lines.append("")
    acc = record.get("accuracy") or {}
    cost = [("sim time (s)", record.get("sim_time")), ("wall (s)", record.get("wall_s")),
            ("engine steps", record.get("engine_steps")), ("error estimate met the tolerance", acc.get("converged"))]
    lines += ["| " + " | ".join(k for k, _ in cost) + " |", "|" + "---|" * len(cost),
              "| " + " | ".join(g(v) for _, v in cost) + " |"]
    return "\n".join(lines) + "\n"


def params_markdown(params: Mapping[str, Any], units: Mapping[str, str] | None = None) -> str:
    """The run's parameters as a markdown table (name, value, unit)."""
    units = units or {}
    rows = ["| parameter | value | unit |", "|---|---|---|"]
    for name, value in params.items():
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        rows.append(f"| {name} | {shown} | {units.get(name, '')} |")
    return "\n".join(rows) + "\n"


def time_text(t: float, dt: float | None) -> str:
    """An event time rounded to the run's resolution there (the step ``dt``, s): 0.4985
    s, 12.3 us -- never 16 digits."""
    if dt is None or not dt > 0 or not math.isfinite(dt):
        return f"{t:.6g} s"
    digits = max(0, min(12, math.ceil(-math.log10(dt))))
    return f"{t:.{digits}f} s"


def impact_speed(spec) -> float | None:
    """The scene's impact speed v_imp (m/s), None if it has none."""
    try:
        return float(spec.v_imp)
    except (AttributeError, KeyError, TypeError, ValueError):
        return None


def film_thickness(spec) -> float | None:
    """The film thickness the forces scale with (m): x0 (or x0_12), else None."""
    values = dict(getattr(spec, "values", {}) or {})
    for name in ("x0", "x0_12", "x0_23"):
        value = values.get(name)
        if isinstance(value, (int, float)) and value > 0:
            return float(value)
    return None


def param_units(scene: str) -> dict[str, str]:
    """name -> unit of the scene's parameters (for the parameters table)."""
    try:
        from stokes_cradle.scenes.catalog import SCENES

        return {p.name: p.unit for p in SCENES[scene].params}
    except (ImportError, KeyError, AttributeError):
        return {}
