"""stokes-cradle: collisions of dry and liquid-coated spheres in pendulum rigs and in free
flight, as MuJoCo and PyBullet scenes with injected contact physics, beside the
reduced-order theory of Donahue 2011 (docs/physics.md).

The public API (the same functions ``cradle`` calls; SI units, angles in degrees)::

    import stokes_cradle as sc
    sc.scene_catalog()                            # name -> doc, presets, interactions
    sc.params("wet-pair")                         # name, default, unit, allowed, meaning, depends
    sc.numerics()                                 # the rig engines' numerical settings and ranges
    sc.presets("stokes-cradle")                   # name -> doc, values
    r = sc.run("wet-pair", St=2)                  # -> RunResult (theory by default)
    r = sc.run("stokes-cradle", engine="mujoco", preset="hmu_cs_tk", v_imp=1.6)
    r = sc.run("my_cradle.toml", engine="mujoco")   # a scene file (docs/scene-files.md)
    text = sc.scene_file("stokes-cradle", preset="hmu_cs_tk")  # a complete scene file to start from
    sc.wet_pair_restitution([1, 2, 5])            # e_w over many St, closed form
    sc.stokes_cradle_regime(np.linspace(0.5, 2, 100), preset="hmu_cs_tk")
    sc.critical_stokes("oblique-pendulum", [0, 15, 30, 45, 65], preset="fig6.2")  # St*(theta0)
    sc.critical_centrifugal(60.0)                 # Ce* of the free pair (Fig. 6.3)
    sc.fit(held_out=True)                         # model=calibrated's p_gt law, leave one chapter out
    sc.regime_speeds("stokes-cradle", "hmu_cs_tk")  # outcome regimes over v_imp, example speeds
    df = sc.sweep("oblique-pendulum", {"St": "0.1:3:30:log", "theta0": [15, 30, 45, 65],
                  "strings": "on,off"}, preset="mmu_x0large_cs_alarge", out="fig57.parquet")
    sc.plot(df, "theta0", "St", out="map.png")  # regime map; sc.compare(df, by="strings")
    v = sc.validate(quick=True)                   # against the source's measurements (docs/validation.md)

The folders ``forces/`` (pure pair physics), ``scenes/`` (specs, presets, rig builders)
and ``runners/`` (the theory, the rig run loop, engines, records, bench, CLI) install as
``stokes_cradle.forces``, ``stokes_cradle.scenes`` and ``stokes_cradle.runners``.
"""
from __future__ import annotations

import importlib

# the subpackages are attributes of the package as usual (``sc.scenes`` is the subpackage
# stokes_cradle.scenes, ``import stokes_cradle.scenes.catalog`` works); their __init__
# files import nothing, so this costs no numpy
import stokes_cradle.forces  # noqa: F401
import stokes_cradle.runners  # noqa: F401
import stokes_cradle.scenes  # noqa: F401
from stokes_cradle.runners.version import __version__  # the one place it is set

#: public name -> the module that defines it.  Imported on first use (PEP 562), so that
#: ``import stokes_cradle`` (and so the ``cradle`` command before it installs its signal
#: handlers) costs no numpy, MuJoCo or Rerun import; ``from stokes_cradle import run`` works
#: as usual.
_API = "stokes_cradle.runners.api"
_LAZY = {
    "ENGINES": _API,
    "critical_centrifugal": _API,
    "critical_stokes": _API,
    "fit": _API,
    "numerical_settings": _API,
    "params": _API,
    "presets": _API,
    "resolve": _API,
    "run": _API,
    "scene_file": _API,
    "stokes_cradle_regime": _API,
    "regime_speeds": _API,
    "sweep": _API,
    "numerics": _API,
    "read_sweep": _API,
    "scene_catalog": _API,
    "plot": _API,
    "plot_file": _API,
    "compare": _API,
    "wet_pair_restitution": _API,
    "plugin_mjcf": _API,
    "validate": _API,
    "RunResult": "stokes_cradle.runners.result",
    "ParameterError": "stokes_cradle.runners.errors",
    "UsageError": "stokes_cradle.runners.errors",
    "RunUnstable": "stokes_cradle.runners.errors",
    "EngineUnstable": "stokes_cradle.runners.errors",
    "SweepIncomplete": "stokes_cradle.runners.errors",
    "WorkersCannotStart": "stokes_cradle.runners.errors",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stokes_cradle' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ENGINES", "EngineUnstable", "ParameterError", "RunResult", "RunUnstable", "UsageError", "__version__", "compare",
    "critical_centrifugal", "critical_stokes", "numerical_settings", "numerics", "params", "plot", "plot_file", "plugin_mjcf", "presets",
    "read_sweep", "regime_speeds", "resolve", "run", "scene_catalog", "scene_file", "stokes_cradle_regime", "sweep",
    "SweepIncomplete", "validate", "wet_pair_restitution", "WorkersCannotStart",
]
