"""The rig engines' numerical settings and their allowed ranges, on their own: what
``cradle run --numerics``, ``--dt-policy``/``--dt``, a scene file's ``[numerics]`` and
``sc.numerics()`` check before any rig module is imported (a theory run, ``cradle params``
and a bad ``--numerics`` value never load the pair physics; issue 22 item 5).

:class:`NumericalSettings` is an explicit, picklable dataclass (sweeps and the speed-vs-error
benchmark vary it); :mod:`stokes_cradle.runners.rig.dt_policy` applies it (the time-step
policies) and :mod:`stokes_cradle.runners.rig.budget` checks a run against it (the fixed
step the strings carry, the step budget); both hand these names on.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import replace

from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.records import frozen_record


#: the settings that must be finite numbers > 0 (NumericalSettings.__post_init__)
_POSITIVE_FIELDS = ("dt_free", "gap_fraction", "rebound_window", "landing_overshoot", "film_steps", "rotation_step",
                    "contact_steps", "hard_overlap", "dt_min", "energy_factor", "arrest_fraction",
                    "rebound_tolerance", "event_tolerance")


@frozen_record
class NumericalSettings:
    """Numerical settings of a run (SI; all picklable plain values).

    policy: 'adaptive' or 'fixed'.
    dt (s or None): fixed policy: the step (None = 1e-6 s); adaptive policy: if given, the
      free-flight step (overrides ``dt_free``).  This is what ``cradle run --dt`` sets.
    dt_free (s): the adaptive policy's free-flight step (coarse; 1 ms resolves the 1 m
      pendulum and the 1.2 kN/m string mode, ~35 steps per string period).
    gap_fraction (-): f, the largest gap change per step as a fraction of the remaining
      distance to the rebound gap (approach) or of the gap (rebound).
    rebound_window (-): w: within w x_reb of the rebound gap the pair takes one step that
      lands it just past it (by ``landing_overshoot`` x_reb), with the step fixed by the
      exact end speed over the landing distance (the lubrication integral).
    landing_overshoot (-): how far past the rebound gap the landing step aims, in x_reb.
    film_steps (-): at least this many steps to cross a film of thickness x_range at v_ref.
    rotation_step (rad): largest turn of a rotating pair's line of centres per step (for a
      turning pair it replaces the film_steps cap).
    contact_steps (-): steps per estimated dry contact time.
    hard_overlap (-): allowed overlap of hard spheres, in radii.
    dt_min (s): floor of the adaptive step.
    t_max (s or None): time limit; None = first-contact time of the rig + ``t_window``.
    t_window (s or None): how long after first contact a run may take to settle (default
      limit); None = 1.2 s for the oblique pendulum (a stuck doublet turns back under its
      strings within about a quarter of the 2 s pendulum period), 4 s for it with its
      strings off (:meth:`window`), 0.3 s otherwise.  A run stopped by the limit reports
      the outcome ``undecided``.
    max_steps: hard cap on the step count (unstable diagnostic when exceeded).
    energy_factor (-): kinetic energy above this multiple of the reference energy
      (initial kinetic + the striker's at v_imp) is a runaway (unstable diagnostic).
    rebound_tolerance (-): a step that lands more than this fraction of the rebound gap past
      it has jumped through the film: the run stops with a diagnostic (the fixed policy at
      too large a step; with events located, only a band opened past it allows that).
    arrest_fraction (-): default threshold |v_n| < fraction * (the pair's initial v_n) for
      "stopped", when the scene has no ``arrest_fraction`` parameter.
    beta_stop_deg (deg): a stuck rotating pair is settled as S when it has turned this far.
    event_tolerance (-): how far past a film or contact event (rebound gap, film entry,
      film end or bridge rupture, dry touch and release) a step may land, as a fraction of
      the event's length scale (runners/rig/events.py); a step that would go further is
      retried shorter, landing on the event.  Pairs whose events fall inside this band at
      the same state rebound together (the simultaneous rule of runners/rig/impulses.py).
    """

    policy: str = "adaptive"
    dt: float | None = None
    dt_free: float = 1e-3
    gap_fraction: float = 0.1
    rebound_window: float = 0.2
    landing_overshoot: float = 5e-5
    film_steps: float = 20.0
    rotation_step: float = 0.01
    contact_steps: float = 50.0
    hard_overlap: float = 1e-6
    dt_min: float = 1e-12
    t_max: float | None = None
    t_window: float | None = None
    max_steps: int = 2_000_000
    energy_factor: float = 4.0
    rebound_tolerance: float = 0.25
    arrest_fraction: float = 0.01
    beta_stop_deg: float = 180.0
    event_tolerance: float = 1e-4

    def __post_init__(self):
        if self.policy not in ("adaptive", "fixed"):
            raise ParameterError(f"parameter policy={self.policy!r} is not allowed: expected one of adaptive, fixed")
        if self.dt is not None and not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0.0):
            raise ParameterError(f"parameter dt={self.dt!r} is not allowed: expected a finite number > 0 (unit: s)")
        for name in _POSITIVE_FIELDS:
            value = getattr(self, name)
            if type(value) is float and 0.0 < value < math.inf:
                continue  # (the common case: for a float exactly the test below)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ParameterError(f"parameter {name}={value!r} is not allowed: expected a finite number > 0")
        for name in ("t_max", "t_window"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"parameter {name}={value!r} is not allowed: expected a finite number >= 0 (unit: s) or None")
        if not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise ParameterError(f"parameter max_steps={self.max_steps!r} is not allowed: expected a whole number >= 1")
        if not (isinstance(self.beta_stop_deg, (int, float)) and 0.0 < self.beta_stop_deg <= 360.0):
            raise ParameterError(f"parameter beta_stop_deg={self.beta_stop_deg!r} is not allowed: expected 0 to 360 (unit: deg)")
        if self.gap_fraction >= 1.0:
            raise ParameterError(f"parameter gap_fraction={self.gap_fraction!r} is not allowed: expected 0 to 1 (exclusive)")

    def window(self, scene: str, strings: bool = True) -> float:
        """The settle window after first contact for ``scene`` (s): ``t_window`` if set;
        else 1.2 s for the oblique pendulum on its strings, 4 s without them (a free
        pair separates only by its own spin: SRS after 0.35 s at theta0 = 60 deg, 1.74 s at
        30 deg, 16 s at 10 deg in the theory, so a run at small angles may end undecided),
        0.3 s otherwise."""
        if self.t_window is not None:
            return float(self.t_window)
        if scene == "oblique-pendulum":
            return 1.2 if strings else 4.0
        return 0.3

    @property
    def dt_fixed(self) -> float:
        """The fixed policy's step (s)."""
        return 1e-6 if self.dt is None else float(self.dt)

    @property
    def dt_coarse(self) -> float:
        """The adaptive policy's free-flight step (s)."""
        return float(self.dt_free if self.dt is None else self.dt)

    def with_(self, **changes) -> "NumericalSettings":
        """A copy with some settings replaced."""
        return replace(self, **changes)


def fixed(dt: float, **kw) -> NumericalSettings:
    """Settings of the fixed-dt policy with step ``dt`` (s)."""
    return NumericalSettings(policy="fixed", dt=dt, **kw)


#: allowed range of every numerical setting: name -> (low, high, unit); None values of
#: t_max / t_window mean "the default" and are always allowed
NUMERIC_RANGES: dict[str, tuple[float, float, str]] = {
    "dt": (1e-15, 0.01, "s"),
    "dt_free": (1e-9, 0.01, "s"),
    "gap_fraction": (1e-4, 0.5, "-"),
    "rebound_window": (1e-3, 1.0, "-"),
    "landing_overshoot": (1e-8, 0.1, "-"),
    "film_steps": (1.0, 1e5, "-"),
    "rotation_step": (1e-5, 0.5, "rad"),
    "contact_steps": (5.0, 1e5, "-"),
    "hard_overlap": (1e-12, 1e-2, "-"),
    "dt_min": (1e-16, 1e-6, "s"),
    "t_max": (0.0, 1000.0, "s"),
    "t_window": (0.0, 1000.0, "s"),
    "max_steps": (1.0, 1e10, "-"),
    "energy_factor": (1.01, 1e6, "-"),
    "rebound_tolerance": (1e-3, 1.0, "-"),
    "event_tolerance": (1e-8, 0.99, "-"),
    "arrest_fraction": (1e-6, 0.5, "-"),
    "beta_stop_deg": (1.0, 360.0, "deg"),
}


def allowed_text(name: str) -> str:
    """'low to high unit' of a numerical setting (its declared range)."""
    lo, hi, unit = NUMERIC_RANGES[name]
    return f"{lo:g} to {hi:g}" + ("" if unit == "-" else f" {unit}")


def numerics_table() -> list[dict]:
    """Every numerical setting: {'name', 'default', 'unit', 'allowed'} (for ``cradle params``)."""
    defaults = NumericalSettings()
    rows = []
    for f in dataclasses.fields(NumericalSettings):
        if f.name in NUMERIC_RANGES:
            rows.append({"name": f.name, "default": getattr(defaults, f.name), "unit": NUMERIC_RANGES[f.name][2],
                         "allowed": allowed_text(f.name)})
    return rows


def check_ranges(settings: NumericalSettings) -> None:
    """Every numerical setting within :data:`NUMERIC_RANGES` (ParameterError, one line; the
    first one out of range in field order)."""
    for name in _RANGED_FIELDS:
        value = getattr(settings, name)
        if value is None:
            continue
        lo, hi, unit = NUMERIC_RANGES[name]
        if not (lo <= value <= hi):
            what = "option --dt" if name == "dt" else f"numerical setting {name}"
            raise ParameterError(f"{what}={value:g} is not allowed: allowed range {allowed_text(name)}"
                                 + (" (dimensionless)" if unit == "-" else ""))


#: the fields of NumericalSettings with a declared range, in field order (check_ranges)
_RANGED_FIELDS = tuple(f.name for f in dataclasses.fields(NumericalSettings) if f.name in NUMERIC_RANGES)
