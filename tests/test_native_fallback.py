"""No compiler, no failure (issue 12 item 4): where the compiled loop is not there, runs
take the Python loop, give the same results, and the summary says so once.  The missing
build is simulated the way the loader sees it (its one cached verdict: no library, with
the reason), so this runs on every install; the real thing (an install with CC=/bin/false)
is in docs/compiled-loop.md."""
from __future__ import annotations

import pytest

import stokes_cradle as sc
from stokes_cradle.runners.engines.native import loader
from stokes_cradle.runners.report import summary


@pytest.fixture
def unbuilt(monkeypatch):
    reason = ("the compiled loop is not built (no compiler at install, or CRADLE_NO_COMPILE): the Python loop runs; "
              "`make install` with gcc builds it")
    monkeypatch.setitem(loader._cache, "lib", (None, reason))
    monkeypatch.delitem(loader._cache, "mujoco", raising=False)
    return reason


def test_runs_fall_back_to_the_python_loop_and_say_so(unbuilt):
    for engine in ("mujoco", "pybullet"):
        r = sc.run("wet-pair", engine=engine, preset="fig6.2", v_imp=0.5, start="contact")
        assert r.extra["kernel"] == {"loop": "python", "note": unbuilt}
        text = summary(r)
        assert text.count("not built") == 1 and "python loop" in text
        ref = sc.run("wet-pair", engine=engine, preset="fig6.2", v_imp=0.5, start="contact", kernel="python")
        assert (r.outcome, r.steps, r.velocities) == (ref.outcome, ref.steps, ref.velocities)
    with pytest.raises(sc.ParameterError, match="kernel=compiled is not allowed for this run: the compiled loop is not built"):
        sc.run("wet-pair", engine="mujoco", start="contact", kernel="compiled")


def test_the_theory_never_loads_the_library():
    """A theory run has no use for the compiled loop: the loader is not even consulted."""
    import subprocess
    import sys

    code = ("import sys, stokes_cradle as sc; sc.run('wet-pair'); "
            "print('stokes_cradle.runners.engines.native.loader' in sys.modules, 'scipy.integrate' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.split() == ["False", "False"]
