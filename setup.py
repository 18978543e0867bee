"""Build of the optional compiled step loop (issue 12; docs/compiled-loop.md).

Everything else about the package is in pyproject.toml.  This file declares two C
libraries: the extension ``stokes_cradle.runners.engines.native._cradle`` (the compiled loop,
runners/engines/native/*.c) and, beside it, ``..._wetpair_plugin`` (the same pair-physics
kernels as the MuJoCo passive-force plugin ``stokes_cradle.wetpair``, cradle_plugin.c,
linked against the wheel's libmujoco; docs/mujoco-plugin.md), both built against the MuJoCo headers that ship in the mujoco-core wheel (``mujoco/include``; the
build environment gets the wheel from ``[build-system] requires``).  The build is
optional: when there is no compiler, the compiler fails, or the headers are missing, the
install still succeeds with one line saying so, and runs use the Python loop
(``cradle run`` says so in its summary).  ``CRADLE_NO_COMPILE=1`` skips the build;
``CRADLE_MUJOCO_INCLUDE=DIR`` names the headers' folder explicitly.
"""
from __future__ import annotations

import hashlib
import os
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

NATIVE = os.path.join("runners", "engines", "native")
SKIPPED = "stokes-cradle: the compiled step loop was not built ({why}); runs use the Python loop"


def _mujoco_include() -> str | None:
    """The folder holding mujoco/mujoco.h: $CRADLE_MUJOCO_INCLUDE, else the wheel's."""
    explicit = os.environ.get("CRADLE_MUJOCO_INCLUDE")
    candidates = [explicit] if explicit else []
    if not explicit:
        try:
            import mujoco  # the build environment's wheel (pyproject [build-system] requires)

            candidates.append(os.path.join(os.path.dirname(mujoco.__file__), "include"))
        except Exception:  # noqa: BLE001 - no mujoco: the kernels are still built, without the driver
            pass
    for inc in candidates:
        if inc and os.path.isfile(os.path.join(inc, "mujoco", "mujoco.h")):
            return inc
    return None


class OptionalBuildExt(build_ext):
    """build_ext that never fails the install: a failed build prints one line."""

    def run(self):
        if os.environ.get("CRADLE_NO_COMPILE"):
            print(SKIPPED.format(why="CRADLE_NO_COMPILE is set"), file=sys.stderr)
            return
        try:
            super().run()
        except Exception as exc:  # noqa: BLE001 - no compiler at all
            print(SKIPPED.format(why=f"{type(exc).__name__}: {exc}"), file=sys.stderr)

    def build_extension(self, ext):
        try:
            super().build_extension(ext)
        except Exception as exc:  # noqa: BLE001 - the compiler failed
            print(SKIPPED.format(why=f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"),
                  file=sys.stderr)


def source_hash(folder: str) -> str:
    """The hash the library carries of the C sources it is built from: SHA-256 over the
    names and bytes of ``cradle*.c`` and ``cradle*.h`` in ``folder``, by name, first 16 hex
    digits (the same function as stokes_cradle.runners.engines.native.loader.source_hash,
    which compares it with the sources installed beside the library)."""
    h = hashlib.sha256()
    for name in sorted(os.listdir(folder)):
        if name.startswith("cradle") and name.endswith((".c", ".h")):
            with open(os.path.join(folder, name), "rb") as f:
                h.update(name.encode() + b"\0" + f.read() + b"\0")
    return h.hexdigest()[:16]


def _extension() -> Extension:
    inc = _mujoco_include()
    sources = [os.path.join(NATIVE, f) for f in ("cradle_kernels.c", "cradle_turning.c", "cradle_forces.c",
                                                     "cradle_events.c", "cradle_loop.c", "cradle_locate.c",
                                                     "cradle_mujoco.c", "cradle_module.c", "cradle_fire.c")]
    macros = ([("CR_WITH_MUJOCO", "1")] if inc else []) + [("CR_SOURCE_HASH", f'"{source_hash(NATIVE)}"')]
    args = [] if sys.platform == "win32" else ["-O2", "-std=c11", "-ffp-contract=off", "-fno-fast-math",
                                                "-Werror=implicit-function-declaration"]
    return Extension(
        "stokes_cradle.runners.engines.native._cradle", sources=sources, depends=[os.path.join(NATIVE, "cradle.h")],
        include_dirs=[NATIVE] + ([inc] if inc else []), define_macros=macros, extra_compile_args=args,
        libraries=[] if sys.platform == "win32" else ["m"], optional=True,
    )


def _libmujoco(inc: str) -> tuple[str, str] | None:
    """(folder, file name) of the wheel's libmujoco beside its include folder (Linux, macOS)."""
    folder = os.path.dirname(inc)
    for name in sorted(os.listdir(folder)):
        if name.startswith("libmujoco.so") or (name.startswith("libmujoco") and name.endswith(".dylib")):
            return folder, name
    return None


def _plugin_extension() -> list[Extension]:
    """The MuJoCo plugin library (docs/mujoco-plugin.md): the kernels shared with the loop
    plus cradle_plugin.c, linked to the wheel's libmujoco by its file name, so that the
    process's one libmujoco (loaded by ``import mujoco``) registers it.  None without the
    headers or on Windows (not built there yet)."""
    inc = _mujoco_include()
    lib = _libmujoco(inc) if inc and sys.platform != "win32" else None
    if lib is None:
        return []
    sources = [os.path.join(NATIVE, f) for f in ("cradle_kernels.c", "cradle_turning.c", "cradle_forces.c",
                                                     "cradle_events.c", "cradle_plugin.c")]
    return [Extension(
        "stokes_cradle.runners.engines.native._wetpair_plugin", sources=sources,
        depends=[os.path.join(NATIVE, "cradle.h")], include_dirs=[NATIVE, inc],
        extra_compile_args=["-O2", "-std=c11", "-ffp-contract=off", "-fno-fast-math",
                            "-Werror=implicit-function-declaration"],
        library_dirs=[lib[0]], libraries=["m", ":" + lib[1]], optional=True,
    )]


setup(ext_modules=[_extension()] + _plugin_extension(), cmdclass={"build_ext": OptionalBuildExt})
