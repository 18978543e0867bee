"""Every command scriptable (issue 21): ``--json`` on sweep, plot, compare and export (one
object, valid against docs/cradle.schema.json, the run's error object on bad input);
``sweep`` takes run's ``--tol NAME=VALUE,...`` and ``--budget`` and checks every argument
before its plan line; a picture asked for is written even when stdout is closed at once;
``--by`` suggestions name only columns the table has; ``python -m stokes_cradle``; a live
viewer that is not there is one line and exit 2, quickly; ``cradle sweep --log DIR``
writes one recording per row with the point in its recording properties."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stokes_cradle.runners import cli

jsonschema = pytest.importorskip("jsonschema")
REPO = Path(__file__).resolve().parent.parent
VALIDATOR = jsonschema.Draft202012Validator(json.loads((REPO / "docs" / "cradle.schema.json").read_text()))
CRADLE = [sys.executable, "-m", "stokes_cradle"]


def _one(capsys, *argv) -> tuple[int, dict]:
    code = cli.main(list(argv))
    out = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert len(out) == 1, out[:5]
    record = json.loads(out[0])
    errors = list(VALIDATOR.iter_errors(record))
    assert not errors, [e.message[:200] for e in errors[:3]]
    assert record["exit_code"] == code
    return code, record


@pytest.fixture(scope="module")
def strings_table(tmp_path_factory):
    path = tmp_path_factory.mktemp("t") / "s.csv"
    assert cli.main(["sweep", "oblique-pendulum", "--preset", "fig6.2", "--vary", "St=0.3,2", "--vary", "theta0=45",
                     "--vary", "strings=on,off", "--out", str(path), "--quiet"]) == 0
    return path


def test_sweep_json_tol_budget_and_checks_before_the_plan(tmp_path, capsys):
    out = tmp_path / "w.csv"
    code, rec = _one(capsys, "sweep", "wet-pair", "--vary", "St=1,4", "--engine", "theory,mujoco", "--tol",
                     "v=0.02,e=0.01", "--budget", "levels=4,wall=30", "--set", "start=contact", "--out", str(out),
                     "--json")
    assert code == 0 and rec["schema"] == "stokes-cradle/sweep/1" and rec["rows_total"] == 4
    assert rec["rows_computed"] == 4 and rec["statuses"] == {"ok": 4} and Path(rec["out"]) == out and out.is_file()
    import pandas as pd

    rig = pd.read_csv(out).query("engine == 'mujoco'")
    assert (rig["acc.converged"]).all()  # verified against the tolerance given (2 % of v_imp, 0.01 in e_w)
    # bad inputs: one line, exit 2, and nothing printed or written first (no plan line)
    for bad, needle in ((["--tol", "v=0.01,q=2"], "tolerance 'q'"), (["--budget", "levels=0"], "levels"),
                        (["--out", str(tmp_path / "w.txt")], ".parquet or .csv"),
                        (["--log", str(tmp_path / "x.rrd")], "give a folder")):
        argv = ["sweep", "wet-pair", "--vary", "St=1,4", "--out", str(tmp_path / "z.csv"), *bad]
        code, rec = _one(capsys, *argv, "--json")
        assert code == 2 and rec["status"] == "error" and needle in rec["error"]["message"], rec["error"]
        assert cli.main(argv) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and len(cap.err.strip().splitlines()) == 1
    assert not (tmp_path / "z.csv").exists()


def test_sc_sweep_takes_the_same_tol_and_budget():
    import stokes_cradle as sc

    df = sc.sweep("wet-pair", {"St": [2.0]}, engine="mujoco", tol="v=0.02,e=0.02", budget={"levels": 3},
                  start="contact", workers=1)
    assert df["status"].tolist() == ["ok"] and df["acc.converged"].tolist() == [True]
    with pytest.raises(sc.ParameterError, match="budget levels"):
        sc.sweep("wet-pair", {"St": [2.0]}, engine="mujoco", budget="levels=0.5")


def test_compare_writes_its_files_before_stdout_and_suggests_only_real_columns(strings_table, tmp_path, capsys):
    picture, table = tmp_path / "x.png", tmp_path / "x.csv"
    # the reader closes stdout before anything is printed (as `| head -0` would)
    proc = subprocess.Popen([*CRADLE, "compare", str(strings_table), "--by", "strings", "-o", str(picture),
                             "--table", str(table)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(120)
    assert picture.is_file() and picture.stat().st_size > 5000 and table.is_file(), err
    assert "Traceback" not in err and proc.returncode in (0, 141)
    code, rec = _one(capsys, "compare", str(strings_table), "--by", "strings", "-o", str(tmp_path / "y.pdf"),
                     "--json")
    assert code == 0 and rec["format"] == "pdf" and rec["sides"] == ["strings", "free"] and len(rec["rows"]) == 2
    code, rec = _one(capsys, "compare", str(strings_table), "--by", "mu", "--json")
    message = rec["error"]["message"]
    assert code == 2 and "strings" in message and "mu'" in message and "radius" not in message


def test_export_json_and_python_dash_m(tmp_path, capsys):
    code, rec = _one(capsys, "export", "wet-pair", "--json")
    assert code == 0 and rec["out"] is None and rec["text"].lstrip().startswith("<mujoco")
    code, rec = _one(capsys, "export", "wet-pair", "-o", str(tmp_path / "m.xml"), "--json")
    assert code == 0 and rec["text"] is None and (tmp_path / "m.xml").read_text().lstrip().startswith("<mujoco")
    code, rec = _one(capsys, "export", "wet-pair", "-o", str(tmp_path), "--json")  # a folder: refused first
    assert code == 2 and "is a folder" in rec["error"]["message"]
    out = subprocess.run([*CRADLE, "scenes", "--json"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and json.loads(out.stdout)["command"] == "scenes"


def test_a_missing_live_viewer_is_one_line_exit_2_and_quick(tmp_path, capsys, monkeypatch):
    """--connect to a port nothing listens on, --spawn without a display: said before any
    work, in one line, within seconds (it used to wait 14 s and print a traceback).  In
    process, so the time is the check's (a 0.5 s connect timeout), not Python's start-up."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # free once closed: nothing listens there
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    import rerun  # noqa: F401 - the log imports it first (~0.4 s), not part of the check

    for extra, needle in ((["--connect", f"rerun+http://127.0.0.1:{port}/proxy"], "no Rerun viewer is listening"),
                          (["--spawn"], "no display")):
        t = time.perf_counter()
        code = cli.main(["run", "wet-pair", "--set", "St=2", *extra])
        err = capsys.readouterr().err
        assert code == 2 and needle in err, err
        assert len(err.strip().splitlines()) == 1 and time.perf_counter() - t < 3.0
        assert "--log PATH.rrd" in err  # what to do instead


def test_sweep_log_dir_one_recording_per_row_with_the_point_as_properties(tmp_path, capsys):
    import pandas as pd
    import rerun as rr

    out, logs = tmp_path / "s.csv", tmp_path / "logs"
    assert cli.main(["sweep", "wet-pair", "--vary", "St=1,4", "--out", str(out), "--log", str(logs), "--quiet"]) == 0
    df = pd.read_csv(out)
    assert df["log"].notna().all() and all(Path(p).is_file() for p in df["log"])
    for _, row in df.iterrows():
        reader = rr.chunk.RrdReader(Path(row["log"]))
        entities = {c.entity_path for c in reader.stream(store=reader.recordings()[0])}
        assert any("properties" in e and e.endswith("sweep") for e in entities), sorted(entities)[:20]
        from stokes_cradle.runners.record.inspect import inspect_rrd

        info = inspect_rrd(row["log"])
        assert info["outcome"] == row["outcome"] and info["params"]["St"] == pytest.approx(row["St"])
        # opened side by side, the logs of one scene share one layout (the viewer keeps one
        # per application id): it fixes no point's collision window on the axes or the time
        # selection, so each plot fits the recording shown
        from stokes_cradle.runners.record.inspect import final_blueprint

        assert reader.recordings()[0].application_id == "stokes-cradle-wet-pair"
        names = [x for c in reader.stream(store=reader.recordings()[0]) if c.entity_path == "/__properties"
                 and "RecordingInfo:name" in c.to_record_batch().schema.names
                 for x in c.to_record_batch().column("RecordingInfo:name").to_pylist()]
        assert names and str(names[0][0]).startswith(f"St={row['St']:g}: wet-pair"), names  # the point first
        fields = {name for store in final_blueprint(reader) for chunk in reader.stream(store=store)
                  for name in chunk.to_record_batch().schema.names}
        assert "TimePanelBlueprint:timeline" in fields
        assert "TimeAxis:view_range" not in fields and "TimePanelBlueprint:time_selection" not in fields
