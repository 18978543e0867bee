"""What a sweep worker does: run a task (a list of points on one engine) and return rows.

A task is plain picklable data (a dict), the same for every executor (in-process, the
local process pool, Dask):

    {'scene', 'preset', 'fixed' (the --set values), 'engine', 'points': [(point, inputs)],
     'settings' (NumericalSettings or None), 'run_options' (e.g. verify, tol),
     'context': {'sweep_id', 'axes', 'version'}}

Every point is resolved exactly as ``cradle run`` resolves it (defaults, preset, --set,
the axes' values) and run with :func:`stokes_cradle.runners.run_spec.execute`; the theory's
points go through their vectorised paths (:mod:`stokes_cradle.runners.sweep.theory_batch`).
A point that fails becomes a row with its reason (``status`` invalid / unstable /
failed): a task never raises for one point.  Workers are long-lived processes, so the
modules and engine libraries are imported once per worker (:func:`warm_up`), not per point.
"""
from __future__ import annotations

import functools
import inspect
import time
from pathlib import Path
import traceback
from typing import Any

from stokes_cradle.runners.sweep.table import base_row, failed_row, result_row
from stokes_cradle.scenes.params import ParameterError

_WARM: set[str] = set()
#: the key of a task's first row that says how many of its rig runs took a shared swing and
#: how many stepped their own (:mod:`stokes_cradle.runners.rig.shared_swing`): (shared,
#: stepped); never written to the table
SWINGS = "swings_shared"
#: the key of a row that says its task's vectorised theory batch failed and its points were
#: computed one at a time: (points, the batch's error); never written to the table
BATCH_RETRIED = "batch_retried"


RUN_PATH = ("stokes_cradle.runners.sweep.tasks", "stokes_cradle.runners.run_spec", "stokes_cradle.runners.theory")
ENGINE_PATHS = {
    "mujoco": ("stokes_cradle.runners.engines.mujoco", "stokes_cradle.runners.rig.run_loop"),
    "pybullet": ("stokes_cradle.runners.engines.pybullet", "stokes_cradle.runners.rig.run_loop"),
}


def preload_modules(engines=("theory", "mujoco", "pybullet")) -> list[str]:
    """The modules a worker of a sweep over ``engines`` runs (the run path, each engine's
    stepper and the rig loop), in import order: a local pool's fork server imports them
    once, so that its workers start with them instead of importing them each."""
    names = list(RUN_PATH)
    for name in engines:
        for family, modules in ENGINE_PATHS.items():
            if name.startswith(family):
                names += [m for m in modules if m not in names]
    return names


def warm_up(engines=("theory", "mujoco", "pybullet")) -> None:
    """Import the run path and the engine libraries once in this process (worker
    initialiser), so no point pays for them (in a fork-server worker they are there
    already: :func:`preload_modules`)."""
    import importlib

    for name in engines:
        if name in _WARM:
            continue
        for module in preload_modules((name,)):
            importlib.import_module(module)
        _WARM.add(name)


@functools.lru_cache(maxsize=4)
def _accepted(function) -> frozenset:
    """The keyword names ``function`` takes (looked up once: ~0.1 ms a point otherwise)."""
    return frozenset(inspect.signature(function).parameters)


def _execute(spec, engine: str, settings, run_options: dict, log=None):
    """run_spec.execute, forwarding the run options (verify, tol, ...) it accepts."""
    from stokes_cradle.runners.run_spec import execute

    if run_options:
        accepted = _accepted(execute)
        options = {k: v for k, v in run_options.items() if k in accepted}
        if engine.endswith("-native"):  # nothing of ours to compile: the baselines take the Python loop
            options.pop("kernel", None)
        return execute(spec, engine, settings, log, **options)
    return execute(spec, engine, settings, log)


def _point_log(task: dict, point: int, inputs: dict):
    """The Rerun log of one sweep row (``--log DIR``): ``DIR/<point>-<engine>.rrd``, with a
    ``sweep`` recording property (sweep id, point, the varied inputs) beside the run's own
    ``params`` and ``result`` properties, so the viewer filters the rows by parameter."""
    if not task.get("log_dir"):
        return None
    from stokes_cradle.runners.record.rerun_log import RerunLog

    path = Path(task["log_dir"]) / f"{point:05d}-{task['engine']}.rrd"
    props = {"sweep_id": task["context"]["sweep_id"], "point": point, "engine": task["engine"], **inputs}
    label = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in inputs.items()) or f"#{point}"
    return RerunLog(path, force=True, properties={"sweep": props}, shared_layout=True,  # opened side by side
                    label=label)


def _resolve(task: dict, inputs: dict):
    from stokes_cradle.scenes.catalog import resolve

    from stokes_cradle.scenes.catalog import scene

    values = dict(task["fixed"])
    values.update(inputs)
    if task.get("body") is not None:  # a body list (scenes/body_file.py) with this point's values set
        from stokes_cradle.runners.sweep.grid import body_spec

        return body_spec(task["body"], values)
    if task.get("base"):  # a scene file's parameters, applied as a preset's (docs/scene-files.md)
        return scene(task["scene"]).resolve(task["preset"], values, base=task["base"])
    return resolve(task["scene"], task["preset"], values)


def _base(task: dict, point: int, inputs: dict) -> dict:
    shown = dict(task["fixed"])
    shown.update(inputs)
    return base_row(point, task["engine"], shown, task["preset"], task["context"])


def _engine_rows(task: dict) -> list[dict]:
    """The rows of a rig engine's task; its points share their swings
    (:mod:`stokes_cradle.runners.rig.shared_swing`) unless the task says ``share_swing``
    False."""
    warm_up((task["engine"],))
    from stokes_cradle.runners.rig.shared_swing import sharing

    if not task.get("share_swing", True):
        return _point_rows(task)
    with sharing() as cache:
        rows = _point_rows(task)
    if rows and (cache.shared or cache.stepped):
        rows[0][SWINGS] = (cache.shared, cache.stepped)
    return rows


def _point_rows(task: dict) -> list[dict]:
    from stokes_cradle.runners.errors import RunUnstable

    rows = []
    for point, inputs in task["points"]:
        row = _base(task, point, inputs)
        try:
            spec = _resolve(task, inputs)
        except ParameterError as exc:
            rows.append(failed_row(row, "invalid", str(exc)))
            continue
        log = _point_log(task, point, inputs)
        if log is not None:
            row["log"] = str(log.path)
        try:
            result = _execute(spec, task["engine"], task.get("settings"), task.get("run_options") or {}, log)
        except RunUnstable as exc:
            rows.append(failed_row(row, "unstable", str(exc), partial=exc.result, inputs=row))
            continue
        except ParameterError as exc:
            rows.append(failed_row(row, "invalid", str(exc)))
            continue
        except Exception as exc:  # noqa: BLE001 - one point's failure never stops the sweep
            where = traceback.extract_tb(exc.__traceback__)[-1]
            rows.append(failed_row(row, "failed", f"{type(exc).__name__}: {exc} (at {where.filename}:{where.lineno})"))
            continue
        rows.append(result_row(row, result, row))
    return rows


def _theory_rows(task: dict) -> list[dict]:
    from stokes_cradle.runners.sweep.theory_batch import theory_results

    rows: list[dict[str, Any] | None] = []
    specs, where = [], []
    for point, inputs in task["points"]:
        row = _base(task, point, inputs)
        try:
            specs.append(_resolve(task, inputs))
            where.append(len(rows))
            rows.append(row)
        except ParameterError as exc:
            rows.append(failed_row(row, "invalid", str(exc)))
    retried = None
    try:
        results = theory_results(task["scene"], specs)
    except Exception as exc:  # noqa: BLE001 - one point at a time, to name the bad ones; said in the report
        retried = f"{type(exc).__name__}: {str(exc)[:200]}"
        results = []
        for spec in specs:
            try:
                results.extend(theory_results(task["scene"], [spec]))
            except Exception as exc:  # noqa: BLE001
                results.append(exc)
    for k, res in zip(where, results):
        row = rows[k]
        if isinstance(res, ParameterError):
            failed_row(row, "invalid", str(res))
        elif isinstance(res, Exception):
            failed_row(row, "failed", f"{type(res).__name__}: {res}")
        else:
            result_row(row, res, row)
    if retried is not None and where:  # run_sweep takes it off the row into the sweep's report
        rows[where[0]][BATCH_RETRIED] = (len(where), retried)
    return rows


def run_task(task: dict) -> list[dict]:
    """Rows of every point of ``task`` (see the module docstring)."""
    t = time.perf_counter()
    # a logged theory row, and a described rig's theory (not in the vectorised batch), run on their own
    batch = task["engine"] == "theory" and not task.get("log_dir") and task.get("body") is None
    rows = _theory_rows(task) if batch else _engine_rows(task)
    for row in rows:
        row.setdefault("wall_s", (time.perf_counter() - t) / max(len(rows), 1))
    return rows
