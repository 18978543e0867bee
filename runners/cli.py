"""The ``cradle`` command line.

    cradle scenes
    cradle params SCENE
    cradle run SCENE [--engine theory|mujoco|pybullet|mujoco-native|pybullet-native]
                     [--preset NAME] [--set NAME=VALUE ...] [--json]
                     [--dt-policy adaptive|fixed] [--dt SECONDS] [--numerics NAME=VALUE ...]
                     [--log [PATH.rrd]] [--force]
    cradle export SCENE --format mjcf [--preset NAME] [--set ...] [-o PATH] [--force]
    cradle inspect PATH.rrd
    cradle demo
    cradle bench [--quick | --smoke] [--sections abcdef]

A user's mistake (unknown scene, preset, parameter, engine; a value out of range) exits
with status 2 and one line naming the parameter, value, allowed range and unit.  A run
that goes unstable exits with status 3 and a diagnostic; what it had logged is kept.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from scenes.params import ParameterError, UsageError

ENGINES = ("theory", "mujoco", "pybullet", "mujoco-native", "pybullet-native")


class CliError(Exception):
    """Raised for user errors detected in the CLI itself."""


def _parse_sets(pairs: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in pairs or []:
        if "=" not in item:
            raise UsageError(f"--set {item!r} is not NAME=VALUE (e.g. --set mu=12)")
        name, value = item.split("=", 1)
        name = name.strip()
        if name in out:
            raise UsageError(f"parameter {name} is set twice with --set")
        out[name] = value.strip()
    return out


def _resolve(args):
    from scenes.catalog import resolve

    return resolve(args.scene, args.preset, _parse_sets(args.set))


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def cmd_scenes(args) -> int:
    from scenes.catalog import SCENES

    for scene in SCENES.values():
        print(f"{scene.name:18s} {scene.doc}")
        if scene.presets:
            print(f"{'':18s} presets: {', '.join(scene.presets)}")
        print(f"{'':18s} interactions: {', '.join(scene.interactions)}")
    return 0


def cmd_params(args) -> int:
    from scenes.catalog import scene

    sc = scene(args.scene)
    rows = [p.describe() for p in sc.params]
    print(f"{'name':18s} {'default':>10s}  {'unit':7s} {'allowed':32s} meaning")
    for r in rows:
        print(f"{r['name']:18s} {_fmt(r['default']):>10s}  {r['unit']:7s} {r['allowed']:32s} {r['meaning']}")
    if sc.presets:
        print("\npresets:")
        for name in sc.presets:
            print(f"  {name:24s} {sc.preset_docs.get(name, '')}")
    return 0


def _numerics(items: list[str] | None) -> dict:
    """``--numerics NAME=VALUE`` pairs -> NumericalSettings keyword arguments."""
    import dataclasses

    from runners.dt_policy import NumericalSettings

    fields = {f.name: f for f in dataclasses.fields(NumericalSettings)}
    tunable = [n for n in fields if n not in ("policy", "dt")]
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UsageError(f"--numerics {item!r} is not NAME=VALUE (e.g. --numerics rotation_step=1e-3)")
        name, value = (t.strip() for t in item.split("=", 1))
        if name not in tunable:
            raise UsageError(f"unknown numerical setting {name!r}; known: {', '.join(tunable)}")
        try:
            number = float(value)
        except ValueError:
            raise ParameterError(f"numerical setting {name}={value} is not allowed (not a number)") from None
        if not math.isfinite(number):
            raise ParameterError(f"numerical setting {name}={value} is not allowed (not a finite number)")
        if name == "max_steps" and (number != int(number) or number < 1):
            raise ParameterError(f"numerical setting max_steps={value} is not allowed: a whole number >= 1")
        out[name] = int(number) if name == "max_steps" else number
    return out


def _settings(args):
    extra = _numerics(getattr(args, "numerics", None))
    if args.dt_policy is None and args.dt is None and not extra:
        return None
    from runners.dt_policy import NumericalSettings

    kwargs = dict(extra)
    if args.dt_policy is not None:
        kwargs["policy"] = args.dt_policy
    if args.dt is not None:
        try:
            dt = float(args.dt)
        except ValueError:
            dt = math.nan
        if not (0.0 < dt < 1.0):
            raise ParameterError(f"option --dt={args.dt} is not allowed: allowed range 0 to 1 s (exclusive)")
        kwargs["dt"] = dt
    return NumericalSettings(**kwargs)


def _make_log(args, spec):
    if args.log is None:
        return None
    from runners.rerun_log import RerunLog, default_log_path

    path = Path(args.log) if args.log else default_log_path(spec.scene, args.engine)
    return RerunLog(path, force=args.force)


def execute(spec, engine: str, settings=None, log=None):
    """Run ``spec`` on ``engine`` and return the RunResult (the theory or a rig engine)."""
    if engine == "theory":
        from runners.theory import run_theory

        result = run_theory(spec)
        if log is not None:
            from runners.theory_log import log_theory

            log_theory(log, spec, result)
        return result
    if engine not in ENGINES:
        raise UsageError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    from runners.run_loop import run
    from runners.scene_numbers import attach_numbers

    return attach_numbers(run(spec, engine=engine, settings=settings, log=log), spec)


def summary(result) -> str:
    """A readable multi-line summary of a RunResult."""
    from runners.scene_numbers import omitted_physics
    from scenes.catalog import SCENES
    from scenes.spec import SceneSpec

    lines = [f"{result.scene}" + (f" [{result.preset}]" if result.preset else "") + f" on {result.engine}"]
    lines.append(f"  outcome      {result.outcome}")
    if result.numbers:
        lines.append("  numbers      " + "  ".join(f"{k}={v:.4g}" for k, v in result.numbers.items() if v is not None))
    for name, vel in result.velocities.items():
        lines.append(f"  {name:12s} u = ({', '.join(f'{c:+.5f}' for c in vel)}) m/s")
    for pair, rec in result.restitution.items():
        items = "  ".join(f"{k}={v:.4f}" for k, v in rec.items() if isinstance(v, (int, float)))
        lines.append(f"  pair {pair:7s} {items}")
    if result.interactions:
        lines.append(f"  physics on   {', '.join(result.interactions)}")
    if result.scene in SCENES:
        spec = SceneSpec(result.scene, result.params, result.preset, tuple(result.interactions))
        for note in omitted_physics(spec, result.numbers):
            lines.append(f"  left out     {note}")
    if result.engine != "theory" and result.extra.get("settled") is False:
        lines.append(f"  NOT SETTLED  stopped at the time limit t = {result.sim_time:.4g} s: the outcome is the "
                     "state there (raise --numerics t_window=S)")
    cost = f"  cost         wall {result.wall_s * 1e3:.1f} ms"
    if result.engine == "theory":
        if result.extra.get("n_collisions"):
            cost += f", {result.extra['n_collisions']} binary collisions"
    elif result.steps:
        cost += f", {result.steps} steps, sim {result.sim_time:.4g} s"
    lines.append(cost)
    return "\n".join(lines)


def _ignored_inputs(args, spec) -> list[str]:
    """Inputs the user gave that this run does not use (said, never silently dropped)."""
    notes = []
    given = _parse_sets(args.set)
    if args.engine == "theory":
        if args.dt_policy or args.dt or getattr(args, "numerics", None):
            notes.append("--dt-policy/--dt/--numerics set the rig engines' time steps; the theory ignores them")
        for name in ("start", "string_length", "string_stiffness"):
            if name in given and spec.scene in ("stokes-cradle", "newtons-cradle", "wet-pair"):
                notes.append(f"parameter {name} shapes the rig; the theory's binary collisions do not use it")
    if spec.scene == "newtons-cradle" and "e_dry" in given and spec["law"] != "hard":
        notes.append(f"parameter e_dry is used by law=hard only; law={spec['law']} takes its Table 2.3 coefficients")
    return notes


def cmd_run(args) -> int:
    spec = _resolve(args)
    if args.engine not in ENGINES:
        raise UsageError(f"unknown engine {args.engine!r}; known: {', '.join(ENGINES)}")
    settings = _settings(args)
    for warning in _ignored_inputs(args, spec):
        print(f"cradle: warning: {warning}", file=sys.stderr)
    log = _make_log(args, spec)
    result = execute(spec, args.engine, settings, log)
    if args.json:
        print(result.to_json())
    else:
        print(summary(result))
        if log is not None:
            print(f"  log          {log.path}  (open: rerun {log.path})")
    return 0


def cmd_export(args) -> int:
    spec = _resolve(args)
    if args.format != "mjcf":
        raise UsageError(f"unknown export format {args.format!r}; known: mjcf")
    from scenes.mujoco_builder import mjcf_from_rig
    from scenes.rig_builder import rig_from_spec

    text = mjcf_from_rig(rig_from_spec(spec), native_contacts=args.native_contacts)
    if args.output in (None, "-"):
        sys.stdout.write(text)
        return 0
    path = Path(args.output)
    if path.exists() and not args.force:
        raise UsageError(f"output {path} exists; give --force to overwrite it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as exc:
        raise UsageError(f"output {path}: cannot write it ({exc.strerror or exc})") from None
    print(f"wrote {path}  (open: python -m mujoco.viewer --mjcf {path})")
    return 0


def cmd_inspect(args) -> int:
    from runners.inspect_log import format_inspection, inspect_rrd

    path = Path(args.path)
    if not path.is_file():
        raise UsageError(f"log file {path} does not exist")
    print(format_inspection(inspect_rrd(path)))
    return 0


def cmd_demo(args) -> int:
    from runners.demo import demo

    return demo()


def cmd_bench(args) -> int:
    from runners.bench import main as bench_main

    sections = args.sections
    if sections is not None and (not sections or set(sections) - set("abcdef")):
        raise UsageError(f"option --sections={sections!r} is not allowed: letters from abcdef")
    return bench_main(quick=args.quick, smoke=args.smoke, sections=sections)


def _common_scene_args(p):
    p.add_argument("scene", help="scene name (see `cradle scenes`)")
    p.add_argument("--preset", help="named preset of the scene (see `cradle params SCENE`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a parameter, SI units (theta0 in degrees); repeatable")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cradle", description="Dry and wet sphere collisions in pendulum rigs and free flight.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("scenes", help="list the scenes and their presets").set_defaults(func=cmd_scenes)
    p = sub.add_parser("params", help="a scene's parameters: name, default, unit, range, meaning")
    p.add_argument("scene")
    p.set_defaults(func=cmd_params)
    p = sub.add_parser("run", help="run a scene on an engine")
    _common_scene_args(p)
    p.add_argument("--engine", default="theory", help=f"one of {', '.join(ENGINES)} (default theory)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    p.add_argument("--dt-policy", choices=("adaptive", "fixed"), help="time-step policy of rig engines")
    p.add_argument("--dt", help="time step in s (the fixed step, or the free-flight step of adaptive)")
    p.add_argument("--numerics", action="append", metavar="NAME=VALUE",
                   help="a numerical setting of the adaptive policy (runners/dt_policy.py NumericalSettings), "
                        "e.g. gap_fraction=0.03 (-), rotation_step=1e-3 (rad), contact_steps=100 (-), "
                        "t_window=0.5 (s); repeatable")
    p.add_argument("--log", nargs="?", const="", metavar="PATH.rrd",
                   help="write a Rerun recording (default logs/<scene>-<engine>-<UTC time>.rrd)")
    p.add_argument("--force", action="store_true", help="allow overwriting an existing log file")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("export", help="export a scene's model (MJCF for MuJoCo's viewer)")
    _common_scene_args(p)
    p.add_argument("--format", default="mjcf", help="mjcf")
    p.add_argument("-o", "--output", help="output file (default stdout)")
    p.add_argument("--native-contacts", action="store_true", help="keep MuJoCo's own sphere contacts")
    p.add_argument("--force", action="store_true", help="allow overwriting the output file")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser("inspect", help="summarise a Rerun log written by `cradle run --log`")
    p.add_argument("path")
    p.set_defaults(func=cmd_inspect)
    sub.add_parser("demo", help="headless Stokes's cradle: MuJoCo rig beside the theory").set_defaults(func=cmd_demo)
    p = sub.add_parser("bench", help="speed and error benchmarks (prints figures)")
    p.add_argument("--quick", action="store_true", help="small sizes: under a minute in all")
    p.add_argument("--smoke", action="store_true", help="tiny sizes: checks that every section runs")
    p.add_argument("--sections", help="a subset of abcdef: a wet closed form vs ODE, b oblique batch vs ODE, "
                   "c step cost, d every preset on both engines, e accuracy vs cost, f logging cost")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParameterError as exc:  # includes UsageError
        print(f"cradle: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file the user named cannot be read or written
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"cradle: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except Exception as exc:  # an unstable run carries its own diagnostic
        if type(exc).__name__ in ("EngineUnstable", "RunUnstable"):
            print(f"cradle: run unstable: {exc}", file=sys.stderr)
            return 3
        raise


if __name__ == "__main__":
    sys.exit(main())
