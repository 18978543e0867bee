"""What the Rerun viewer shows when a run's log opens: the blueprint, the collision
window, the camera on the contact and the spheres' orientation.

The blueprint (:func:`blueprint`) opens on the collision, not on the swing before it:

- **collision window**: from the first film contact (``approach``) or dry touch
  (``contact``) event to the outcome (the ``outcome`` event, else the last event), with
  a margin of 15 % of that span on each side (at least 5 % of the logged run when the
  collision window is a single instant); the whole run if no pair ever met.
  :func:`collision_window`.
- **time series**: x axis (``axis_x`` view range) and queried range (``time_ranges``, so
  the y axis fits the collision, not the 0.5 s swing) both on that window; the series are
  logged with MinMax aggregation (``SeriesLines(aggregation_policy='MinMax')``, set in
  :mod:`stokes_cradle.runners.record.rerun_log`), so a one-step force spike or the
  minimum gap survives zooming out.  The viewer can still pan and zoom to the whole run.
- **sent twice**: a layout before any data (the views the run will fill, on ``sim_time``;
  :data:`START_LAYOUT`), because a viewer reads a file front to back and shows its own
  heuristic layout until a blueprint arrives -- with the layout only at the end, a viewer
  still loading a large log (software rendering, a busy machine), a live stream or a
  killed run's ``.part`` showed Rerun's default views; and the final layout at the end
  (the window, the camera below; :data:`FINAL_LAYOUT`), which replaces it.  Both are
  ``make_active`` and ``make_default`` for the scene's application id (the viewer applies a
  blueprint only to recordings of its own application id).
- **time panel**: the ``sim_time`` timeline, the collision window as the time selection,
  looping over it, playback speed so that the window plays in about 10 s of wall time
  (a 2 ms collision at 2e-4 x real time), paused: the blueprint of Rerun 0.41 cannot place
  the time cursor, the viewer opens it at the start of the active timeline, which is the
  first contact on ``since_contact``; press play (space) to watch the collision loop.
- **3-D**: two tabs.  ``contact`` looks at the first pair's contact point at first contact
  from about 4 sphere diameters away (side-on for head-on scenes, from above and in front
  for oblique scenes, whose doublet turns in the horizontal plane), so a 100 um bead fills
  the view as a 12.7 mm steel ball does; ``rig`` frames the whole rig (pivots, strings).
  Spheres under 1 mm are drawn magnified (the rig in units of 10^k m, a scale on ``/rig``;
  the view's title says the unit), since the viewer's camera clips what is nearer than
  about a millimetre.
- **orientation**: each sphere carries two great circles and a radial tick
  (``rig/marks/sphere_<i>``, :func:`body_marks`, static in the body frame, moved by one
  Transform3D per 3-D frame) that turn with it, so the spin (and theta_R against the line
  of centres) can be seen.
  The orientation is integrated from the logged angular velocities (world frame, rad/s):
  q_{k+1} = exp(omega_{k+1} (t_{k+1} - t_k) / 2) q_k, the engines' semi-implicit rule (the
  velocity after the step turns the body over it); :func:`integrate_orientation`.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

#: playback: the collision window plays in about this many seconds of wall time
PLAYBACK_WALL_S = 10.0
#: 3-D contact view: the eye's distance from the contact point in sphere radii
EYE_RADII = 6.5
MERIDIAN_POINTS = 33


#: time-series views of the blueprint: title -> quantities plotted together
PLOT_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("gap, log10(h / 1 µm)", ("gap",)),
    ("approach speed v_n (m/s)", ("v_n",)),
    ("axis pressure, sign(p) log10(1 + |p| / 1 Pa)", ("pressure",)),
    ("forces F_n, F_t, F_c (N)", ("F_n", "F_t", "F_c")),
    ("beta (rad)", ("beta",)),
    ("omega, xi (rad/s)", ("omega", "xi")),
)


def collision_window(events: Sequence[tuple], span: Sequence[float]) -> tuple[float, float] | None:
    """(t_lo, t_hi) in s around the collision (module docstring) from the logged events
    (t, pair, kind, detail, ...) and the run's logged time span [t0, t1]; None without a
    span."""
    if not span:
        return None
    t0, t1 = float(span[0]), float(span[-1])
    contacts = [e[0] for e in events if e[2] in ("approach", "contact")]
    if not contacts:
        return (t0, t1)
    start = min(contacts)
    ends = [e[0] for e in events if e[2] == "outcome"] or [e[0] for e in events]
    end = max(max(ends), start)
    margin = max(0.15 * (end - start), 0.05 * (t1 - t0) if end == start else 0.0, 1e-9)
    return (max(t0, start - margin), min(t1, end + margin))


def contact_camera(centres: Sequence[Sequence[float]], radius: float, oblique: bool):
    """(eye position, look target) in m: the first pair's contact point, seen from
    ``EYE_RADII`` radii away (module docstring)."""
    c = np.asarray(centres, dtype=float)
    target = 0.5 * (c[0] + c[1]) if len(c) >= 2 else c[0]
    if len(c) >= 3:  # three in a line: look at the middle of the chain
        target = c[:3].mean(axis=0)
    d = EYE_RADII * radius * (1.4 if len(c) >= 3 else 1.0)
    direction = np.array([0.15, -0.55, 0.82]) if oblique else np.array([0.0, -1.0, 0.22])
    direction /= np.linalg.norm(direction)
    return (target + d * direction).tolist(), target.tolist()


def integrate_orientation(q0: Sequence[np.ndarray], t: np.ndarray, spins: np.ndarray) -> np.ndarray:
    """Orientations (xyzw quaternions, shape (n, N, 4)) at the n logged steps from the
    orientations ``q0`` (N, 4) before the first of them, the step times ``t`` (n,) (s) and
    the world-frame angular velocities ``spins`` (n, N, 3) (rad/s) at those steps (module
    docstring); the first step is turned by ``spins[0]`` over zero time (identity)."""
    t = np.asarray(t, dtype=float)
    w = np.asarray(spins, dtype=float)
    n, nb = w.shape[0], w.shape[1]
    dt = np.diff(np.concatenate(([t[0]], t)))
    rotvec = w * dt[:, None, None]                        # (n, N, 3) rad
    angle = np.linalg.norm(rotvec, axis=2)                # (n, N)
    half = 0.5 * angle
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = np.where(angle[..., None] > 0, rotvec / angle[..., None], 0.0)
    dq = np.concatenate((axis * np.sin(half)[..., None], np.cos(half)[..., None]), axis=2)  # xyzw
    out = np.empty((n, nb, 4))
    q = np.array(q0, dtype=float).reshape(nb, 4)
    for k in range(n):  # sequential product; only logged runs pay it (~1 us per sphere-step)
        a, b = dq[k], q
        q = np.stack((
            a[:, 3] * b[:, 0] + a[:, 0] * b[:, 3] + a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 3] * b[:, 1] - a[:, 0] * b[:, 2] + a[:, 1] * b[:, 3] + a[:, 2] * b[:, 0],
            a[:, 3] * b[:, 2] + a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] + a[:, 2] * b[:, 3],
            a[:, 3] * b[:, 3] - a[:, 0] * b[:, 0] - a[:, 1] * b[:, 1] - a[:, 2] * b[:, 2],
        ), axis=1)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        out[k] = q
    return out


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4), xyzw."""
    u, s = q[..., :3], q[..., 3:4]
    return 2.0 * np.sum(u * v, axis=-1, keepdims=True) * u + (s * s - np.sum(u * u, axis=-1, keepdims=True)) * v \
        + 2.0 * s * np.cross(u, v)


def body_marks(radius: float):
    """A sphere's orientation marks in its own frame (m): two great circles (the x-z
    meridian and the x-y equator, so a turn about any axis shows from the side or from
    above) at 1.01 R and a radial tick along +x from the surface: (strips (2, P, 3),
    tick origin (3,), tick vector (3,))."""
    a = np.linspace(0.0, 2.0 * math.pi, MERIDIAN_POINTS)
    c, s, z = np.cos(a), np.sin(a), np.zeros_like(a)
    rings = 1.01 * radius * np.stack((np.stack((c, z, s), axis=1), np.stack((c, s, z), axis=1)))
    return rings, np.array([radius, 0.0, 0.0]), np.array([0.6 * radius, 0.0, 0.0])


def _common_root(contents: Sequence[str]) -> str:
    """The first entity path segment every ``+ /a/...`` expression shares (a view's origin)."""
    roots = {c.lstrip("+ ").strip("/").split("/")[0] for c in contents}
    return f"/{roots.pop()}" if len(roots) == 1 else "/"


def event_log_view(timeline: str):
    """The event log: the time on ``timeline`` and the plain-words text only (no entity
    path or log level columns, which say nothing here)."""
    import rerun.blueprint as rrb
    from rerun.blueprint.encodings import TextLogColumn, TextLogColumnKind, TimelineColumn

    columns = rrb.archetypes.TextLogColumns(
        timeline_columns=[TimelineColumn(timeline, visible=True)],
        text_log_columns=[TextLogColumn(TextLogColumnKind.EntityPath, visible=False),
                          TextLogColumn(TextLogColumnKind.LogLevel, visible=False),
                          TextLogColumn(TextLogColumnKind.Body, visible=True)])
    return rrb.TextLogView(origin="/events", name="events", columns=columns)


#: the name of the layout's root container: the final layout (sent when the run ends) and
#: the one sent before any data (replaced by the final one); a log holds both
FINAL_LAYOUT = "stokes-cradle view"
START_LAYOUT = "stokes-cradle view at the run's start (the final one replaces it)"


def blueprint(plots_spec, window, camera, scene_name: str, unit: str = "m", t_contact: float | None = None,
              final: bool = True, shared: bool = False):
    """The viewer layout (module docstring).  ``plots_spec``: [(title, [entity paths])];
    ``window``: (t_lo, t_hi) s or None; ``camera``: (eye, target) or None, in the 3-D
    views' unit ``unit`` (``m``, or e.g. ``0.0001 m`` for magnified tiny spheres);
    ``t_contact``: the first contact (s): the views then run on the ``since_contact``
    timeline (time from that contact, which starts there, so the cursor opens on it).  ``final``: the
    layout of a finished log (else the one sent before any data, :data:`START_LAYOUT`).
    ``shared``: one of many logs opened together (a sweep's points): the viewer keeps one
    layout per application id, the one loaded last, for all of them, so no run's window
    is fixed on the axes or the time selection -- each plot fits the recording shown."""
    import rerun.blueprint as rrb

    timeline = "sim_time"
    if t_contact is not None and window is not None:
        timeline = "since_contact"
        window = (max(window[0] - t_contact, 0.0), max(window[1] - t_contact, 0.0))

    ranges = axis = None
    if window is not None and not shared:
        lo, hi = window
        start, end = rrb.TimeRangeBoundary.absolute(seconds=lo), rrb.TimeRangeBoundary.absolute(seconds=hi)
        axis = rrb.TimeAxis(view_range=rrb.TimeRange(start=start, end=end))
    plots = [rrb.TimeSeriesView(origin=_common_root(contents), contents=contents, name=title, time_ranges=ranges,
                                axis_x=axis) for title, contents in plots_spec]
    follow = scene_name == "oblique-free"  # the free pair drifts: its view rides on its centre of mass
    if follow and camera:
        camera = ([e - c for e, c in zip(camera[0], camera[1])], [0.0, 0.0, 0.0])
    contact = rrb.Spatial3DView(
        origin="/follow" if follow else "/", contents=["+ /rig/**"],
        name=f"contact ({unit}, z up{', following the pair' if follow else ''})",
        eye_controls=rrb.EyeControls3D(position=camera[0], look_target=camera[1], eye_up=(0.0, 0.0, 1.0))
        if camera else None)
    whole = rrb.Spatial3DView(origin="/", contents=["+ /rig/**"], name=f"rig ({unit}, z up)")
    top = rrb.Horizontal(
        rrb.Tabs(contact, whole, active_tab=0),
        rrb.Vertical(
            rrb.Tabs(rrb.TextDocumentView(origin="/run/summary", name="what happened, result"),
                     rrb.TextDocumentView(origin="/run/parameters", name="parameters"),
                     rrb.TextDocumentView(origin="/run/result", name="result (JSON)")),
            event_log_view(timeline),
            row_shares=[3, 2],
        ),
        column_shares=[3, 2],
    )
    # three plots a row: each wide enough for the time axis to carry several tick labels
    name = FINAL_LAYOUT if final else START_LAYOUT
    layout = (rrb.Vertical(top, rrb.Grid(*plots, grid_columns=min(3, len(plots))), row_shares=[1, 1], name=name)
              if plots else rrb.Vertical(top, name=name))
    # paused: the cursor stays where the viewer opens it, at the start of since_contact
    # (the first contact); press play to loop over the collision window
    panel = {"timeline": timeline, "play_state": "paused"}
    if window is not None and window[1] > window[0] and not shared:
        lo_ns, hi_ns = int(round(window[0] * 1e9)), int(round(window[1] * 1e9))
        panel.update(time_selection=rrb.components.AbsoluteTimeRange(lo_ns, hi_ns), loop_mode="selection",
                     playback_speed=(window[1] - window[0]) / PLAYBACK_WALL_S)
    return rrb.Blueprint(layout, rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="expanded", **panel))
