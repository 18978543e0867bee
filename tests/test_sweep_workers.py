"""Pool workers that die, with a real pool and real deaths (runners/sweep/executors.py):
a script that runs a pool sweep without ``if __name__ == "__main__":`` (every worker re-runs
it as it starts and stops there) fails at once with one line and no worker's traceback;
a worker killed (SIGKILL from the test) part-way loses only the points it held: the
command line keeps the others in the journal and exits 1, ``sc.sweep`` raises
SweepIncomplete with them, and the same sweep again computes only the lost rows."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.sweep.journal import journal_path, read_journal
from stokes_cradle.runners.sweep.table import read_table

#: a MuJoCo sweep of short rig runs (~25 ms each, released from rest on the strings): long
#: enough to kill a worker part-way, short enough for seconds
VARY = {"St": "0.5:4:60:log"}
SWEEP = ["wet-pair", "--engine", "mujoco", "--vary", "St=0.5:4:60:log", "--set", "mu=12"]
CANNOT_START = "sweep: the pool's worker processes died before any of them started"


def _script(tmp_path, body: str, name="user_script.py"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def _python(path, cwd, timeout=60):
    """Run a user's script; the timeout is a hang guard (it used to retry new pools)."""
    return subprocess.run([sys.executable, str(path)], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def test_a_script_without_the_main_guard_fails_at_once_with_one_line(tmp_path):
    out = tmp_path / "s.csv"
    path = _script(tmp_path, f"""
        import stokes_cradle as sc
        df = sc.sweep('stokes-cradle', preset='hmu_cs_tk', engine='mujoco', vary=['v_imp=0.3:2.5:4', 'mu=5,30'],
                      executor='pool', workers=2, out={str(out)!r})
        print('rows', len(df))
    """)
    proc = _python(path, tmp_path)
    assert proc.returncode == 1 and "rows" not in proc.stdout, proc.stdout + proc.stderr
    err = proc.stderr
    # the user's script ends with our exception (one line), and no worker printed anything
    assert err.strip().splitlines()[-1].startswith(f"stokes_cradle.runners.errors.WorkersCannotStart: {CANNOT_START}")
    assert 'if __name__ == "__main__":' in err and "executor='threads'" in err
    assert err.count("Traceback") == 1 and "bootstrapping" not in err, err
    # nothing was computed: no table written, the journal (its header) stays for the rerun,
    # which computes every row
    assert not out.exists() and journal_path(out).exists()
    df = sc.sweep("stokes-cradle", ["v_imp=0.3:2.5:4", "mu=5,30"], engine="mujoco", preset="hmu_cs_tk",
                  executor="threads", workers=2, out=out)
    assert len(df) == 8 and set(df["status"]) == {"ok"}
    assert "0 already there, 8 computed now" in df.attrs["report"][0]


def test_the_same_script_with_the_guard_runs_on_the_pool(tmp_path):
    path = _script(tmp_path, """
        import stokes_cradle as sc

        if __name__ == "__main__":
            df = sc.sweep('wet-pair', {'St': [1.0, 3.0]}, engine='mujoco', executor='pool', workers=2)
            print('rows', len(df), sorted(set(df['status'])), df.attrs['report'][0])
    """)
    proc = _python(path, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "rows 2 ['ok']" in proc.stdout and "on pool (2 workers)" in proc.stdout


def test_a_script_read_from_stdin_runs_on_threads_and_refuses_the_pool_at_once(tmp_path):
    # the workers of a pool re-run the main script as they start: '<stdin>' is no file; a theory
    # sweep (the pool by default) runs on threads instead
    body = """
        import stokes_cradle as sc
        df = sc.sweep('wet-pair', {'St': [1.0, 3.0]}, engine='theory', workers=2, executor=EXECUTOR)
        print('rows', len(df), df.attrs['report'][0])
    """
    run = [sys.executable, "-"]
    pool = subprocess.run(run, input=textwrap.dedent(body).replace("EXECUTOR", "'pool'"), capture_output=True,
                          text=True, cwd=tmp_path, timeout=60)
    assert pool.returncode == 1 and pool.stderr.count("Traceback") == 1, pool.stderr
    assert pool.stderr.strip().splitlines()[-1].startswith(
        "stokes_cradle.runners.errors.WorkersCannotStart: sweep: a pool's worker processes cannot start here") \
        and "<stdin> is not a file" in pool.stderr
    default = subprocess.run(run, input=textwrap.dedent(body).replace("EXECUTOR", "None"), capture_output=True,
                             text=True, cwd=tmp_path, timeout=60)
    assert default.returncode == 0 and "rows 2" in default.stdout and "on threads (2 workers)" in default.stdout, \
        default.stderr


def test_the_command_line_says_the_same_one_line_and_exits_1(tmp_path):
    # the command line's own entry point, called from a script without the guard
    path = _script(tmp_path, f"""
        import sys
        from stokes_cradle.runners.cli import main
        sys.exit(main(['sweep', 'wet-pair', '--engine', 'mujoco', '--vary', 'St=1,3', '--out', 'c.csv',
                       '--executor', 'pool', '--workers', '2', '--quiet', '--json']))
    """)
    proc = _python(path, tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip().startswith(f"cradle: error: {CANNOT_START}") and len(proc.stderr.strip().splitlines()) == 1
    record = json.loads(proc.stdout)
    assert record["status"] == "failed" and record["exit_code"] == 1
    assert record["rows_total"] == 2 and record["rows_lost"] == 2 and record["rows_computed"] == 0
    assert record["lost_reasons"][0].startswith(CANNOT_START)


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    stat = fh.read()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(entry))
    return kids


def _fork_servers(pid: int) -> list[int]:
    """The multiprocessing fork servers among the children of ``pid``."""
    servers = []
    for kid in _children(pid):
        try:
            with open(f"/proc/{kid}/cmdline", "rb") as fh:
                if b"multiprocessing.forkserver" in fh.read():
                    servers.append(kid)
        except OSError:
            continue
    return servers


def _kill_a_worker_after(out, rows: int, parent: int, timeout=60.0) -> int | None:
    """Once ``rows`` rows are journaled, SIGKILL one pool worker (a child of the fork
    server, a child of ``parent``); its pid, or None if the sweep ended first."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        _, done, _ = read_journal(journal_path(out))
        if len(done) >= rows:
            for server in _fork_servers(parent):
                workers = _children(server)
                if workers:
                    os.kill(workers[0], signal.SIGKILL)
                    return workers[0]
        time.sleep(0.005)
    return None


def test_a_worker_killed_part_way_keeps_the_other_rows_and_the_rerun_computes_the_rest(tmp_path):
    out = tmp_path / "k.csv"
    proc = subprocess.Popen([sys.executable, "-m", "stokes_cradle.runners.cli", "sweep", *SWEEP, "--out", str(out),
                             "--workers", "2", "--executor", "pool", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = _kill_a_worker_after(out, 8, proc.pid)
    stdout, stderr = proc.communicate(timeout=120)
    assert killed is not None, "the sweep finished before a worker could be killed: make it longer"
    assert proc.returncode == 1, stdout + stderr
    lost = int(stdout.split("sweep: ")[2].split(" rows lost with a worker")[0])
    # the killed worker held at most its share of the 2 x 2 tasks in flight (one point each)
    assert 1 <= lost <= 4, stdout
    assert f"{60 - lost} computed now on pool (2 workers)" in stdout and "Traceback" not in stderr
    _, journaled, _ = read_journal(journal_path(out))
    assert len(journaled) == 60 - lost == len(read_table(out))
    rerun = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "sweep", *SWEEP, "--out", str(out),
                            "--workers", "2", "--executor", "pool", "--quiet"], capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{60 - lost} already there, {lost} computed now" in rerun.stdout
    table = read_table(out)
    assert len(table) == 60 and not table.duplicated(["point", "engine"]).any() and set(table["status"]) == {"ok"}
    assert not journal_path(out).exists()


def test_sc_sweep_raises_with_the_finished_rows_when_a_worker_is_killed(tmp_path):
    out = tmp_path / "k.parquet"
    killer = threading.Thread(target=lambda: killed.append(_kill_a_worker_after(out, 8, os.getpid())))
    killed: list = []
    killer.start()
    try:
        with pytest.raises(sc.SweepIncomplete, match=r"^sweep: \d of 60 rows lost with a worker process that died") as info:
            sc.sweep("wet-pair", VARY, engine="mujoco", mu="12", executor="pool", workers=2, out=out)
    finally:
        killer.join()
    assert killed and killed[0] is not None
    exc = info.value
    assert not isinstance(exc, sc.WorkersCannotStart) and "\n" not in str(exc)
    lost = exc.report.rows_lost
    assert 1 <= lost <= 4 and len(exc.frame) == 60 - lost and set(exc.frame["status"]) == {"ok"}
    assert f"the {60 - lost} finished rows are kept in {out} and its journal" in str(exc)
    # every finished row is in the journal and the table; the same call computes only the rest
    _, journaled, _ = read_journal(journal_path(out))
    assert len(journaled) == 60 - lost == len(read_table(out))
    df = sc.sweep("wet-pair", VARY, engine="mujoco", mu="12", executor="pool", workers=2, out=out)
    assert f"{60 - lost} already there, {lost} computed now" in df.attrs["report"][0]
    assert len(df) == 60 and not journal_path(out).exists()


def test_a_table_with_no_rows_does_not_block_the_sweep(tmp_path):
    # what a sweep that lost every row with its workers wrote before: the header only
    out = tmp_path / "empty.csv"
    out.write_text("point,engine\n")
    df = sc.sweep("wet-pair", {"St": [1.0, 3.0]}, workers=1, out=out)
    assert len(df) == 2 and len(read_table(out)) == 2 and "0 already there, 2 computed now" in df.attrs["report"][0]
