"""Files and sinks of the Rerun logs: default names, the log's folder (checked before a
run), partial files and their atomic placement, time stamps on the ``sim_time`` timeline,
recording-property values, and the live viewer
:class:`stokes_cradle.runners.record.rerun_log.RerunLog` can spawn (on 127.0.0.1)."""
from __future__ import annotations

import json
import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from stokes_cradle.runners.json_clean import jsonable
from stokes_cradle.scenes.params import ParameterError

def _utc_stamp(now: datetime | None = None) -> str:
    now = datetime.now(timezone.utc) if now is None else now
    if now.tzinfo is None:
        now = now.replace(tzinfo=timezone.utc)
    return now.astimezone(timezone.utc).strftime("%Y%m%dT%H%M%SZ")


def default_log_path(scene: str, engine: str, now: datetime | None = None, directory: str | Path = "logs") -> Path:
    """``logs/<scene>-<engine>-<UTC time>.rrd`` (UTC time like ``20261212T235901Z``).

    If that file already exists, ``-2``, ``-3``, ... is appended before ``.rrd``: an
    existing log is never chosen.  ``now`` (a datetime; naive means UTC) is for tests.
    """
    directory = Path(directory)
    stem = f"{scene}-{engine}-{_utc_stamp(now)}"
    path = directory / f"{stem}.rrd"
    n = 2
    while path.exists():
        path = directory / f"{stem}-{n}.rrd"
        n += 1
    return path



def check_log_folder(path: Path) -> None:
    """Make the folder of the log file ``path`` and check it can be written (ParameterError
    naming the path otherwise); a file where a folder must be is said so (mkdir would only
    say "File exists")."""
    for folder in path.parents:
        if folder.exists():
            if not folder.is_dir():
                raise ParameterError(f"log path {path}: {folder} is a file, not a folder")
            break
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"log path {path}: cannot create its folder ({exc.strerror or exc})") from None
    if not os.access(path.parent, os.W_OK):
        raise ParameterError(f"log path {path}: its folder {path.parent} is not writable")

def part_path(path: Path) -> Path:
    """A fresh partial-file name next to ``path`` (a random tag, so a partial file left by
    an earlier crashed run is never reused or deleted)."""
    return path.with_name(f"{path.name}.{os.urandom(4).hex()}.part")


def place_log(part: Path, path: Path, force: bool) -> Path:
    """Move the finished ``part`` to ``path``.  Without ``force`` an existing ``path`` (a
    file that appeared while the run was going) is never replaced: the log goes to
    ``<stem>-2.rrd``, ``-3``, ... instead, and that path is returned."""
    if force:
        os.replace(part, path)
        return path
    candidate, n = path, 2
    while True:
        try:
            os.link(part, candidate)      # atomic: fails if the name exists
        except FileExistsError:
            candidate = path.with_name(f"{path.stem}-{n}{path.suffix}")
            n += 1
            continue
        except OSError:                   # no hard links on this file system
            if candidate.exists():
                candidate = path.with_name(f"{path.stem}-{n}{path.suffix}")
                n += 1
                continue
            os.replace(part, candidate)
            return candidate
        os.unlink(part)
        return candidate


def seconds_to_ns(t: np.ndarray) -> np.ndarray:
    """Seconds (float64) to rounded integer nanoseconds as timedelta64[ns] (rerun's own
    ``TimeColumn`` truncates float arrays; ``set_time`` rounds: we round everywhere)."""
    return np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def distinct_ns(t: np.ndarray, last: int | None) -> np.ndarray:
    """Rounded integer nanoseconds, made strictly increasing after ``last`` (the previous
    chunk's last stamp): a stamp not above the one before becomes that one + 1 ns."""
    ns = np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)
    if len(ns):
        base = np.arange(len(ns), dtype=np.int64)
        floor = ns[0] - 1 if last is None else int(last)
        # running max of (ns - index) keeps ns[k] >= ns[k-1] + 1 with the least shift
        ns = np.maximum.accumulate(np.maximum(ns - base, floor + 1)) + base
    return ns


def property_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """Flat scalar values for a recording property (AnyValues): numbers, strings, bools;
    None (unset) is left out."""
    out = {}
    for k, v in values.items():
        if isinstance(v, bool) or isinstance(v, (int, float, str)):
            out[str(k)] = v
        elif v is None:
            continue
        else:
            out[str(k)] = json.dumps(jsonable(v))
    return out


def result_summary(record: Mapping[str, Any]) -> dict[str, Any]:
    """The result's headline numbers for the ``result`` recording property."""
    out = {"outcome": record.get("outcome"), "status": record.get("status", "incomplete"),
           "settled": (record.get("extra") or {}).get("settled"),
           "sim_time_s": record.get("sim_time"), "wall_s": record.get("wall_s"),
           "engine_steps": record.get("engine_steps"), "binary_collisions": record.get("binary_collisions")}
    for k, v in (record.get("numbers") or {}).items():
        out[k] = v
    for pair, rec in (record.get("restitution") or {}).items():
        for k, v in (rec or {}).items():
            out[f"{k}_{pair}"] = v
    if record.get("reason"):
        out["reason"] = record["reason"]
    return out


def rig_record(rig: Any) -> dict | None:
    """The rig of a run as plain JSON (spheres, strings, pairs, gravity, meta) for the
    log's ``run/spec``; None without a rig (the theory)."""
    if rig is None:
        return None
    return jsonable({
        "name": getattr(rig, "name", None),
        "spheres": [{"name": s.name, "radius": s.radius, "mass": s.mass, "position": s.position,
                     "velocity": s.velocity} for s in getattr(rig, "spheres", ())],
        "strings": [{"name": s.name, "sphere": s.sphere, "pivot": s.pivot, "length": s.length}
                    for s in getattr(rig, "strings", ())],
        "pairs": [list(p) for p in getattr(rig, "pairs", ())],
        "gravity": getattr(rig, "gravity", None),
        "meta": getattr(rig, "meta", None),
    })
