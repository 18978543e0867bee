"""The refined twin (level 1) of a verified run stepped on a second thread while level 0
runs (issue 22 item 3): the same two runs, so the same answer and the same error estimate
bit for bit, in the wall time of the longer one instead of the sum.

The compiled loop steps MuJoCo with the GIL released (runners/engines/native/loader.py), and
the engine pool hands each thread its own engine (runners/engines/stepper_cache.py), so two
runs of one point overlap on two cores.  The one input of level 1 that level 0 decides is its
step cap: the refine loop gives level 1 what is left of the step budget after level 0
(runners/rig/accuracy.py).  The twin started early gets the least that can be left, the
budget less level 0's own cap; a run that finishes under a smaller cap takes the same steps
as under a larger one.  If the early twin fails in any way (refused up front, unstable,
capped, a bug), :meth:`EarlyTwin.take` runs level 1 again on the caller's thread with the
refine loop's own cap, so what is reported or raised is what the sequential loop gives.

It saves wall time only with a core to spare: the two runs' Python parts (set-up, the
iterations at events) still take turns on the GIL, and on a loaded machine the pair was
measured slower than one after the other (docs/accuracy.md); so it is an option
(``sc.run(..., twin_thread=True)``), off by default.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable


class EarlyTwin:
    """Level 1 (``settings``, capped at ``cap`` steps) stepped by ``run_level`` on a daemon
    thread from construction on."""

    def __init__(self, run_level: Callable[[Any], Any], settings, cap: int):
        self.run_level = run_level
        self.settings = settings.with_(max_steps=max(1, min(settings.max_steps, cap)))
        self.result = None
        self.failed: BaseException | None = None
        self.wall = 0.0
        self._thread = threading.Thread(target=self._run, name="cradle-twin", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t0 = time.perf_counter()
        try:
            self.result = self.run_level(self.settings)
        except BaseException as exc:  # noqa: BLE001 - any failure: take() reruns it where the loop would
            self.failed = exc
        self.wall = time.perf_counter() - t0

    def take(self, settings) -> tuple[Any, float, bool]:
        """(level 1's result, its wall time (s), True if the early run was used) for the
        refine loop's own ``settings`` of level 1: the early run when it finished and its cap
        was no larger than the loop's (so the cap never bound), else level 1 run here."""
        self._thread.join()
        if self.failed is None and self.settings.max_steps <= settings.max_steps:
            return self.result, self.wall, True
        t0 = time.perf_counter()
        result = self.run_level(settings)
        return result, time.perf_counter() - t0, False
