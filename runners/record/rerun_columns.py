"""How :class:`stokes_cradle.runners.record.rerun_log.RerunLog` sends what it buffered: the
steps and events as Rerun columns (``run/t``, ``pairs/<p>/<q>``, ``events``) and the
decimated 3-D frames (``rig/spheres``, ``rig/marks``, ``rig/strings``), one chunk at a time.
The layout of the recording is in :mod:`stokes_cradle.runners.record.rerun_log`.

Cost and buffering.  A single ``rr.log`` call costs tens of microseconds, more than an
engine step, so ``RerunLog.step`` only appends to Python lists; the buffer is turned into
columns and sent with ``send_columns`` every ``chunk_steps`` steps (memory stays bounded)
and at ``RerunLog.end``.

Decimation rule (3-D frames only).  Scalars and events are never decimated: every
accepted step is in ``pairs/*`` and ``run/t``, every event is in ``events``.  A 3-D frame
is kept for a step when any of these holds:

1. it is the first or the last step of the run;
2. it is the first step in its ``1/max_frames_per_s`` slot of sim time;
3. it is the last step logged before an event, or the first one after it;
4. within its buffered chunk it holds a pair's minimum gap or maximum ``|F_n|`` /
   pressure (so the global extremes always have a frame, whatever the chunking).

So at most ``max_frames_per_s`` frames per simulated second come from rule 2, plus at most
two per event and a few per chunk; ``max_frames_per_s=None`` keeps every step.  Only the
kept positions are ever converted to arrays, so the 3-D part costs almost nothing per step.
"""
from __future__ import annotations

import operator
from itertools import compress, repeat
from typing import Any

import numpy as np

from stokes_cradle.runners.record import view_style as style
from stokes_cradle.runners.record.view_story import event_sentence
from stokes_cradle.runners.record.rrd_files import distinct_ns, seconds_to_ns

#: pair quantities the run loop may pass: name -> (label, unit)
PAIR_QUANTITIES: dict[str, tuple[str, str]] = {
    "gap": ("surface gap", "m"),
    "v_n": ("approach speed", "m/s"),
    "pressure": ("axis pressure", "Pa"),
    "F_n": ("normal force (repulsive +)", "N"),
    "F_t": ("tangential force magnitude", "N"),
    "F_c": ("capillary force", "N"),
    "beta": ("angle beta", "rad"),
    "omega": ("omega", "rad/s"),
    "xi": ("xi", "rad/s"),
}


class ColumnWriter:
    """The sending half of :class:`stokes_cradle.runners.record.rerun_log.RerunLog` (a mixin):
    turns the buffers that ``begin``/``step``/``event`` fill into columns and 3-D frames
    (module docstring)."""

    def _flush(self, final: bool) -> None:
        """Send the buffered steps and events as columns and clear the buffers (a signal
        waits until the chunk is written: :func:`stokes_cradle.runners.process.signals_deferred`)."""
        from stokes_cradle.runners.process import signals_deferred

        with signals_deferred():
            self._flush_now(final)

    def _flush_now(self, final: bool) -> None:
        rr, rec = self._rr, self._rec
        # a step() cut short by a signal may have appended to some buffers only
        n = min(len(self._t), len(self._pos), len(self._spins))
        if n < len(self._t) or n < len(self._pos) or n < len(self._spins):
            del self._t[n:], self._pos[n:], self._spins[n:]
            for rows, dicts in self._pairs.values():
                m = min(len(rows), len(dicts))
                del rows[m:], dicts[m:]
                while rows and rows[-1] >= n:
                    rows.pop()
                    dicts.pop()
        if n:
            t = np.asarray(self._t, dtype=np.float64)
            self._span = [self._span[0] if self._span else float(t[0]), float(t[-1])]
            steps = np.arange(self._n0, self._n0 + n, dtype=np.int64)
            ns = distinct_ns(t, self._last_ns)
            self._last_ns = int(ns[-1])
            self._ns_map = (t, ns)
            index = self._index(steps, ns)
            rec.send_columns("run/t", indexes=index, columns=rr.Scalars.columns(scalars=t))
            self._send_spheres(t, index)
            extremes = self._send_pairs(t, steps, ns)
            self._send_frames(t, steps, extremes, final, ns)
            self.stats["steps"] += n
            self.stats["chunks"] += 1
        if self._events:
            ev = self._events
            index = self._index(np.array([e[4] for e in ev], dtype=np.int64),
                                np.asarray(seconds_to_ns([e[0] for e in ev])).astype(np.int64))
            dry = getattr(self.spec, "scene", "") == "newtons-cradle"
            texts = [f"{event_sentence(kind, pair, detail, dry)} at t = {style.time_text(t, e[5] if len(e) > 5 else None)}"
                     + (f": {detail}" if detail and kind != "outcome" else "") for e in ev for t, pair, kind, detail in [e[:4]]]
            levels = ["WARN" if e[2] == "unstable" else "INFO" for e in ev]
            columns = [*rr.TextLog.columns(text=texts, level=levels),
                       *rr.AnyValues.columns(event_t=np.array([e[0] for e in ev], dtype=np.float64),
                                             event_pair=[e[1] for e in ev], event_kind=[e[2] for e in ev],
                                             event_detail=[e[3] for e in ev])]
            rec.send_columns("events", indexes=index, columns=columns)
            self.stats["events"] += len(ev)
            self._events = []
        self._n0 += n
        self._t, self._pos, self._pairs, self._spins = [], [], {}, []
        self._forced = {i for i in self._forced if i >= self._n0}

    def _send_pairs(self, t: np.ndarray, steps: np.ndarray, ns: np.ndarray) -> set[int]:
        """Columns per pair quantity (only the steps where it is present); returns the
        buffered-local indices of each pair's extremes (rule 4)."""
        rr, rec = self._rr, self._rec
        cols: list[tuple[str, str, Any, Any]] = []
        for pair, (rows, dicts) in self._pairs.items():
            rows_a = np.asarray(rows, dtype=np.int64)
            names = list(dict.fromkeys(dicts[0]))
            names += sorted(set().union(*dicts).difference(names))  # quantities that come and go
            for q in names:  # every pass below runs at C speed (map/compress), not per-step Python
                present = np.fromiter(map(operator.contains, dicts, repeat(q)), bool, count=len(dicts))
                if present.all():
                    chosen, idx = dicts, rows_a
                else:
                    chosen, idx = list(compress(dicts, present)), rows_a[present]
                cols.append((pair, q, idx, list(map(operator.itemgetter(q), chosen))))
        extremes: set[int] = set()
        for pair, q, idx, vals in cols:
            idx_a = np.asarray(idx, dtype=np.int64)
            v = np.asarray(vals, dtype=np.float64)  # None -> NaN (a gap in the plot)
            if (pair, q) not in self._seen:
                self._seen.add((pair, q))
                if pair not in self._pair_names:
                    self._pair_names.append(pair)
                label, unit = PAIR_QUANTITIES.get(q, (q, ""))
                color = [style.pair_color(pair, q)]
                # MinMax: zoomed out, a one-step force spike and the minimum gap still show
                rec.log(f"pairs/{pair}/{q}", rr.SeriesLines(names=f"{pair} {q} ({unit})" if unit else f"{pair} {q}",
                                                            colors=color, aggregation_policy="MinMax"), static=True)
                if self._display_entity(pair, q):
                    rec.log(self._display_entity(pair, q), rr.SeriesLines(
                        names=style.series_name(pair, q, self._force_unit[1]), colors=color,
                        aggregation_policy="MinMax"), static=True)
            indexes = self._index(steps[idx_a], ns[idx_a])
            rec.send_columns(f"pairs/{pair}/{q}", indexes=indexes, columns=rr.Scalars.columns(scalars=v))
            if self._display_entity(pair, q):  # the plotted copy: log gap, symlog pressure, prefixed forces
                rec.send_columns(self._display_entity(pair, q), indexes=indexes, columns=rr.Scalars.columns(
                    scalars=style.transform(q, v, self._force_unit[0])))
            finite = np.isfinite(v)
            if finite.any():
                if q == "gap":
                    extremes.add(int(idx_a[np.nanargmin(np.where(finite, v, np.nan))]))
                elif q in ("F_n", "pressure"):
                    extremes.add(int(idx_a[np.nanargmax(np.where(finite, np.abs(v), np.nan))]))
        return extremes

    def _send_frames(self, t: np.ndarray, steps: np.ndarray, extremes: set[int], final: bool,
                     ns: np.ndarray) -> None:
        """Decimate the buffered positions (module docstring) and send the 3-D frames.

        The keep-mask is computed from the times, events and extremes first, so only the
        kept positions are ever converted to arrays."""
        rr, rec = self._rr, self._rec
        n = len(t)
        keep = np.zeros(n, dtype=bool)
        if self._keep_next:                      # rule 1: the first step of the run
            keep[0] = True
            self._keep_next = False
        if self.max_frames_per_s is None:
            keep[:] = True
        else:                                    # rule 2: the first step of each time slot
            bins = np.floor(t * self.max_frames_per_s)
            prev = np.concatenate(([self._last_bin if self._last_bin is not None else np.nan], bins[:-1]))
            keep |= bins != prev
            self._last_bin = bins[-1]
        for g in self._forced:                   # rule 3: the steps either side of an event
            if self._n0 <= g < self._n0 + n:
                keep[g - self._n0] = True
        for i in extremes:                       # rule 4
            keep[i] = True
        if final:
            keep[-1] = True                      # rule 1
        quats = self._orientations(t)
        sel = np.flatnonzero(keep)
        if not len(sel):
            return
        try:
            frames = np.array([self._pos[i] for i in sel], dtype=np.float64)
            frames = frames.reshape(len(sel), -1, 3)   # (F, N, 3)
        except ValueError:  # the number of bodies changed mid-run: no 3-D for this chunk
            return
        f, n_body = frames.shape[0], frames.shape[1]
        if n_body == 0:
            return
        index = self._index(steps[sel], ns[sel])
        q = quats[sel] if quats is not None and quats.shape[1] == n_body else np.tile([0.0, 0.0, 0.0, 1.0], (f, n_body, 1))
        kw = {"centers": frames.reshape(-1, 3), "quaternions": q.reshape(-1, 4)}
        if not self._radii and self._radius_default:  # no rig: radii from the spec, per frame
            kw["half_sizes"] = np.full((f * n_body, 3), self._radius_default)
        rec.send_columns("rig/spheres", indexes=index, columns=rr.Ellipsoids3D.columns(**kw).partition([n_body] * f))
        radii = self._radii if self._radii and len(self._radii) == n_body else [self._radius_default or 0.0] * n_body
        if any(radii):  # the marks: static body-frame geometry, moved by one transform per sphere and frame
            if not self._marks_sent:
                from stokes_cradle.runners.record.view import body_marks

                for b in range(n_body):
                    strips, origin, vector = body_marks(radii[b])
                    rec.log(f"rig/marks/sphere_{b + 1}/rings", rr.LineStrips3D(strips, colors=(250, 220, 60)), static=True)
                    rec.log(f"rig/marks/sphere_{b + 1}/tick", rr.Arrows3D(origins=[origin], vectors=[vector],
                                                                         colors=(200, 40, 160)), static=True)
                self._marks_sent = True
            for b in range(n_body):
                rec.send_columns(f"rig/marks/sphere_{b + 1}", indexes=index,
                                 columns=rr.Transform3D.columns(translation=frames[:, b, :], quaternion=q[:, b, :]))
        strings = [(p, s) for p, s in self._strings if s < n_body]
        if strings:
            pivots = np.array([p for p, _ in strings], dtype=np.float64)
            which = np.array([s for _, s in strings], dtype=np.int64)
            strips = np.stack((np.broadcast_to(pivots, (f,) + pivots.shape), frames[:, which, :]), axis=2)  # (F, S, 2, 3)
            rec.send_columns("rig/strings", indexes=index,
                             columns=rr.LineStrips3D.columns(strips=np.ascontiguousarray(strips.reshape(-1, 2, 3)))  # numpy fast path
                             .partition([len(strings)] * f))
        self._send_films(t[sel], frames, radii, index, f)
        if self._bridge and n_body >= 2:  # the free pair drifts: a frame at its centre of mass, for the contact view
            rec.send_columns("follow", indexes=index, columns=rr.Transform3D.columns(
                translation=self._view_scale * frames[:, :2, :].mean(axis=1)))
        if any(radii):
            self._send_labels(frames, radii, index, f, n_body)
        self.stats["frames"] += f

    def _send_labels(self, frames: np.ndarray, radii, index, f: int, n_body: int) -> None:
        """The spheres' names above them (never on them), one point per sphere and frame."""
        rr, rec = self._rr, self._rec
        offsets = style.sphere_label_offsets(frames, radii, self._planar_motion)
        if not self._labels_sent:
            rec.log("rig/labels", rr.Points3D.from_fields(labels=[f"sphere {b + 1}" for b in range(n_body)],
                                                          colors=[style.sphere_color(b) for b in range(n_body)],
                                                          radii=[0.02 * max(radii)] * n_body, show_labels=True),
                    static=True)
            self._labels_sent = True
        rec.send_columns("rig/labels", indexes=index, columns=rr.Points3D.columns(
            positions=(frames + offsets).reshape(-1, 3)).partition([n_body] * f))

    def _index(self, steps: np.ndarray, ns: np.ndarray) -> list:
        """The time columns of a send: ``step``, ``sim_time`` and, from the first contact
        on, ``since_contact`` (sim time since the first film contact or dry touch: the
        viewer's time axis reads microseconds of the collision, and its cursor opens at
        the contact; the log flushes at that event, so a chunk is all before or all after)."""
        rr = self._rr
        ns = np.asarray(ns).astype(np.int64)
        index = [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("sim_time", duration=ns.astype("timedelta64[ns]"))]
        if self._t_contact is not None:
            rel = ns - int(round(self._t_contact * 1e9))
            index.append(rr.TimeColumn("since_contact", duration=rel.astype("timedelta64[ns]")))
        return index

    def _display_entity(self, pair: str, q: str) -> str | None:
        """Where the plotted copy of a pair quantity goes (None: the raw series is plotted)."""
        if q == "gap":
            return f"pairs/{pair}/display/gap_log10_um"
        if q == "pressure":
            return f"pairs/{pair}/display/pressure_symlog"
        if q in ("F_n", "F_t", "F_c") and self._force_unit[0] != 1.0:
            return f"pairs/{pair}/display/{q}_{self._force_unit[1]}"
        return None

    def _send_spheres(self, t: np.ndarray, index) -> None:
        """Per-sphere series: the velocity (m/s) of every step from its centres,
        (x_k - x_(k-1)) / (t_k - t_(k-1)) -- the engines' semi-implicit Euler sets x_k from
        the velocity after the step, so this is that velocity, exactly -- and the spin
        |omega| (rad/s) from the logged angular velocities."""
        rr, rec = self._rr, self._rec
        try:
            P = np.array(self._pos, dtype=np.float64)
            P = P.reshape(len(self._pos), -1, 3)
        except ValueError:  # the number of bodies changed mid-run: no sphere series for this chunk
            return
        prev = self._last_centres
        if prev is not None and prev[1].shape == P.shape[1:]:
            tt, PP = np.concatenate(([prev[0]], t)), np.concatenate((prev[1][None], P))
        else:
            tt, PP = np.concatenate(([t[0]], t)), np.concatenate((P[:1], P))
        dt = np.diff(tt)
        with np.errstate(divide="ignore", invalid="ignore"):
            V = np.diff(PP, axis=0) / np.where(dt > 0, dt, np.nan)[:, None, None]
        self._last_centres = (float(t[-1]), P[-1].copy())
        W = None
        if self._spins and all(w is not None for w in self._spins):
            try:
                W = np.linalg.norm(np.array(self._spins, dtype=np.float64).reshape(len(self._spins), -1, 3), axis=2)
            except ValueError:
                W = None
        axes = ("v_x", "v_y") if self._planar_motion else ("v_x",)
        for b in range(P.shape[1]):
            color = [style.sphere_color(b)]
            series = [(f"spheres/sphere_{b + 1}/{a}", f"sphere {b + 1} {a} (m/s)", V[:, b, k]) for k, a in enumerate(axes)]
            if W is not None and W.shape[1] == P.shape[1]:
                series.append((f"spheres/sphere_{b + 1}/spin", f"sphere {b + 1} |omega| (rad/s)", W[:, b]))
            for entity, name, values in series:
                if entity not in self._sphere_series:
                    self._sphere_series.append(entity)
                    rec.log(entity, rr.SeriesLines(names=name, colors=color, aggregation_policy="MinMax"), static=True)
                rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=values))

    def _send_films(self, times: np.ndarray, frames: np.ndarray, radii, index, f: int) -> None:
        """The film (or bridge) of every pair that met, as a cylinder per 3-D frame
        (:func:`stokes_cradle.runners.record.view_style.film_geometry`)."""
        rr, rec = self._rr, self._rec
        tags = []  # (pair, label positions (F, 3), short state labels (F,))
        for pair, history in self._film_history.items():
            try:
                i, j = int(pair[0]) - 1, int(pair[1]) - 1
            except (ValueError, IndexError):
                continue
            if len(pair) != 2 or max(i, j) >= frames.shape[1] or not radii[i] or not radii[j]:
                continue
            geo = style.film_geometry(frames[:, i, :], frames[:, j, :], radii[i], radii[j],
                                      self._film_extent.get(pair), style.state_at(history, times))
            name = "bridge" if self._bridge else "film"
            away = style.film_tag_offsets(frames[:, i, :], frames[:, j, :], max(radii[i], radii[j]),
                                          self._planar_motion, len(tags))
            tags.append((pair, geo["centers"] + away,
                         [style.film_tag(pair, s) if s else "" for s in geo["labels"]]))
            if pair not in self._films_sent:
                rec.log(f"rig/{name}/{pair}", rr.Cylinders3D.from_fields(show_labels=False,
                                                                        fill_mode=rr.components.FillMode.Solid),
                        static=True)
                self._films_sent.add(pair)
            rec.send_columns(f"rig/{name}/{pair}", indexes=index, columns=rr.Cylinders3D.columns(
                centers=geo["centers"], lengths=geo["lengths"], radii=geo["radii"], quaternions=geo["quaternions"],
                colors=geo["colors"], labels=[f"{pair} {name}: {s}" if s else "" for s in geo["labels"]])
                .partition([1] * f))
        for pair, positions, labels in tags:  # the state in words below the gap, never on the spheres
            color = style.pair_color(pair)
            rec.send_columns(f"rig/film_state/{pair}", indexes=index, columns=rr.Points3D.columns(
                positions=positions, labels=labels, colors=[color] * f,
                radii=[0.01 * max(radii)] * f, show_labels=[True] * f).partition([1] * f))

    def _orientations(self, t: np.ndarray):
        """Orientations (xyzw, (n, N, 4)) of the buffered steps, integrated from their spins
        (:func:`stokes_cradle.runners.record.view.integrate_orientation`); None when the
        run loop passed no spins (identity orientations are drawn)."""
        if not self._spins or any(s is None for s in self._spins):
            return None
        from stokes_cradle.runners.record.view import integrate_orientation

        try:
            w = np.array(self._spins, dtype=np.float64).reshape(len(self._spins), -1, 3)
        except ValueError:
            return None
        if self._quat is None or self._quat.shape[0] != w.shape[1]:
            self._quat = np.tile([0.0, 0.0, 0.0, 1.0], (w.shape[1], 1))
            t_prev = t[0]
        else:
            t_prev = self._t_prev
        out = integrate_orientation(self._quat, np.concatenate(([t_prev], t)), np.concatenate((w[:1], w)))[1:]
        self._quat, self._t_prev = out[-1], float(t[-1])
        return out
