"""Import PyBullet without its banner.

PyBullet's C extension prints "pybullet build time: ..." on the process's standard output
when it is first imported, which would corrupt ``cradle run --json`` (exactly one JSON
object on stdout) and adds a line of noise to every run's stderr.  :func:`quiet_pybullet`
imports it with file descriptors 1 and 2 pointed at the null device for the duration of the
import (``pybullet.getAPIVersion()`` and the package metadata still say which build it is).
"""
from __future__ import annotations

import os
import sys


def quiet_pybullet():
    """Return the ``pybullet`` module, imported with its banner discarded."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        import pybullet
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        os.close(null)
    return pybullet
