"""The ``cradle`` command line: parse, call :mod:`stokes_cradle.runners.api`, print.

    cradle scenes [--json]
    cradle params SCENE [--preset NAME] [--json]
    cradle run SCENE [--engine theory|mujoco|pybullet|mujoco-native|pybullet-native]
                     [--preset NAME] [--set NAME=VALUE ...] [--json]
                     [--dt-policy adaptive|fixed] [--dt SECONDS] [--numerics NAME=VALUE ...]
                     [--tol TOL] [--budget NAME=VALUE,...] [--no-verify]
                     [--log [PATH.rrd]] [--force] [--spawn | --connect [URL]]
                     [--kernel python|compiled]
    cradle export SCENE [--format mjcf] [--preset NAME] [--set ...] [-o PATH] [--force]
                        [--native-contacts]
    cradle inspect PATH.rrd [--json]
    cradle demo
    cradle bench [--quick | --smoke] [--sections abcdefgh] [--json]
    cradle sweep SCENE --vary NAME=START:STOP:N[:log] [--vary NAME=v1,v2,...] --out FILE.parquet|FILE.csv ...
    cradle plot FILE --x NAME --y NAME [--color outcome|NAME] [-o FILE.png]
    cradle compare FILE [FILE2] [--by strings|engine] [-o FILE.png]
    cradle --version

Exit statuses and signals: :mod:`stokes_cradle.runners.process` (0 done, 2 a user's
mistake in one line, 3 an unstable run with its diagnostic, 130/143 SIGINT/SIGTERM,
141 stdout closed).  With ``--json`` every outcome, errors and interruptions included,
prints exactly one JSON object on stdout (:mod:`stokes_cradle.runners.json_out`,
docs/json-schema.md); everything else goes to stderr.

Nothing heavy is imported at module level: :func:`main` installs the signal handlers
first, so a Ctrl-C while numpy, the engines or Rerun load is one line too.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from stokes_cradle.runners import process
from stokes_cradle.scenes.params import ParameterError, UsageError, shown

#: the engines (stokes_cradle.runners.api.ENGINES, restated so that building the parser
#: imports no numpy; tests/test_cli.py checks the two agree)
ENGINE_CHOICES = ("theory", "mujoco", "pybullet", "mujoco-native", "pybullet-native")
EXPORT_FORMATS = ("mjcf",)
COMMANDS = ("scenes", "params", "run", "export", "inspect", "demo", "bench", "sweep", "plot", "compare")
ANGLES = "SI units except the angles theta0 and contact_angle, in degrees"


class CliError(UsageError):
    """A user error detected in the CLI itself (argparse's, turned into one line)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2 through :func:`main`, never a usage dump)."""

    def error(self, message):
        import re

        m = re.match(r"argument (\S+): invalid choice: '?([^']*)'? \(choose from (.*)\)", message)
        if m:
            option, value, allowed = m.group(1).split("/")[-1], m.group(2), m.group(3).replace("'", "")
            message = f"option {option}={value} is not allowed: allowed values {allowed}"
        raise CliError(f"{message} (see: {self.prog} --help)")


class _Context:
    """What an error or an interruption report needs: the command, --json, the inputs as
    given, the log (once one exists)."""

    def __init__(self, argv: list[str]):
        self.command = next((a for a in argv if a in COMMANDS), "cradle")
        self.json = "--json" in argv
        self.inputs: dict = {}
        self.log = None


def _parse_sets(pairs: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in pairs or []:
        if "=" not in item:
            raise UsageError(f"--set {shown(item)!r} is not NAME=VALUE (e.g. --set mu=12)")
        name, value = item.split("=", 1)
        name = name.strip()
        if name in out:
            raise UsageError(f"parameter {shown(name)} is set twice with --set")
        out[name] = value.strip()
    return out


def _pairs(items: list[str] | None, option: str, example: str) -> dict[str, str]:
    """``--numerics NAME=VALUE`` pairs -> {name: value} (strings; checked by the API)."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UsageError(f"{option} {shown(item)!r} is not NAME=VALUE (e.g. {option} {example})")
        name, value = (t.strip() for t in item.split("=", 1))
        if name in out:  # as --set: a repeated name is a mistake, not "the last one wins"
            raise UsageError(f"numerical setting {shown(name)} is set twice with {option}")
        out[name] = value
    return out


def _resolve(args):
    from stokes_cradle.scenes.catalog import resolve

    return resolve(args.scene, args.preset, _parse_sets(args.set))


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _emit(obj) -> None:
    print(json.dumps(obj))


# ------------------------------------------------------------------ commands
def cmd_scenes(args) -> int:
    from stokes_cradle.runners.api import scenes

    table = scenes()
    if args.json:
        from stokes_cradle.runners.json_out import scenes_record

        _emit(scenes_record(table))
        return 0
    for name, scene in table.items():
        print(f"{name:18s} {scene['doc']}")
        if scene["presets"]:
            print(f"{'':18s} presets: {', '.join(scene['presets'])}")
        print(f"{'':18s} interactions: {', '.join(scene['interactions'])}")
    return 0


def _regime_lines(reg) -> list[str]:
    if not reg or not reg["regimes"]:
        return [f"  {reg['note']}"] if reg else []
    parts = []
    for r in reg["regimes"]:
        lo, hi = r["v_lo"], r["v_hi"]
        span = (f"below {hi:.3g} m/s" if lo is None else f"above {lo:.3g} m/s" if hi is None
                else f"{lo:.3g}-{hi:.3g} m/s")
        parts.append(f"{r['outcome']} {span}")
    ex = ", ".join(f"{w} {v:.3g}" for w, v in reg["examples"].items())
    return [f"  {'; '.join(parts)} (v_imp)", f"  example speeds (m/s): {ex}   ({reg['note']})"]


def cmd_params(args) -> int:
    from stokes_cradle.runners.api import numerics, params, presets, regime_speeds, resolve

    rows = params(args.scene)
    table = presets(args.scene)
    values = {}
    if args.preset is not None:
        resolve(args.scene, args.preset)  # an unknown preset is the catalog's one-line error
        values = table[args.preset]["values"]
    regimes = regime_speeds(args.scene, args.preset) if args.preset is not None or not table else None
    if args.json:
        from stokes_cradle.runners.json_out import params_record

        for r in rows:
            r["value"] = values.get(r["name"], r["default"])
        _emit(params_record(args.scene, args.preset, rows, table, regimes, numerics()))
        return 0
    head = "value" if args.preset else "default"
    if args.preset:
        print(f"{args.scene} [{args.preset}]: {table[args.preset]['doc']}   (* = set by the preset)")
    print(f"{'name':18s} {head:>10s}  {'unit':7s} {'allowed':32s} meaning")
    for r in rows:
        mark = "*" if r["name"] in values else " "
        value = _fmt(values.get(r["name"], r["default"]))
        allowed = r["allowed"] + (" +" if r.get("depends") else "")
        print(f"{r['name']:18s} {value:>10s}{mark} {r['unit']:7s} {allowed:32s} {r['meaning']}")
    if any(r.get("depends") for r in rows):
        print("\n+ also depends on other parameters (checked before a run; figures at the defaults):")
        for r in rows:
            if r.get("depends"):
                print(f"  {r['name']:16s} {r['depends']}")
    if regimes is not None:
        print("\nregimes" + (f" at {args.preset}" if args.preset else "") + ":")
        for line in _regime_lines(regimes):
            print(line)
    if table and not args.preset:
        print("\npresets (cradle params SCENE --preset NAME: their values and the speeds of each regime):")
        for name, p in table.items():
            print(f"  {name:24s} {p['doc']}")
    print("\nnumerical settings of the rig engines (--numerics NAME=VALUE; --dt sets dt):")
    for r in numerics():
        print(f"  {r['name']:18s} {_fmt(r['default']):>10s}  {r['unit']:7s} {r['allowed']}")
    return 0


def _settings(args):
    from stokes_cradle.runners.api import numerical_settings

    numerics = _pairs(getattr(args, "numerics", None), "--numerics", "rotation_step=1e-3")
    return numerical_settings(args.dt_policy, args.dt, numerics)


def _make_log(args, spec):
    """The run's log: a file (``--log``), a live viewer (``--spawn`` / ``--connect``), or None."""
    if args.log is None and not args.spawn and args.connect is None:
        return None
    from stokes_cradle.runners.record.rerun_log import RerunLog, default_log_path

    path = None
    if args.log is not None:
        path = Path(args.log) if args.log else default_log_path(spec.scene, args.engine)
    return RerunLog(path, force=args.force, spawn=args.spawn, connect=args.connect)


def _run_inputs(args) -> dict:
    """The run's inputs as the user typed them (echoed in the JSON record)."""
    return {"scene": args.scene, "engine": args.engine, "preset": args.preset, "set": _parse_sets(args.set),
            "dt_policy": args.dt_policy, "dt": args.dt,
            "numerics": _pairs(getattr(args, "numerics", None), "--numerics", "rotation_step=1e-3"),
            "log": args.log, "tol": args.tol, "budget": args.budget, "verify": not args.no_verify}


def cmd_run(args) -> int:
    from stokes_cradle.runners.api import execute, ignored_inputs, verification_notes
    from stokes_cradle.runners.report import summary

    ctx = args.ctx
    ctx.inputs = _run_inputs(args)
    spec = _resolve(args)
    settings = _settings(args)
    numerics_given = bool(args.dt_policy or args.dt or getattr(args, "numerics", None))
    for warning in ignored_inputs(spec, args.engine, _parse_sets(args.set), numerics_given):
        print(f"cradle: warning: {warning}", file=sys.stderr)
    for warning in verification_notes(args.engine, args.tol, not args.no_verify, args.budget):
        print(f"cradle: warning: {warning}", file=sys.stderr)
    log = ctx.log = _make_log(args, spec)
    result = execute(spec, args.engine, settings, log, tol=args.tol, verify=not args.no_verify, budget=args.budget,
                     kernel=args.kernel)
    result.inputs = ctx.inputs
    if args.json:
        _emit(result.to_record())
    else:
        print(summary(result))
        if result.log:
            print(f"  log          {result.log}  (open: .venv/bin/rerun {result.log}; headless: "
                  f".venv/bin/rerun --web-viewer --bind 127.0.0.1 {result.log})")
    return 0


def cmd_export(args) -> int:
    spec = _resolve(args)
    from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    text = mjcf_from_rig(rig_from_spec(spec), native_contacts=args.native_contacts, spec=spec)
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
    contacts = ("MuJoCo's own sphere contacts on (--native-contacts)" if args.native_contacts else
                "sphere contacts off: the pair physics lives in cradle's run loop, not in the file")
    print(f"wrote {path}  ({contacts}; open: python -m mujoco.viewer --mjcf {path}, "
          "needs the viewer extra)")
    return 0


def cmd_inspect(args) -> int:
    from stokes_cradle.runners.record.inspect import format_inspection, inspect_rrd

    path = Path(args.path)
    if not path.is_file():
        raise UsageError(f"log file {shown(path, 200)} does not exist")
    info = inspect_rrd(path)
    if args.json:
        from stokes_cradle.runners.json_out import inspect_record

        _emit(inspect_record(info))
    else:
        print(format_inspection(info))
    return 0


def cmd_demo(args) -> int:
    from stokes_cradle.runners.demo import demo

    return demo()


def cmd_bench(args) -> int:
    from stokes_cradle.runners.bench.sections import main as bench_main

    from stokes_cradle.runners.bench.work_precision import cli_bench

    if args.work_precision or args.scene or args.engine or args.out:
        return cli_bench(args)
    sections = args.sections
    if sections is not None and (not sections or set(sections) - set("abcdefgh")):
        raise UsageError(f"option --sections={shown(sections)!r} is not allowed: letters from abcdefgh")
    if not args.json:
        return bench_main(quick=args.quick, smoke=args.smoke, sections=sections)
    from stokes_cradle.runners.json_out import bench_record

    collected: dict = {}
    code = bench_main(quick=args.quick, smoke=args.smoke, sections=sections,
                      out=lambda line="": print(line, file=sys.stderr, flush=True), collect=collected)
    _emit(bench_record(collected.get("mode"), collected.get("sections", []), collected.get("failures", 0),
                       collected.get("wall_s", 0.0)))
    return code


# ------------------------------------------------------------------ the parser
def _sub(sub, name: str, help: str, description: str, examples: str):
    return sub.add_parser(name, help=help, description=description, epilog="examples:\n" + examples,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def _common_scene_args(p):
    p.add_argument("scene", help="scene name: newtons-cradle, stokes-cradle, wet-pair, oblique-pendulum, "
                                 "oblique-free (see `cradle scenes`)")
    p.add_argument("--preset", help="named preset of the scene (see `cradle params SCENE`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help=f"override a parameter ({ANGLES}; units in `cradle params SCENE`); repeatable")


def _json_arg(p):
    p.add_argument("--json", action="store_true",
                   help="print exactly one JSON object on stdout, whatever happens (docs/json-schema.md)")


def _version_text() -> str:
    from importlib import metadata

    from stokes_cradle import __version__

    parts = []
    for dist in ("mujoco-core", "pybullet", "rerun-sdk", "numpy", "scipy"):
        try:
            parts.append(f"{dist} {metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            parts.append(f"{dist} missing")
    return f"cradle (stokes-cradle) {__version__}; python {sys.version.split()[0]}, {', '.join(parts)}"


class _VersionAction(argparse.Action):
    """``--version``: the versions are looked up only when asked for (importlib.metadata
    costs ~60 ms, which every other command would pay at parser build)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show the versions of the package, Python and the engines, and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(_version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cradle", description="Dry and wet sphere collisions in pendulum rigs and free flight: "
                     "MuJoCo and PyBullet scenes with our contact physics injected, beside the source's theory.",
                     epilog="examples:\n  cradle scenes\n  cradle params stokes-cradle --preset hmu_cs_tk\n"
                            "  cradle run stokes-cradle --preset hmu_cs_tk --set v_imp=1.38 --engine mujoco --log\n"
                            "exit statuses: 0 done, 2 bad input, 3 unstable run, 130/143 interrupted (SIGINT/SIGTERM)",
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = _sub(sub, "scenes", "list the scenes and their presets",
             "List every scene: what it models (with the source's chapter), its presets and the physics it "
             "turns on.", "  cradle scenes\n  cradle scenes --json")
    _json_arg(p)
    p.set_defaults(func=cmd_scenes)
    p = _sub(sub, "params", "a scene's parameters: name, default, unit, range, meaning",
             f"List a scene's parameters with default, unit, allowed range and meaning ({ANGLES}). With "
             "--preset, the values the preset sets (marked *) and the impact speeds of each outcome regime "
             "according to the theory, with an example speed inside each.",
             "  cradle params wet-pair\n  cradle params stokes-cradle --preset hmu_cs_tk\n"
             "  cradle params oblique-free --preset fig6.3 --json")
    p.add_argument("scene", help="scene name (see `cradle scenes`)")
    p.add_argument("--preset", help="show this preset's values and the speeds of each regime")
    _json_arg(p)
    p.set_defaults(func=cmd_params)
    p = _sub(sub, "run", "run a scene on an engine",
             "Run a scene on the theory or a rig engine and print the outcome, velocities (m/s), restitution, "
             f"the dimensionless numbers and the cost. Parameters: --set NAME=VALUE, {ANGLES}. Outcome words: "
             "FA/NC/RNC/FS (stokes-cradle), stick/bounce (wet-pair), S/SRS/B (oblique scenes), "
             "striker_reverses/stops/follows (newtons-cradle), undecided (stopped before any collision).",
             "  cradle run wet-pair --set St=2\n"
             "  cradle run stokes-cradle --preset hmu_cs_tk --set v_imp=1.38 --engine mujoco --json\n"
             "  cradle run --log oblique-free --preset fig6.3 --set St=0.1 --set theta0=30 --engine pybullet\n"
             "  cradle run wet-pair --engine mujoco --dt-policy fixed --dt 1e-5 --log logs/fixed.rrd")
    _common_scene_args(p)
    p.add_argument("--engine", default="theory", choices=ENGINE_CHOICES, metavar="ENGINE",
                   help=f"one of {', '.join(ENGINE_CHOICES)} (default theory); the -native baselines use the "
                        "engine's own sphere contacts instead of our laws")
    _json_arg(p)
    p.add_argument("--dt-policy", choices=("adaptive", "fixed"),
                   help="time-step policy of rig engines: adaptive (default) or fixed (needs --dt)")
    p.add_argument("--dt", metavar="SECONDS",
                   help="time step in s: the fixed step (required with --dt-policy fixed), or the free-flight "
                        "step of the adaptive policy (default 1e-3 s)")
    p.add_argument("--numerics", action="append", metavar="NAME=VALUE",
                   help="a setting of the adaptive policy (runners/rig/dt_policy.py NumericalSettings), e.g. "
                        "gap_fraction=0.03 (-), rotation_step=1e-3 (rad), contact_steps=100 (-), t_window=0.5 (s), "
                        "beta_stop_deg=180 (deg); repeatable")
    p.add_argument("--tol", metavar="TOL",
                   help="what a rig run must meet (it refines itself until it does): a number for all, or "
                        "v=FRACTION_OF_V_IMP,e=RESTITUTION,theta_R=RELATIVE (default v=0.01,e=0.01,theta_R=0.01)")
    p.add_argument("--budget", metavar="NAME=VALUE,...",
                   help="what the refinement may spend: levels=N (policy refined 2^N), steps=N (engine steps), "
                        "wall=S (s); default levels=10,steps=4e6,wall=60")
    p.add_argument("--no-verify", action="store_true",
                   help="run once at the given numerics, no error estimate (sweeps)")
    p.add_argument("--log", nargs="?", const="", metavar="PATH.rrd",
                   help="write a Rerun recording: to PATH.rrd (a path ending in .rrd, or --log=PATH), or with "
                        "no path to logs/<scene>-<engine>-<UTC time>.rrd; never swallows the scene name")
    p.add_argument("--force", action="store_true", help="allow overwriting an existing log file")
    p.add_argument("--kernel", choices=("python", "compiled"),
                   help="who takes a rig run's steps: the Python loop (the reference) or the compiled loop "
                        "(default: compiled where it is built; the same steps either way)")
    live = p.add_mutually_exclusive_group()
    live.add_argument("--spawn", action="store_true",
                      help="also stream the run live to a Rerun viewer started for it (listening on 127.0.0.1)")
    live.add_argument("--connect", nargs="?", const="", metavar="URL",
                      help="also stream the run live to a running viewer (default rerun+http://127.0.0.1:9876/proxy)")
    p.set_defaults(func=cmd_run)
    p = _sub(sub, "export", "export a scene's model (MJCF for MuJoCo's viewer)",
             "Write the MJCF of a scene's rig (spheres, V strings as one-sided tendons, a camera on the contact, "
             "the scene's parameters in <custom>). Sphere contacts are off: the pair physics (lubrication, "
             "rebound, bridges) lives in cradle's run loop, so stepping the file alone lets the spheres pass "
             "through each other; --native-contacts turns MuJoCo's own contacts on (a baseline, not our physics).",
             "  cradle export stokes-cradle --preset hmu_cs_tk -o models/cradle.xml\n"
             "  cradle export oblique-free --preset fig6.3 --native-contacts > beads.xml\n"
             "  python -m mujoco.viewer --mjcf models/cradle.xml   (the viewer extra)")
    _common_scene_args(p)
    p.add_argument("--format", default="mjcf", choices=EXPORT_FORMATS, help="mjcf (default)")
    p.add_argument("-o", "--output", help="output file (default stdout); missing folders are created")
    p.add_argument("--native-contacts", action="store_true",
                   help="keep MuJoCo's own sphere contacts (default off: cradle injects the pair physics)")
    p.add_argument("--force", action="store_true", help="allow overwriting the output file")
    p.set_defaults(func=cmd_export)
    p = _sub(sub, "inspect", "summarise a Rerun log written by `cradle run --log`",
             "Read a .rrd written by `cradle run --log` back from disk and print the run, its outcome, the "
             "parameters, per-pair extremes (minimum gap, peak pressure and forces) and the events.",
             "  cradle inspect logs/wet-pair-mujoco-20261212T234022Z.rrd\n  cradle inspect run.rrd --json")
    p.add_argument("path", help="the .rrd file")
    _json_arg(p)
    p.set_defaults(func=cmd_inspect)
    p = _sub(sub, "demo", "headless Stokes's cradle: MuJoCo rig beside the theory",
             "Run the Stokes's cradle preset hmu_cs_tk at three speeds on the theory and on MuJoCo, print both, "
             "then the last MuJoCo run in full and the command that opens its Rerun log.", "  cradle demo")
    p.set_defaults(func=cmd_demo)
    p = _sub(sub, "bench", "speed and error benchmarks (prints figures)",
             "Measure speed and accuracy side by side in one process and print the figures (README: Speed and "
             "accuracy). Wall times are noisy on a shared machine: read the ratios.",
             "  cradle bench --quick\n  cradle bench --sections cd\n  cradle bench --smoke --json\n"
             "  cradle bench --work-precision --quick\n"
             "  cradle bench --work-precision --scene wet-pair --engine mujoco --out wp")
    p.add_argument("--quick", action="store_true", help="small sizes: under a minute in all")
    p.add_argument("--smoke", action="store_true", help="tiny sizes: checks that every section runs")
    p.add_argument("--sections", help="a subset of abcdefgh: a wet closed form vs ODE, b oblique batch vs ODE, "
                   "c step cost, d every preset on both engines, e accuracy vs cost, f logging cost, "
                   "g sweep points per second (in-process, pool, Dask), h the error estimate at the hard "
                   "points and its overhead")
    p.add_argument("--work-precision", action="store_true",
                   help="error against cost at hard points, per engine, loop and ladder of settings: CSV tables "
                        "and PNG work-precision diagrams in --out (README: Work-precision diagrams)")
    p.add_argument("--scene", action="append", metavar="S", help="with --work-precision: a scene or case name "
                   "(repeatable; default every case, --quick the quick ones)")
    p.add_argument("--engine", action="append", metavar="E", help="with --work-precision: theory, mujoco, "
                   "pybullet, mujoco-native or pybullet-native (repeatable; default all)")
    p.add_argument("--out", metavar="DIR", help="with --work-precision: folder for the tables and diagrams "
                   "(default ./work-precision)")
    _json_arg(p)
    p.set_defaults(func=cmd_bench)
    from stokes_cradle.runners.sweep.cli_commands import add_parsers as add_sweep_parsers

    add_sweep_parsers(sub, ENGINE_CHOICES)
    return parser


def _log_value_fix(argv: list[str]) -> list[str]:
    """Options with an optional value take it only when it is one: ``--log X.rrd`` (or
    ``--log=X``), ``--connect URL`` (with ``://``); ``--log wet-pair`` is ``--log`` (the
    default path) followed by the scene name, ``--connect wet-pair`` likewise."""
    out = list(argv)
    for i, tok in enumerate(out[:-1]):
        nxt = out[i + 1]
        if nxt.startswith("-"):
            continue
        if tok == "--log" and not nxt.lower().endswith(".rrd"):
            out[i] = "--log="
        elif tok == "--connect" and "://" not in nxt:
            out[i] = "--connect="
    return out


def _main(argv: list[str], ctx: _Context) -> int:
    parser = build_parser()
    args = parser.parse_args(_log_value_fix(argv))
    args.ctx = ctx
    if args.command == "run":
        ctx.inputs = {"scene": args.scene, "engine": args.engine, "preset": args.preset}
    return int(args.func(args) or 0)


def _report_error(ctx: _Context, exc: BaseException, exit_code: int, text: str) -> int:
    print(text, file=sys.stderr)
    if ctx.json:
        from stokes_cradle.runners.json_out import error_record

        _emit(error_record(ctx.command, exc, ctx.inputs, exit_code))
    return exit_code


def main(argv: list[str] | None = None) -> int:
    restore = process.install_signal_handlers()
    argv = list(sys.argv[1:] if argv is None else argv)
    ctx = _Context(argv)
    try:
        os.environ.setdefault("MUJOCO_GL", "egl")
        try:
            return _main(argv, ctx)
        except ParameterError as exc:  # includes UsageError and the parser's own errors
            return _report_error(ctx, exc, process.EXIT_USAGE, f"cradle: error: {exc}")
        except BrokenPipeError:
            raise
        except OSError as exc:  # a file the user named cannot be read or written
            where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
            return _report_error(ctx, exc, process.EXIT_USAGE, f"cradle: error: {exc.strerror or exc}{where}")
        except Exception as exc:  # an unstable run carries its own diagnostic
            if type(exc).__name__ not in ("EngineUnstable", "RunUnstable"):
                raise
            print(f"cradle: run unstable: {exc}", file=sys.stderr)
            if ctx.json and hasattr(exc, "result"):
                from stokes_cradle.runners.json_out import unstable_record

                log = getattr(ctx.log, "path", None)
                _emit(unstable_record(exc, ctx.inputs, str(log) if log is not None and Path(log).exists() else None))
            return process.EXIT_UNSTABLE
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM (process.Interrupted); the log is closed by now
        code, name = process.exit_code_of(exc)
        try:
            print("cradle: interrupted", file=sys.stderr)
            if ctx.json:
                from stokes_cradle.runners.json_out import interrupted_record

                log = getattr(ctx.log, "path", None)
                _emit(interrupted_record(ctx.command, name, code, ctx.inputs,
                                         str(log) if log is not None and Path(log).exists() else None))
            sys.stdout.flush()
        except BrokenPipeError:
            process.silence_stdout()
        except KeyboardInterrupt:
            pass
        return code
    except BrokenPipeError:  # the reader closed stdout (cradle scenes | head -1): quiet, 141
        process.silence_stdout()
        return process.EXIT_BROKEN_PIPE
    finally:
        restore()


if __name__ == "__main__":
    sys.exit(main())
