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
    saved = dict(loader._cache)  # the verdicts a run caches from this fake one go with it
    loader._cache.clear()
    loader._cache["lib"] = (None, reason)
    yield reason
    loader._cache.clear()
    loader._cache.update(saved)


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


def test_a_library_of_other_sources_is_refused_not_a_traceback(tmp_path):
    """An out-of-date build (here: a library that exports only ``cr_layout``, as a build of
    older sources misses the newer kernels) is refused with a one-line reason, so runs take
    the Python loop instead of failing with ctypes' AttributeError."""
    import shutil
    import subprocess

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler to build the stale library with")
    src = tmp_path / "stale.c"
    src.write_text("int cr_layout(void) { return 1; }\n")
    lib = tmp_path / "stale.so"
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(lib), str(src)], check=True, capture_output=True)
    got, reason = loader._open(str(lib))
    assert got is None
    assert reason.startswith("the compiled loop is out of date (") and "make install" in reason
    assert "\n" not in reason


def test_the_library_is_built_where_a_compiler_is():
    """The equality tests (test_native_loop, test_native_kernels) skip without the library;
    this keeps a broken C build from passing as skips: with a compiler on PATH and no
    CRADLE_NO_COMPILE, the install must have built a library the loader accepts."""
    import os
    import shutil

    if os.environ.get("CRADLE_NO_COMPILE") or not (shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no compiler (or CRADLE_NO_COMPILE): the Python loop is the expected path")
    ok, reason = loader.kernel_status()
    assert ok, f"the compiled loop is not usable though a compiler is here: {reason}"
    ok, reason = loader.mujoco_status()
    assert ok, f"the compiled MuJoCo driver is not usable though a compiler is here: {reason}"


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_cli_kernel_option_gives_the_same_run(engine):
    """`cradle run --kernel python|compiled --json`: the same record but for the cost and
    the kernel note (the equality is exact: docs/compiled-loop.md)."""
    import json
    import subprocess
    import sys

    def run(kernel):
        out = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "run", "stokes-cradle",
                              "--engine", engine, "--no-verify", "--kernel", kernel, "--json"],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        rec = json.loads(out.stdout)
        kern = rec["engine_detail"].pop("kernel")
        rec.pop("wall_s")
        return rec, kern

    py, kp = run("python")
    co, kc = run("compiled")
    assert kp["loop"] == "python" and kc["loop"] == "compiled" and kc["compiled_steps"] > 0
    assert py == co


@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_kernel_on_the_theory_is_refused(kernel):
    with pytest.raises(sc.ParameterError, match=f"kernel={kernel} is not allowed with engine theory"):
        sc.run("wet-pair", kernel=kernel)


def test_a_library_built_from_other_kernel_code_is_refused(tmp_path, monkeypatch):
    """Kernel code changed without a struct change (same CR_LAYOUT, same sizes) is caught by
    the hash of the C sources the library carries: the installed library is checked against
    the sources beside it edited by one line (a copy), and refused with one line that says
    what to run; against the unedited sources it is accepted."""
    import os
    import shutil

    if not loader.kernel_status()[0]:
        pytest.skip(f"no compiled library to check ({loader.kernel_status()[1]})")
    import importlib.util

    path = importlib.util.find_spec("stokes_cradle.runners.engines.native._cradle").origin
    here = os.path.dirname(loader.__file__)
    edited = tmp_path / "native"
    edited.mkdir()
    for name in os.listdir(here):
        if name.startswith("cradle") and name.endswith((".c", ".h")):
            shutil.copy(os.path.join(here, name), edited / name)
    with open(edited / "cradle_kernels.c", "a") as f:
        f.write("/* a kernel edited after the build */\n")
    assert loader._open(path)[0] is not None  # the sources it was built from
    hash_of = loader.source_hash
    monkeypatch.setattr(loader, "source_hash", lambda folder=None: hash_of(str(edited)))
    got, reason = loader._open(path)
    assert got is None and "\n" not in reason
    assert reason.startswith("the compiled loop is stale: built from other C sources")
    assert "run `make install` (or `pip install -e .`)" in reason


def test_setup_and_the_loader_hash_the_sources_alike():
    """setup.py compiles its hash of the C sources into the library; the loader computes the
    same function over the installed sources (setup.py's copy, read from its text)."""
    import ast
    import os

    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    tree = ast.parse(open(os.path.join(repo, "setup.py")).read())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "source_hash")
    scope: dict = {}
    import hashlib

    exec(compile(ast.Module(body=[fn], type_ignores=[]), "setup.py", "exec"), {"hashlib": hashlib, "os": os}, scope)
    folder = os.path.join(repo, "runners", "engines", "native")
    assert scope["source_hash"](folder) == loader.source_hash(folder) == loader.source_hash()


def test_a_calibrated_film_on_the_compiled_loop_names_where_its_limit_comes_from():
    """model=calibrated sets a tensile limit p_cav the user did not type: the refusal says so."""
    with pytest.raises(sc.ParameterError, match="kernel=compiled is not allowed .*p_cav.*model=calibrated"):
        sc.run("stokes-cradle", engine="mujoco", model="calibrated", kernel="compiled", verify=False)
    r = sc.run("stokes-cradle", engine="mujoco", model="calibrated", verify=False)
    assert r.extra["kernel"]["loop"] == "python" and "model=calibrated" in r.extra["kernel"]["note"]
