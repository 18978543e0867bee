"""The ``cradle`` command line, run as a user runs it (a subprocess)."""
import json
import subprocess
import sys

import pytest


def cradle(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_scenes_and_params_list_everything():
    out = cradle("scenes")
    assert out.returncode == 0
    for name in ("newtons-cradle", "stokes-cradle", "wet-pair", "oblique-pendulum", "oblique-free"):
        assert name in out.stdout
    out = cradle("params", "stokes-cradle")
    assert out.returncode == 0
    for token in ("x0_12", "Pa s", "hmu_cs_tk", "5.5e+08"):
        assert token in out.stdout


@pytest.mark.parametrize("args,needle", [
    (("run", "nope"), "unknown scene"),
    (("run", "wet-pair", "--preset", "nope"), "unknown preset"),
    (("run", "wet-pair", "--set", "nope=1"), "unknown parameter"),
    (("run", "wet-pair", "--set", "mu=-1"), "mu=-1"),
    (("run", "wet-pair", "--set", "x0=1e-7"), "x_b"),
    (("run", "wet-pair", "--set", "St=1", "--set", "v_imp=0.1"), "not both"),
    (("run", "newtons-cradle", "--set", "law=foo"), "law=foo"),
    (("run", "wet-pair", "--engine", "nope"), "--engine=nope is not allowed"),
    (("params", "nope"), "unknown scene"),
])
def test_bad_input_is_one_line_and_nonzero(args, needle):
    out = cradle(*args)
    assert out.returncode == 2
    assert needle in out.stderr
    assert "Traceback" not in out.stderr and out.stderr.strip().count("\n") == 0


def test_run_json_is_exactly_one_object():
    out = cradle("run", "wet-pair", "--preset", "fig6.2", "--json")
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    for key in ("scene", "engine", "outcome", "numbers", "velocities", "restitution", "wall_s"):
        assert key in record
    assert record["engine"] == "theory" and record["outcome"] in ("stick", "bounce")
    assert {"St", "Ca", "Re"} <= set(record["numbers"])


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_engine_run_json_is_exactly_one_object(engine):
    """PyBullet prints a banner on import and MuJoCo may warn: stdout must still hold
    exactly one JSON object (everything else goes to stderr)."""
    out = cradle("run", "wet-pair", "--preset", "fig6.2", "--set", "St=2", "--set", "start=contact",
                 "--engine", engine, "--json")
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert record["engine"] == engine and record["outcome"] == "bounce"
    assert record["restitution"]["12"]["e_w"] > 0


def test_export_mjcf_compiles_and_refuses_overwrite(tmp_path):
    import mujoco

    path = tmp_path / "cradle.xml"
    out = cradle("export", "stokes-cradle", "--preset", "hmu_cs_tk", "--format", "mjcf", "-o", str(path))
    assert out.returncode == 0, out.stderr
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nbody == 4 and model.ntendon == 6  # world + 3 spheres; a V of two strings each
    again = cradle("export", "stokes-cradle", "--format", "mjcf", "-o", str(path))
    assert again.returncode == 2 and "--force" in again.stderr


def test_unstable_run_exits_3_with_a_diagnostic_and_keeps_its_log(tmp_path, monkeypatch):
    """A fixed step of 0.2 ms at 1 m/s moves the gap ~200 um per step; with the event band
    opened to 90 % of the rebound gap (``event_tolerance=0.9``, wider than the jump check's
    25 %) the step that crosses the glass-transition gap (~117 um) is not retried and lands
    far past it.  The run stops with status 3, names where (time, step, pair) and why, and
    the log written so far is complete and readable."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    log = tmp_path / "unstable.rrd"
    out = cradle("run", "wet-pair", "--preset", "fig6.2", "--engine", "mujoco", "--dt-policy", "fixed",
                 "--dt", "2e-4", "--numerics", "event_tolerance=0.9", "--set", "v_imp=1.0", "--set", "start=contact",
                 "--log", str(log))
    assert out.returncode == 3
    assert "gap jumped through the film" in out.stderr and "pair=12" in out.stderr
    assert "Traceback" not in out.stderr
    shown = cradle("inspect", str(log))
    assert shown.returncode == 0 and "unstable" in shown.stdout


def test_numerics_option_refines_and_rejects_bad_names():
    """--numerics reaches the dt policy: a finer rotation step takes more steps and moves
    theta_R of the free bridged SRS collision towards the theory (first-order convergence,
    runners/bench/sections.py section e); unknown names and out-of-range values exit 2."""
    base = ("run", "oblique-free", "--set", "v_imp=3", "--set", "theta0=60", "--engine", "mujoco", "--no-verify",
            "--json")
    coarse = json.loads(cradle(*base).stdout)
    fine = json.loads(cradle(*base, "--numerics", "rotation_step=1e-3").stdout)
    theory = json.loads(cradle(*base[:-4], "--json").stdout)
    assert fine["engine_steps"] > 3 * coarse["engine_steps"]
    th = theory["restitution"]["12"]["theta_R_deg"]
    assert abs(fine["restitution"]["12"]["theta_R_deg"] - th) < abs(coarse["restitution"]["12"]["theta_R_deg"] - th)
    bad = cradle("run", "wet-pair", "--engine", "mujoco", "--numerics", "nope=1")
    assert bad.returncode == 2 and "unknown numerical setting" in bad.stderr
    bad = cradle("run", "wet-pair", "--engine", "mujoco", "--numerics", "gap_fraction=2")
    assert bad.returncode == 2 and "gap_fraction" in bad.stderr


@pytest.mark.parametrize("args,needle", [
    (("run", "wet-pair", "--log", "{file}/a.rrd"), "is a file, not a folder"),
    (("export", "wet-pair", "-o", "{file}/m.xml"), "cannot write it"),
    (("run", "wet-pair", "--engine", "mujoco", "--numerics", "max_steps=inf"), "max_steps=inf"),
    (("run", "wet-pair", "--engine", "mujoco", "--numerics", "t_max=-1"), "t_max=-1"),
    (("run", "wet-pair", "--engine", "mujoco", "--dt", "abc"), "--dt=abc"),
    (("run", "oblique-free", "--engine", "mujoco", "--set", "published_factors=on"), "published_factors=on"),
])
def test_bad_paths_and_settings_are_one_line_errors(tmp_path, args, needle):
    """Paths the user names that cannot be written, non-finite or out-of-range numerical
    settings, and the theory-only published_factors on a rig: exit 2, one line, no run."""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    out = cradle(*(arg.replace("{file}", str(a_file)) for arg in args))
    assert out.returncode == 2, out.stderr
    assert needle in out.stderr and "Traceback" not in out.stderr
    assert out.stderr.strip().count("\n") == 0


def test_a_run_stopped_before_any_collision_is_undecided():
    """A time limit before first contact leaves nothing to classify: the outcome says so and
    the summary flags the run as not settled (instead of a physical-looking 'stick')."""
    out = cradle("run", "wet-pair", "--engine", "mujoco", "--numerics", "t_max=0.1")
    assert out.returncode == 0
    assert "undecided" in out.stdout and "NOT SETTLED" in out.stdout


def test_version_names_the_installed_package_and_engines():
    """`cradle --version` prints one line on stdout, exit 0, with the version the installed
    distribution declares (importlib.metadata, not the code's own constant) and the engines'."""
    from importlib import metadata

    out = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "--version"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stderr == ""
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1
    assert f"stokes-cradle) {metadata.version('stokes-cradle')};" in lines[0]
    assert f"mujoco-core {metadata.version('mujoco-core')}" in lines[0]
