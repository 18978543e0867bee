"""The Python face of stokes-cradle: what ``cradle`` does, as functions.

The command line (:mod:`stokes_cradle.runners.cli`) parses its arguments and calls these;
:mod:`stokes_cradle` hands them on as the public API.  Everything is SI (lengths in m,
viscosity in Pa s, pressure in Pa, speeds in m/s) except the angles ``theta0``,
``contact_angle`` and ``beta_stop_deg``, in degrees.

    >>> import stokes_cradle as sc
    >>> r = sc.run("wet-pair", St=2)                       # the theory, closed form
    >>> r.outcome, round(r.restitution["12"]["e_w"], 4)
    ('bounce', 0.5292)
    >>> r = sc.run("stokes-cradle", engine="mujoco", preset="hmu_cs_tk", v_imp=1.6)

A user's mistake raises :class:`stokes_cradle.ParameterError` (a :class:`ValueError`) with
the one-line message ``cradle`` prints; an unstable rig run raises
:class:`stokes_cradle.RunUnstable`, which carries the partial result.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any, Mapping

import numpy as np

from stokes_cradle.runners.result import RunResult
from stokes_cradle.runners.run_inputs import (  # noqa: F401 - part of the API
    attach_scene_file, body_of, file_numerics, numerical_settings, scene_file, sweep_scene)
# ENGINES: the engine names ``run`` accepts (the theory, the rigs with our pair physics injected,
# the native-contact baselines); KERNELS: who takes a rig run's steps (python | compiled)
from stokes_cradle.runners.engines.names import ENGINES, KERNELS  # noqa: F401 - part of this face
from stokes_cradle.runners.errors import ParameterError, SweepIncomplete, UsageError
from stokes_cradle.runners.run_spec import execute, ignored_inputs, verification_notes
from stokes_cradle.scenes.params import shown


# ------------------------------------------------------------------ catalog
def scene_catalog() -> dict[str, dict[str, Any]]:
    """Every scene: name -> {'doc', 'presets' (names), 'interactions' (the physics it
    turns on)}."""
    from stokes_cradle.scenes.catalog import SCENES

    return {s.name: {"doc": s.doc, "presets": list(s.presets), "interactions": list(s.interactions)}
            for s in SCENES.values()}


def params(scene) -> list[dict[str, Any]]:
    """A scene's parameters, each {'name', 'default', 'unit', 'allowed', 'meaning',
    'depends'} (what ``cradle params SCENE`` prints): 'allowed' is the parameter's own range,
    'depends' (None if none) the rule that ties it to other parameters, with its figure at
    the defaults (:mod:`stokes_cradle.scenes.limits`).  ``scene`` may be a scene file
    (docs/scene-files.md): each row then also has 'value' (what the file resolves to) and
    'set' (whether the file or its preset sets it)."""
    from stokes_cradle.scenes.catalog import scene as scene_def
    from stokes_cradle.scenes.limits import dependent_ranges
    from stokes_cradle.scenes.scene_file import load_scene

    spec, sf, _ = load_scene(scene)
    sd = scene_def(spec.scene)
    depends = dependent_ranges(sd)
    rows = [dict(p.describe(), depends=depends.get(p.name)) for p in sd.params]
    if sf is not None:
        given = set(sf.parameters) | set(sd.presets.get(sf.preset, {}) if sf.preset else ())
        for r in rows:
            r["value"], r["set"] = spec.values.get(r["name"]), r["name"] in given
    return rows


def numerics() -> list[dict[str, Any]]:
    """The table of the rig engines' numerical settings (``--numerics NAME=VALUE``), each
    {'name', 'default', 'unit', 'allowed'} (also printed by ``cradle params``);
    :func:`numerical_settings` builds a run's settings from such names and values."""
    from stokes_cradle.runners.rig.settings import numerics_table

    return numerics_table()


def presets(scene: str) -> dict[str, dict[str, Any]]:
    """A scene's presets: name -> {'doc', 'values' (the parameter values the preset sets,
    SI)}."""
    from stokes_cradle.scenes.catalog import scene as scene_def

    sc = scene_def(scene)
    return {name: {"doc": sc.preset_docs.get(name, ""), "values": dict(values)}
            for name, values in sc.presets.items()}


def resolve(scene, preset: str | None = None, **values: Any):
    """The checked :class:`stokes_cradle.scenes.spec.SceneSpec` of a scene: its defaults,
    then the preset, then ``values`` (each parsed and range-checked as ``--set`` is).
    ``scene``: a name or a scene file (str or Path, docs/scene-files.md); a file's
    ``values`` may be dotted keys (``**{"parameters.mu": 5}``); or a
    :class:`stokes_cradle.scenes.bodies.RigDescription` (docs/rigs.md), whose start speed
    ``v_imp`` or ``St`` may be set."""
    return _load(scene, preset, values)[0]


def _load(scene, preset, values):
    """(spec, scene file or None, --set numerics) of a scene name, file or rig description."""
    from stokes_cradle.scenes.bodies import RigDescription

    if isinstance(scene, RigDescription):
        from stokes_cradle.scenes.described import described_spec

        return described_spec(scene, preset, values), None, {}
    from stokes_cradle.scenes.scene_file import load_scene

    return load_scene(scene, preset, values)


# ------------------------------------------------------------------ running
def run(scene: str, engine: str = "theory", preset: str | None = None, *, dt_policy: str | None = None,
        dt: float | None = None, numerics: Mapping[str, Any] | None = None, log=None, tol=None,
        verify: bool = True, budget=None, kernel: str | None = None, twin_thread: bool = False,
        **values: Any) -> RunResult:
    """Run ``scene`` on ``engine`` (one of :data:`ENGINES`), from its defaults, then
    ``preset``, then the parameter ``values`` (SI; see :func:`params`): the same defaults,
    numbers and checks as ``cradle run SCENE --engine ENGINE --preset P --set NAME=VALUE``.

    ``dt_policy``, ``dt`` (s) and ``numerics`` set a rig engine's time steps (see
    :func:`numerical_settings`); ``log`` a path (str or Path, ``.rrd``) or a
    :class:`~stokes_cradle.runners.record.rerun_log.RerunLog` to record the run to.
    ``tol``, ``verify`` and ``budget``: the error check of rig runs (see
    :func:`stokes_cradle.runners.run_spec.execute`;
    ``r.accuracy`` holds the estimate, ``r.accuracy['converged']`` whether it met ``tol``).
    ``kernel`` 'python' | 'compiled': who takes a rig run's steps (default compiled where
    it is built).  ``twin_thread``: a verified rig run steps its refined twin on a second
    thread while the default level runs (the same results bit for bit; less wall time only
    with a core to spare, docs/accuracy.md).  Inputs the run
    does not use are reported with :func:`warnings.warn`.

    ``scene`` may be a scene file (str or Path, docs/scene-files.md): its preset,
    parameters and ``[numerics]`` apply, then ``values`` (dotted keys allowed:
    ``**{"numerics.gap_fraction": 0.03}``) and the keywords above."""
    spec, sf, set_numerics = _load(scene, preset, values)
    if engine not in ENGINES:
        raise UsageError(f"unknown engine {shown(engine)!r}; known: {', '.join(ENGINES)}")
    settings, given = file_numerics(sf, dt_policy, dt, numerics, set_numerics)
    if (engine != "theory" and spec.rig is not None and spec.rig.end.t_max is not None
            and (settings is None or settings.t_max is None)):  # a described rig's own end (docs/rigs.md)
        from stokes_cradle.runners.rig.settings import NumericalSettings

        settings = dataclasses.replace(settings or NumericalSettings(), t_max=float(spec.rig.end.t_max))
    numerics_given = dt_policy is not None or dt is not None or bool(numerics) or bool(set_numerics)
    for note in ignored_inputs(spec, engine, values, numerics_given) + verification_notes(
            engine, tol, verify, budget):
        warnings.warn(note, stacklevel=2)
    if log is not None and not hasattr(log, "end"):
        from pathlib import Path

        from stokes_cradle.runners.record.rerun_log import RerunLog

        log = RerunLog(Path(log))
    attach_scene_file(log, spec, sf, given, engine)  # a described rig is logged as its body list
    return execute(spec, engine, settings, log, tol=tol, verify=verify, budget=budget, kernel=kernel,
                   twin_thread=twin_thread)


# ------------------------------------------------------------------ the theory, vectorised
def wet_pair_restitution(St, preset: str | None = None, **values: Any) -> dict[str, np.ndarray]:
    """Head-on wet restitution over many Stokes numbers, in one vectorised call of the
    closed form (docs/physics.md section 4; Donahue 2011, ch. 3.4 and 5.4.1).

    ``St``: array of St = m v0/(6 pi mu a^2) (-); the pair is the ``wet-pair`` scene's with
    ``preset`` and ``values``.  Returns {'St', 'v_imp' (m/s), 'e_w' (-), 'outcome'
    ('stick'/'bounce'), 'criterion' (the rebound length scale that acted), 'St_star' (the
    pair's critical Stokes number, scalar)}."""
    from stokes_cradle.forces.numbers import speed_from_stokes
    from stokes_cradle.forces.wet_normal import critical_stokes, wet_normal_collision
    from stokes_cradle.runners.theory.wet_pair import pair_params

    spec = resolve("wet-pair", preset, **values)
    St = np.atleast_1d(np.asarray(St, dtype=float))
    if not np.all(np.isfinite(St)) or np.any(St <= 0.0):
        raise ParameterError("parameter St is not allowed: every value must be a finite number > 0 (dimensionless)")
    v = speed_from_stokes(St, spec.m, float(spec["mu"]), spec.a)
    p = pair_params(spec)
    out = wet_normal_collision(v, **p)
    return {"St": St, "v_imp": v, "e_w": np.asarray(out.e_w), "outcome": np.asarray(out.outcome),
            "criterion": np.asarray(out.criterion_name), "St_star": float(critical_stokes(**p))}


def stokes_cradle_regime(v_imp, preset: str | None = None, *, refine: bool = True, **values: Any) -> dict:
    """The Stokes's cradle outcome (FA/NC/RNC/FS) over many striker speeds ``v_imp`` (m/s),
    vectorised over the source's series of binary collisions (docs/physics.md section 5;
    Donahue 2011, ch. 3, Figs 3.5-3.9, Fig. 4.3), and the transition speeds between
    neighbouring outcomes (bisected to 1e-6 relative with ``refine``).

    Returns {'v_imp', 'St', 'outcome', 'e_w12', 'e_w23', 'sequence' (the distinct outcomes
    in order of speed), 'transitions': [{'from', 'to', 'v_imp', 'St'}]}."""
    from stokes_cradle.runners.theory.stokes import stokes_regime

    spec = resolve("stokes-cradle", preset, **values)
    v = np.atleast_1d(np.asarray(v_imp, dtype=float))
    if not np.all(np.isfinite(v)) or np.any(v <= 0.0):
        raise ParameterError("parameter v_imp is not allowed: every value must be a finite number > 0 m/s")
    return stokes_regime(spec, v, refine=refine)


def critical_stokes(scene: str = "oblique-pendulum", theta0=0.0, preset: str | None = None, *,
                    lo: float = 0.01, hi: float = 10.0, steps: int = 14, **values: Any):
    """St*(theta0): the smallest normal Stokes number St_n = m v0 cos(theta0)/(6 pi mu a^2)
    (-) at which an oblique wet pair of ``scene`` ('oblique-pendulum' or 'oblique-free')
    separates (SRS or B) instead of sticking, by geometric bisection in [lo, hi] with the
    vectorised integrator of the reduced equations (docs/physics.md section 6; Donahue
    2011, sec. 5.5.1 and Fig. 6.2; the free pair, Fig. 6.3).  ``theta0`` in degrees,
    scalar or array (bisected all at once); NaN where [lo, hi] does not bracket it.  The
    scene comes first, as in every function of the API; the older call with the angle
    first (``critical_stokes([0, 30], preset=...)``) still works, with a FutureWarning."""
    from stokes_cradle.runners.theory.oblique_thresholds import critical_stokes as _critical

    if not isinstance(scene, str):  # the angle first: the signature before the scene came first
        warnings.warn("critical_stokes(theta0, scene, ...) is deprecated: give the scene first, "
                      "critical_stokes('oblique-pendulum', theta0, preset=...)", FutureWarning, stacklevel=2)
        scene, theta0 = (theta0 if isinstance(theta0, str) else "oblique-pendulum"), scene
    if scene not in ("oblique-pendulum", "oblique-free"):
        raise UsageError(f"critical_stokes needs an oblique scene (oblique-pendulum, oblique-free), not {scene!r}")
    return _critical(resolve(scene, preset, **values), theta0, lo=lo, hi=hi, steps=steps)


def critical_centrifugal(theta0=60.0, preset: str | None = "fig6.3", *, lo: float = 0.5, hi: float = 50.0,
                         steps: int = 14, **values: Any):
    """Ce*(theta0) of the free oblique pair with its capillary bridge: the centrifugal
    number Ce = m w0^2/sigma above which a collision that would stick separates by
    centrifugal force (S -> SRS), by geometric bisection in [lo, hi] (docs/physics.md
    section 7; Donahue 2011, ch. 6.5, eq. 6.1, Fig. 6.3).  ``theta0`` in degrees, scalar or
    array; NaN where the first separating outcome is a bounce (that boundary is St_n*)."""
    from stokes_cradle.runners.theory.oblique_thresholds import critical_centrifugal as _critical

    return _critical(resolve("oblique-free", preset, **values), theta0, lo=lo, hi=hi, steps=steps)


# ------------------------------------------------------------------ model=calibrated
def fit(training=None, *, held_out: bool = False, write: bool = False, progress=None) -> dict[str, Any]:
    """Fit the global parameters of ``model=calibrated`` - one glass-transition pressure
    p_gt for every oil (Pa) and the head-on films' tensile limit p_cav (Pa) - on the
    declared ``training`` cases (a list of chapters, or {chapter: kinds}; default: the
    shipped fit's, ch. 3) with the validation's scoring as the
    objective (docs/validation.md "Calibration", runners/fit/calibrate.py; deterministic).

    Returns {'fit': p_gt_ref, p_cav, objective, agreement, training case ids, evaluations;
    'tension', 'source_objective', 'source_agreement' (the source model on the same cases),
    'shipped', 'reproduces_shipped', 'held_out' (with ``held_out``: one row per fold, fitted
    on ch. 3 or ch. 4 alone and scored on the other wet chapters), 'written' (with ``write``:
    the data file)}.
    ``progress`` is given each trial's {'log10_p_gt_ref', 'log10_tension', 'objective',
    'agreement'}."""
    from stokes_cradle.runners.fit.held_out import fit_report

    return fit_report(training, held_out=held_out, write=write, progress=progress)


# ------------------------------------------------------------------ sweeps, plots, comparisons
def sweep_plan(scene: str, vary, engine="theory", preset: str | None = None, *, verify: bool = True, tol=None,
               budget=None, dt_policy: str | None = None, dt: float | None = None,
               numerics: Mapping[str, Any] | None = None, kernel: str | None = None, **values: Any):
    """(grid, settings, run_options) of a sweep, every input checked and no point run:
    what :func:`sweep` and ``cradle sweep`` start from.  ``tol`` and ``budget`` as
    :func:`run` (a number, a mapping or the ``--tol`` / ``--budget`` text); they join the
    sweep's identity (a different tolerance is a different table), the kernel does not
    (both loops give the same rows)."""
    from dataclasses import asdict

    from stokes_cradle.runners.rig.accuracy_options import parse_budget, parse_tolerance
    from stokes_cradle.runners.sweep.grid import make_grid

    engines = [e.strip() for e in engine.split(",")] if isinstance(engine, str) else list(engine)
    scene, preset, base, values, sf, set_numerics = sweep_scene(scene, preset, values)
    settings, ident = file_numerics(sf, dt_policy, dt, numerics, set_numerics)
    run_options: dict[str, Any] = {}
    if not verify:
        run_options["verify"] = False
        ident["verify"] = False
    if tol is not None:
        tolerance = parse_tolerance(tol)
        run_options["tol"] = tolerance
        # one number for all (--tol 0.01) keeps the identity such sweeps always had
        one_number = isinstance(tol, (int, float)) or (isinstance(tol, str) and "=" not in tol)
        ident["tol"] = tolerance.velocity if one_number else asdict(tolerance)
    if budget is not None:
        spend = parse_budget(budget)
        run_options["budget"] = spend
        ident["budget"] = asdict(spend)
    if kernel is not None:
        run_options["kernel"] = kernel
    grid = make_grid(scene, vary, engines=engines, preset=preset, fixed=values, numerics=ident, base=base,
                     body=body_of(sf))
    return grid, settings, run_options


def sweep(scene: str, vary, engine="theory", preset: str | None = None, *, out=None, workers: int | None = None,
          dask: str | None = None, force: bool = False, verify: bool = True, tol=None, budget=None,
          dt_policy: str | None = None, dt: float | None = None, numerics: Mapping[str, Any] | None = None,
          progress: bool | None = None, kernel: str | None = None, log_dir=None, executor: str | None = None,
          share_swing: bool = True, **values: Any):
    """Run ``scene`` over the cartesian product of the ``vary`` axes on each ``engine``
    and return a pandas DataFrame, one row per point and engine (columns:
    :mod:`stokes_cradle.runners.sweep.table`); what ``cradle sweep`` does.

    ``vary``: {name: values}, the values a sequence, or a text as on the command line
    (``'0.1:10:20:log'``, ``'0:60:7'``, ``'on,off'``), or the ``--vary`` texts themselves
    (``['v_imp=0.3:2.5:30', 'mu=5,30']``); ``engine``: a name or a list (or
    ``'theory,mujoco'``); ``values``: the fixed parameters (as ``--set``, SI).  ``out``: a
    ``.parquet`` or ``.csv`` path: rows are journaled as they finish, a rerun computes only
    the missing ones, and a different sweep's file is never overwritten unless ``force``.
    ``workers``: local worker processes (default: the cores); ``dask``: a scheduler address
    or ``'local'`` (a LocalCluster on 127.0.0.1); ``executor``: 'inline', 'pool' or
    'threads' (``--executor``; default: threads when every engine is MuJoCo on the compiled
    loop or the script was read from standard input, else the pool; in-process for one
    worker or one task);
    ``share_swing`` (default True; ``--no-share-swing``): rig points that differ only in
    ``mu`` take the release swing from the first of them (the same rows, docs/sweeps.md).  ``verify``/``tol``/``budget``: the rig
    runs' accuracy check, as :func:`run` (``tol='v=0.01,e=0.005'``, ``budget='levels=6'``);
    ``log_dir``: a folder that receives one Rerun recording per row
    (``<point>-<engine>.rrd``, recording properties = the point's inputs and outcome; the
    table's ``log`` column names it); ``kernel``: 'python' or
    'compiled' for the rig engines with our physics (as :func:`run`; the same rows either
    way); ``dt_policy``, ``dt``,
    ``numerics`` as :func:`run`.  The theory's points go through its vectorised paths.
    ``df.attrs['report']`` holds the summary lines.  A worker process that dies (killed,
    out of memory) raises :class:`~stokes_cradle.runners.errors.SweepIncomplete` at the end:
    the rows that finished are its ``.frame`` (and in ``out`` with its journal: the same call
    again computes only the lost rows); workers that die before any of them started (a
    script without ``if __name__ == "__main__":``) raise its subclass
    :class:`~stokes_cradle.runners.errors.WorkersCannotStart` at once (docs/sweeps.md).  ``scene`` may be a scene file (str or
    Path, docs/scene-files.md): its preset, parameters and ``[numerics]`` are the sweep's
    base, which ``values`` and the axes override."""
    from pathlib import Path

    from stokes_cradle.runners.sweep.run import run_sweep

    grid, settings, run_options = sweep_plan(scene, vary, engine, preset, verify=verify, tol=tol, budget=budget,
                                             dt_policy=dt_policy, dt=dt, numerics=numerics, kernel=kernel, **values)
    df, report = run_sweep(grid, Path(out) if out is not None else None, workers=workers, dask=dask, force=force,
                           settings=settings, run_options=run_options, progress=progress,
                           log_dir=Path(log_dir) if log_dir is not None else None, share_swing=share_swing,
                           executor=executor)
    df.attrs["report"] = report.lines()
    if report.rows_lost:
        raise SweepIncomplete(report.lost_message(), report=report, frame=df)
    return df


def read_sweep(path):
    """A sweep table written by :func:`sweep` / ``cradle sweep`` (.parquet or .csv)."""
    from stokes_cradle.runners.sweep.table import read_table

    return read_table(path)


def plot(df, x: str, y: str, color: str = "outcome", out=None, *, where: Mapping[str, Any] | None = None,
         logx: bool | None = None, logy: bool | None = None):
    """Draw a sweep DataFrame (what ``cradle plot`` does): a regime map when ``y`` is an
    input (outcome areas, boundaries marked; Donahue 2011 Figs. 3.6, 3.9, 4.3, 6.2, 6.3),
    curves when ``y`` is a result (e_w, e_n, theta_R, ...; Figs. 3.7, 5.6-5.11), one per
    value of ``color`` when it names a column.  ``where``: {column: value} filters.
    Returns the matplotlib Figure, always; with ``out`` it is also written there as a PNG
    (:func:`plot_file` writes the PNG and returns its Path).  Needs matplotlib (the
    ``plots`` extra: ``pip install matplotlib``; docs/install.md)."""
    from stokes_cradle.runners.sweep.plots import plot as _plot

    return _plot(df, x, y, color, out, where=where, logx=logx, logy=logy)


def plot_file(df, x: str, y: str, out, color: str = "outcome", *, where: Mapping[str, Any] | None = None,
              logx: bool | None = None, logy: bool | None = None):
    """:func:`plot` written as a PNG to ``out``; returns the file's :class:`~pathlib.Path`
    (what ``cradle plot FILE X Y -o OUT.png`` does)."""
    from stokes_cradle.runners.sweep.plots import plot_file as _plot_file

    return _plot_file(df, x, y, out, color, where=where, logx=logx, logy=logy)


def compare(df, by: str | None = "strings", other=None, *, on=None, tol_e: float = 0.02, tol_theta: float = 0.05,
            shares: bool | None = None, out=None):
    """Side by side (what ``cradle compare`` does): the sides of a sweep DataFrame by the
    column ``by`` (``'strings'`` for on/off, ``'engine'`` for engines against the theory),
    or ``df`` against ``other`` matched on the columns ``on``.  Returns a DataFrame with the
    outcome and every restitution column per side, their differences, the string
    tension's share (oblique-pendulum theory rows) and ``disagree`` / ``why``; with ``out``
    also the PNG (e_n and theta_R against the first input, disagreements circled)."""
    from stokes_cradle.runners.sweep.compare import compare as _compare
    from stokes_cradle.runners.sweep.compare import compare_plot

    table = _compare(df, by, other, on=on, tol_e=tol_e, tol_theta=tol_theta, shares=shares)
    if out is not None:
        compare_plot(table, out)
    return table


def validate(engine="theory", model="source", *, cases=None, quick: bool = False, ids=None, kinds=None,
             plot=None, baseline=None, progress=None, **values: Any):
    """Score the models against the source's measurements (what ``cradle validate`` does;
    docs/validation.md): every experimental observation of Donahue 2011, shipped as data,
    scored on ``engine`` (a name, a list or ``'theory,mujoco'``) and ``model`` ('source' |
    'calibrated', or a list) by the rule of its kind.  Returns a pandas DataFrame, one row
    per case, engine and model (columns id, source, kind, quantity, scene, engine, model,
    observed, predicted, distance, agree, source_verdict, reading, detail, runnable,
    where); ``df.attrs['rates']`` holds the agreement per kind beside the source's own
    model, ``df.attrs['fallen']`` the scores below ``baseline`` (a ``cradle validate
    --json`` record).  ``cases``: a user's CSV or TOML file, or None for the shipped ones;
    ``quick``: the fast subset; ``ids``/``kinds``: a selection; ``plot``: write the figure
    (.png/.pdf/.svg); ``values``: parameters applied to every case whose scene has them
    (SI, e.g. ``p_gt=3e8``)."""
    from stokes_cradle.runners.validate.run import validate as run_validation

    return run_validation(engine, model, cases=cases, quick=quick, ids=ids, kinds=kinds, overrides=values,
                          plot=plot, baseline=baseline, progress=progress)


def regime_speeds(scene: str, preset: str | None = None, **values: Any) -> dict | None:
    """The outcome regimes of a scene at a preset over the impact speed, from the theory,
    with one example speed inside each (what ``cradle params SCENE --preset P`` prints):
    {'scene', 'preset', 'regimes': [{'outcome', 'v_lo', 'v_hi' (m/s, None = open), 'St_lo',
    'St_hi'}], 'examples': {outcome: v_imp (m/s)}, 'note'}.  None for ``newtons-cradle``
    (its outcome follows the law and the gap, not a speed threshold).

    stokes-cradle: :func:`stokes_cradle_regime` over v_imp 0.05-4 m/s (4 m/s: about the
    fastest release on 1 m strings), transitions bisected; wet-pair: St* of the closed form
    (stick below, bounce above); oblique scenes: St_n*(theta0) of :func:`critical_stokes`
    (S below; above it the theory's outcome at 2 St_n*).  Example speeds: the middle of
    each regime (geometric), 0.7x the first threshold, 1.3x the last."""
    import numpy as np

    spec = resolve(scene, preset, **values)
    given = {k: v for k, v in values.items() if k not in ("v_imp", "St")}
    if scene == "stokes-cradle":
        r = stokes_cradle_regime(np.geomspace(0.05, 4.0, 240), preset, **given)
        edges = [t["v_imp"] for t in r["transitions"]]
        words = list(r["sequence"])
        note = "theory: the source's series of binary collisions; the rig engines put FA->RNC/NC 20-25 % lower"
    elif scene == "wet-pair":
        st_star = float(wet_pair_restitution([1.0], preset, **given)["St_star"])
        edges, words = [_speed(spec, st_star)], ["stick", "bounce"]
        note = "theory: the closed form's St*"
    elif scene in ("oblique-pendulum", "oblique-free"):
        theta0 = float(spec["theta0"])
        st_star = float(np.atleast_1d(critical_stokes(scene, theta0, preset, **given))[0])
        if not math.isfinite(st_star):
            return {"scene": scene, "preset": preset, "regimes": [], "examples": {},
                    "note": f"no S -> separation threshold in St_n 0.01-10 at theta0={theta0:g} deg"}
        v_star = _speed(spec, st_star) / max(math.cos(math.radians(theta0)), 1e-12)
        above = run(scene, preset=preset, **{**given, "v_imp": min(2.0 * v_star, 10.0)}).outcome
        edges, words = [v_star], ["S", above]
        note = f"theory: St_n*(theta0={theta0:g} deg) by bisection of the reduced equations"
    else:
        return None
    st = lambda v: None if v is None else float(v) / float(spec.v_imp) * _stokes(spec)  # noqa: E731
    bounds = [None, *edges, None]
    regimes, examples = [], {}
    for k, word in enumerate(words):
        lo, hi = bounds[k], bounds[k + 1]
        v = 0.7 * hi if lo is None else (1.3 * lo if hi is None else math.sqrt(lo * hi))
        regimes.append({"outcome": word, "v_lo": lo, "v_hi": hi, "St_lo": st(lo), "St_hi": st(hi)})
        examples.setdefault(word, v)
    return {"scene": scene, "preset": preset, "regimes": regimes, "examples": examples, "note": note}


def _stokes(spec) -> float:
    """St (St_n for oblique scenes at theta0 = 0) of the spec's impact speed."""
    from stokes_cradle.forces.numbers import stokes_number

    return float(stokes_number(spec.m, float(spec.v_imp), float(spec["mu"]), spec.a))


def _speed(spec, St: float) -> float:
    from stokes_cradle.forces.numbers import speed_from_stokes

    return float(speed_from_stokes(St, spec.m, float(spec["mu"]), spec.a))



def plugin_mjcf(scene: str, preset: str | None = None, *, dt: float = 1e-6, **values: Any) -> str:
    """The MJCF of ``scene`` with the pair physics as the MuJoCo passive-force plugin
    ``stokes_cradle.wetpair`` (docs/mujoco-plugin.md), stepped at the fixed step ``dt``
    (s, Euler): ``mujoco.MjModel.from_xml_string(sc.plugin_mjcf("wet-pair", St=10))``
    steps the wet collision inside MuJoCo (``mj_step``, ``mujoco.rollout``, the viewer),
    the same as ``cradle export SCENE --plugin``.  Head-on films, dry and hard contacts;
    scenes with tangential pairs are refused (UsageError)."""
    from stokes_cradle.runners.engines.native.plugin import checked_mjcf

    return checked_mjcf(resolve(scene, preset, **values), dt)
