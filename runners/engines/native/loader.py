"""Finding and checking the compiled loop's library (issue 12 items 1, 2, 4).

The library is the extension ``stokes_cradle.runners.engines.native._cradle`` that the
project's install builds (setup.py), used through :mod:`ctypes`: ``PyDLL`` (the GIL held:
the short kernel calls), but ``cr_mj_advance``, the MuJoCo driver's stepping loop, through
a ``CDLL`` handle of the same library, so the GIL is released while it steps and a sweep's
threads step their runs at once (runners/sweep/executors.py); MuJoCo's warning callback
into Python (runners/engines/mujoco.py) is still safe there, the bindings' callback takes
the GIL (tests/test_sweep_shared_swing.py steps an unstable run on two threads).  It is checked
once per process, lazily (a run on the theory never loads it):

- :func:`kernel_status` - the pair-physics kernel (PyBullet, and the MuJoCo driver's
  core): the library exists, its ``CR_LAYOUT`` and struct sizes equal the Python mirrors
  of :mod:`.layout`, and the hash of the C sources it was built from (``cr_source_hash``,
  set by setup.py) is that of the sources installed beside it (:func:`source_hash`): a
  stale build, kernel code changed without a struct change, is refused with the one line
  that says to rebuild;
- :func:`mujoco_status` - the MuJoCo driver in addition: the library was built against
  MuJoCo's headers, their ``mjVERSION_HEADER`` equals the installed library's
  ``mj_version()``, ``mj_step`` is taken from the wheel's ``libmujoco`` (the instance the
  bindings use: its warning hook is the one the bindings installed); and per run
  (:func:`probe`) the library reads ``qpos``, ``qvel``, ``xfrc_applied``, ``time`` and
  ``opt.timestep`` of the run's own model where the bindings have them (so no struct
  layout is trusted unchecked).

Each returns (ok, reason); the reason is one line for ``cradle run``'s summary and for the
``kernel`` record of a result.
"""
from __future__ import annotations

import ctypes as C
import hashlib
import importlib.util
import os
from contextlib import contextmanager

from stokes_cradle.runners.engines.native import layout

_MODULE = "stokes_cradle.runners.engines.native._cradle"
_cache: dict = {}


def _load():
    """(library or None, reason)."""
    if "lib" in _cache:
        return _cache["lib"]
    try:
        spec = importlib.util.find_spec(_MODULE)
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.origin or not os.path.isfile(spec.origin):
        out = (None, "the compiled loop is not built (no compiler at install, or CRADLE_NO_COMPILE): "
                     "the Python loop runs; `make install` with gcc builds it")
    else:
        out = _open(spec.origin)
    _cache["lib"] = out
    return out


#: what to run when the library is missing a piece or stale (a clone: make install)
REBUILD = "run `make install` (or `pip install -e .`) to rebuild it"


def source_hash(folder: str | None = None) -> str:
    """SHA-256 over the names and bytes of ``cradle*.c`` and ``cradle*.h`` in ``folder``
    (default: this package's, where the sources are installed beside the library), by
    name, first 16 hex digits: setup.py computes the same at build time and compiles it
    into the library (``cr_source_hash``)."""
    folder = os.path.dirname(os.path.abspath(__file__)) if folder is None else folder
    h = hashlib.sha256()
    for name in sorted(os.listdir(folder)):
        if name.startswith("cradle") and name.endswith((".c", ".h")):
            with open(os.path.join(folder, name), "rb") as f:
                h.update(name.encode() + b"\0" + f.read() + b"\0")
    return h.hexdigest()[:16]


def _open(path: str):
    """(library or None, reason) for the shared library at ``path``: loaded, its functions
    declared, its layout and struct sizes checked against :mod:`.layout`."""
    try:
        lib = C.PyDLL(path)
        _declare(lib)
        stepping = C.CDLL(path).cr_mj_advance  # the GIL released while it steps (module docstring)
        stepping.argtypes, stepping.restype = lib.cr_mj_advance.argtypes, lib.cr_mj_advance.restype
        lib.cr_mj_advance = stepping
        got = {"run": lib.cr_sizeof_run(), "pair": lib.cr_sizeof_pair(), "rt": lib.cr_sizeof_rt(),
               "state": lib.cr_sizeof_state()}
        if lib.cr_layout() != layout.LAYOUT or got != layout.sizes():
            return None, (f"the compiled loop is out of date (layout {lib.cr_layout()} {got}, expected "
                          f"{layout.LAYOUT} {layout.sizes()}): {REBUILD}; the Python loop runs")
        built, sources = lib.cr_source_hash().decode() or "none", source_hash()
        if built != sources:
            return None, (f"the compiled loop is stale: built from other C sources (hash {built}, the sources "
                          f"installed {sources}): {REBUILD}; the Python loop runs")
        return lib, ""
    except OSError as exc:
        return None, f"the compiled loop cannot be loaded ({exc}): the Python loop runs"
    except AttributeError as exc:  # a symbol _declare names is missing: a build of other sources
        return None, f"the compiled loop is out of date ({exc}): {REBUILD}; the Python loop runs"


def _declare(lib) -> None:
    R = C.POINTER(layout.Run)
    D = C.c_double
    sig = {
        "cr_layout": ([], C.c_int), "cr_source_hash": ([], C.c_char_p), "cr_sizeof_run": ([], C.c_int), "cr_sizeof_pair": ([], C.c_int),
        "cr_sizeof_rt": ([], C.c_int), "cr_sizeof_state": ([], C.c_int), "cr_mujoco_header_version": ([], C.c_int),
        "cr_kernel_begin": ([R], C.c_int), "cr_kernel_after": ([R], C.c_int), "cr_kernel_restore": ([R], None),
        "cr_mj_advance": ([R, C.c_int64], C.c_int),
        "cr_mj_probe": ([C.c_void_p, C.c_void_p, C.POINTER(D)], None),
        "cr_mj_bare": ([C.c_void_p, C.c_void_p, C.c_void_p, C.POINTER(D), C.c_int64, D], None),
        "cr_decay_impulse": ([D] * 4, D),
        "cr_lub_integral": ([D] * 3, D), "cr_film_integral": ([D] * 3, D),
        "cr_bridge_force": ([C.POINTER(layout.Pair), D], D),
        "cr_dry_force": ([C.POINTER(layout.Pair), D, D, D, C.POINTER(D)], D),
        "cr_rebound_gap": ([C.POINTER(layout.Pair), D, C.POINTER(C.c_int32)], D),
        "cr_lub_stops": ([C.POINTER(layout.Pair), D, D, C.c_int, D], C.c_int),
        "cr_tangential_lubrication": ([C.POINTER(layout.Pair), C.POINTER(layout.Rt), D, C.POINTER(D), C.POINTER(D),
                                       D, D, C.POINTER(D), C.c_int, C.c_int], None),
        "cr_kinematics": ([R, C.POINTER(layout.State), C.POINTER(layout.Kin)], None),
        "cr_signed_integral": ([D] * 3, D), "cr_staggered_speed": ([D] * 7, D), "cr_step_overshoots": ([D] * 5, C.c_int),
        "cr_group2": ([D] * 16 + [C.POINTER(D)], None), "cr_dry_damping": ([C.POINTER(layout.Pair), D], D),
        "cr_release_overlap": ([C.POINTER(layout.Pair), D], D), "cr_film_rate": ([C.POINTER(layout.Pair), D], D),
        "cr_tp_advance": ([C.POINTER(layout.Pair)] + [D] * 6 + [C.POINTER(D)], None),
        "cr_fire_wet": ([R, C.c_int, D, D], C.c_int), "cr_fire_impulses": ([R], C.c_int),
    }
    for name, (args, res) in sig.items():
        f = getattr(lib, name)
        f.argtypes = args
        f.restype = res


def library():
    """The loaded library (ctypes) or None."""
    return _load()[0]


def kernel_status() -> tuple[bool, str]:
    """(the compiled pair-physics kernel can be used, why not)."""
    lib, why = _load()
    return lib is not None, why


def mujoco_status() -> tuple[bool, str]:
    """(the compiled MuJoCo driver can be used, why not): module docstring."""
    if "mujoco" in _cache:
        return _cache["mujoco"]
    lib, why = _load()
    if lib is None:
        out = (False, why)
    else:
        out = _check_mujoco(lib)
    _cache["mujoco"] = out
    return out


def mj_step_address() -> int:
    """Address of ``mj_step`` in the wheel's libmujoco (after :func:`mujoco_status` is ok)."""
    return _cache["mj_step"]


def probe(model, data) -> tuple[bool, str]:
    """Does the library see this run's mjModel/mjData where the bindings do?  It reads
    ``qpos``, ``qvel``, ``xfrc_applied``, ``time``, ``opt.timestep``, ``nq``, ``nv`` and
    ``nbody`` through the struct layout of the headers it was built against; the bindings
    read them through theirs (~10 us, every run: no layout is trusted unchecked)."""
    lib = library()
    out = (C.c_double * 8)()
    lib.cr_mj_probe(model._address, data._address, out)
    want = [data.qpos.ctypes.data, data.qvel.ctypes.data, data.xfrc_applied.ctypes.data, data.time,
            model.opt.timestep, model.nq, model.nv, model.nbody]
    if [float(w) for w in want] != list(out):
        return False, "the compiled loop does not see mjModel/mjData where the bindings do: the Python loop runs"
    return True, ""


def _check_mujoco(lib) -> tuple[bool, str]:
    import mujoco

    import stokes_cradle.runners.engines.mujoco  # noqa: F401 - installs the warning hook the check looks for

    header = lib.cr_mujoco_header_version()
    if header == 0:
        return False, "the compiled loop was built without MuJoCo's headers: MuJoCo runs use the Python loop"
    if header != mujoco.mj_version():
        return False, (f"the compiled loop was built against MuJoCo {header}, the installed MuJoCo is "
                       f"{mujoco.mj_version()}: rerun `make install`; MuJoCo runs use the Python loop")
    folder = os.path.dirname(mujoco.__file__)
    # (os.listdir, not glob: fnmatch compiles its patterns, ~10 ms of a first MuJoCo run)
    names = sorted(os.path.join(folder, n) for n in os.listdir(folder)
                   if n.startswith("libmujoco.so") or (n.startswith("libmujoco") and n.endswith(".dylib"))
                   or n == "mujoco.dll")
    if not names:
        return False, f"no libmujoco in {folder}: MuJoCo runs use the Python loop"
    try:
        mj = C.CDLL(names[0])
    except OSError as exc:
        return False, f"cannot open {names[0]} ({exc}): MuJoCo runs use the Python loop"
    if mujoco.get_mju_user_warning() is not None and not C.c_void_p.in_dll(mj, "mju_user_warning").value:
        return False, f"{names[0]} is not the library the bindings use: MuJoCo runs use the Python loop"
    _cache["mj_step"] = C.cast(mj.mj_step, C.c_void_p).value
    _cache["libmujoco"] = mj  # keep the handle
    try:
        _cache["mjcb_time"] = C.c_void_p.in_dll(mj, "mjcb_time")
    except ValueError:  # (no such global: nothing to switch off)
        pass
    return True, ""


def profiler_callback() -> int | None:
    """The address in ``mjcb_time`` now (None: no profiler callback, or no MuJoCo driver)."""
    slot = _cache.get("mjcb_time")
    return None if slot is None else slot.value


@contextmanager
def profiler_off():
    """MuJoCo's profiler off while the compiled loop steps (``mjcb_time`` NULL, put back
    after).  The Python bindings install a timer callback at import so that
    ``mjData.timer`` fills; MuJoCo then reads the clock at the start and end of every stage
    of every step, which is 31-48 % of a bare ``mj_step`` of the Stokes's cradle
    (``cradle bench`` sections i and j print both floors).  No physics reads the timers:
    the answers are the same bit for bit; only the run's own ``mjData.timer`` stays empty.
    A callback set meanwhile (not ours) is kept.  The loop steps with the GIL released, so a
    sweep's threads may overlap here: the last to leave puts the callback back, and one
    thread's put-back can switch the profiler on under another's steps (timers only)."""
    slot = _cache.get("mjcb_time")
    if slot is None:
        yield
        return
    saved = slot.value
    slot.value = None
    try:
        yield
    finally:
        if slot.value is None:
            slot.value = saved
