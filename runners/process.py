"""How a ``cradle`` process ends: exit statuses, signals and a closed stdout.

Exit statuses (docs/cli.md "Errors"; every ``--json`` object carries its ``exit_code``):

====  ==============================================================================
0     done
1     ``cradle bench``: a measurement failed (its row says ERROR); ``cradle sweep``: rows
      lost with a worker that died, or workers that could not start (docs/sweeps.md)
2     a user's mistake: one line naming the parameter, its value, the allowed range and
      the unit (argparse's own errors are turned into the same one line)
3     a rig run went unstable: a diagnostic (where, why, advice); its log is kept
130   SIGINT (Ctrl-C), 128 + 2
143   SIGTERM, 128 + 15
141   stdout was closed by the reader (``cradle scenes | head -1``): 128 + SIGPIPE (13),
      what a C tool killed by SIGPIPE reports, so ``set -o pipefail`` scripts can tell
      the output was cut; nothing is printed
====  ==============================================================================

Signals: :func:`install_signal_handlers` makes SIGINT and SIGTERM raise
:class:`Interrupted` (a :class:`KeyboardInterrupt`, so ``except Exception`` never swallows
it and every cleanup that handles Ctrl-C handles SIGTERM too).  Inside
:func:`signals_deferred` (a log writing a chunk or finishing its file) a signal waits
until the block ends, so a file is never left half-written.  Only the first signal
raises: later ones are counted and ignored, so that a log being finalised after the
first (``RerunLog.close``: the buffered steps, an ``incomplete`` result record, the file
moved to its requested path) is not cut short by an impatient second Ctrl-C.  The
command then prints ``cradle: interrupted`` and exits 128 + the signal number.  The
``cradle`` entry point installs the handlers before it imports numpy, the engines or
Rerun (``import stokes_cradle`` loads none of them), so a Ctrl-C during those imports is
the same one line -- also inside ``import mujoco``, where the interruption arrives
wrapped in an ImportError (:func:`interruption_behind`) -- and the modules of the command
line itself load inside :mod:`stokes_cradle.runners.cli_entry`, which says the same
line; only the interpreter's own start-up (site, the editable install's path hook: tens
of milliseconds) comes before it and keeps Python's default (killed by SIGINT, which a
shell reports as 130).
"""
from __future__ import annotations

import os
import signal
import sys
from contextlib import contextmanager

from stokes_cradle.runners.errors import Interrupted

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNSTABLE = 3
EXIT_BROKEN_PIPE = 128 + 13


class _Handler:
    def __init__(self):
        self.first: int | None = None
        self.ignored = 0
        self.defer = 0
        self.pending: int | None = None

    def __call__(self, signum, frame):
        if self.first is not None:  # finalising after the first signal: do not cut it short
            self.ignored += 1
            return
        if self.defer:  # inside signals_deferred(): raise when the block ends
            if self.pending is None:
                self.pending = signum
            return
        self.first = signum
        raise Interrupted(signum)


_ACTIVE: _Handler | None = None


@contextmanager
def signals_deferred():
    """A block that SIGINT/SIGTERM must not cut in two (a log chunk being written): a
    signal that arrives inside waits, and is raised as :class:`Interrupted` when the
    block ends.  Does nothing unless :func:`install_signal_handlers` is in force."""
    h = _ACTIVE
    if h is None:
        yield
        return
    h.defer += 1
    try:
        yield
    finally:
        h.defer -= 1
        if not h.defer and h.pending is not None and h.first is None and sys.exc_info()[0] is None:
            signum, h.pending = h.pending, None
            h.first = signum
            raise Interrupted(signum)


def starting_as_a_worker() -> bool:
    """Whether this process is a multiprocessing child still running its parent's main
    script to start (a script without ``if __name__ == "__main__":``; the script runs as
    ``__mp_main__`` and becomes ``__main__`` only once it has finished): no pool can start
    from it (Python refuses to start a process from one that has not finished starting),
    and its parent may end it with SIGTERM at any moment."""
    script = sys.modules.get("__mp_main__")
    return script is not None and script is not sys.modules.get("__main__")


def install_signal_handlers():
    """SIGINT and SIGTERM raise :class:`Interrupted` once (module docstring).  Returns a
    function that restores the previous handlers (for in-process callers and tests).
    Only possible in the main thread; elsewhere nothing is installed.  Nor in a worker
    still starting (:func:`starting_as_a_worker`: the ``cradle`` entry point called from a
    script without the guard): its pool ends it with SIGTERM, which must stay quiet."""
    global _ACTIVE
    handler = _Handler()
    previous = {}
    if starting_as_a_worker():
        return lambda: None
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, handler)
        _ACTIVE = handler
    except ValueError:  # not the main thread
        pass

    def restore():
        global _ACTIVE
        if _ACTIVE is handler:
            _ACTIVE = None
        for sig, old in previous.items():
            try:
                signal.signal(sig, old)
            except (ValueError, TypeError):
                pass

    return restore


def interruption_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The interruption (SIGINT/SIGTERM) that caused ``exc``, if any: a signal that lands
    while a compiled extension initialises (``import mujoco``: pybind11 modules import
    each other) reaches us as ``ImportError: initialization failed`` raised from the
    :class:`KeyboardInterrupt`; followed along ``__cause__`` and ``__context__``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def exit_code_of(exc: KeyboardInterrupt) -> tuple[int, str]:
    """(exit status, signal name) of an interruption: a plain KeyboardInterrupt is SIGINT."""
    if isinstance(exc, Interrupted):
        return exc.exit_code, exc.name
    return 128 + signal.SIGINT, "SIGINT"


def silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so that the interpreter's final flush
    raises nothing ("Exception ignored ... BrokenPipeError" otherwise)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
