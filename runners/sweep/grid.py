"""The points of a sweep: the cartesian product of its ``--vary`` axes.

An axis is one scene parameter and its values, written as on the command line:

    NAME=START:STOP:N        N values evenly spaced from START to STOP (both included)
    NAME=START:STOP:N:log    N values evenly spaced in log(value) (START, STOP > 0)
    NAME=v1,v2,v3            the listed values (any kind: numbers, on/off, material names)

or from Python as a sequence of values.  Every value is parsed and range-checked by the
scene's own :class:`stokes_cradle.scenes.params.Param` (the same one-line error as
``--set``), so a sweep never starts on a value a single run would refuse.  Values that are
each allowed but not together (a film below the roughness, St and v_imp both set) are
found per point: such a point is recorded with its reason and the sweep goes on.

The points are numbered in ``itertools.product`` order of the axes as given (the last axis
varies fastest); that number (``point``) and the engine name identify a row.  The sweep's
identity (:attr:`Grid.sweep_id`) is a hash of everything that decides its rows: scene,
preset, fixed values, axes, engines and numerical settings.  A rerun with the same
identity resumes; a different identity never overwrites an existing file without
``--force``.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from stokes_cradle.scenes.params import ParameterError, UsageError

#: the largest grid a sweep accepts (rows = points x engines); a typo such as N=1e7 is
#: refused before anything is planned
MAX_POINTS = 5_000_000


@dataclass(frozen=True)
class Axis:
    """One ``--vary`` axis: a parameter name, its checked values, and whether its values
    are evenly spaced in log (plots draw such an axis on a log scale)."""

    name: str
    values: tuple[Any, ...]
    log: bool = False

    def describe(self) -> str:
        return f"{self.name} ({len(self.values)} values{', log' if self.log else ''})"


def _number(text: str, name: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"option --vary {name}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ParameterError(f"option --vary {name}: {what} {text!r} is not a finite number")
    return value


def parse_range(name: str, text: str) -> tuple[list[float], bool]:
    """``START:STOP:N[:log]`` -> (values, log)."""
    parts = [t.strip() for t in text.split(":")]
    if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
        raise UsageError(f"option --vary {name}={text} is not START:STOP:N or START:STOP:N:log "
                         f"(e.g. --vary {name}=0.1:10:20:log)")
    start, stop = _number(parts[0], name, "START"), _number(parts[1], name, "STOP")
    n = _number(parts[2], name, "N")
    if n != int(n) or not 1 <= n <= MAX_POINTS:
        raise ParameterError(f"option --vary {name}={text}: N={parts[2]} is not allowed: a whole number 1 to {MAX_POINTS}")
    n = int(n)
    log = len(parts) == 4 and parts[3] == "log"
    if n == 1 and start != stop:
        raise ParameterError(f"option --vary {name}={text}: N=1 needs START = STOP (or give N >= 2)")
    if log:
        if start <= 0 or stop <= 0:
            raise ParameterError(f"option --vary {name}={text}: a log axis needs START and STOP > 0")
        values = np.geomspace(start, stop, n)
    else:
        values = np.linspace(start, stop, n)
    # the end points exactly as typed (geomspace/linspace can be off by one ulp)
    out = [float(v) for v in values]
    out[0], out[-1] = start, stop
    return out, log


def parse_axis(scene_def, name: str, spec: Any) -> Axis:
    """An :class:`Axis` of ``scene_def`` from a command-line text (range or list) or a
    Python sequence / scalar; each value checked by the parameter's own rules."""
    param = scene_def.param(name.strip())  # UsageError naming the known parameters
    log = False
    if isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise UsageError(f"option --vary {name}= has no values (START:STOP:N[:log] or v1,v2,...)")
        if ":" in text:
            if param.kind not in ("float", "int"):
                raise UsageError(f"option --vary {name}={text}: a range needs a numeric parameter; "
                                 f"list the values instead ({param.allowed()})")
            raw, log = parse_range(name, text)
        else:
            raw = [t.strip() for t in text.split(",")]
            if any(not t for t in raw):
                raise UsageError(f"option --vary {name}={text}: an empty value in the list")
    elif isinstance(spec, (str, bytes)) or not isinstance(spec, (Sequence, np.ndarray)):
        raw = [spec]
    else:
        raw = list(np.asarray(spec).tolist()) if isinstance(spec, np.ndarray) else list(spec)
    if not raw:
        raise UsageError(f"option --vary {name}: no values")
    values = tuple(param.parse(v) for v in raw)
    if any(v is None for v in values):
        raise ParameterError(f"option --vary {name}: every value must be set (got None)")
    if len(set(map(repr, values))) != len(values):
        raise UsageError(f"option --vary {name}: a value is listed twice")
    return Axis(param.name, values, log)


def parse_vary_option(item: str) -> tuple[str, str]:
    """``NAME=SPEC`` -> (name, spec)."""
    if "=" not in item:
        raise UsageError(f"--vary {item!r} is not NAME=START:STOP:N[:log] or NAME=v1,v2,... (e.g. --vary St=0.5:5:10)")
    name, spec = item.split("=", 1)
    return name.strip(), spec.strip()


def _canonical(value: Any) -> Any:
    if isinstance(value, float):
        return repr(value)
    return value


@dataclass(frozen=True)
class Grid:
    """The plan of a sweep: scene, preset, fixed values (parsed), axes, engines and the
    numerical settings of the rig engines (a plain dict)."""

    scene: str
    preset: str | None
    fixed: Mapping[str, Any]
    axes: tuple[Axis, ...]
    engines: tuple[str, ...]
    numerics: Mapping[str, Any] = field(default_factory=dict)
    #: a scene file's parameters (applied after the preset, before --set and the axes)
    base: Mapping[str, Any] = field(default_factory=dict)
    #: a body list, {'path', 'text', 'tree'}: each point is the file with the point's values set
    body: Any = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64)) if self.axes else 1

    @property
    def n_rows(self) -> int:
        return self.n_points * len(self.engines)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    def points(self) -> Iterator[tuple[int, dict[str, Any]]]:
        """(point number, {axis name: value}) in product order."""
        for i, combo in enumerate(itertools.product(*(a.values for a in self.axes))):
            yield i, dict(zip(self.names, combo))

    def identity(self) -> dict[str, Any]:
        """Everything that decides the rows (the hash input of :attr:`sweep_id`)."""
        ident = {
            "scene": self.scene, "preset": self.preset,
            "fixed": {k: _canonical(v) for k, v in sorted(self.fixed.items())},
            "axes": [[a.name, [_canonical(v) for v in a.values]] for a in self.axes],
            "engines": list(self.engines),
            "numerics": {k: _canonical(v) for k, v in sorted(self.numerics.items())},
        }
        if self.base:  # only when set, so that a sweep of a scene name keeps its id
            ident["file"] = {k: _canonical(v) for k, v in sorted(self.base.items())}
        if self.body is not None:
            ident["body"] = json.dumps(self.body["tree"], sort_keys=True, default=repr)  # floats exact (repr)
        return ident

    @property
    def sweep_id(self) -> str:
        text = json.dumps(self.identity(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def describe(self) -> str:
        axes = " x ".join(a.describe() for a in self.axes) or "one point"
        return (f"{self.scene}{f' [{self.preset}]' if self.preset else ''}: {axes} = {self.n_points} points"
                f" x {len(self.engines)} engine(s) ({', '.join(self.engines)}) = {self.n_rows} rows")


# ------------------------------------------------------------------ body-list sweeps
# The axes of a body-list file's sweep (docs/scene-files.md) are dotted keys of the file
# (--vary spheres.1.radius=0.01:0.02:5, --vary pairs.1.film.mu=1,5,12) or the start speed
# (v_imp in m/s, St); each point is the file with the point's values set, read and checked
# as `cradle run FILE --set KEY=VALUE` reads it, so a point that cannot be built is a row
# with its one-line reason.  An axis is checked up front at its first and last value.
def body_spec(body: Mapping[str, Any], values: Mapping[str, Any]):
    """The scene spec of the body list ``body`` ({'path', 'text', 'tree'}) with ``values``
    ({dotted key or v_imp / St: value}) set."""
    from stokes_cradle.scenes.scene_file import load_body_list

    return load_body_list(Path(body["path"]), body["text"], copy.deepcopy(body["tree"]), dict(values))[0]


def _body_values(name: str, spec: Any) -> tuple[list[Any], bool]:
    if isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise UsageError(f"option --vary {name}= has no values (START:STOP:N[:log] or v1,v2,...)")
        if ":" in text:
            return parse_range(name, text)
        raw = [t.strip() for t in text.split(",")]
        if any(not t for t in raw):
            raise UsageError(f"option --vary {name}={text}: an empty value in the list")
        return raw, False
    if isinstance(spec, np.ndarray):
        return list(spec.tolist()), False
    if isinstance(spec, Sequence):
        return list(spec), False
    return [spec], False


def body_axes(body: Mapping[str, Any], items, fixed: Mapping[str, Any]) -> tuple[list[Axis], dict[str, Any]]:
    """The axes and fixed values of a body list's sweep (module docstring)."""
    axes, seen = [], set()
    for name, spec in items:
        name = name.strip()
        if name in seen:
            raise UsageError(f"key {name} is varied twice")
        if name in fixed:
            raise UsageError(f"key {name} is both varied (--vary) and fixed (--set)")
        values, log = _body_values(name, spec)
        if not values:
            raise UsageError(f"option --vary {name}: no values")
        if len(set(map(repr, values))) != len(values):
            raise UsageError(f"option --vary {name}: a value is listed twice")
        for probe in {0, len(values) - 1}:
            body_spec(body, {**fixed, name: values[probe]})
        seen.add(name)
        axes.append(Axis(name, tuple(values), log))
    return axes, dict(fixed)


def _scene_axes(sdef, items, fixed: Mapping[str, Any]) -> tuple[list[Axis], dict[str, Any]]:
    """The axes and the parsed fixed values of a built-in scene's sweep."""
    axes, seen = [], set()
    for name, spec in items:
        axis = parse_axis(sdef, name, spec)
        if axis.name in seen:
            raise UsageError(f"parameter {axis.name} is varied twice")
        seen.add(axis.name)
        axes.append(axis)
    fixed_parsed = {}
    for name, raw in fixed.items():
        p = sdef.param(name)
        if p.name in seen:
            raise UsageError(f"parameter {p.name} is both varied (--vary) and fixed (--set)")
        fixed_parsed[p.name] = p.parse(raw)
    return axes, fixed_parsed


VARY_FORMS = "give {name: values}, (name, values) pairs or 'NAME=START:STOP:N[:log]' / 'NAME=v1,v2,...' texts"


def vary_items(vary) -> list[tuple[str, Any]]:
    """The (name, values) pairs of a sweep's ``vary``: a mapping {name: values}, a sequence
    of (name, values) pairs, or of ``'NAME=SPEC'`` texts as ``--vary`` takes them
    (``['v_imp=0.3:2.5:30', 'mu=5,30']``); anything else is a one-line :class:`UsageError`."""
    if isinstance(vary, Mapping):
        return list(vary.items())
    if isinstance(vary, str):
        vary = [vary]
    if not isinstance(vary, (list, tuple)):
        raise UsageError(f"vary: {vary!r} is not a parameter and its values: {VARY_FORMS}")
    items = []
    for item in vary:
        if isinstance(item, str) and "=" in item:
            name, spec = item.split("=", 1)
            items.append((name.strip(), spec))
        elif isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[0], str):
            items.append((item[0], item[1]))
        else:
            raise UsageError(f"vary: {item!r} is not a parameter and its values: {VARY_FORMS}")
    return items


def make_grid(scene: str, vary: Mapping[str, Any] | Sequence[tuple[str, Any]], *, engines: Sequence[str] = ("theory",),
              preset: str | None = None, fixed: Mapping[str, Any] | None = None,
              numerics: Mapping[str, Any] | None = None, base: Mapping[str, Any] | None = None,
              body: Mapping[str, Any] | None = None) -> Grid:
    """Check a sweep's inputs and build its :class:`Grid`.  ``vary`` maps a parameter name
    to a range text (``'0.1:10:20:log'``), a list text (``'on,off'``) or a sequence of
    values; ``fixed`` are the ``--set`` values (parsed and checked here); ``engines`` the
    engine names (:data:`stokes_cradle.runners.engines.names.ENGINES`); ``base`` a scene
    file's checked parameters (applied as a preset's: the axes and ``fixed`` override them);
    ``body`` a body list ({'path', 'text', 'tree'}): its axes are dotted keys of the file
    (``spheres.1.radius``) or ``v_imp`` / ``St`` (:func:`body_axes`)."""
    from stokes_cradle.runners.engines.names import ENGINES
    from stokes_cradle.scenes.catalog import scene as scene_def

    sdef = scene_def(scene)
    if preset is not None and preset not in sdef.presets:
        raise UsageError(f"unknown preset {preset!r} for scene {scene}; known: {', '.join(sdef.presets) or 'none'}")
    items = vary_items(vary)
    if not items:
        raise UsageError("a sweep needs at least one --vary NAME=START:STOP:N[:log] or NAME=v1,v2,...")
    if body is not None:
        axes, fixed_parsed = body_axes(body, items, fixed or {})
    else:
        axes, fixed_parsed = _scene_axes(sdef, items, fixed or {})
    seen = {a.name for a in axes}
    if "St" in seen | set(fixed_parsed) and "v_imp" in seen | set(fixed_parsed):
        raise ParameterError("parameters St and v_imp are both given: vary or set either v_imp (m/s) or St (-), not both")
    engines = tuple(e.strip() for e in engines if e.strip())
    if not engines:
        raise UsageError("option --engine: no engine named")
    for e in engines:
        if e not in ENGINES:
            raise UsageError(f"unknown engine {e!r}; known: {', '.join(ENGINES)}")
    if len(set(engines)) != len(engines):
        raise UsageError("option --engine: an engine is named twice")
    grid = Grid(scene, preset, fixed_parsed, tuple(axes), engines, dict(numerics or {}), dict(base or {}), body)
    if grid.n_rows > MAX_POINTS:
        raise ParameterError(f"the sweep has {grid.n_rows} rows: allowed at most {MAX_POINTS} (points x engines)")
    return grid
