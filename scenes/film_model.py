"""The film model a scene runs with: ``model`` (source | calibrated) and the physics
variants of issue 18 (docs/physics.md section 4.10; forces/film_variants.py), turned into
the numbers every engine uses.

* :func:`glass_transition_pressure` - the absolute axis pressure at which the source's
  constant-viscosity gap pressure q0 (eq. 3.4) triggers the glass-transition rebound: the
  scene's ``p_gt`` (``p_gt_mode`` = fixed, the source), the oil's row of
  ``scenes/data/p_gt_per_oil.toml`` (per_oil, ch. 5.4.4) or the law
  p_gt = p_gt_ref (mu / 12 Pa s)^p_gt_exponent (law); then Barus's law with
  ``barus_alpha`` (forces.film_variants.barus_glass_transition_pressure).
* :func:`cavitation_pressure` - the film's pressure limit on separation, -inf when off.
* ``model = calibrated`` replaces those rules by the fitted global values of
  ``scenes/data/calibrated.toml`` (``cradle fit`` reproduces them); the scene's own
  ``p_gt``, ``p_gt_mode``, ``p_gt_ref``, ``p_gt_exponent`` and ``barus_alpha`` are then not
  used (:func:`ignored_by_model` names them).  The dry scene has no film: both models are
  the same model there.

Everything is read from the spec when a run starts, so a sweep that varies ``mu`` or
``model`` (``SceneSpec.with_values``) gets the rule's value at every point.
"""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

from stokes_cradle.forces.film_variants import barus_glass_transition_pressure, check_cavitation_pressure
from stokes_cradle.scenes.params import ParameterError
from stokes_cradle.scenes.spec import SceneSpec

DATA = Path(__file__).resolve().parent / "data"
P_GT_PER_OIL_FILE = DATA / "p_gt_per_oil.toml"
CALIBRATED_FILE = DATA / "calibrated.toml"
#: the viscosity the p_gt law is referred to (Pa s): the oil whose p_gt the source prints (Fig. 6.2)
MU_REF = 12.0
MODELS = ("source", "calibrated")
P_GT_MODES = ("fixed", "per_oil", "law")
#: scene parameters that ``model=calibrated`` replaces by its fitted rule
CALIBRATED_REPLACES = ("p_gt", "p_gt_mode", "p_gt_ref", "p_gt_exponent", "barus_alpha", "p_cav")


@lru_cache(maxsize=None)
def p_gt_per_oil() -> tuple[float, tuple[tuple[float, float, str], ...]]:
    """(relative mu tolerance, ((mu Pa s, p_gt Pa, source), ...)) from p_gt_per_oil.toml."""
    import tomllib  # read when first asked for: a start reads no data file it does not use

    with open(P_GT_PER_OIL_FILE, "rb") as fh:
        data = tomllib.load(fh)
    rows = tuple((float(r["mu"]), float(r["p_gt"]), str(r["source"])) for r in data["oil"])
    return float(data["mu_tolerance"]), rows


@lru_cache(maxsize=None)
def calibrated_values() -> dict[str, Any]:
    """The fitted global parameters of ``model=calibrated`` and their provenance (the
    ``[parameters]`` and ``[fit]`` tables of calibrated.toml)."""
    import tomllib

    with open(CALIBRATED_FILE, "rb") as fh:
        return tomllib.load(fh)


def oil_glass_transition_pressure(mu: float) -> float:
    """p_gt (Pa) of the oil of viscosity ``mu`` (Pa s) from the per-oil table; a one-line
    error naming mu and the oils the table holds when there is no row."""
    tol, rows = p_gt_per_oil()
    for mu_row, p_gt, _ in rows:
        if abs(mu - mu_row) <= tol * mu_row:
            return p_gt
    oils = ", ".join(f"{r[0]:g}" for r in rows)
    raise ParameterError(
        f"parameter mu={mu:g} is not allowed with p_gt_mode=per_oil: the per-oil p_gt table "
        f"(Donahue 2011, ch. 5.4.4) has oils of {oils} Pa s (within {tol:.0%}); allowed: those viscosities, "
        "or p_gt_mode=fixed / law", parameter="mu", value=f"{mu:g}", allowed=oils, unit="Pa s")


def law_glass_transition_pressure(mu: float, p_ref: float, exponent: float) -> float:
    """p_gt = p_ref (mu / 12 Pa s)^exponent (Pa): one glass-transition pressure law for
    every oil (exponent 0: one p_gt for all oils)."""
    if exponent == 0.0:
        return float(p_ref)
    return float(p_ref) * (float(mu) / MU_REF) ** float(exponent)


def _rule(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The variant values in force for ``spec``: the scene's own (source) or calibrated.toml's."""
    if spec.get("model", "source") == "calibrated":
        par = calibrated_values()["parameters"]
        return {"p_gt_mode": "law", "p_gt_ref": float(par["p_gt_ref"]),
                "p_gt_exponent": float(par["p_gt_exponent"]), "barus_alpha": float(par.get("barus_alpha", 0.0)),
                "p_gt": spec.get("p_gt")}
    return {"p_gt_mode": spec.get("p_gt_mode", "fixed"), "p_gt_ref": spec.get("p_gt_ref"),
            "p_gt_exponent": spec.get("p_gt_exponent", 0.0), "barus_alpha": spec.get("barus_alpha", 0.0) or 0.0,
            "p_gt": spec.get("p_gt")}


def base_glass_transition_pressure(spec: Mapping[str, Any]) -> float:
    """p_gt (Pa) by the rule in force, before Barus's law."""
    rule = _rule(spec)
    mode = rule["p_gt_mode"]
    if mode == "fixed":
        return float(rule["p_gt"])
    if mode == "per_oil":
        return oil_glass_transition_pressure(float(spec["mu"]))
    return law_glass_transition_pressure(float(spec["mu"]), rule["p_gt_ref"], rule["p_gt_exponent"])


def glass_transition_pressure(spec: Mapping[str, Any]) -> float:
    """The rebound threshold of the axis pressure (Pa, absolute) every engine uses: the
    rule's p_gt mapped through Barus's law (exactly the rule's p_gt at barus_alpha = 0)."""
    rule = _rule(spec)
    return float(barus_glass_transition_pressure(base_glass_transition_pressure(spec), rule["barus_alpha"]))


def cavitation_pressure(spec: Mapping[str, Any]) -> float:
    """p_cav (Pa, absolute): the film's pressure limit on separation; -inf (the full film of
    eq. 3.3) when the scene has no ``p_cav`` or it is unset; with ``model=calibrated`` the
    fitted value on the scenes that have the parameter (the head-on ones)."""
    names = spec.values if isinstance(spec, SceneSpec) else spec
    if "p_cav" not in names:
        return -math.inf
    if spec.get("model", "source") == "calibrated":
        value = calibrated_values()["parameters"].get("p_cav")
        return -math.inf if value is None else check_cavitation_pressure(float(value))
    value = spec.get("p_cav")
    return -math.inf if value is None else check_cavitation_pressure(float(value))


def ignored_by_model(spec: Mapping[str, Any], given: Mapping[str, Any]) -> list[str]:
    """The parameters the user gave that ``model=calibrated`` does not use."""
    if spec.get("model", "source") != "calibrated":
        return []
    return [name for name in CALIBRATED_REPLACES if name in given]


def model_record(spec: Mapping[str, Any]) -> dict[str, Any]:
    """What a result records about the film model: the model's name, the p_gt rule and
    the threshold used, p_cav, and for ``calibrated`` the data file's provenance."""
    names = spec.values if isinstance(spec, SceneSpec) else spec
    if "mu" not in names:
        return {"model": spec.get("model", "source"), "film": None,
                "note": "dry scene: source and calibrated are the same model"}
    rule = _rule(spec)
    rec = {"model": spec.get("model", "source"), "p_gt_mode": rule["p_gt_mode"],
           "p_gt_used": base_glass_transition_pressure(spec), "barus_alpha": rule["barus_alpha"],
           "p_gt_threshold": glass_transition_pressure(spec)}
    if "p_cav" in names:
        p_cav = cavitation_pressure(spec)
        rec["p_cav"] = None if p_cav == -math.inf else p_cav
    if rec["model"] == "calibrated":
        fit = calibrated_values().get("fit", {})
        rec["calibration"] = {"file": "scenes/data/calibrated.toml", "objective": fit.get("objective"),
                              "training_cases": len(fit.get("training_cases", []))}
    return rec
