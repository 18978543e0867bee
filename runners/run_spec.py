"""Run a resolved scene spec on an engine: the one path every face takes (``sc.run``,
``cradle run``, sweeps, the demo, the benchmarks).  The theory runs once; a rig run is
repeated at refined numerical settings until its error estimate meets the tolerance
(:mod:`stokes_cradle.runners.rig.accuracy`), then logged if asked.

Also here: the notes on inputs a run does not use (said, never silently dropped), which
``sc.run`` gives as warnings and ``cradle run`` prints.
"""
from __future__ import annotations

import time
import warnings
from typing import Any, Mapping

from stokes_cradle.runners.engines.names import ENGINES, KERNELS
from stokes_cradle.runners.errors import ParameterError, RunUnstable, UsageError
from stokes_cradle.runners.result import RunResult
from stokes_cradle.scenes.params import shown


def execute(spec, engine: str = "theory", settings=None, log=None, *, tol=None, verify: bool = True,
            budget=None, kernel: str | None = None, twin_thread: bool = False) -> RunResult:
    """Run a resolved scene ``spec`` on ``engine`` with numerical ``settings`` (rig engines
    only) and an optional log (:class:`stokes_cradle.runners.record.rerun_log.RerunLog`);
    returns the :class:`RunResult`, its numbers (St, Ca, Re, Ce) and its ``accuracy``
    record filled in.

    Rig engines with ``verify`` (default): the run is repeated at refined policies until
    its estimated error meets ``tol`` or ``budget`` is spent, and the finest run is
    returned (:mod:`stokes_cradle.runners.rig.accuracy`; ``tol``: None for 1 % of v_imp in
    velocities, 0.01 in each restitution coefficient and 1 % in theta_R, a number for all
    three, a mapping or the ``--tol`` text ``v=0.01,e=0.01,theta_R=0.01``; ``budget``: None
    for 10 levels, 4e6 steps, 60 s wall, or a mapping / the ``--budget`` text
    ``levels=6,steps=1e6,wall=30``).  With a log file every level of the check is logged
    while it runs (each replacing the one before; an interrupted check leaves the last
    level's log, marked incomplete with the level and the time it reached), and the
    reported level is run once more with the log attached (runs are deterministic: the
    same result), its accuracy record in the log's result.  ``verify=False``
    runs once at ``settings`` (sweeps) and says the error was not estimated.  ``kernel``
    (rig engines): 'python' or 'compiled' (default: compiled where it is built; the same
    steps and results either way, docs/compiled-loop.md); ``result.extra['kernel']`` says
    which ran and why.  ``twin_thread`` (verified rig runs without a log file): the refined
    twin steps on a second thread while the default level runs, the same results in less
    wall time where a core is free (:mod:`stokes_cradle.runners.rig.twin_thread`; off by
    default: sweeps keep their own threads)."""
    if kernel is not None and kernel not in KERNELS:
        raise ParameterError(f"parameter kernel={kernel!r} is not allowed: expected one of {', '.join(KERNELS)}")
    if engine != "theory" or tol is not None or budget is not None:  # (a theory run without them checks none)
        from stokes_cradle.runners.rig.accuracy_options import parse_budget, parse_tolerance

        tolerance, spend = parse_tolerance(tol), parse_budget(budget)  # bad input fails before any run
    if engine == "theory":
        if kernel is not None:
            raise ParameterError(f"parameter kernel={kernel} is not allowed with engine theory: the theory has no "
                                 "step loop (kernel= chooses who steps a rig engine: mujoco, pybullet)")
        return _theory_run(spec, log)
    if engine not in ENGINES:
        raise UsageError(f"unknown engine {shown(engine)!r}; known: {', '.join(ENGINES)}")
    try:
        return _rig_run(spec, engine, settings, log, verify, tolerance, spend, kernel, twin_thread)
    except BaseException:  # also before the loop's own guard (building the world): finalise the log
        if log is not None and hasattr(log, "close"):
            log.close()
        raise


def _theory_run(spec, log) -> RunResult:
    """The theory's run of ``spec``, its accuracy record, and its log if asked: what the log
    holds, and why not its time history if it has none, goes into ``extra['theory_log']``,
    the summary and a warning (never dropped)."""
    from stokes_cradle.runners.rig.accuracy_records import theory_accuracy
    from stokes_cradle.runners.theory import run_theory

    result = run_theory(spec)
    result.accuracy = theory_accuracy(result)
    if log is None:
        return result
    from stokes_cradle.runners.record.theory_log import log_theory

    try:
        summary = log_theory(log, spec, result)
    except BaseException:  # Ctrl-C, SIGTERM, a bug: the log is finalised, marked incomplete
        getattr(log, "close", lambda: None)()
        raise
    result.extra["theory_log"] = summary
    if not summary.get("history"):
        warnings.warn(f"the log of this theory run has no time history: {summary.get('reason')}; "
                      "it holds the result and its events only", stacklevel=4)
    return result


def _rig_run(spec, engine: str, settings, log, verify: bool, tolerance, spend, kernel, twin_thread=False) -> RunResult:
    """A rig engine's run of ``spec``: once (native baselines, ``verify=False``), or verified
    (:func:`stokes_cradle.runners.rig.accuracy.verified_run` over refined levels of one rig
    geometry), the reported level then run again with the log attached."""
    import threading  # a theory run needs none (~1 ms of its start)

    from stokes_cradle.runners.rig import accuracy as acc
    from stokes_cradle.runners.rig.run_loop import run as run_rig

    if engine.endswith("-native") or not verify:
        result = run_rig(spec, engine, settings=settings, log=log, kernel=kernel)
        result.accuracy = acc.native_accuracy() if engine.endswith("-native") else acc.unverified_accuracy()
        return result
    # the rig geometry and its pair models, built once for every level of the verified run
    # (they depend on the spec only, not on the numerical settings)
    rig, models = [], []
    level_logs = []  # with a log file, each level of the error check is logged as it runs
    file_log = log if log is not None and getattr(log, "path", None) is not None and \
        hasattr(log, "for_level") else None

    building = threading.Lock()  # the twin's thread and this one ask for the rig at once

    def level(s, log=None):
        with building:
            if not rig:
                from stokes_cradle.runners.rig.pair_model import pair_models
                from stokes_cradle.runners.rig.run_loop import check_rig_spec
                from stokes_cradle.scenes.rig_builder import rig_from_spec

                check_rig_spec(spec)  # what run_rig refuses before building anything, refused first here too
                built = rig_from_spec(spec)
                models.append(pair_models(spec, built, float(spec.v_imp)))  # (as run_rig builds them)
                rig.append(built)
        if log is None and file_log is not None:
            # an interrupted check leaves this level's log, readable, saying where it stopped
            log = file_log.for_level(len(level_logs), level_logs[-1].path if level_logs else None)
            level_logs.append(log)
            try:
                return run_rig(spec, engine, settings=s, log=log, kernel=kernel, rig=rig[0], models=models[0])
            except BaseException:  # also before the loop's own guard (building the world)
                log.close()
                raise
        return run_rig(spec, engine, settings=s, log=log, kernel=kernel, rig=rig[0], models=models[0])

    try:
        result = acc.verified_run(spec, level, settings, tolerance, spend,
                                  twin_thread=twin_thread and file_log is None)
    except RunUnstable:
        if log is not None:
            if level_logs:
                log.take_over(level_logs[-1].path)
            level(settings, log)  # the same run, logged: raises again, log kept
        raise
    if log is not None:
        record = result.accuracy
        w = time.perf_counter()
        if level_logs:  # the reported run replaces the check's last level log (ours) in place
            log.take_over(level_logs[-1].path)
        result = level(acc.refined(settings, record["reported_level"]), log)
        record["cost"]["log_rerun_wall_s"] = time.perf_counter() - w
        result.accuracy = record
    return result


def ignored_inputs(spec, engine: str, given: Mapping[str, Any], numerics_given: bool) -> list[str]:
    """Inputs a user gave that this run does not use (said, never silently dropped)."""
    notes = []
    if engine == "theory":
        if numerics_given:
            notes.append("--dt-policy/--dt/--numerics set the rig engines' time steps; the theory ignores them")
        for name in ("start", "string_length", "string_stiffness"):
            if name in given and spec.scene in ("stokes-cradle", "newtons-cradle", "wet-pair"):
                notes.append(f"parameter {name} shapes the rig; the theory's binary collisions do not use it")
    if spec.scene == "newtons-cradle" and "e_dry" in given and spec["law"] != "hard":
        notes.append(f"parameter e_dry is used by law=hard only; law={spec['law']} takes its Table 2.3 coefficients")
    return notes


def verification_notes(engine: str, tol, verify: bool, budget) -> list[str]:
    """Error-check options that a run on ``engine`` does not use (said, never dropped)."""
    given = [name for name, on in (("tol", tol is not None), ("budget", budget is not None),
                                    ("no-verify", not verify)) if on]
    if not given or engine in ("mujoco", "pybullet"):
        return []
    why = ("the theory's error is exact (closed form) or its integrator's tolerance" if engine == "theory"
           else "a native baseline's error is that of the engine's contact model, not estimated")
    return [f"{', '.join('--' + g for g in given)} set the rig engines' error check; {why}"]
