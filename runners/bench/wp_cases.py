"""The hard points and the ladders of numerical settings of the work-precision bench
(:mod:`stokes_cradle.runners.bench.work_precision`, ``cradle bench --work-precision``).

A **case** is one scene at one hard point (near a regime transition, a pair that sticks
and turns, a thin film, stiff dry contacts), with the reference its errors are measured
against:

- ``closed-form``: the wet pair's closed form (docs/physics.md section 4; ch. 3.4 and
  5.4.1), exact for the free pair (``strings=off``: no strings, no gravity, so the rig
  carries the same physics as the closed form);
- ``theory``: the theory integrated at a tight tolerance (oblique solve_ivp at rtol 1e-12,
  the dry three-body chain at rtol 1e-13), where the rig carries the same physics (the
  free oblique pair; the dry cradle from contact, whose strings act for the ~100 us of the
  contacts only);
- ``rig``: a tight MuJoCo run (every resolution setting 2**-8 of its default), where the
  rig and the theory are different models (the Stokes's cradle's simultaneous films
  against the theory's series of binary collisions; the pendulum's strings and pivots).

A **ladder** is one numerical setting taken from coarse to fine with every other setting
at its default (or, ``uniform``, every resolution setting at once, scaled by a factor h:
``gap_fraction``, ``rotation_step``, ``dt_free``, ``event_tolerance``, ``rebound_window``,
``landing_overshoot``, ``hard_overlap`` times h, ``contact_steps`` and ``film_steps``
divided by it; h = 2**-k is the accuracy record's refinement level k).  Each ladder has a
step parameter (for the observed order: error ~ C step**p) and its default value (marked
on the diagrams).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from stokes_cradle.runners.rig.dt_policy import NumericalSettings

#: resolution settings of the adaptive policy multiplied / divided by h in the uniform ladder
SCALED_UP = ("gap_fraction", "rotation_step", "dt_free", "event_tolerance", "rebound_window",
             "landing_overshoot", "hard_overlap")
SCALED_DOWN = ("contact_steps", "film_steps")
#: the rig references: h of the reference and of its check (their difference is the
#: reference's own uncertainty)
REFERENCE_H = (2.0 ** -8, 2.0 ** -7)


def _in_range(name: str, value: float) -> float:
    from stokes_cradle.runners.rig.budget import NUMERIC_RANGES

    lo, hi, _ = NUMERIC_RANGES.get(name, (-math.inf, math.inf, "-"))
    return min(max(value, lo), hi)


def scaled(h: float, base: NumericalSettings | None = None) -> NumericalSettings:
    """The adaptive policy with every resolution setting scaled by ``h`` (h < 1 finer),
    kept inside the settings' allowed ranges; the step cap grows with 1/h."""
    s = NumericalSettings() if base is None else base
    changes = {n: _in_range(n, getattr(s, n) * h) for n in SCALED_UP}
    changes.update({n: _in_range(n, getattr(s, n) / h) for n in SCALED_DOWN})
    changes["max_steps"] = int(_in_range("max_steps", s.max_steps / min(h, 1.0)))
    return s.with_(**changes)


@dataclass(frozen=True)
class Ladder:
    """One setting from coarse to fine.  ``values``: the setting's values (full report);
    ``quick``: the subset ``--quick`` runs; ``default``: the value a run takes by default
    (None: no default on this ladder, e.g. fixed steps); ``step``: value -> the step
    parameter of the order fit; ``settings``: value -> NumericalSettings (rig ladders)."""

    name: str
    label: str
    unit: str
    values: tuple
    quick: tuple
    default: float | None
    step: Callable[[float], float] = lambda v: v
    settings: Callable[[float], Any] | None = None


#: the labels of the ladders the work-precision run makes per case (fixed steps, the
#: theory's other model and closed form, verified runs)
OTHER_LADDER_LABELS = {"fixed": "fixed dt", "model": "binary collisions (another model)",
                       "closed_form": "closed form (exact)", "verified": "verified runs, --tol"}


def _one(name: str) -> Callable[[float], NumericalSettings]:
    return lambda v: NumericalSettings(**{name: v})


def _halving(top: float, n: int) -> tuple:
    return tuple(top * 2.0 ** -k for k in range(n))


D = NumericalSettings()
RIG_LADDERS = {
    "uniform": Ladder("uniform", "all tolerances x h", "-", _halving(4.0, 9), (2.0, 1.0, 0.25, 2.0 ** -4), 1.0,
                      settings=scaled),
    "gap_fraction": Ladder("gap_fraction", "gap_fraction", "-", _halving(0.4, 8), (), D.gap_fraction,
                           settings=_one("gap_fraction")),
    "rotation_step": Ladder("rotation_step", "rotation_step", "rad", _halving(0.08, 8), (), D.rotation_step,
                            settings=_one("rotation_step")),
    "contact_steps": Ladder("contact_steps", "contact_steps", "-", tuple(6.25 * 2 ** k for k in range(8)), (),
                            D.contact_steps, step=lambda v: 1.0 / v, settings=_one("contact_steps")),
    "event_tolerance": Ladder("event_tolerance", "event_tolerance", "-", _halving(1.6e-3, 9) + (1e-6, 1e-7), (),
                              D.event_tolerance, settings=_one("event_tolerance")),
    "film_steps": Ladder("film_steps", "film_steps", "-", tuple(5.0 * 2 ** k for k in range(8)), (), D.film_steps,
                         step=lambda v: 1.0 / v, settings=_one("film_steps")),
    "rebound_window": Ladder("rebound_window", "rebound_window", "-", _halving(0.8, 8), (), D.rebound_window,
                             settings=_one("rebound_window")),
    "dt_free": Ladder("dt_free", "dt_free", "s", _halving(4e-3, 8), (), D.dt_free, settings=_one("dt_free")),
}
#: the native baselines take the free-flight step throughout (no finer steps at contact)
NATIVE_LADDER = Ladder("native_dt", "dt_free", "s", _halving(2e-3, 8), (1e-3, 2.5e-4), D.dt_free,
                       settings=_one("dt_free"))
#: the theory's own tolerances (default = what ``cradle run`` / the sweeps use)
THEORY_LADDERS = {
    "ivp_rtol": Ladder("ivp_rtol", "solve_ivp rtol", "-", tuple(10.0 ** -k for k in range(3, 11)),
                       (1e-4, 1e-6, 1e-8), 1e-8),
    "batch_eta": Ladder("batch_eta", "batch eta", "-", _halving(0.08, 8), (0.04, 0.02, 0.005), 0.02),
    "chain_rtol": Ladder("chain_rtol", "chain rtol", "-", tuple(10.0 ** -k for k in range(4, 12)),
                         (1e-5, 1e-7, 1e-10), 1e-10),
    "ode_rtol": Ladder("ode_rtol", "wet ODE rtol (LSODA)", "-", tuple(10.0 ** -k for k in range(3, 12)),
                       (1e-4, 1e-7, 1e-10), 1e-10),
}


@dataclass(frozen=True)
class Case:
    """One scene at one hard point.  ``values``: the parameters (SI, angles in degrees);
    ``reference``: 'closed-form' | 'theory' | 'rig'; ``ladders``: the rig ladders the
    primary engine (MuJoCo) runs besides ``uniform``; ``fixed``: the fixed steps (s) of its
    fixed-step ladder; ``theory``: the theory's ladders ('model': a single run of a
    theory with no tolerance of its own); ``axes``: velocity components compared (0 = x,
    along the line of centres; None = all three); ``e_key``: the restitution coefficient
    compared; ``quick``: part of ``--quick``; ``published``: sphere velocities (m/s) from
    an independent code, printed beside the reference."""

    name: str
    scene: str
    preset: str | None
    values: dict
    title: str
    why: str
    reference: str
    e_key: str
    ladders: tuple = ()
    fixed: tuple = ()
    theory: tuple = ()
    axes: tuple | None = (0,)
    quick: bool = False
    published: dict | None = field(default=None)

    @property
    def kinds(self) -> tuple:
        """The error kinds of the case: velocity, e (its e_key), theta_R (oblique scenes)."""
        return ("velocity", "e", "theta_R") if self.scene.startswith("oblique") else ("velocity", "e")


#: the wet pair's critical Stokes number at the wet-pair defaults and at the Fig. 6.3
#: bead parameters (the closed form's St*, docs/physics.md section 4; recomputed by the
#: bench, these values only place the hard points)
_BEADS = dict(material="glass", radius=1e-4, mu=2.0, x0=8e-6, x_b=2e-7, p_gt=2e7, elastohydro="off")
_LAMMPS = {  # issue 9: LAMMPS pair granular, chrome, 0.6 m/s, touching targets, dt 1e-9 s
    "hertz": {"sphere_1": -0.0425714, "sphere_2": 0.0458418, "sphere_3": 0.5967296},
    "kk": {"sphere_1": -0.0401559, "sphere_2": 0.0493664, "sphere_3": 0.5907895},
}

CASES: tuple[Case, ...] = (
    Case("stokes-1.38", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38},
         "Stokes's cradle hmu_cs_tk, 1.38 m/s (released)",
         "two nearly simultaneous rebounds: the default once fired 2-3 first (V1 off by 6.5 % of v_imp)",
         "rig", "e_w", ladders=("film_steps", "gap_fraction", "rebound_window", "event_tolerance", "dt_free"),
         fixed=(1e-4, 3e-5, 1e-5, 3e-6),
         theory=("model",)),
    Case("stokes-1.22", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.22},
         "Stokes's cradle hmu_cs_tk, 1.22 m/s (released)",
         "the rig's FA->FS transition (the theory's FA/RNC lies at 1.36 m/s)",
         "rig", "e_w", ladders=("film_steps", "gap_fraction", "event_tolerance"), fixed=(1e-4, 3e-5, 1e-5, 3e-6),
         theory=("model",)),
    Case("wet-pair-1.01St", "wet-pair", None, {"St": "1.01*St*", "strings": "off"},
         "wet pair at 1.01 St* (free pair)", "e_w is steep just above St* (de_w/dSt ~ 3)",
         "closed-form", "e_w", ladders=("event_tolerance", "gap_fraction", "rebound_window"),
         fixed=(1e-4, 1e-5, 1e-6, 3e-7),
         theory=("ode_rtol",), quick=True),
    Case("thin-film", "wet-pair", None, dict(_BEADS, St="1.1*St*", strings="off"),
         "8 um film on 0.2 um roughness, glass beads, 1.1 St* (free pair)",
         "a thin film (x0 = 40 x_b) on 100 um beads: the rebound gap 4.75 um inside an 8 um film",
         "closed-form", "e_w", ladders=("gap_fraction", "event_tolerance"), fixed=(1e-6, 1e-7, 3e-8),
         theory=("ode_rtol",)),
    Case("srs-free-30", "oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0},
         "free bead pair, fig6.3, St_n 0.1, theta0 30 deg (SRS)",
         "sticks, turns 669 deg in its film and bridge, then separates (the chord once gave 273 deg)",
         "theory", "e_n", ladders=("rotation_step", "rebound_window", "gap_fraction"), fixed=(1e-5, 3e-6, 1e-6),
         theory=("ivp_rtol", "batch_eta"), axes=(0, 1), quick=True),
    Case("srs-pendulum-40", "oblique-pendulum", None,
         {"St": 1.3, "material": "chrome", "mu": 12.0, "p_gt": 12e6, "theta0": 40.0, "x0": 418e-6},
         "oblique pendulum, chrome 12 Pa s, x0 418 um, St_n 1.3, 40 deg (SRS, released)",
         "sticks and turns 112 deg on its strings before it separates",
         "rig", "e_n", ladders=("rotation_step", "gap_fraction", "rebound_window", "dt_free"),
         fixed=(1e-4, 3e-5, 1e-5, 3e-6),
         theory=("ivp_rtol", "batch_eta"), axes=None),
    Case("dry-hertz", "newtons-cradle", None, {"law": "hertz", "v_imp": 0.6, "start": "contact"},
         "dry cradle, Hertz, chrome, 0.6 m/s, touching targets",
         "two stiff contacts at once (t12 99 us, t23 132 us)", "theory", "e_norm",
         ladders=("contact_steps",), fixed=(1e-5, 3e-6, 1e-6, 3e-7, 1e-7), theory=("chain_rtol",), quick=True,
         published=_LAMMPS["hertz"]),
    Case("dry-kk", "newtons-cradle", None, {"law": "kk", "v_imp": 0.6, "start": "contact"},
         "dry cradle, KK, chrome, 0.6 m/s, touching targets", "damped stiff contacts (t12 96 us)", "theory",
         "e_norm", ladders=("contact_steps",), fixed=(1e-5, 3e-6, 1e-6, 3e-7), theory=("chain_rtol",),
         published=_LAMMPS["kk"]),
    Case("dry-lsd", "newtons-cradle", None, {"law": "lsd", "v_imp": 0.6, "start": "contact"},
         "dry cradle, LSD, chrome, 0.6 m/s, touching targets", "linear spring-dashpot: the tail of the unloading",
         "theory", "e_norm", ladders=("contact_steps",), fixed=(1e-5, 3e-6, 1e-6, 3e-7), theory=("chain_rtol",)),
)


def case_values(case: Case) -> dict:
    """The case's parameter values with the St* placeholders ('1.01*St*') replaced by the
    closed form's critical Stokes number of the same parameters."""
    values = dict(case.values)
    st = values.get("St")
    if isinstance(st, str) and st.endswith("*St*"):
        import stokes_cradle as sc

        base = {k: v for k, v in values.items() if k != "St"}
        star = float(sc.run(case.scene, preset=case.preset, **base).extra["St_star"])
        values["St"] = float(st.split("*")[0]) * star
    return values


def select(scenes=None, quick: bool = False) -> list[Case]:
    """The cases to run: those of the given scene names or case names (all when None);
    ``quick``: the quick subset only (unless named explicitly)."""
    from stokes_cradle.scenes.params import UsageError

    if not scenes:
        return [c for c in CASES if c.quick or not quick]
    known = {c.scene for c in CASES} | {c.name for c in CASES}
    for s in scenes:
        if s not in known:
            raise UsageError(f"option --scene={s!r} is not allowed: one of {', '.join(sorted(known))}")
    picked = [c for c in CASES if c.name in scenes or c.scene in scenes]
    if quick:  # a scene named with --quick: its quick cases, or its first case
        out = []
        for s in scenes:
            mine = [c for c in picked if c.name == s or c.scene == s]
            out += [c for c in mine if c.quick] or mine[:1]
        picked = [c for c in CASES if c in out]
    return picked
