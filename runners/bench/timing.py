"""The benchmark's one timer: the best wall time of a few calls, shared by every section
of ``cradle bench`` (the minimum is the figure least disturbed by other work on the
machine; the last call's value is handed back so that a section can check what it timed)."""
from __future__ import annotations

import math
import time


def best_of(fn, repeat: int):
    """(the smallest wall time over ``repeat`` calls of ``fn()`` in s, the last call's
    return value); ``repeat`` below 1 counts as 1."""
    best, value = math.inf, None
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value
