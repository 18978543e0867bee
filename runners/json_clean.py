"""The one JSON cleaner of the project, at the bottom of ``runners/`` (it imports nothing
of the project): :class:`~stokes_cradle.runners.result.RunResult`, the versioned records
(:mod:`stokes_cradle.runners.json_out`), sweep tables and Rerun logs all clean with it."""
from __future__ import annotations

import math
from typing import Any, Mapping


#: exact types that are JSON as they are
_AS_IS = frozenset((type(None), bool, int, str))


def jsonable(value: Any) -> Any:
    """A strict-JSON-safe copy of ``value`` (the one cleaner of the project): mappings to
    dicts with string keys, tuples and arrays to lists, numpy scalars to Python numbers,
    NaN and inf to None, anything else that JSON cannot hold to its ``str``."""
    t = type(value)  # exact built-in types first: the typing.Mapping test costs ~1 us a value
    if t is float:
        return value if math.isfinite(value) else None
    if t in _AS_IS:
        return value
    if t is dict:
        return {str(k): jsonable(v) for k, v in value.items()}
    if t is list or t is tuple:
        return [jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()  # numpy arrays and scalars
        if isinstance(value, list):
            return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)
