"""Scene files (docs/scene-files.md): every shipped file gives the same run as its built-in
name, bit for bit, on every engine; files everywhere a scene name goes; --set dotted keys;
export --format toml round trips; the Rerun log holds the scene file that reproduces it.

The equality is exact by construction (the catalog reads its presets from these very
files, and floats are written with repr, an exact round trip), so the tests compare the
whole JSON records with ``==``, minus the two fields that cannot agree: ``wall_s`` (timing)
and ``inputs`` (the echo of the command line, which names the file instead of the scene).
Rig runs are unverified (--no-verify: one run, the same steps) to keep the suite fast.
"""
from __future__ import annotations

import contextlib
import io
import json
import tomllib
from pathlib import Path

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.cli import main
from stokes_cradle.scenes.catalog import SCENES, TABLE_3_2
from stokes_cradle.scenes.shipped_files import FILES, shipped_file, shipped_files

PRESET_FILES = [(s.name, p) for s in SCENES.values() for p in s.presets]


def cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def record(argv: list[str]) -> dict:
    code, out, err = cli(argv + ["--json"])
    assert code == 0, err
    rec = json.loads(out)
    rec.pop("wall_s")
    rec.pop("inputs")
    return rec


def test_every_builtin_scene_and_preset_ships_as_a_file():
    listed = {shipped_file(s.name) for s in SCENES.values()} | {shipped_file(s, p) for s, p in PRESET_FILES}
    assert listed == set(shipped_files()) - {FILES / "index.toml"}
    for path in listed:
        assert path.is_file(), path


@pytest.mark.parametrize("scene,preset", PRESET_FILES)
def test_preset_file_equals_preset_name_on_the_theory(scene, preset):
    by_name = record(["run", scene, "--preset", preset])
    by_file = record(["run", str(shipped_file(scene, preset))])
    assert by_file == by_name


@pytest.mark.parametrize("scene", list(SCENES))
def test_scene_defaults_file_equals_scene_name(scene):
    spec_file = sc.resolve(shipped_file(scene))
    spec_name = sc.resolve(scene)
    assert dict(spec_file.values) == dict(spec_name.values) and spec_file.preset is None


def _one_file_per_scene():
    return [(s.name, next(iter(s.presets), None)) for s in SCENES.values()]


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("scene,preset", _one_file_per_scene())
def test_file_equals_name_on_the_rig_engines(engine, scene, preset):
    name_args = ["run", scene] + (["--preset", preset] if preset else [])
    by_name = record(name_args + ["--engine", engine, "--no-verify"])
    by_file = record(["run", str(shipped_file(scene, preset)), "--engine", engine, "--no-verify"])
    assert by_file == by_name


def test_presets_are_read_from_the_files():
    """The catalog's preset is the file's [parameters] table, value for value (one source);
    Table 3.2's printed thicknesses (um) are those numbers to the micrometre."""
    for scene, preset in PRESET_FILES:
        tree = tomllib.loads(shipped_file(scene, preset).read_text())
        assert dict(SCENES[scene].presets[preset]) == tree["parameters"]
        assert SCENES[scene].preset_docs[preset] == tree["doc"]
    for name, (mu, steel, x12, x23, xe, _, _) in TABLE_3_2.items():
        values = SCENES["stokes-cradle"].presets[name]
        assert (values["mu"], values["material"]) == (mu, steel)
        assert [round(values[k] * 1e6, 6) for k in ("x0_12", "x0_23", "xf_23")] == [x12, x23, xe]


def test_set_on_a_file_and_dotted_keys(tmp_path):
    path = shipped_file("stokes-cradle", "hmu_cs_tk")
    plain = record(["run", str(path), "--set", "v_imp=1.38"])
    dotted = record(["run", str(path), "--set", "parameters.v_imp=1.38"])
    by_name = record(["run", "stokes-cradle", "--preset", "hmu_cs_tk", "--set", "v_imp=1.38"])
    assert plain == dotted == by_name
    # St on the command line replaces the file's v_imp, as it replaces a preset's
    assert record(["run", str(path), "--set", "St=3"]) == record(
        ["run", "stokes-cradle", "--preset", "hmu_cs_tk", "--set", "St=3"])
    # --set preset= swaps the preset the file starts from (the file's own values still win)
    bare = tmp_path / "bare.toml"
    bare.write_text('scene = "stokes-cradle"\n[parameters]\nmu = 5.1\n')
    other = record(["run", str(bare), "--set", "preset=hmu_ss_tk"])
    assert other == record(["run", "stokes-cradle", "--preset", "hmu_ss_tk", "--set", "mu=5.1"])


def test_file_numerics_are_defaults_the_command_line_overrides(tmp_path):
    """A file's [numerics] give the same run as the same --numerics on the command line."""
    path = tmp_path / "fixed.toml"
    path.write_text('scene = "wet-pair"\n[parameters]\nSt = 2.0\n[numerics]\ndt_policy = "fixed"\ndt = 2e-5\n')
    by_file = record(["run", str(path), "--engine", "mujoco", "--no-verify"])
    by_cli = record(["run", "wet-pair", "--set", "St=2", "--engine", "mujoco", "--no-verify", "--dt-policy", "fixed",
                     "--dt", "2e-5"])
    assert by_file == by_cli
    finer = record(["run", str(path), "--engine", "mujoco", "--no-verify", "--dt", "1e-5"])
    assert finer["engine_steps"] > by_file["engine_steps"]


def test_export_toml_round_trips(tmp_path):
    out = tmp_path / "mine.toml"
    code, _, err = cli(["export", "oblique-pendulum", "--preset", "fig6.2", "--format", "toml", "--set", "St=0.9",
                        "--set", "theta0=30", "-o", str(out)])
    assert code == 0, err
    assert record(["run", str(out)]) == record(["run", "oblique-pendulum", "--preset", "fig6.2", "--set", "St=0.9",
                                                "--set", "theta0=30"])
    # the exported file is a starting point: every parameter written, with unit and range
    text = out.read_text()
    assert 'preset = "fig6.2"' in text and "theta0 = 30.0" in text and "deg" in text


def test_python_api_takes_files(tmp_path):
    path = shipped_file("wet-pair", "fig6.2")
    assert sc.run(path, St=2).to_record()["params"] == sc.run("wet-pair", preset="fig6.2", St=2).to_record()["params"]
    rows = {r["name"]: r for r in sc.params(path)}
    assert rows["x0"]["value"] == 420e-6 and rows["x0"]["set"] and not rows["rho_l"]["set"]
    text = sc.scene_file("wet-pair", preset="fig6.2", St=2.5)
    mine = tmp_path / "st25.toml"
    mine.write_text(text)
    assert sc.run(mine).restitution == sc.run("wet-pair", preset="fig6.2", St=2.5).restitution


def test_sweep_of_a_file_equals_sweep_of_the_name(tmp_path):
    path = shipped_file("stokes-cradle", "hmu_cs_tk")
    vary = {"v_imp": [0.4, 1.0, 1.4]}
    a = sc.sweep(path, vary, workers=1, progress=False)
    b = sc.sweep("stokes-cradle", vary, preset="hmu_cs_tk", workers=1, progress=False)
    cols = ["v_imp", "outcome", "e_w12", "e_w23"]
    assert a[cols].equals(b[cols])
    code, out, err = cli(["sweep", str(path), "--vary", "St=1:4:3", "--out", str(tmp_path / "s.csv"), "--quiet",
                          "--workers", "1"])
    assert code == 0, err


def test_log_holds_the_scene_file_that_reproduces_the_run(tmp_path):
    """Run from a file with --set on MuJoCo with a log; the scene file read back from the
    .rrd alone, run again, gives the same record."""
    from stokes_cradle.runners.record.inspect import inspect_rrd

    log = tmp_path / "run.rrd"
    argv = ["run", str(shipped_file("wet-pair", "fig6.2")), "--set", "St=3", "--engine", "mujoco", "--no-verify",
            "--numerics", "gap_fraction=0.08"]
    first = record(argv + ["--log", str(log)])
    info = inspect_rrd(log)
    assert info["scene_file_source"].endswith(shipped_file("wet-pair", "fig6.2").read_text())
    again = tmp_path / "again.toml"
    code, out, _ = cli(["inspect", str(log), "--scene-file"])
    assert code == 0 and out == info["scene_file"]
    again.write_text(out)
    second = record(["run", str(again), "--engine", "mujoco", "--no-verify"])
    first.pop("log")
    second.pop("log")
    for rec in (first, second):  # how the kernel took it: a logged run's events are Python's (docs/compiled-loop.md)
        for key in ("events_fired", "hand_backs"):
            rec["engine_detail"]["kernel"].pop(key, None)
    assert second == first


def test_docs_key_reference_lists_every_key_with_its_range():
    """docs/scene-files.md has a row for every parameter of every scene and every numerical
    setting, with the range the code checks (the doc cannot drift from the code)."""
    from stokes_cradle.runners.api import numerics

    doc = (Path(__file__).resolve().parents[1] / "docs" / "scene-files.md").read_text()
    for s in SCENES.values():
        section = doc.split(f"#### `{s.name}`", 1)[1].split("####", 1)[0]
        for p in s.params:
            allowed = "true, false" if p.kind == "bool" else p.allowed()
            assert f"| `parameters.{p.name}` |" in section and f"| {allowed} |" in section, (s.name, p.name)
    for r in numerics():
        assert f"| `numerics.{r['name']}` |" in doc and f"| {r['allowed']} |" in doc, r["name"]


def test_generated_files_are_up_to_date():
    """The scenes' defaults files and the docs' key reference are what
    scripts/scene_files.py writes from the parameter declarations (run it after changing a
    parameter or adding a scene); every preset has its file."""
    import importlib.util

    script = Path(__file__).resolve().parents[1] / "scripts" / "scene_files.py"
    module_spec = importlib.util.spec_from_file_location("scene_files_script", script)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    for path, text in module.expected().items():
        assert path.read_text() == text, f"{path} is stale: run python scripts/scene_files.py"
    for scene, preset in PRESET_FILES:
        assert shipped_file(scene, preset).is_file(), (scene, preset)
