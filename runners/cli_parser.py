"""The ``cradle`` command line's parser: every subcommand, its options, help and examples
(:mod:`stokes_cradle.runners.cli` dispatches the parsed arguments; the sweep, plot and
compare subcommands come from :mod:`stokes_cradle.runners.sweep.cli_commands`).

Building the parser imports no numpy, no engine: ``cradle --help`` and a one-line usage
error stay fast.
"""
from __future__ import annotations

import argparse
import sys

from stokes_cradle.runners.engines.names import ENGINES
from stokes_cradle.runners.errors import CliError  # noqa: F401 - handed on (its old home)

#: the engines (:data:`stokes_cradle.runners.engines.names.ENGINES`, whose module imports
#: nothing, so that building the parser imports no numpy)
ENGINE_CHOICES = ENGINES
EXPORT_FORMATS = ("mjcf", "toml", "bodies")
COMMANDS = ("scenes", "params", "run", "export", "inspect", "demo", "bench", "sweep", "plot", "compare", "validate",
            "fit")
ANGLES = "SI units except the angles theta0 and contact_angle, in degrees"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2 through :func:`main`, never a usage dump)."""

    def error(self, message):
        import re

        m = re.match(r"argument (\S+): invalid choice: '?([^']*)'? \(choose from (.*)\)", message)
        if m:
            option, value, allowed = m.group(1).split("/")[-1], m.group(2), m.group(3).replace("'", "")
            message = f"option {option}={value} is not allowed: allowed values {allowed}"
        raise CliError(f"{message} (see: {self.prog} --help)")


def _sub(sub, name: str, help: str, description: str, examples: str):
    return sub.add_parser(name, help=help, description=description, epilog="examples:\n" + examples,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def _common_scene_args(p):
    p.add_argument("scene", help="scene name: newtons-cradle, stokes-cradle, wet-pair, oblique-pendulum, "
                                 "oblique-free (see `cradle scenes`), or a scene file FILE.toml "
                                 "(docs/scene-files.md)")
    p.add_argument("--preset", help="named preset of the scene (see `cradle params SCENE`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help=f"override a parameter ({ANGLES}; units in `cradle params SCENE`); repeatable; on a "
                        "scene file also dotted keys: parameters.NAME, numerics.NAME, preset")


def _json_arg(p):
    p.add_argument("--json", action="store_true",
                   help="print exactly one JSON object on stdout, whatever happens (docs/json-schema.md)")


def _version_text() -> str:
    from stokes_cradle.runners.version import __version__, installed_versions

    parts = installed_versions(("mujoco-core", "pybullet", "rerun-sdk", "numpy", "scipy"))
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


def _add_scenes(sub, commands: dict) -> None:
    """``cradle scenes``: the scene list."""
    p = _sub(sub, "scenes", "list the scenes and their presets",
             "List every scene: what it models (with the source's chapter), its presets and the physics it "
             "turns on.", "  cradle scenes\n  cradle scenes --json")
    _json_arg(p)
    p.set_defaults(func=commands["scenes"])


def _add_params(sub, commands: dict) -> None:
    """``cradle params SCENE``: a scene's parameters."""
    p = _sub(sub, "params", "a scene's parameters: name, default, unit, range, meaning",
             f"List a scene's parameters with default, unit, allowed range and meaning ({ANGLES}). With "
             "--preset, the values the preset sets (marked *) and the impact speeds of each outcome regime "
             "according to the theory, with an example speed inside each.",
             "  cradle params wet-pair\n  cradle params stokes-cradle --preset hmu_cs_tk\n"
             "  cradle params oblique-free --preset fig6.3 --json")
    p.add_argument("scene", help="scene name (see `cradle scenes`) or a scene file FILE.toml")
    p.add_argument("--preset", help="show this preset's values and the speeds of each regime")
    _json_arg(p)
    p.set_defaults(func=commands["params"])


def _add_run(sub, commands: dict) -> None:
    """``cradle run SCENE``: one run on an engine (the scene options, the engine, the time steps, the error check, the log)."""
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
    p.set_defaults(func=commands["run"])


def _add_export(sub, commands: dict) -> None:
    """``cradle export SCENE``: a scene's model file."""
    p = _sub(sub, "export", "export a scene's model (MJCF for MuJoCo's viewer)",
             "Write the MJCF of a scene's rig (spheres, V strings as one-sided tendons, a camera on the contact, "
             "the scene's parameters in <custom>). Sphere contacts are off: the pair physics (lubrication, "
             "rebound, bridges) lives in cradle's run loop, so stepping the file alone lets the spheres pass "
             "through each other; --native-contacts turns MuJoCo's own contacts on (a baseline, not our physics).",
             "  cradle export stokes-cradle --preset hmu_cs_tk -o models/cradle.xml\n"
             "  cradle export oblique-free --preset fig6.3 --native-contacts > beads.xml\n"
             "  cradle export wet-pair --set St=10 --plugin -o wet.xml   (the pair physics inside MuJoCo)\n"
             "  python -m mujoco.viewer --mjcf models/cradle.xml   (the viewer extra)")
    _common_scene_args(p)
    p.add_argument("--format", default="mjcf", choices=EXPORT_FORMATS,
                   help="mjcf (default): the rig's MuJoCo model; toml: a scene file with every parameter "
                        "(docs/scene-files.md), a starting point to edit and run; bodies: the scene's rig as a "
                        "body list (every sphere, pair and film), to make a rig of your own from it")
    p.add_argument("-o", "--output", help="output file (default stdout); missing folders are created")
    p.add_argument("--native-contacts", action="store_true",
                   help="keep MuJoCo's own sphere contacts (default off: cradle injects the pair physics)")
    p.add_argument("--force", action="store_true", help="allow overwriting the output file")
    p.add_argument("--plugin", action="store_true",
                   help="name the passive-force plugin stokes_cradle.wetpair with the scene's pair physics, so "
                        "MuJoCo itself (viewer, mj_step, mujoco.rollout) steps the wet collision "
                        "(docs/mujoco-plugin.md; head-on films, dry and hard contacts)")
    p.add_argument("--dt", type=float, default=None, metavar="S",
                   help="with --plugin: the model's fixed timestep (s, default 1e-6)")
    _json_arg(p)
    p.set_defaults(func=commands["export"])


def _add_inspect(sub, commands: dict) -> None:
    """``cradle inspect PATH``: a log read back."""
    p = _sub(sub, "inspect", "summarise a Rerun log written by `cradle run --log`",
             "Read a .rrd written by `cradle run --log` back from disk and print the run, its outcome, the "
             "parameters, per-pair extremes (minimum gap, peak pressure and forces) and the events.",
             "  cradle inspect logs/wet-pair-mujoco-20261212T234022Z.rrd\n  cradle inspect run.rrd --json")
    p.add_argument("path", help="the .rrd file")
    p.add_argument("--scene-file", action="store_true",
                   help="print the run's scene as a scene file (TOML, every value the run used): "
                        "`cradle inspect RUN.rrd --scene-file > again.toml; cradle run again.toml` reproduces it")
    _json_arg(p)
    p.set_defaults(func=commands["inspect"])


def _add_demo(sub, commands: dict) -> None:
    """``cradle demo``."""
    p = _sub(sub, "demo", "headless Stokes's cradle: MuJoCo rig beside the theory",
             "Run the Stokes's cradle preset hmu_cs_tk at three speeds on the theory and on MuJoCo, print both, "
             "then the last MuJoCo run in full and the command that opens its Rerun log.", "  cradle demo")
    p.set_defaults(func=commands["demo"])


def _add_bench(sub, commands: dict) -> None:
    """``cradle bench``: the speed and accuracy figures, work-precision diagrams."""
    p = _sub(sub, "bench", "speed and error benchmarks (prints figures)",
             "Measure speed and accuracy side by side in one process and print the figures (docs/benchmarks.md). "
             "Wall times are noisy on a shared machine: read the ratios.",
             "  cradle bench --quick\n  cradle bench --sections cd\n  cradle bench --smoke --json\n"
             "  cradle bench --work-precision --quick\n"
             "  cradle bench --work-precision --scene wet-pair --engine mujoco --out wp")
    p.add_argument("--quick", action="store_true", help="small sizes: under a minute in all")
    p.add_argument("--smoke", action="store_true", help="tiny sizes: checks that every section runs")
    p.add_argument("--sections", help="a subset of abcdefghij: a wet closed form vs ODE, b oblique batch vs ODE, "
                   "c step cost, d every preset on both engines, e accuracy vs cost, f logging cost, "
                   "g sweep points per second (in-process, pool, Dask), h the error estimate at the hard "
                   "points and its overhead, i the MuJoCo plugin vs the loops and the bare mj_step floor, "
                   "j start-up (fresh cradle run processes, first vs next run in a process)")
    p.add_argument("--work-precision", action="store_true",
                   help="error against cost at hard points, per engine, loop and ladder of settings: CSV tables "
                        "and PNG work-precision diagrams in --out (docs/benchmarks.md: Work-precision diagrams)")
    p.add_argument("--scene", action="append", metavar="S", help="with --work-precision: a scene or case name "
                   "(repeatable; default every case, --quick the quick ones)")
    p.add_argument("--engine", action="append", metavar="E", help="with --work-precision: theory, mujoco, "
                   "pybullet, mujoco-native or pybullet-native (repeatable; default all)")
    p.add_argument("--out", metavar="DIR", help="with --work-precision: folder for the tables and diagrams "
                   "(default ./work-precision)")
    _json_arg(p)
    p.set_defaults(func=commands["bench"])


def command_word(argv: list[str]) -> str | None:
    """The subcommand of a command line as argparse finds it (the first word that is not an
    option: the top level has no option that takes a value), if it is one of COMMANDS."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def build_parser(commands: dict, only: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``commands`` maps each of scenes, params, run, export, inspect, demo,
    bench and validate to the function that runs it (set as ``args.func``).  ``only``: a
    subcommand of COMMANDS, the only one given its options (argparse reads one subcommand
    per command line: :func:`command_word` finds it first, and a run's start does not
    build the other eleven, ~2-3 ms)."""
    parser = _Parser(prog="cradle", description="Dry and wet sphere collisions in pendulum rigs and free flight: "
                     "MuJoCo and PyBullet scenes with our contact physics injected, beside the source's theory.",
                     epilog="examples:\n  cradle scenes\n  cradle params stokes-cradle --preset hmu_cs_tk\n"
                            "  cradle run stokes-cradle --preset hmu_cs_tk --set v_imp=1.38 --engine mujoco --log\n"
                            "exit statuses: 0 done, 2 bad input, 3 unstable run, 130/143 interrupted (SIGINT/SIGTERM)",
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, add in (("scenes", _add_scenes), ("params", _add_params), ("run", _add_run), ("export", _add_export),
                      ("inspect", _add_inspect), ("demo", _add_demo), ("bench", _add_bench), ("validate", _add_validate)):
        if only in (None, name):
            add(sub, commands)
    if only in (None, "sweep", "plot", "compare"):
        from stokes_cradle.runners.sweep.cli_commands import add_parsers as add_sweep_parsers

        add_sweep_parsers(sub, ENGINE_CHOICES)
    if only in (None, "fit"):
        from stokes_cradle.runners.fit.cli_commands import add_parsers as add_fit_parsers

        add_fit_parsers(sub)
    return parser


def _add_validate(sub, commands: dict) -> None:
    """``cradle validate`` (:mod:`stokes_cradle.runners.validate.cli_command`)."""
    p = _sub(sub, "validate", "score the models against the source's measurements",
             "Score every experimental observation of Donahue 2011 (shipped as data; docs/validation.md) on the "
             "chosen engines and models: outcomes inside their uncertainty box, sequences over the measured speed "
             "range, thresholds and numbers in units of their measurement error, trends and shapes by a stated rule. "
             "Prints a table per case and the agreement rate per kind beside the source's own model. Exit 0 scored, "
             "1 a score fell below --baseline's, 2 bad input.",
             "  cradle validate --quick\n  cradle validate --plot docs/images/validation.png\n"
             "  cradle validate --json > baseline.json; cradle validate --baseline baseline.json\n"
             "  cradle validate --set p_gt=3e8 --id t3.2-lmu_cs_tn\n"
             "  cradle validate --cases my_measurements.csv --engine theory,mujoco")
    p.add_argument("--engine", default="theory", metavar="E[,E...]",
                   help="theory, mujoco, pybullet, comma-separated (default theory; the rig engines score outcomes and "
                        "sequences, seconds per run)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="model=source|calibrated (a comma list scores each; calibrated needs a scene parameter model), "
                        f"or a parameter applied to every case whose scene has it ({ANGLES}); repeatable")
    p.add_argument("--cases", metavar="FILE", help="score your own measurements instead: a .csv (columns scene, preset, "
                   "parameters, kind, quantity, observed, error, uncertainty; docs/validation.md) or a .toml case file")
    p.add_argument("--quick", action="store_true", help="the fast subset (seconds; what the test suite runs)")
    p.add_argument("--id", action="append", metavar="ID[,ID...]", help="only these cases (repeatable)")
    p.add_argument("--kind", metavar="K[,K...]", help="only these kinds: outcome, sequence, threshold, number, trend, shape")
    p.add_argument("--plot", metavar="FILE", help="write the figure (agreement per kind and a case x model dot "
                   "matrix) as PNG, PDF or SVG by the suffix, 200 dpi")
    p.add_argument("--table", metavar="FILE.csv", help="write the per-case table as CSV")
    p.add_argument("--baseline", metavar="FILE", help="a record of `cradle validate --json`: exit 1, one line per "
                   "score (rate per kind, or a case) that fell below it")
    p.add_argument("--quiet", action="store_true", help="no per-case progress lines on stderr")
    _json_arg(p)
    p.set_defaults(func=commands["validate"])


def log_value_fix(argv: list[str]) -> list[str]:
    """Options with an optional value take it only when it is one: ``--log X.rrd`` (or
    ``--log=X``), ``--connect URL`` (with ``://``); ``--log wet-pair`` is ``--log`` (the
    default path) followed by the scene name, ``--connect wet-pair`` likewise.  Only for
    ``cradle run`` (``cradle plot --log xy`` is another option, with a required value)."""
    out = list(argv)
    if next((a for a in argv if a in COMMANDS), None) != "run":
        return out
    for i, tok in enumerate(out[:-1]):
        nxt = out[i + 1]
        if nxt.startswith("-"):
            continue
        if tok == "--log" and not nxt.lower().endswith(".rrd"):
            out[i] = "--log="
        elif tok == "--connect" and "://" not in nxt:
            out[i] = "--connect="
    return out


