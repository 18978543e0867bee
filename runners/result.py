"""Result records: what every engine (the theory included) returns for a run.

Plain data, picklable, JSON-serialisable (``to_json``), so sweeps and the command line
can put an engine's result beside the theory's with no translation.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class RunResult:
    """One run of one scene on one engine.

    outcome: FA/NC/RNC/FS (Stokes's cradle), stick/bounce (wet pair), S/SRS/B (oblique),
      or a descriptive word for dry rigs (e.g. 'striker_reverses').
    numbers: dimensionless numbers that apply (St, Ca, Re, Ce, St_n).
    velocities: per sphere (name -> [vx, vy, vz], m/s) after the collision.
    restitution: per pair (e.g. '12' -> {'e_w': ...}; oblique: e_n, theta_R_deg).
    events: film-state changes, each {'t': s, 'pair': '12', 'event': ..., ...}.
    extra: anything scene-specific (contact times, catch-up count, ...).
    """

    scene: str
    engine: str
    outcome: str
    params: dict[str, Any] = field(default_factory=dict)
    preset: str | None = None
    numbers: dict[str, float] = field(default_factory=dict)
    velocities: dict[str, list[float]] = field(default_factory=dict)
    restitution: dict[str, dict[str, float]] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    interactions: list[str] = field(default_factory=list)
    steps: int = 0
    sim_time: float = 0.0
    wall_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return _clean(asdict(self))

    def to_json(self, **kwargs) -> str:
        return json.dumps(self.to_dict(), **kwargs)


def _clean(value):
    """Make a value strict-JSON safe: numpy scalars to floats, NaN/inf to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
