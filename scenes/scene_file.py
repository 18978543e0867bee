"""Scene files (docs/scene-files.md): a built-in scene and its values, in TOML.

A scene file of the first level names a built-in scene and, optionally, the preset it
starts from, then sets any of the scene's parameters and the rig engines' numerical
settings::

    scene = "stokes-cradle"        # a built-in scene (cradle scenes)
    preset = "hmu_cs_tk"           # optional: start from this preset
    doc = "Table 3.2, 12 Pa s chrome spheres, thick film"   # optional, one line

    [parameters]                   # any parameter of the scene (cradle params SCENE), SI
    v_imp = 0.435
    mu = 12.0

    [numerics]                     # optional defaults of the rig engines' numerics
    dt_policy = "adaptive"
    gap_fraction = 0.05

Resolution is that of ``cradle run SCENE --preset P --set ...``: the scene's defaults,
then the preset's values, then the file's ``[parameters]`` (as a preset's: a file's ``St``
replaces the preset's ``v_imp``), then the command line's ``--set``.  Every built-in
preset is such a file in ``scenes/files/<scene>/<preset>.toml`` and the catalog reads its
presets from them (:func:`shipped_presets`), so a shipped file and the built-in name give
the very same numbers.
"""
from __future__ import annotations

import os
from dataclasses import field
from pathlib import Path
from typing import Any, Mapping

from stokes_cradle.scenes.params import ParameterError, shown
from stokes_cradle.scenes.records import frozen_record
from stokes_cradle.scenes.toml_files import SceneFileError, key_line, nearest, read_toml

#: the keys of a first-level scene file and what each holds
TOP_KEYS = {
    "scene": "the built-in scene (cradle scenes)",
    "preset": "the built-in preset to start from (cradle params SCENE)",
    "doc": "one line saying what the file sets up",
    "parameters": "table: the scene's parameters (cradle params SCENE), SI, angles in deg",
    "numerics": "table: defaults of the rig engines' numerical settings (cradle params SCENE)",
}
#: numerics keys beside NumericalSettings' fields: the options --dt-policy and --dt
NUMERIC_OPTIONS = ("dt_policy", "dt")


@frozen_record
class SceneFile:
    """A read scene file: where it is, its text, the scene and preset it names, its
    ``[parameters]`` (checked values) and ``[numerics]`` (as written; checked by the run)."""

    path: str
    text: str
    scene: str
    preset: str | None = None
    doc: str = ""
    parameters: Mapping[str, Any] = field(default_factory=dict)
    numerics: Mapping[str, Any] = field(default_factory=dict)

    def where(self) -> str:
        return f"scene file {shown(self.path, 200)}"


def is_scene_file(name: Any) -> bool:
    """Whether a command's SCENE argument names a file: a Path, a name ending in .toml, or
    a path with a folder in it that is not a built-in scene's name."""
    if isinstance(name, os.PathLike):
        return True
    text = str(name)
    return text.lower().endswith(".toml") or os.sep in text or "/" in text


def read_scene_file(path: str | os.PathLike, sets: Mapping[str, Any] | None = None) -> SceneFile:
    """Read and check a first-level scene file; ``sets`` are dotted-key overrides of the
    top-level keys (``preset``, ``doc``; the parameters and numerics are overridden at
    resolution, see :func:`split_sets`)."""
    path = Path(path)
    text, tree = read_toml(path)
    where = f"scene file {shown(path, 200)}"
    for key, value in (sets or {}).items():
        tree[key] = value
    return check_tree(tree, str(path), text, where)


def check_tree(tree: dict[str, Any], path: str, text: str, where: str) -> SceneFile:
    """The :class:`SceneFile` of a parsed TOML tree; every key and value checked."""
    from stokes_cradle.scenes.catalog import SCENES

    for key in tree:
        if key not in TOP_KEYS:
            raise SceneFileError(f"{where}: unknown key {shown(key)}{nearest(key, TOP_KEYS)}; a scene file holds "
                                 f"{', '.join(TOP_KEYS)}")
    if "scene" not in tree:
        raise SceneFileError(f"{where}: missing key scene (the built-in scene the file sets up: one of "
                             f"{', '.join(SCENES)})")
    scene = tree["scene"]
    if not isinstance(scene, str) or scene not in SCENES:
        raise SceneFileError(f"{where}: scene = {shown(scene)!r} is not allowed{nearest(scene, SCENES)}: one of "
                             f"{', '.join(SCENES)}")
    sdef = SCENES[scene]
    preset = tree.get("preset")
    if preset is not None and (not isinstance(preset, str) or preset not in sdef.presets):
        raise SceneFileError(f"{where}: preset = {shown(preset)!r} is not a preset of {scene}"
                             f"{nearest(preset, sdef.presets)}; known: {', '.join(sdef.presets) or 'none'}")
    doc = tree.get("doc", "")
    if not isinstance(doc, str):
        raise SceneFileError(f"{where}: doc = {shown(doc)} is not allowed: a string (one line)")
    parameters = _section(tree, "parameters", where)
    numerics = _section(tree, "numerics", where)
    return SceneFile(path, text, scene, preset, doc.strip(), check_parameters(sdef, parameters, where), numerics)


def _section(tree: Mapping[str, Any], name: str, where: str) -> dict[str, Any]:
    section = tree.get(name, {})
    if not isinstance(section, dict):
        raise SceneFileError(f"{where}: {name} = {shown(section)} is not allowed: a table ([{name}])")
    for key, value in section.items():
        if isinstance(value, (dict, list)):
            raise SceneFileError(f"{where}: {name}.{key} = {shown(value)} is not allowed: a single value, not a "
                                 "table or an array")
    return dict(section)


def check_parameters(sdef, parameters: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The file's ``[parameters]``, each parsed and range-checked by the scene's own
    :class:`~stokes_cradle.scenes.params.Param`; errors name the dotted key."""
    names = [p.name for p in sdef.params]
    out: dict[str, Any] = {}
    for key, value in parameters.items():
        if key not in names:
            raise SceneFileError(f"{where}: unknown key parameters.{shown(key)}{nearest(key, names, 'parameters.')}; the "
                                 f"parameters of {sdef.name}: cradle params {sdef.name}")
        param = sdef.param(key)
        try:
            out[key] = param.parse(value)
        except ParameterError as exc:
            unit = " (dimensionless)" if param.kind in ("float", "int") and param.unit in ("", "-") else ""
            kind = "allowed values" if param.kind in ("choice", "bool") else "allowed range"
            why = str(exc).split(" is not allowed", 1)[1].split(":", 1)[0] if " is not allowed" in str(exc) else ""
            raise SceneFileError(f"{where}: parameters.{key} = {shown(value)} is not allowed{why}: {kind} "
                                 f"{param.allowed()}{unit} ({param.doc})", parameter=f"parameters.{key}",
                                 value=shown(value), allowed=param.allowed(), unit=param.unit) from None
    if out.get("St") is not None and out.get("v_imp") is not None:
        raise SceneFileError(f"{where}: parameters.St = {out['St']!r} and parameters.v_imp = {out['v_imp']!r} are both "
                             "set: give either v_imp (m/s) or St (-), not both")
    return out


def split_sets(sets: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Command-line ``--set`` items on a first-level file -> (top-level keys, parameter
    overrides, numerics overrides): ``mu`` or ``parameters.mu`` is a parameter,
    ``numerics.NAME`` a numerical setting, ``preset`` / ``doc`` the file's own keys."""
    top, params, numerics = {}, {}, {}
    for key, value in sets.items():
        head, _, rest = key.partition(".")
        if head == "parameters" and rest:
            params[rest] = value
        elif head == "numerics" and rest:
            numerics[rest] = value
        elif key in ("preset", "doc"):
            top[key] = value
        elif key == "scene":
            raise SceneFileError(f"--set scene={shown(value)}: a file's scene cannot be changed from the command "
                                 "line (write another file, or run the scene by name)")
        elif "." in key:
            raise SceneFileError(f"--set {shown(key)}: no such key in a scene file{nearest(key, _dotted_known())}; "
                                 "keys: NAME, parameters.NAME, numerics.NAME, preset, doc")
        else:
            params[key] = value
    return top, params, numerics


def _dotted_known() -> list[str]:
    return ["parameters.", "numerics.", "preset", "doc"]


def resolve_scene_file(sf: SceneFile, overrides: Mapping[str, Any] | None = None):
    """The :class:`~stokes_cradle.scenes.spec.SceneSpec` of a read file: defaults, preset,
    the file's parameters, then ``overrides`` (parameter name -> value, as ``--set``).  An
    error of the combination says which file."""
    from stokes_cradle.scenes.catalog import SCENES

    try:
        return SCENES[sf.scene].resolve(sf.preset, overrides or {}, base=sf.parameters)
    except SceneFileError:
        raise
    except ParameterError as exc:
        raise SceneFileError(f"{sf.where()}: {exc}", parameter=exc.parameter, value=exc.value, allowed=exc.allowed,
                             unit=exc.unit) from None


# ------------------------------------------------------------------ writing a file
def scene_file_text(sdef, values: Mapping[str, Any], *, preset: str | None = None, doc: str = "",
                    numerics: Mapping[str, Any] | None = None, header: str = "", commented_defaults: bool = False) -> str:
    """A first-level scene file that resolves to ``values`` (every value written by
    :func:`repr`, so it reads back bit for bit).  ``commented_defaults``: the parameters not
    in ``values`` are listed as comments at their defaults (a preset file sets only its own
    values; the rest stay the scene's)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += ["# stokes-cradle scene file (docs/scene-files.md).  Run: cradle run THIS.toml [--engine mujoco]",
              f"# [--set NAME=VALUE]; every parameter with its unit and range: cradle params {sdef.name}", ""]
    lines.append(key_line("scene", sdef.name))
    if preset is not None:
        lines.append(key_line("preset", preset, "start from this preset; the values below override it"))
    if doc:
        lines.append(key_line("doc", doc))
    lines += ["", "[parameters]    # NAME = VALUE  # allowed range and unit; meaning"]
    for p in sdef.params:
        value = values.get(p.name)
        dimensionless = " (-)" if p.kind in ("float", "int") and p.unit in ("", "-") else ""
        allowed = "true or false" if p.kind == "bool" else p.allowed()
        comment = f"{allowed}{dimensionless}; {p.doc}"
        if value is not None:
            lines.append(key_line(p.name, value, comment))
        elif p.default is None:
            lines.append(f"# {p.name}: unset ({allowed}{dimensionless}; {p.doc})")
        elif commented_defaults:
            lines.append("# " + key_line(p.name, p.default, "default; " + comment, width=26))
    if numerics:
        lines += ["", "[numerics]"]
        lines += [key_line(k, v) for k, v in numerics.items()]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ a command's SCENE argument
def load_scene(scene: Any, preset: str | None = None, sets: Any = None):
    """A command's SCENE argument (a built-in name or a scene file) with its ``--preset``
    and ``--set`` items -> (spec, the :class:`SceneFile` or None, numerics overrides from
    ``--set numerics.NAME=VALUE``).  ``sets``: ``--set`` strings or a mapping of
    (dotted) keys to values."""
    from stokes_cradle.scenes.catalog import SCENES, resolve
    from stokes_cradle.scenes.toml_files import parse_sets

    items = parse_sets(sets)
    if not is_scene_file(scene) or str(scene) in SCENES:
        return resolve(str(scene), preset, items), None, {}
    if preset is not None:
        raise SceneFileError(f"scene file {shown(scene, 200)}: --preset {shown(preset)} is for a scene name; a file "
                             "names its preset inside (preset = \"NAME\"), or give --set preset=NAME")
    from stokes_cradle.scenes.body_file import is_body_list

    text, tree = read_toml(Path(scene))
    if is_body_list(tree):
        return load_body_list(Path(scene), text, tree, items)
    top, params, numerics = split_sets(items)
    for key, value in top.items():
        tree[key] = value
    sf = check_tree(tree, str(scene), text, f"scene file {shown(scene, 200)}")
    return resolve_scene_file(sf, params), sf, numerics


def load_body_list(path: Path, text: str, tree: dict[str, Any], items: Mapping[str, Any]):
    """A body-list file (:mod:`stokes_cradle.scenes.body_file`) with its ``--set`` items:
    ``numerics.NAME`` a numerical setting, ``v_imp`` (m/s) or ``St`` (-) the start speed
    (as for a built-in scene), any other dotted key a value of the file
    (``spheres.2.radius=0.01``, entries numbered from 1; the text is read as a TOML value,
    so ``--set spheres.1.position=[0,0,0.1]`` and ``--set strings.kind=single`` both work)."""
    from stokes_cradle.scenes.body_file import read_body_file
    from stokes_cradle.scenes.toml_files import set_dotted, toml_text_value

    where = f"scene file {shown(path, 200)}"
    numerics, speed = {}, {}
    for key, value in items.items():
        if key.startswith("numerics.") and key.count(".") == 1:
            numerics[key.split(".", 1)[1]] = value
        elif key == "v_imp":  # the start speed: written into the file, so its text reproduces the run
            set_dotted(tree, "start.speed", toml_text_value(value), where)
        elif key == "St":
            speed[key] = value
        else:
            set_dotted(tree, key, toml_text_value(value), where)
    bf = read_body_file(path, tree, text)
    from stokes_cradle.scenes.described import described_spec

    try:
        spec = described_spec(bf.description, None, speed)
    except ParameterError as exc:
        raise SceneFileError(f"{where}: {exc}") from None
    return spec, bf, numerics


def scene_text(spec, scene_file=None, numerics: Mapping[str, Any] | None = None, header: str = "") -> str:
    """A complete scene file of a run: a body list's own tree (after ``--set``) with the
    numerics given, a rig described in Python as its body list, else the first-level file
    of the spec (:func:`spec_file_text`)."""
    from stokes_cradle.scenes.toml_files import dump_tree

    tree = getattr(scene_file, "tree", None)
    if tree is None and getattr(spec, "rig", None) is not None:  # a rig described in Python
        from stokes_cradle.scenes.body_file import description_tree

        tree = description_tree(spec.rig)
    if tree is None:
        return spec_file_text(spec, numerics, header)

    tree = dict(tree)
    header = header or "a body-list scene file (docs/scene-files.md): cradle run THIS.toml [--engine mujoco]"
    if numerics:
        tree["numerics"] = {**tree.get("numerics", {}), **numerics}
    if spec.get("St") is not None:
        header += f"\nstarted at St = {spec['St']!r}: give --set St={spec['St']!r} again"
    return dump_tree(tree, header)


def spec_file_text(spec, numerics: Mapping[str, Any] | None = None, header: str = "") -> str:
    """A complete scene file of a resolved spec: every parameter it ran with (so it
    reproduces the run bit for bit) and the numerical settings given."""
    from stokes_cradle.scenes.catalog import SCENES

    sdef = SCENES[spec.scene]
    return scene_file_text(sdef, spec.values, preset=spec.preset, doc=sdef.preset_docs.get(spec.preset, sdef.doc)
                           if spec.preset else sdef.doc, numerics=numerics, header=header)
