"""Signals and a closed stdout, with real subprocesses and real signals (runners/process.py):
SIGINT and SIGTERM print one line and exit 130 / 143, the log is finalised at the requested
path, verifies with ``rerun rrd verify`` and is marked incomplete; a Ctrl-C during the
imports is the same one line; ``cradle scenes | head -1`` exits quietly."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

RERUN = str(Path(sys.executable).with_name("rerun"))
#: a rig run long enough to be caught mid-loop: a fixed 1 us step on a wet pair (~500,000 steps)
LONG_RUN = ["run", "wet-pair", "--engine", "mujoco", "--dt-policy", "fixed", "--dt", "1e-6"]


def _start(args, tmp_path):
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "cfg"), XDG_DATA_HOME=str(tmp_path / "data"))
    return subprocess.Popen([sys.executable, "-m", "stokes_cradle.runners.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env)


def _wait_for(path: Path, proc, timeout=120.0):
    """Until the run is inside its loop: its .part file has grown past the static header
    (tens of KB with the layout sent before any data) by the first chunk of steps (20,000
    steps, ~1 MB), so the signal lands mid-loop."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        parts = list(path.parent.glob(path.name + ".*.part"))
        if parts and parts[0].stat().st_size > 300_000:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("the run never wrote its first chunk of steps")


@pytest.mark.parametrize("sig,code,name", [(signal.SIGINT, 130, "SIGINT"), (signal.SIGTERM, 143, "SIGTERM")])
def test_signal_mid_run_finalises_the_log(tmp_path, sig, code, name):
    log = tmp_path / "out" / "run.rrd"
    proc = _start([*LONG_RUN, "--log", str(log), "--json"], tmp_path)
    _wait_for(log, proc)  # well inside the ~500,000-step loop
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().startswith(f"cradle: interrupted; the log {log} holds the run") and \
        len(err.strip().splitlines()) == 1, err                 # one line naming the log, no traceback
    record = json.loads(out)                                   # one JSON object, even now
    assert record["status"] == "interrupted" and record["signal"] == name and record["exit_code"] == code
    assert record["log"] == str(log) and log.is_file()
    assert not list(log.parent.glob("*.part"))                 # finalised at the requested path
    verify = subprocess.run([RERUN, "rrd", "verify", str(log)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stdout + verify.stderr
    from stokes_cradle.runners.record.inspect import inspect_rrd

    info = inspect_rrd(log)
    assert not info["complete"] and info["outcome"] == "incomplete"
    assert info["result"]["reason"].startswith(f"interrupted by {name} at sim time t = ") and info["samples"] >= 20000
    assert any(e["kind"] == "incomplete" for e in info["events"])


def _handlers_installed(pid: int) -> bool:
    """cradle's handlers are in: the kernel lists SIGTERM among the caught signals."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) & (1 << (signal.SIGTERM - 1)))
    except (OSError, ValueError):
        pass
    return False


def test_ctrl_c_during_the_imports_is_one_line(tmp_path):
    """SIGINT as soon as ``main`` has installed its handlers, i.e. while the parser, numpy
    and MuJoCo are still being imported (about 0.5 s of imports before the run starts):
    one line, exit 130, one JSON object.  The interpreter's own start-up before ``main``
    (tens of ms) is the one window where Python's default traceback remains."""
    exe = Path(sys.executable).with_name("cradle")
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "cfg"), XDG_DATA_HOME=str(tmp_path / "data"))
    proc = subprocess.Popen([str(exe), "run", "wet-pair", "--engine", "mujoco", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env)
    deadline = time.time() + 30
    while not _handlers_installed(proc.pid):
        assert time.time() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.002)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip() == "cradle: interrupted", err
    assert "Traceback" not in err and json.loads(out)["status"] == "interrupted", out


@pytest.mark.parametrize("signum,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interruption_before_main_reports_still_writes_the_json(signum, code, capsys):
    """A signal in the instants around cli.main's installing its handlers reaches the console
    script's own guard (runners/cli_entry.py): the same line, exit status and JSON object as
    one cli.main reports (it once wrote the line alone, and the suite's test above saw an
    empty stdout now and then)."""
    from stokes_cradle.runners import cli_entry
    from stokes_cradle.runners.errors import Interrupted

    assert cli_entry.report_interrupted(["run", "wet-pair", "--json"], Interrupted(signum)) == code
    out, err = capsys.readouterr()
    record = json.loads(out)
    assert err.strip() == "cradle: interrupted"
    assert (record["command"], record["status"], record["exit_code"], record["signal"]) == \
        ("run", "interrupted", code, signal.Signals(signum).name)
    assert cli_entry.report_interrupted(["run", "wet-pair"], KeyboardInterrupt()) == 130
    assert capsys.readouterr().out == ""


def test_a_signal_as_the_handlers_are_put_back_adds_no_second_object(monkeypatch, capsys):
    """A Ctrl-C that lands after cli.main has written its object, as it puts the previous
    handlers back, reaches the console script's guard: the line and exit 130, and still one
    JSON object on stdout (the command's)."""
    from stokes_cradle.runners import cli_entry, process

    install = process.install_signal_handlers

    def install_then_interrupt_on_restore():
        restore = install()

        def restore_then_interrupt():
            restore()
            raise KeyboardInterrupt
        return restore_then_interrupt

    monkeypatch.setattr(process, "install_signal_handlers", install_then_interrupt_on_restore)
    assert cli_entry.main(["scenes", "--json"]) == 130
    out, err = capsys.readouterr()
    assert err.strip() == "cradle: interrupted"
    assert json.loads(out)["status"] == "ok"  # one object: json.loads refuses a second


def test_broken_pipe_exits_quietly(tmp_path):
    """stdout closed by its reader: cradle says nothing and exits 141 (128 + SIGPIPE, what a
    C tool killed by SIGPIPE reports, so `set -o pipefail` sees the cut).  Deterministic
    with a pipe whose read end is closed before cradle writes; with `| head -1` the exit
    is 0 or 141 depending on whether head had closed the pipe before cradle's write."""
    r, w = os.pipe()
    os.close(r)
    done = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "scenes"], stdout=w,
                          stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    os.close(w)
    assert done.returncode == 141 and done.stderr == "", done.stderr
    cmd = f"'{sys.executable}' -m stokes_cradle.runners.cli scenes | head -1; echo \"rc=${{PIPESTATUS[0]}}\""
    done = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, cwd=tmp_path)
    lines = done.stdout.strip().splitlines()
    assert lines[0].startswith("newtons-cradle") and lines[-1] in ("rc=0", "rc=141"), done.stdout
    assert done.stderr == "", done.stderr


def test_an_interrupted_verified_run_leaves_a_readable_log_saying_where_it_stopped(tmp_path):
    """A verified run (the default) logs each level of its error check as it runs; a real
    SIGINT during the check (here: a tolerance of 1e-9, which the check pursues to its
    budget) leaves the current level's log at the path asked for, readable, marked
    incomplete, its last event naming the signal, the sim time and the level; the one
    stderr line names the log; --json prints one object with the log's path."""
    log = tmp_path / "v.rrd"
    proc = _start(["run", "stokes-cradle", "--engine", "mujoco", "--tol", "1e-9", "--log", str(log), "--json"], tmp_path)
    _wait_for(log, proc)  # a level's log holds its first chunk of steps: the check is under way
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert f"the log {log} holds the run up to where it stopped" in err and "Traceback" not in err
    record = json.loads(out)
    assert record["status"] == "interrupted" and record["log"] == str(log)
    from stokes_cradle.runners.record.inspect import inspect_rrd

    info = inspect_rrd(log)
    assert not info["complete"] and info["samples"] > 0
    # stopped inside a level: the signal, the sim time and the level; between two levels:
    # the level that ran to its end, and that the verified result was not reached
    reason = info["result"]["reason"]
    assert "error check's level" in reason, reason
    assert ("SIGINT" in reason and "sim time t =" in reason) or "verified result was not reached" in reason
    assert not list(tmp_path.glob("v.rrd*.part"))


#: a real SIGINT sent to the process itself at the moment a module named on the command
#: line is looked up for import (a meta-path finder that finds nothing, so the import
#: itself is the normal one): the signal lands exactly there, every time
_SIGINT_AT_IMPORT = """
import os, signal, sys
# as a user's shell starts a command: SIGINT unblocked and Python's own handler (a test
# worker's thread may pass on a blocked mask or an ignored SIGINT to its children)
signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
signal.signal(signal.SIGINT, signal.default_int_handler)
target = sys.argv[1]
class SigintAt:
    def find_spec(self, name, path=None, target_=None):
        if name == target:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, SigintAt())
from stokes_cradle.runners.cli_entry import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("module", [
    "mujoco._structs",               # inside `import mujoco`: mujoco._specs's pybind11 init imports it
    "stokes_cradle.scenes.params",   # while the command line's own modules load, before its handlers
])
def test_ctrl_c_at_a_given_import_is_one_line(tmp_path, module):
    """SIGINT inside ``import mujoco`` reaches Python as "ImportError: initialization
    failed" raised from the KeyboardInterrupt (pybind11 wraps what a module's init
    raises); SIGINT while cli.py's imports run comes before its handlers.  Both are the
    one line and exit 130, no traceback."""
    script = tmp_path / "sigint_at.py"
    script.write_text(_SIGINT_AT_IMPORT)
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "cfg"), XDG_DATA_HOME=str(tmp_path / "data"))
    done = subprocess.run([sys.executable, str(script), module, "run", "wet-pair", "--engine", "mujoco"],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert done.returncode == 130 and done.stderr == "cradle: interrupted\n", done.stderr[-1500:]
    assert done.stdout == ""
