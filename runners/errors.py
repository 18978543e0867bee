"""Every exception the toolkit raises on purpose, in one module at the bottom of
``runners/`` (it imports only :mod:`stokes_cradle.forces.errors` and the standard library),
so that any module can catch one by class (``except RunUnstable``), never by its name.

=================  =====================================================================
ParameterError     a user's input is not allowed: one line naming the parameter, its
                   value, the allowed range and the unit (a :class:`ValueError`; exit 2)
UsageError         an unknown scene, preset, engine or option (a ParameterError; exit 2)
CliError           a user error found by the command line's parser itself (exit 2)
EngineUnstable     the engine's integration blew up (NaN/Inf, huge values, a reset)
RunUnstable        a rig run went unstable: where, why, a cure, the partial result (exit 3)
SweepIncomplete    a sweep lost rows with a worker process that died: how many, where the
                   finished rows are kept, what to do (``sc.sweep``; the CLI exits 1)
WorkersCannotStart a sweep's pool lost its worker processes before any of them started
                   (a SweepIncomplete; the usual cause: a script without the ``__main__``
                   guard; exit 1)
Interrupted        SIGINT or SIGTERM arrived (a :class:`KeyboardInterrupt`; exit 128 + n)
=================  =====================================================================

``ParameterError`` and ``UsageError`` are defined in :mod:`stokes_cradle.forces.errors`
(the pure physics validates its own coefficients and imports nothing of the rest) and
handed on here.
"""
from __future__ import annotations

import signal

from stokes_cradle.forces.errors import ParameterError, UsageError

__all__ = ["CliError", "EngineUnstable", "Interrupted", "ParameterError", "RunUnstable", "SweepIncomplete", "UsageError",
           "WorkersCannotStart"]


class CliError(UsageError):
    """A user error detected in the CLI itself (argparse's, turned into one line)."""


class EngineUnstable(RuntimeError):
    """The engine's integration blew up (NaN/Inf/huge values, or the engine reset its
    state); the message says where and why.  Usual cures: a smaller dt, or an injected
    force law that is stable at this dt."""


class RunUnstable(RuntimeError):
    """A run that went unstable.  ``where`` (dict: t, step, pair), ``why`` (text) and
    ``result`` (the partial :class:`~stokes_cradle.runners.result.RunResult`, outcome
    'unstable') are attributes; the message is one readable line with a suggested cure."""

    def __init__(self, why: str, where: dict, result):
        self.why = why
        self.where = where
        self.result = result
        loc = ", ".join(f"{k}={v:.9g}" if isinstance(v, float) else f"{k}={v}" for k, v in where.items())
        policy = ((result.extra or {}).get("settings") or {}).get("policy", "adaptive")
        if why.startswith("step limit"):
            cure = "raise --numerics max_steps or shorten the run"
        elif policy == "fixed":
            cure = "try a smaller --dt or --dt-policy adaptive"
        else:  # never advise the policy in use
            cure = "try finer adaptive steps (e.g. --numerics gap_fraction=0.02, a smaller --dt for free flight)"
        super().__init__(f"{why} ({loc}); {cure}")


class SweepIncomplete(RuntimeError):
    """A sweep that did not compute every row: a worker process died (killed, out of
    memory) with points in flight.  The message is one line: how many rows were lost,
    where the finished ones are, what to do.  Attributes: ``report``, the sweep's
    :class:`~stokes_cradle.runners.sweep.run.SweepReport`; ``frame``, the rows that did
    finish (a DataFrame from ``sc.sweep``, a list of dicts on the command line's path).
    With an output file every finished row is also kept in it and its journal, and the
    same sweep again computes only the missing rows."""

    def __init__(self, message: str, report=None, frame=None):
        self.report = report
        self.frame = frame
        super().__init__(message)


class WorkersCannotStart(SweepIncomplete):
    """A sweep's process pool lost its worker processes before any of them had started
    (imported the engines), so retrying cannot help.  The usual cause: a script that runs a
    pool sweep at its top level, without ``if __name__ == "__main__":``; every worker
    re-runs the script while it starts and stops there."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` and ``name`` ('SIGINT', 'SIGTERM')."""

    def __init__(self, signum: int):
        self.signum = int(signum)
        self.name = signal.Signals(signum).name
        super().__init__(f"interrupted by {self.name}")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum
