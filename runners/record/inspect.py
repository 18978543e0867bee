"""Read a run's Rerun file back (from disk, not memory) and summarise it.

:func:`inspect_rrd` opens the ``.rrd`` written by :class:`stokes_cradle.runners.record.rerun_log.RerunLog` with
``rerun.chunk.RrdReader`` and pyarrow, and returns plain data: scene, engine, preset,
parameters, the result record (outcome, velocities, ...), the event list, per-pair
extremes (minimum gap, maximum pressure, maximum |F| of each force, maximum |v_n|), the
number of logged steps and the sim-time span.  :func:`format_inspection` prints it.
"""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from stokes_cradle.scenes.params import ParameterError


def _flat(column) -> np.ndarray:
    """A rerun component column (list<double>, one value per row) as a float64 array."""
    import pyarrow as pa

    if pa.types.is_list(column.type) or pa.types.is_large_list(column.type):
        column = column.flatten()
    return np.asarray(column.to_numpy(zero_copy_only=False), dtype=np.float64)


def _strings(column) -> list[str]:
    import pyarrow as pa

    if pa.types.is_list(column.type) or pa.types.is_large_list(column.type):
        return [None if v is None else (v[0] if v else None) for v in column.to_pylist()]
    return column.to_pylist()


def _ns_seconds(column) -> np.ndarray:
    """A duration[ns] timeline column as float64 seconds."""
    return column.cast("int64").to_numpy(zero_copy_only=False).astype(np.float64) * 1e-9


def _col(batch, name: str):
    try:
        return batch.column(name)
    except KeyError:
        return None


def inspect_rrd(path: str | Path) -> dict[str, Any]:
    """Summarise the Rerun recording at ``path`` (see the module docstring).

    Raises :class:`ParameterError` (one line) if the file does not exist or is not a
    recording written by this toolkit.  The steps: read the chunks (:func:`_read_chunks`),
    sort them into the run's records (:class:`_Contents`), the per-pair extremes
    (:func:`_pair_extremes`), the blueprint's views (:func:`_views`; a blueprint that
    cannot be read is said in ``views_note``, never hidden).
    """
    path = Path(path)
    reader, stores, chunks = _read_chunks(path)
    found = _Contents()
    for chunk in chunks:
        found.add(chunk)
    if not found.spec and found.result is None:  # a Rerun file, but no run of ours in it
        app = getattr(stores[0], "application_id", "?") if stores else "?"
        raise ParameterError(f"log file {path} is a Rerun recording of application {str(app)[:60]!r}, not one "
                             "written by cradle (no run/spec or run/result in it): nothing to inspect")
    samples, t_span = found.step_span()
    found.events.sort(key=lambda e: e["t"])
    spec, result = found.spec, found.result or {}
    views, views_note = _views(reader)
    return {
        "path": str(path),
        "size_bytes": path.stat().st_size,
        "scene": spec.get("scene") or result.get("scene"),
        "engine": spec.get("engine") or result.get("engine"),
        "preset": spec.get("preset"),
        "params": spec.get("params", {}),
        "interactions": spec.get("interactions", []),
        "rig": spec.get("rig"),
        "outcome": result.get("outcome"),
        "result": result,
        "complete": bool(result) and result.get("outcome") != "incomplete",
        "events": found.events,
        "pairs": _pair_extremes(found.series, found.exact_times()),
        "samples": samples,
        "frames_3d": found.frames,
        "sim_time_span": t_span,
        "blueprint": bool(reader.blueprints()),
        "views": views,
        "views_note": views_note,
        "scene_file": found.texts.get("scene_file"),
        "scene_file_source": found.texts.get("scene_file_source"),
    }


def _read_chunks(path: Path):
    """(reader, recordings, the first recording's chunks) of the file; a missing file or
    one that is not a Rerun recording is a one-line ParameterError."""
    import rerun as rr

    if not path.is_file():
        raise ParameterError(f"log file {path} does not exist")
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:  # said in our one line, not as a RerunWarning
            warnings.simplefilter("always")
            reader = rr.chunk.RrdReader(path)
        stores = reader.recordings()
        if not stores:
            raise ParameterError(f"log file {path} holds no recording")
        chunks = list(reader.stream(store=stores[0]))
    except ParameterError:
        raise
    except Exception as exc:  # corrupt / not an rrd: the reason goes into the one line
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if any("footer" in str(w.message) for w in caught):
            why = "it has no RRD footer: an unfinished (.part) or truncated file; " + why
        raise ParameterError(f"log file {path} cannot be read as a Rerun recording: {why}") from None
    return reader, stores, chunks


class _Contents:
    """The run's records found in a recording's chunks: the spec and result documents,
    the scene file's text and source, events, per-(pair, quantity) series (step, sim time (s), value), the exact step times
    (``run/t``) and the number of 3-D frames."""

    def __init__(self):
        self.spec: dict[str, Any] = {}
        self.texts: dict[str, str] = {}  # the scene file the run came from, and its source
        self.result: dict[str, Any] | None = None
        self.events: list[dict[str, Any]] = []
        self.series: dict[tuple[str, str], list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        self.step_t: list[np.ndarray] = []
        self.step_idx: list[np.ndarray] = []
        self.frames = 0

    def add(self, chunk) -> None:
        """File one chunk by its entity path."""
        entity = chunk.entity_path.strip("/")
        batch = chunk.to_record_batch()
        if entity == "run/spec":
            self.spec = json.loads(_strings(batch.column("TextDocument:text"))[0])
        elif entity in ("run/scene_file", "run/scene_file_source"):
            self.texts[entity.split("/", 1)[1]] = _strings(batch.column("TextDocument:text"))[0]
        elif entity == "run/result":
            self.result = json.loads(_strings(batch.column("TextDocument:text"))[0])
        elif entity == "run/t":
            if _col(batch, "Scalars:scalars") is not None:
                self.step_t.append(_flat(batch.column("Scalars:scalars")))
                self.step_idx.append(batch.column("step").to_numpy(zero_copy_only=False))
        elif entity == "events":
            if _col(batch, "event_t") is None:
                return
            ts = _flat(batch.column("event_t"))
            pairs = _strings(batch.column("event_pair"))
            kinds = _strings(batch.column("event_kind"))
            details = _strings(batch.column("event_detail"))
            for t, p, k, d in zip(ts, pairs, kinds, details):
                self.events.append({"t": float(t), "pair": p, "kind": k, "detail": d})
        elif entity.startswith("pairs/") and entity.count("/") == 2:
            if _col(batch, "Scalars:scalars") is None:
                return  # the static SeriesLines styling row
            _, pair, q = entity.split("/")
            self.series.setdefault((pair, q), []).append(
                (batch.column("step").to_numpy(zero_copy_only=False),
                 _ns_seconds(batch.column("sim_time")), _flat(batch.column("Scalars:scalars"))))
        elif entity == "rig/spheres" and not chunk.is_static:
            self.frames += chunk.num_rows

    def exact_times(self) -> dict:
        """step -> its exact float64 time (``run/t``; the sim_time timeline is in ns, made distinct)."""
        exact_t = {}
        for ts, ns in zip(self.step_t, self.step_idx):
            exact_t.update(zip(np.asarray(ns).tolist(), np.asarray(ts).tolist()))
        return exact_t

    def step_span(self) -> tuple[int, tuple]:
        """(logged steps, (first, last) sim time (s), None if no step was logged)."""
        if not self.step_t:
            return 0, (None, None)
        t_all = np.concatenate(self.step_t)
        n_all = np.concatenate(self.step_idx)
        return int(len(np.unique(n_all))), (float(t_all.min()), float(t_all.max()))


def _pair_extremes(series, exact_t: dict) -> dict[str, dict[str, Any]]:
    """Per pair: the samples of each quantity and its extremes (the minimum gap, the
    maximum pressure, the maximum |F_n|, |F_t|, |F_c|, |v_n|, the range of the others),
    each with its time (s)."""
    pairs_out: dict[str, dict[str, Any]] = {}
    for (pair, q), parts in sorted(series.items()):
        steps = np.concatenate([p[0] for p in parts])
        times = np.concatenate([p[1] for p in parts])
        vals = np.concatenate([p[2] for p in parts])
        order = np.argsort(steps, kind="stable")
        steps, times, vals = steps[order], times[order], vals[order]
        if exact_t:
            times = np.array([exact_t.get(int(k), t) for k, t in zip(steps, times)], dtype=np.float64)
        rec = pairs_out.setdefault(pair, {})
        finite = np.isfinite(vals)
        rec.setdefault("samples", {})[q] = int(len(vals))
        if not finite.any():
            continue
        v = np.where(finite, vals, np.nan)
        if q == "gap":
            i = int(np.nanargmin(v))
            rec["gap_min"] = float(vals[i])
            rec["gap_min_t"] = float(times[i])
            rec["gap_min_step"] = int(steps[i])
        elif q == "pressure":
            i = int(np.nanargmax(v))
            rec["pressure_max"] = float(vals[i])
            rec["pressure_max_t"] = float(times[i])
        elif q in ("F_n", "F_t", "F_c", "v_n"):
            i = int(np.nanargmax(np.abs(v)))
            rec[f"{q}_absmax"] = float(abs(vals[i]))
            rec[f"{q}_absmax_t"] = float(times[i])
        else:
            rec[f"{q}_min"] = float(np.nanmin(v))
            rec[f"{q}_max"] = float(np.nanmax(v))
    return pairs_out


def final_blueprint(reader) -> list:
    """[the blueprint store of the log's final layout] (its root container is named
    :data:`stokes_cradle.runners.record.view.FINAL_LAYOUT`), else [the last store] (a log
    written before the layout was sent twice), or []."""
    from stokes_cradle.runners.record.view import FINAL_LAYOUT

    stores = list(reader.blueprints())
    for store in stores:
        for chunk in reader.stream(store=store):
            if chunk.entity_path.startswith("/container/"):
                name = _col(chunk.to_record_batch(), "ContainerBlueprint:display_name")
                if name is not None and FINAL_LAYOUT in _strings(name):
                    return [store]
    return stores[-1:]


def _views(reader) -> tuple[list[tuple[str, str]], str | None]:
    """(kind, title) of every view in the file's blueprint, e.g. ('TimeSeries', 'gap (m)'),
    and None; or the views read before a blueprint chunk could not be read, and why (the
    blueprint is a convenience: the inspection goes on, the reason is reported).  A log
    holds the layout sent at its start and the final one sent at its end, which the viewer
    ends on: the final one is read (:func:`final_blueprint`)."""
    views = []
    note = None
    try:
        for store in final_blueprint(reader):
            for chunk in reader.stream(store=store):
                if not chunk.entity_path.startswith("/view/") or chunk.entity_path.endswith("ViewContents"):
                    continue
                batch = chunk.to_record_batch()
                kind = _col(batch, "ViewBlueprint:class_identifier")
                name = _col(batch, "ViewBlueprint:display_name")
                if kind is not None:
                    views.append((_strings(kind)[0], _strings(name)[0] if name is not None else None))
    except Exception as exc:  # noqa: BLE001 - any reader failure: said in views_note
        note = f"the blueprint could not be read ({type(exc).__name__}: {str(exc)[:160]}); views listed before it only"
    return sorted(views, key=lambda v: (v[0] or "", v[1] or "")), note


def _g(x: Any, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.6g}{(' ' + unit) if unit else ''}"


def format_inspection(info: dict[str, Any]) -> str:
    """A readable multi-line report of :func:`inspect_rrd`'s dict."""
    lines = [f"{info['path']}  ({info['size_bytes'] / 1024:.1f} KiB)"]
    head = f"{info.get('scene')}" + (f" [{info['preset']}]" if info.get("preset") else "") + f" on {info.get('engine')}"
    lines.append(f"  run          {head}")
    lines.append(f"  outcome      {info.get('outcome') or '- (no result record: the run did not finish)'}")
    t0, t1 = info.get("sim_time_span") or (None, None)
    span = f"{_g(t0, 's')} .. {_g(t1, 's')}" if t0 is not None else "-"
    lines.append(f"  steps        {info.get('samples', 0)} logged, sim time {span}, {info.get('frames_3d', 0)} 3-D frames")
    params = info.get("params") or {}
    if params:
        text = "  ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items() if v is not None)
        lines.append(f"  parameters   {text}")
    result = info.get("result") or {}
    for name, vel in (result.get("velocities") or {}).items():
        if vel:
            lines.append(f"  {name:12s} u = ({', '.join(_g(c) for c in vel)}) m/s")
    for pair, rec in (result.get("restitution") or {}).items():
        items = "  ".join(f"{k}={v:.4f}" for k, v in rec.items() if isinstance(v, (int, float)))
        lines.append(f"  pair {pair:7s} {items}")
    for pair, rec in (info.get("pairs") or {}).items():
        parts = []
        if "gap_min" in rec:
            parts.append(f"gap min {_g(rec['gap_min'], 'm')} at {_g(rec['gap_min_t'], 's')}")
        if "pressure_max" in rec:
            parts.append(f"p max {_g(rec['pressure_max'], 'Pa')}")
        for q, unit in (("v_n", "m/s"), ("F_n", "N"), ("F_t", "N"), ("F_c", "N")):
            if f"{q}_absmax" in rec:
                parts.append(f"|{q}| max {_g(rec[f'{q}_absmax'], unit)}")
        for q, unit in (("beta", "rad"), ("omega", "rad/s"), ("xi", "rad/s")):
            if f"{q}_min" in rec:
                parts.append(f"{q} {_g(rec[f'{q}_min'])} .. {_g(rec[f'{q}_max'], unit)}")
        lines.append(f"  pair {pair:7s} " + ("; ".join(parts) if parts else "(no extremes)"))
    if info.get("views_note"):
        lines.append(f"  note         {info['views_note']}")
    events = info.get("events") or []
    lines.append(f"  events       {len(events)}")
    for e in events:
        lines.append(f"    t={e['t']:.9g} s  pair {e['pair'] or '-':4s} {e['kind']}" + (f"  {e['detail']}" if e.get("detail") else ""))
    return "\n".join(lines)
