"""Import PyBullet without its banner.

PyBullet's C extension prints "pybullet build time: ..." on the process's standard output
when it is first imported, which would corrupt ``cradle run --json`` (exactly one JSON
object on stdout).  :func:`quiet_pybullet` imports it with file descriptor 1 pointed at
stderr for the duration of the import.
"""
from __future__ import annotations

import os
import sys


def quiet_pybullet():
    """Return the ``pybullet`` module, imported with its banner sent to stderr."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        import pybullet
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return pybullet
