"""A :class:`stokes_cradle.runners.record.runlog.RunLog` that writes a Rerun recording (``.rrd``) of a run.

One file per run, written through its own :class:`rerun.RecordingStream` (no global
recording, no viewer, no network).  Layout of the recording:

``run/spec``            static, JSON text: scene, engine, preset, interactions, parameters.
``run/scene_file``      static, TOML text: the scene as a complete scene file (every value
                        the run used, its numerics): ``cradle run`` of it reproduces the run
                        (docs/scene-files.md); ``run/scene_file_source``: a file run's own text.
``run/result``          static, JSON text: the run's ``stokes-cradle/run/1`` record
                        (:mod:`stokes_cradle.runners.json_out`), or ``{"outcome":
                        "incomplete", "complete": false, "reason": ...}`` for a run that was
                        interrupted or failed.
recording properties    ``run`` (scene, engine, preset, status complete/incomplete, reason,
                        toolkit and schema versions), ``params`` (every parameter, SI, angles
                        in deg), ``model`` (the film model: source/calibrated, the p_gt rule
                        and threshold used, p_cav; scenes/film_model.py) and ``result`` (outcome, settled, numbers, restitution as
                        ``e_w_12`` ..., sim time, wall time, steps): the viewer's recording
                        panel and ``rerun rrd`` tools show them without opening a view.
``run/t``               float64 scalar: the exact sim time (s) of every accepted step.
``pairs/<p>/<q>``       float64 scalars, every step: ``gap`` (m), ``v_n`` (m/s),
                        ``pressure`` (Pa), ``F_n``/``F_t``/``F_c`` (N), ``beta`` (rad),
                        ``omega``/``xi`` (rad/s) -- whichever the run loop passes.
``events``              TextLog, one row per film-state change / outcome; each row also
                        carries ``event_t`` (exact float64 s), ``event_pair``, ``event_kind``,
                        ``event_detail`` components, so nothing is parsed back from text.
``rig``                 3-D: ``rig/spheres`` (Ellipsoids3D, radii static, centres and
                        orientations per frame), ``rig/marks/sphere_<i>`` (two great circles and a
                        radial tick, static in the body frame, with a Transform3D per frame:
                        the sphere's centre and orientation), ``rig/strings`` (pivot-to-centre
                        line strips per frame), ``rig/pivots`` (static points); z up, metres.

Timelines: ``sim_time`` (a duration, i.e. integer nanoseconds: the viewer's time axis) and
``step`` (the accepted-step index, exact).  ``sim_time`` is made strictly increasing: a
step that would fall on the same nanosecond as the one before (a rebound logged as the
states just before and after its impulse, consecutive binary collisions of the theory, or
sub-nanosecond steps) is moved to the next nanosecond, so every logged state has its own
time in the viewer; the exact float64 times are in ``run/t`` and ``event_t``.

Application id: ``stokes-cradle-<scene>`` (the viewer keeps one blueprint per id, so every
scene opens in its own layout).  The blueprint opens on the collision
(:mod:`stokes_cradle.runners.record.view`).

Live viewing: ``spawn=True`` starts a Rerun viewer listening on 127.0.0.1 (never Rerun's
default 0.0.0.0) and streams to it as well; ``connect=URL`` streams to a running viewer
(default ``rerun+http://127.0.0.1:9876/proxy``).  Either works with or without a file.

The buffering, the columns and the decimation of the 3-D frames are in
:mod:`stokes_cradle.runners.record.rerun_columns`; file names, partial files and the live
viewer in :mod:`stokes_cradle.runners.record.rrd_files`.
"""
from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from stokes_cradle.runners.record import view_style as style
from stokes_cradle.runners.record.live_viewer import DEFAULT_URL, FLUSH_TIMEOUT_S, check_viewer, spawn_viewer
from stokes_cradle.runners.record.rerun_columns import PAIR_QUANTITIES, ColumnWriter
from stokes_cradle.runners.record.rrd_files import (  # noqa: F401  (default_log_path: the public name)
    check_log_folder, part_path, place_log, property_values, result_summary, default_log_path, rig_record,
)
from stokes_cradle.runners.record.runlog import RunLog
from stokes_cradle.runners.record.view_story import story_markdown
from stokes_cradle.runners.json_clean import jsonable
from stokes_cradle.scenes.film_model import model_record
from stokes_cradle.scenes.params import ParameterError

APPLICATION_ID = "stokes-cradle"  #: prefix: a run's application id is stokes-cradle-<scene>


def application_id(scene: str) -> str:
    return f"{APPLICATION_ID}-{scene}"


class RerunLog(ColumnWriter, RunLog):
    """Write a run to the Rerun file ``path``.

    path: target ``.rrd``; parent folders are created.  An existing file is refused
      (:class:`stokes_cradle.scenes.params.ParameterError`) unless ``force=True``.  While the run is
      being written the data go to ``<path>.<tag>.part``, moved to ``path`` by :meth:`end`,
      so a forced overwrite replaces the old file only once the new one is complete; if
      ``path`` appeared meanwhile and ``force`` is off, the log goes to ``<stem>-2.rrd``
      (``self.path`` is always where the log is).
    max_frames_per_s: at most this many time-slot 3-D frames per simulated second (rule 2
      of the decimation rule, :mod:`stokes_cradle.runners.record.rerun_columns`); the default, one frame per 0.1 ms of sim time,
      gives ~20 frames for a 2 ms collision and 3000 for a 0.3 s window at any dt (a 3-D
      frame costs ~50 bytes); ``None`` keeps every step in 3-D.
    chunk_steps: steps buffered before a chunk is sent (bounds memory).
    spawn / connect: also stream live to a viewer (module docstring); ``path`` may then be
      None (no file).
    properties: more recording properties, {name: {key: value}} (a sweep's row: its sweep
      id, point number and varied inputs), shown and filterable in the viewer.
    shared_layout: one of many logs opened together (a sweep's): the layout fixes no
      run's collision window (:func:`stokes_cradle.runners.record.view.blueprint`).
    label: put before the recording's name in the viewer ("St=2: wet-pair [fig6.2] on
      mujoco"), so logs opened together tell apart even when the name is cut short.
    """

    takes_spins = True

    def __init__(self, path: str | Path | None, force: bool = False, *, max_frames_per_s: float | None = 10000.0,
                 chunk_steps: int = 20000, spawn: bool = False, connect: str | None = None,
                 properties: Mapping[str, Mapping[str, Any]] | None = None, shared_layout: bool = False,
                 label: str | None = None) -> None:
        self.shared_layout = bool(shared_layout)
        self.label = label
        self.properties = {str(k): dict(v) for k, v in (properties or {}).items()}
        self.spawn = bool(spawn)
        self.connect = (connect or DEFAULT_URL) if connect is not None else None
        self.live_error: str | None = None  # the live viewer went away during the run (one line)
        self.stage: str | None = None  # what part of a verified run this log records (level logs)
        if path is None and not (self.spawn or self.connect):
            raise ParameterError("a RerunLog needs a path, spawn=True or connect=URL")
        if self.spawn:  # the viewer is found or started now, before any work (live_viewer)
            self.connect = self.connect or DEFAULT_URL
            spawn_viewer(self.connect)
        elif self.connect:
            check_viewer(self.connect)
        self.path = Path(path) if path is not None else None
        self.force = bool(force)
        self.status = "open"
        if self.path is None:
            self._common_init(max_frames_per_s, chunk_steps)
            return
        if self.path.is_dir():
            raise ParameterError(f"log path {self.path} is a folder: give a file name ending in .rrd")
        if self.path.exists() and not self.force:
            raise ParameterError(f"log file {self.path} already exists: not overwriting it; "
                                 "choose another path, or pass --force to replace it")
        self._common_init(max_frames_per_s, chunk_steps)
        check_log_folder(self.path)  # now, before a run is computed, so a bad path costs the user nothing

    def _common_init(self, max_frames_per_s, chunk_steps) -> None:
        if max_frames_per_s is not None and not max_frames_per_s > 0:
            raise ParameterError(f"max_frames_per_s={max_frames_per_s!r} is not allowed: expected > 0 (unit: 1/s) or None")
        if chunk_steps < 2:
            raise ParameterError(f"chunk_steps={chunk_steps!r} is not allowed: expected at least 2")
        self.max_frames_per_s = max_frames_per_s
        self.chunk_steps = int(chunk_steps)
        self._rec = None
        self._closed = False
        self.stats: dict[str, Any] = {"steps": 0, "frames": 0, "events": 0, "chunks": 0}
        # Rerun's first import costs ~0.4 s; pay it here, before a run starts its clock
        import rerun  # noqa: F401
        import rerun.blueprint  # noqa: F401

    def attach_text(self, entity: str, text: str) -> None:
        """A static text document written at :meth:`begin` (the scene file of the run,
        ``run/scene_file``: the log then holds what reproduces it)."""
        self._texts = {**getattr(self, "_texts", {}), entity: str(text)}

    # ------------------------------------------------------------------ hooks
    def begin(self, spec: Any, engine: str, rig: Any = None) -> None:
        """Open the recording and write the static part: parameters, rig geometry (a
        signal waits until that is done, so :meth:`close` always finds a whole header)."""
        from stokes_cradle.runners.process import signals_deferred

        with signals_deferred():
            self._begin_now(spec, engine, rig)

    def _begin_now(self, spec: Any, engine: str, rig: Any = None) -> None:
        """Write the recording's header at the run's start.  Over 80 lines: the recording's header written in one go (properties, the blueprint,
        the static entities of every sphere and pair), in the order the viewer shows them."""
        import rerun as rr

        self._rr = rr
        self.spec, self.engine, self.rig = spec, str(engine), rig
        scene = getattr(spec, "scene", str(spec))
        rec = rr.RecordingStream(application_id(scene), recording_id=os.urandom(16).hex(), send_properties=True)
        sinks = []
        self._part = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._part = part_path(self.path)
            sinks.append(rr.FileSink(str(self._part)))
        if self.connect:
            sinks.append(rr.GrpcSink(self.connect))
        try:
            rec.set_sinks(*sinks)
        except (OSError, RuntimeError) as exc:
            raise ParameterError(f"log path {self.path}: cannot write there ({exc})") from None
        self._rec = rec
        preset = getattr(spec, "preset", None)
        name = f"{scene}{' [' + preset + ']' if preset else ''} on {self.engine}"
        rec.send_recording_name(f"{self.label}: {name}" if self.label else name)

        # buffers (one entry per accepted step since the last flush)
        self._t: list[float] = []
        self._pos: list[tuple] = []
        self._pairs: dict[str, tuple[list[int], list[dict]]] = {}  # pair -> (buffer indices, quantities)
        self._events: list[tuple] = []
        self._forced: set[int] = set()   # global step indices whose 3-D frame must be kept
        self._n0 = 0                     # global index of the first buffered step
        self._keep_next = True           # rule 1: the first step
        self._last_bin = None            # rule 2 state
        self._seen: set[tuple[str, str]] = set()
        self._span: list[float] = []     # first and last step time (s)
        self._pair_names: list[str] = []
        self._spins: list = []           # angular velocities per buffered step (or None)
        self._quat = None                # orientations after the last flushed step (N, 4)
        self._t_prev = 0.0               # and that step's time (s)
        self._last_ns: int | None = None  # the last sim_time stamp sent (ns)
        self._all_events: list[tuple] = []  # (t, pair, kind, detail) of every event (the window, the story)
        self._contact_pos = None         # sphere centres at the first contact event
        self._marks_sent = False         # the orientation marks' static geometry
        self._labels_sent = False        # the sphere labels' static part
        self._last_centres = None        # (t, centres) of the last flushed step (sphere velocities)
        self._sphere_series: list[str] = []
        self._film_history: dict[str, list[tuple[float, str]]] = {}  # pair -> (t, film state)
        self._film_extent: dict[str, float] = {}  # pair -> gap at film contact (m)
        self._films_sent: set[str] = set()
        self._bridge = scene == "oblique-free"
        self._planar_motion = scene.startswith("oblique")
        self._force_unit = (1.0, "N")
        self._t_contact: float | None = None  # the first contact (s): the since_contact timeline's zero

        info = {
            "scene": scene,
            "engine": self.engine,
            "preset": preset,
            "interactions": list(getattr(spec, "interactions", ()) or ()),
            "params": jsonable(dict(getattr(spec, "values", {}) or {})),
            "model": jsonable(model_record(dict(getattr(spec, "values", {}) or {}))),
            "rig": rig_record(rig),
            "log": {"max_frames_per_s": self.max_frames_per_s, "chunk_steps": self.chunk_steps, "rerun_sdk": rr.__version__},
        }
        rec.log("run/spec", rr.TextDocument(json.dumps(info, indent=1), media_type=rr.MediaType.TEXT), static=True)
        rec.log("run/parameters", rr.TextDocument(style.params_markdown(info["params"], style.param_units(scene)),
                                                  media_type=rr.MediaType.MARKDOWN), static=True)
        for entity, text in getattr(self, "_texts", {}).items():
            rec.log(entity, rr.TextDocument(text, media_type=rr.MediaType.TEXT), static=True)
        rec.log("run/t", rr.SeriesLines(names="sim time of each step (s)"), static=True)
        rec.send_property("params", rr.AnyValues(**property_values(info["params"])))
        rec.send_property("model", rr.AnyValues(**property_values(info["model"])))
        for name, values in self.properties.items():
            rec.send_property(name, rr.AnyValues(**property_values(jsonable(values))))
        self._send_run_property("running")
        rec.log("rig", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

        self._radii = None
        self._radius_default = None
        if rig is not None and getattr(rig, "spheres", None):
            self._radii = [float(s.radius) for s in rig.spheres]
            names = [s.name for s in rig.spheres]
            n = len(names)
            rec.log("rig/spheres", rr.Ellipsoids3D.from_fields(
                half_sizes=[(r, r, r) for r in self._radii], labels=names, show_labels=False,
                colors=[style.sphere_color(i) for i in range(n)],
                fill_mode=rr.components.FillMode.Solid), static=True)
            masses = [float(getattr(s, "mass", 0.0) or 0.0) for s in rig.spheres]
            self._force_unit = style.force_unit(min(masses) if masses else None, style.impact_speed(spec),
                                                style.film_thickness(spec))
            strings = tuple(getattr(rig, "strings", ()) or ())
            self._strings = [(tuple(map(float, s.pivot)), int(s.sphere)) for s in strings]
            if strings:
                rec.log("rig/pivots", rr.Points3D([p for p, _ in self._strings], radii=0.002,
                                                  labels=[s.name for s in strings]), static=True)
                rec.log("rig/strings", rr.LineStrips3D.from_fields(radii=0.0005, colors=(160, 160, 160)),
                        static=True)
            self._pair_names = [f"{i + 1}{j + 1}" for i, j in getattr(rig, "pairs", ())]
        else:
            self._strings = []
            try:
                self._radius_default = float(spec.radius)
            except (AttributeError, KeyError, TypeError, ValueError):
                self._radius_default = None
        # tiny spheres (the 100 um beads of Fig. 6.3) are drawn magnified: the viewer's 3-D
        # camera clips anything nearer than about a millimetre, so the rig is shown in units
        # of 10^k m (a Transform3D scale on /rig; the logged data stay in metres)
        radius = max(self._radii) if self._radii else (self._radius_default or 1.0)
        self._view_scale = 1.0 if radius >= 1e-3 else 10.0 ** (-math.floor(math.log10(radius)))
        rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if self._view_scale != 1.0:
            rec.log("rig", rr.Transform3D(scale=self._view_scale), static=True)
        # the layout before any data: a viewer reads a file front to back and builds its
        # own heuristic layout until a blueprint arrives, so one sent only at the end (as
        # before) left a slow viewer -- a large log, software rendering, a live stream, a
        # killed run's .part -- showing the wrong views; end() sends the final one (the
        # collision window, the camera), which replaces this
        rec.send_blueprint(self._blueprint(expected=True), make_active=True, make_default=True)

    def step(self, t: float, positions: Sequence, pairs: Mapping[str, Mapping[str, float]],
             spins: Sequence | None = None) -> None:
        """Buffer one accepted step (cheap: list appends; see the module docstring);
        ``spins``: the spheres' world-frame angular velocities (rad/s), for their
        orientation in 3-D."""
        if len(self._t) >= self.chunk_steps:
            self._flush(final=False)
        i = len(self._t)
        self._t.append(t)
        if isinstance(positions, np.ndarray):  # rows of an array could be views of a reused buffer
            positions = positions.tolist()
        self._pos.append(tuple(positions))
        if self._contact_pos == "next":
            self._contact_pos = self._pos[-1]
        if spins is not None and isinstance(spins, np.ndarray):
            spins = spins.tolist()
        self._spins.append(tuple(spins) if spins is not None else None)
        if pairs:
            buf = self._pairs
            for name, quantities in pairs.items():
                entry = buf.get(name)
                if entry is None:
                    entry = buf[name] = ([], [])
                entry[0].append(i)
                entry[1].append(dict(quantities))  # a copy: the caller may reuse its dicts

    def event(self, t: float, pair: str, kind: str, detail: str = "") -> None:
        """Buffer an event; the 3-D frames just before and after it are kept (rule 3)."""
        if self._rec is None or self._closed:
            return
        dt = self._t[-1] - self._t[-2] if len(self._t) >= 2 else None  # the run's resolution there
        entry = self._pairs.get(str(pair or ""))
        gap = entry[1][-1].get("gap") if entry and entry[1] else None  # the pair's gap at the event
        if self._t_contact is None and kind in ("approach", "contact") and t is not None:
            # everything before the first contact goes out now: later chunks carry the
            # since_contact timeline (rerun_columns.ColumnWriter._index)
            if self._t:
                self._forced.add(self._n0 + len(self._t) - 1)  # the step just before the contact has a 3-D frame
                self._flush(final=False)
            self._t_contact = float(t)
        n = self._n0 + len(self._t)  # index the next step will get
        if t is None:                # no time given: the last step's
            t = self._t[-1] if self._t else (self._span[1] if self._span else 0.0)
        # on the 'step' timeline the event sits on the step logged at its time, if that
        # step came before the event, else on the next step
        at = n - 1 if self._t and self._t[-1] == t else n
        self._events.append((float(t), str(pair) if pair is not None else "", str(kind),
                             "" if detail is None else str(detail), at, dt))
        self._note_film(float(t), str(pair or ""), str(kind), "" if detail is None else str(detail), gap)
        self._all_events.append((float(t), str(pair or ""), str(kind), "" if detail is None else str(detail)))
        if self._contact_pos is None and kind in ("approach", "contact"):
            if self._pos:
                self._contact_pos = self._pos[-1]
            else:
                self._contact_pos = "next"  # before any step: the next step's centres
        if self._t:
            self._forced.add(n - 1)      # the step at (just before) the event
        self._forced.add(n)              # the first step after it

    def _note_film(self, t: float, pair: str, kind: str, detail: str, gap: float | None) -> None:
        """A pair's film state after an event, and its extent (the gap at film contact)."""
        if not pair:
            return
        history = self._film_history.setdefault(pair, [])
        state = style.film_state_after(kind, detail, getattr(self.spec, "scene", ""), history[-1][1] if history else None)
        if kind == "approach" and pair not in self._film_extent:
            if gap is not None and math.isfinite(gap) and gap > 0:
                self._film_extent[pair] = float(gap)
        if state is not None and (not history or history[-1][1] != state):
            history.append((t, state))
        elif not history:
            del self._film_history[pair]

    def end(self, result: Any) -> None:
        """Write everything buffered, the result record, the recording properties and the
        blueprint; close the file and move it to its path."""
        if self._rec is None or self._closed:
            return
        rr, rec = self._rr, self._rec
        self._closed = True
        from stokes_cradle.runners.process import signals_deferred

        with signals_deferred():
            self._end_now(rr, rec, result)

    def _end_now(self, rr, rec, result) -> None:
        try:
            self._flush_now(final=True)
            if hasattr(result, "to_record"):
                if self.path is not None and getattr(result, "log", None) is None:
                    result.log = str(self.path)
                record = result.to_record()
            else:
                record = jsonable(result)
            if self.stage and record.get("outcome") != "incomplete":
                # a level of the error check ran to its end: not yet the verified result
                record = {"outcome": "incomplete", "complete": False, "scene": record.get("scene"),
                          "engine": record.get("engine"), "level_outcome": record.get("outcome"),
                          "reason": f"{self.stage} ran to its end; the verified result was not reached "
                                    "(the check was stopped before its next level)"}
            complete = record.get("outcome") != "incomplete"
            self.status = "complete" if complete else "incomplete"
            rec.log("run/result", rr.TextDocument(json.dumps(jsonable(record), indent=1),
                                                  media_type=rr.MediaType.TEXT), static=True)
            story = story_markdown(self._all_events, self._t_contact)
            rec.log("run/summary", rr.TextDocument(style.result_markdown(jsonable(record), story),
                                                   media_type=rr.MediaType.MARKDOWN), static=True)
            rec.send_property("result", rr.AnyValues(**property_values(result_summary(record))))
            self._send_run_property(self.status, record.get("reason"))
            rec.send_blueprint(self._blueprint(), make_active=True, make_default=True)
        finally:
            try:
                rec.flush(timeout_sec=FLUSH_TIMEOUT_S if self.connect else 1e38)
            except RuntimeError as exc:  # a live viewer that went away: the file is still finished
                self.live_error = (f"the live viewer at {self.connect} stopped taking data "
                                   f"({str(exc).splitlines()[0][:160]}); the run itself finished")
            rec.disconnect()  # finalises the file sink (writes the footer)
            self._rec = None
            if self.path is not None:
                self.path = place_log(self._part, self.path, self.force)
                if hasattr(result, "to_record"):
                    result.log = str(self.path)

    def close(self, reason: str | None = None) -> None:
        """Write what is buffered and close the file without a result (an interrupted or
        failed run): the result record and the ``run`` property say ``incomplete`` and
        why; :meth:`end` is the normal way.  ``reason`` defaults to the exception being
        handled (SIGINT, SIGTERM, an error), if any."""
        if self._rec is None or self._closed:
            return
        if self.stage and not self._t and not self.stats["steps"] and self.path is not None and self.path.exists():
            self._discard()  # a level stopped before its first step: the previous level's log stays
            return
        if reason is None:
            exc = sys.exc_info()[1]
            if isinstance(exc, KeyboardInterrupt):
                reason = f"interrupted by {getattr(exc, 'name', 'SIGINT')}"
            elif exc is not None:
                reason = f"the run failed: {type(exc).__name__}: {str(exc)[:200]}"
            else:
                reason = "the run ended without a result"
        t_end = self._t[-1] if self._t else (self._span[1] if self._span else 0.0)
        reason = f"{reason} at sim time t = {t_end:.6g} s" + (f", during {self.stage}" if self.stage else "")
        self.event(t_end, "", "incomplete", reason)
        self.end({"outcome": "incomplete", "complete": False, "reason": reason,
                  "scene": getattr(self.spec, "scene", None), "engine": self.engine})

    def _discard(self) -> None:
        """Close without writing anything more, and remove the partial file."""
        self._closed = True
        rec, self._rec = self._rec, None
        try:
            rec.disconnect()
        finally:
            if self._part is not None:
                self._part.unlink(missing_ok=True)

    def for_level(self, level: int, previous: Path | None = None) -> "RerunLog":
        """The log of one level of a verified run's error check: the same file (replacing
        the previous level's, ``previous``), no live stream; its ``stage`` names the level,
        so an interrupted check's log says where it stopped."""
        path = previous if previous is not None else self.path
        sibling = RerunLog(path, force=self.force or previous is not None, max_frames_per_s=self.max_frames_per_s,
                           chunk_steps=self.chunk_steps, properties=self.properties, shared_layout=self.shared_layout,
                           label=self.label)
        sibling.stage = (f"the error check's level {level} (time-step policy refined {2 ** level}x), before the "
                         "reported run was logged")
        return sibling

    def take_over(self, path: Path) -> None:
        """Write to ``path``, replacing the file there (a level log of this same run)."""
        self.path, self.force = Path(path), True

    def _send_run_property(self, status: str, reason: str | None = None) -> None:
        from stokes_cradle.runners.version import __version__
        from stokes_cradle.runners.json_out import schema_id

        spec = self.spec
        values = {"scene": getattr(spec, "scene", str(spec)), "engine": self.engine,
                  "preset": getattr(spec, "preset", None) or "", "status": status, "reason": reason or "",
                  "toolkit": f"stokes-cradle {__version__}", "result_schema": schema_id("run")}
        self._rec.send_property("run", self._rr.AnyValues(**values))

    # --------------------------------------------------------------- internals
    def _expected_series(self) -> tuple[set[tuple[str, str]], list[str]]:
        """The (pair, quantity) series and sphere series a run of this scene will log, for
        the blueprint sent before any data: the head-on quantities, and the tangential
        ones for oblique scenes; the spheres' v_x (v_y and spin for oblique scenes)."""
        wet = getattr(self.spec, "scene", "") != "newtons-cradle"  # the dry cradle has no film pressure
        qs = ("gap", "v_n") + (("pressure",) if wet else ()) + ("F_n",) \
            + (("F_t", "F_c", "beta", "omega", "xi") if self._planar_motion else ())
        axes = ("v_x", "v_y", "spin") if self._planar_motion else ("v_x",)
        n = len(self._radii or ())
        return ({(p, q) for p in self._pair_names for q in qs},
                [f"spheres/sphere_{b + 1}/{a}" for b in range(n) for a in axes])

    def _blueprint(self, expected: bool = False):
        """Viewer layout (:func:`stokes_cradle.runners.record.view.blueprint`): 3-D contact
        and rig tabs with the event log on top, the pair time series below, all opening on
        the collision window; ``expected``: from the series the run will log (at its
        start: no window or camera yet), else from those it logged."""
        from stokes_cradle.runners.record.view import PLOT_GROUPS, blueprint, collision_window, contact_camera

        seen, sphere_series = self._expected_series() if expected else (self._seen, self._sphere_series)
        pairs = self._pair_names or sorted({p for p, _ in seen})
        present = {q for _, q in seen}
        plots = []
        for title, quantities in PLOT_GROUPS:
            qs = [q for q in quantities if q in present]
            if qs:
                title = title.replace("(N)", f"({self._force_unit[1]})")
                plots.append((title, [f"+ /{self._display_entity(p, q) or f'pairs/{p}/{q}'}" for p in pairs
                                      for q in qs if (p, q) in seen]))
        # head-on scenes: no spin plot (|omega| is round-off there; the series stays in the log)
        for axis in ("v_x", "v_y", "spin") if self._planar_motion else ("v_x",):
            entities = [f"+ /{e}" for e in sphere_series if e.endswith("/" + axis)]
            if entities:
                plots.append(({"spin": "sphere spin |omega| (rad/s)"}.get(axis, f"sphere velocity {axis} (m/s)"),
                              entities))
        for q in sorted(q for q in present if q not in PAIR_QUANTITIES):
            plots.append((q, [f"+ /pairs/{p}/{q}" for p in pairs if (p, q) in seen]))
        window = collision_window(self._all_events, self._span)
        camera = None
        radius = max(self._radii) if self._radii else self._radius_default
        if self._contact_pos is not None and self._contact_pos != "next" and radius:
            scene = getattr(self.spec, "scene", "")
            camera = contact_camera(np.asarray(self._contact_pos) * self._view_scale, radius * self._view_scale,
                                    scene.startswith("oblique"))
        unit = "m" if self._view_scale == 1.0 else f"{1.0 / self._view_scale:g} m"
        return blueprint(plots, window, camera, getattr(self.spec, "scene", ""), unit, self._t_contact,
                         final=not expected, shared=self.shared_layout)
