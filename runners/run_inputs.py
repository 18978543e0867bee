"""A run's inputs beside its parameters: the SCENE argument as a name or a scene file
(docs/scene-files.md), and the rig engines' numerical settings, from the command line and
from a file's ``[numerics]``.

:mod:`stokes_cradle.runners.api` hands these on (``sc.numerical_settings``,
``sc.scene_file``); the command line calls them for ``run``, ``sweep`` and ``export``.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from stokes_cradle.scenes.params import ParameterError, UsageError, parse_number, shown


def scene_file(scene, preset: str | None = None, *, numerics: Mapping[str, Any] | None = None,
               bodies: bool = False, **values: Any) -> str:
    """The text of a complete scene file (TOML, docs/scene-files.md) of a scene name or
    file with ``preset`` and ``values``: every parameter written (floats exactly), so
    ``run(that_file)`` reproduces ``run(scene, preset=preset, **values)`` bit for bit (what
    ``cradle export SCENE --format toml`` writes).  ``numerics``: settings to write into
    its ``[numerics]`` table.  ``bodies``: write the scene's rig as a body list instead
    (``--format bodies``: every sphere, pair and film spelled out, to make a rig of one's
    own from a built-in one; the line scenes only: newtons-cradle, stokes-cradle, wet-pair,
    wet-wall)."""
    from stokes_cradle.scenes.scene_file import load_scene, scene_text

    spec, sf, set_numerics = load_scene(scene, preset, values)
    merged = dict(sf.numerics) if sf is not None else {}
    merged.update(set_numerics)
    merged.update(numerics or {})
    if bodies and getattr(sf, "tree", None) is None:
        return body_list_text(spec, merged)
    return scene_text(spec, sf, merged)


def body_list_text(spec, numerics: Mapping[str, Any] | None = None) -> str:
    """A built-in scene's rig as a body-list file (its description, scenes/builtin_rigs.py)."""
    from stokes_cradle.scenes.body_file import description_tree
    from stokes_cradle.scenes.body_schema import FAMILIES
    from stokes_cradle.scenes.builtin_rigs import description_from_spec
    from stokes_cradle.scenes.toml_files import dump_tree

    if spec.scene not in FAMILIES:
        raise UsageError(f"scene {spec.scene} has no body-list form (--format bodies): its rig is not a head-on line; "
                         f"body lists take the families {', '.join(FAMILIES)} (--format toml writes this scene)")
    tree = description_tree(description_from_spec(spec))
    if numerics:
        tree["numerics"] = dict(numerics)
    header = (f"{spec.scene}" + (f" [{spec.preset}]" if spec.preset else "") + " as a body list: every sphere, "
              "pair and film spelled out (docs/scene-files.md)\nrun: cradle run THIS.toml [--engine mujoco]")
    return dump_tree(tree, header)


def numerical_settings(dt_policy: str | None = None, dt: float | None = None,
                       numerics: Mapping[str, Any] | None = None):
    """The :class:`stokes_cradle.runners.rig.settings.NumericalSettings` of a rig run,
    always (the defaults when nothing is given; :func:`stokes_cradle.numerics` lists every
    setting with its default, unit and allowed range).  ``dt_policy`` 'adaptive' | 'fixed'; ``dt`` (s) the fixed step
    or the free-flight step of the adaptive policy; ``numerics`` any other setting of the
    adaptive policy by name (``gap_fraction``, ``rotation_step`` in rad, ``contact_steps``,
    ``t_window`` in s, ...).  Values may be numbers or strings (as from the command line)."""
    from stokes_cradle.runners.rig.settings import NUMERIC_RANGES, NumericalSettings, allowed_text

    tunable = [f.name for f in dataclasses.fields(NumericalSettings) if f.name not in ("policy", "dt")]
    kwargs: dict[str, Any] = {}
    for name, value in (numerics or {}).items():
        if name not in tunable:
            raise UsageError(f"unknown numerical setting {shown(name)!r}; known: {', '.join(tunable)}")
        try:
            number = parse_number(value)
        except (TypeError, ValueError):
            raise ParameterError(f"numerical setting {name}={shown(value)} is not allowed (not a number)") from None
        if not math.isfinite(number):
            raise ParameterError(f"numerical setting {name}={shown(value)} is not allowed (not a finite number)")
        if name == "max_steps" and (number != int(number) or number < 1):
            raise ParameterError(f"numerical setting max_steps={shown(value)} is not allowed: a whole number >= 1")
        lo, hi, unit = NUMERIC_RANGES.get(name, (-math.inf, math.inf, "-"))
        if not lo <= number <= hi:
            raise ParameterError(f"numerical setting {name}={shown(value)} is not allowed: allowed range "
                                 f"{allowed_text(name)}" + (" (dimensionless)" if unit == "-" else ""))
        kwargs[name] = int(number) if name == "max_steps" else number
    if dt_policy is None and dt is None and not kwargs:
        return NumericalSettings()
    if dt_policy == "fixed" and dt is None:
        # a silent default step (1e-6 s) costs 500,000 steps and a 56 MB log on a wet pair
        raise ParameterError("option --dt-policy=fixed needs --dt SECONDS: the fixed step in s, allowed range "
                             "0 to 1 s (exclusive), e.g. --dt 1e-5", parameter="--dt-policy", value="fixed",
                             allowed="fixed with --dt SECONDS (0 to 1 s exclusive), or adaptive", unit="s")
    if dt_policy is not None:
        kwargs["policy"] = dt_policy
    if dt is not None:
        try:
            step = parse_number(dt)
        except (TypeError, ValueError):
            step = math.nan
        lo, hi, _ = NUMERIC_RANGES["dt"]
        if not (lo <= step <= hi):
            raise ParameterError(f"option --dt={shown(dt)} is not allowed: allowed range {allowed_text('dt')}")
        kwargs["dt"] = step
    return NumericalSettings(**kwargs)


def file_numerics(scene_file, dt_policy: str | None = None, dt: Any = None,
                  numerics: Mapping[str, Any] | None = None, set_numerics: Mapping[str, Any] | None = None):
    """(settings, what was given): the numerical settings of a run whose scene may come
    from a scene file: the file's ``[numerics]`` (checked on their own first, so an error
    names the file's key), then ``--set numerics.NAME``, then ``--dt-policy``/``--dt``/
    ``--numerics``.  'what was given' is the merged {name: value} (``dt_policy`` and ``dt``
    included) a reproducing scene file writes into its ``[numerics]``."""
    from stokes_cradle.scenes.scene_file import NUMERIC_OPTIONS
    from stokes_cradle.scenes.toml_files import SceneFileError, nearest

    given = dict(numerics or {})
    for name, value in (set_numerics or {}).items():
        if name in given:
            raise UsageError(f"numerical setting {shown(name)} is set twice (--numerics and --set numerics.{name})")
        given[name] = value
    file_values = dict(scene_file.numerics) if scene_file is not None else {}
    if file_values:
        known = [f.name for f in dataclasses.fields(_settings_class()) if f.name != "policy"] + ["dt_policy"]
        for name in file_values:
            if name not in known:
                raise SceneFileError(f"{scene_file.where()}: unknown key numerics.{shown(name)}{nearest(name, known, 'numerics.')}; "
                                     f"known: {', '.join(known)}")
        policy = file_values.get("dt_policy")
        if policy is not None and policy not in ("adaptive", "fixed"):
            raise SceneFileError(f"{scene_file.where()}: numerics.dt_policy = {shown(policy)!r} is not allowed: "
                                 "one of adaptive, fixed")
        try:
            numerical_settings(policy, file_values.get("dt"),
                               {k: v for k, v in file_values.items() if k not in NUMERIC_OPTIONS})
        except ParameterError as exc:
            raise SceneFileError(f"{scene_file.where()}: [numerics]: {exc}") from None
    merged = {**file_values, **given}
    if dt_policy is not None:
        merged["dt_policy"] = dt_policy
    if dt is not None:
        merged["dt"] = dt
    rest = {k: v for k, v in merged.items() if k not in NUMERIC_OPTIONS}
    return numerical_settings(merged.get("dt_policy"), merged.get("dt"), rest), merged


def _settings_class():
    from stokes_cradle.runners.rig.settings import NumericalSettings

    return NumericalSettings


def attach_scene_file(log, spec, scene_file=None, numerics: Mapping[str, Any] | None = None,
                      engine: str = "ENGINE") -> None:
    """Give a Rerun log the scene as a complete scene file (``run/scene_file``: every
    value the run used, so ``cradle run`` of that text reproduces it) and, for a run from a
    file, the file's own text (``run/scene_file_source``); a log without
    ``attach_text`` (a user's own RunLog) is left alone."""
    if log is None or not hasattr(log, "attach_text"):
        return
    from stokes_cradle.scenes.scene_file import scene_text

    header = f"the scene of a logged run; reproduce it: cradle run THIS.toml --engine {engine}"
    log.attach_text("run/scene_file", scene_text(spec, scene_file, numerics, header=header))
    if scene_file is not None:
        log.attach_text("run/scene_file_source", f"# {scene_file.path}\n{scene_file.text}")


def sweep_scene(scene, preset: str | None, values: Mapping[str, Any]):
    """A sweep's SCENE argument -> (scene name, preset, the file's parameters (or {}), the
    fixed ``values`` as parameter names, the SceneFile (or BodyFile) or None, numerics
    overrides).  For a body list the fixed values are its dotted keys (and v_imp / St),
    set on the file at each point (:mod:`stokes_cradle.runners.sweep.body_axes`)."""
    from stokes_cradle.scenes.scene_file import is_scene_file, load_scene, read_scene_file, split_sets
    from stokes_cradle.scenes.catalog import SCENES

    if not is_scene_file(scene) or str(scene) in SCENES:
        return str(scene), preset, {}, dict(values), None, {}
    if preset is not None:
        raise UsageError(f"scene file {shown(scene, 200)}: --preset is for a scene name; a file names its preset "
                         "inside (preset = \"NAME\")")
    spec, sf, set_numerics = load_scene(scene, None, {k: v for k, v in values.items() if k.startswith("numerics.")})
    if getattr(sf, "tree", None) is not None:  # a body list: each point is the file with its values set
        fixed = {k: v for k, v in values.items() if not k.startswith("numerics.")}
        return spec.scene, None, {}, fixed, sf, set_numerics
    top, params, set_numerics = split_sets(dict(values))
    sf = read_scene_file(scene, top)
    return sf.scene, sf.preset, dict(sf.parameters), params, sf, set_numerics


def body_of(scene_file) -> dict[str, Any] | None:
    """What a sweep's workers need of a body-list file ({'path', 'text', 'tree'}: plain,
    picklable), or None for a first-level file or a scene name."""
    tree = getattr(scene_file, "tree", None)
    if tree is None:
        return None
    return {"path": scene_file.path, "text": scene_file.text, "tree": tree}
