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
    cradle bench [--quick | --smoke] [--sections abcdefghij] [--json]
    cradle sweep SCENE --vary NAME=START:STOP:N[:log] [--vary NAME=v1,v2,...] --out FILE.parquet|FILE.csv ...
    cradle plot FILE --x NAME --y NAME [--color outcome|NAME] [-o FILE.png]
    cradle compare FILE [FILE2] [--by strings|engine] [-o FILE.png]
    cradle validate [--engine theory,mujoco,pybullet] [--set model=source|calibrated] [--set NAME=VALUE ...]
                    [--cases FILE.csv] [--quick] [--id ID] [--kind K] [--plot FILE] [--table FILE.csv]
                    [--baseline FILE.json] [--json]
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

import os
import sys
from pathlib import Path

from stokes_cradle.runners import process
from stokes_cradle.runners.cli_parser import (  # noqa: F401 - ENGINE_CHOICES, CliError: part of this face
    COMMANDS, ENGINE_CHOICES, CliError, command_word, log_value_fix, build_parser as _build_parser)
from stokes_cradle.runners.errors import EngineUnstable, ParameterError, RunUnstable, UsageError
from stokes_cradle.scenes.params import shown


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


def _load(args):
    """(spec, SceneFile or None, --set numerics.*) of the SCENE argument: a name or a
    scene file (docs/scene-files.md)."""
    from stokes_cradle.scenes.scene_file import load_scene

    return load_scene(args.scene, args.preset, _parse_sets(args.set))


def _resolve(args):
    return _load(args)[0]


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _emit(obj) -> None:
    import json  # --json only: a plain run prints text (~2 ms of a start)

    print(json.dumps(obj))


# ------------------------------------------------------------------ commands
def cmd_scenes(args) -> int:
    from stokes_cradle.runners.api import scene_catalog

    table = scene_catalog()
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
    from stokes_cradle.scenes.scene_file import is_scene_file

    if is_scene_file(args.scene):
        return _params_of_file(args)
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


def _params_of_file(args) -> int:
    """``cradle params FILE``: the values the file resolves to (* = set by the file or its
    preset), the file's numerics, and the regimes at those values."""
    from stokes_cradle.runners.api import file_numerics, numerics, params, regime_speeds
    from stokes_cradle.scenes.scene_file import load_scene

    if args.preset is not None:
        raise UsageError("--preset is for a scene name; a scene file names its preset inside (preset = \"NAME\")")
    spec, sf, _ = load_scene(args.scene)
    if getattr(sf, "tree", None) is not None:
        return _params_of_body_list(args, spec, sf)
    rows = params(args.scene)
    _, given = file_numerics(sf)
    fixed = {k: v for k, v in spec.values.items() if k not in ("v_imp", "St") and v is not None}
    regimes = regime_speeds(spec.scene, spec.preset, **fixed) if spec.scene != "newtons-cradle" else None
    if args.json:
        from stokes_cradle.runners.json_out import params_record

        record = params_record(spec.scene, spec.preset, rows, {}, regimes, numerics())
        record["scene_file"] = {"path": sf.path, "doc": sf.doc, "numerics": given}
        _emit(record)
        return 0
    print(f"{sf.path}: scene {spec.scene}" + (f", preset {spec.preset}" if spec.preset else "")
          + (f" - {sf.doc}" if sf.doc else "") + "   (* = set by the file or its preset)")
    print(f"{'name':18s} {'value':>10s}  {'unit':7s} {'allowed':32s} meaning")
    for r in rows:
        mark = "*" if r["set"] else " "
        print(f"{r['name']:18s} {_fmt(r['value']):>10s}{mark} {r['unit']:7s} {r['allowed']:32s} {r['meaning']}")
    if regimes is not None:
        print("\nregimes at these values:")
        for line in _regime_lines(regimes):
            print(line)
    print("\nnumerical settings of the rig engines" + (" set by the file: " + ", ".join(
        f"{k}={_fmt(v)}" for k, v in given.items()) if given else ": the defaults (cradle params "
        f"{spec.scene} lists them)"))
    return 0


def _params_of_body_list(args, spec, body_file) -> int:
    """``cradle params FILE`` of a body list: every key the file sets, with its unit and
    range, and what it builds."""
    from stokes_cradle.scenes.body_file import key_rows

    rows = key_rows(body_file.tree)
    desc = body_file.description
    if args.json:
        from stokes_cradle.runners.json_out import params_record
        from stokes_cradle.runners.api import numerics

        record = params_record(spec.scene, None, [], {}, None, numerics())
        record["scene_file"] = {"path": body_file.path, "family": desc.family, "keys": rows}
        _emit(record)
        return 0
    print(f"{body_file.path}: a body list, family {desc.family}: {len(desc.spheres)} spheres, {len(desc.walls)} "
          f"walls, {len(desc.pairs)} pairs, strings {desc.strings.kind}, start {desc.start.mode} at "
          f"{spec.v_imp:.6g} m/s")
    print(f"{'key':28s} {'value':>14s}  {'allowed':36s} meaning")
    for r in rows:
        print(f"{r['key']:28s} {_fmt(r['value']):>14s}  {r['allowed']:36s} {r['meaning']}")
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
    from stokes_cradle.runners.run_inputs import attach_scene_file, file_numerics
    from stokes_cradle.runners.run_spec import execute, ignored_inputs, verification_notes
    from stokes_cradle.runners.report import summary

    ctx = args.ctx
    ctx.inputs = _run_inputs(args)
    spec, scene_file, set_numerics = _load(args)
    numerics_given = bool(args.dt_policy or args.dt or getattr(args, "numerics", None) or set_numerics)
    if args.engine == "theory" and scene_file is None and not numerics_given:
        settings, given = None, {}  # the theory has no numerical settings (and needs no rig module: ~1.5 ms)
    else:
        settings, given = file_numerics(scene_file, args.dt_policy, args.dt,
                                        _pairs(getattr(args, "numerics", None), "--numerics", "rotation_step=1e-3"),
                                        set_numerics)
    for warning in ignored_inputs(spec, args.engine, _parse_sets(args.set), numerics_given):
        print(f"cradle: warning: {warning}", file=sys.stderr)
    for warning in verification_notes(args.engine, args.tol, not args.no_verify, args.budget):
        print(f"cradle: warning: {warning}", file=sys.stderr)
    log = ctx.log = _make_log(args, spec)
    attach_scene_file(log, spec, scene_file, given, args.engine)
    result = execute(spec, args.engine, settings, log, tol=args.tol, verify=not args.no_verify, budget=args.budget,
                     kernel=args.kernel)
    result.inputs = ctx.inputs
    live_error = getattr(log, "live_error", None)
    if args.json:
        record = result.to_record()
        if live_error:
            record["warnings"] = [live_error]
        _emit(record)
    else:
        print(summary(result))
        if result.log:
            from stokes_cradle.runners.record.live_viewer import rerun_command

            rerun = rerun_command()
            print(f"  log          {result.log}  (open: {rerun} {result.log}; headless: "
                  f"{rerun} --web-viewer --bind 127.0.0.1 {result.log})")
    if live_error:  # the result is printed above; the viewer's failure is one line and exit 2
        print(f"cradle: error: {live_error}", file=sys.stderr)
        return process.EXIT_USAGE
    return 0


def cmd_export(args) -> int:
    if args.dt is not None and not args.plugin:
        raise UsageError("--dt is the plugin model's timestep: give it with --plugin")
    args.ctx.inputs = {"scene": args.scene, "preset": args.preset, "set": _parse_sets(args.set),
                       "format": args.format, "output": args.output, "native_contacts": args.native_contacts,
                       "plugin": args.plugin}
    path = None if args.output in (None, "-") else Path(args.output)
    if path is not None:  # the output name is checked before the model is built
        if path.is_dir():
            raise UsageError(f"output {path} is a folder: give a file name (e.g. {path}/model.xml)")
        if path.exists() and not args.force:
            raise UsageError(f"output {path} exists; give --force to overwrite it")
    if args.format in ("toml", "bodies"):
        from stokes_cradle.runners.api import scene_file

        if args.native_contacts:
            raise UsageError("option --native-contacts is for --format mjcf (a scene file has no engine contacts)")
        if args.plugin:
            raise UsageError("option --plugin is for --format mjcf (the plugin is part of a MuJoCo model)")
        text = scene_file(args.scene, args.preset, bodies=args.format == "bodies", **_parse_sets(args.set))
    elif args.plugin:
        if args.native_contacts:
            raise UsageError("--plugin and --native-contacts exclude each other (the plugin is cradle's contact "
                             "physics)")
        from stokes_cradle.runners.engines.native.plugin import checked_mjcf

        text = checked_mjcf(_resolve(args), args.dt)
    else:
        spec = _resolve(args)
        from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
        from stokes_cradle.scenes.rig_builder import rig_from_spec

        text = mjcf_from_rig(rig_from_spec(spec), native_contacts=args.native_contacts, spec=spec)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        except OSError as exc:
            raise UsageError(f"output {path}: cannot write it ({exc.strerror or exc})") from None
    if args.json:
        from stokes_cradle.runners.json_commands import export_record

        _emit(export_record(str(args.scene), args.format, path, text if path is None else None, args.native_contacts,
                            args.ctx.inputs))
        return 0
    if path is None:
        sys.stdout.write(text)
        return 0
    if args.format in ("toml", "bodies"):
        print(f"wrote {path}  (a scene file: edit it, then cradle run {path}; keys: docs/scene-files.md)")
        return 0
    contacts = ("MuJoCo's own sphere contacts on (--native-contacts)" if args.native_contacts else
                "the pair physics in the plugin stokes_cradle.wetpair, loaded by `import mujoco`" if args.plugin else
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
    if args.scene_file:
        if not info.get("scene_file"):
            raise UsageError(f"log file {shown(path, 200)} holds no scene file (written before scene files were logged)")
        sys.stdout.write(info["scene_file"])
        return 0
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
    if sections is not None and (not sections or set(sections) - set("abcdefghij")):
        raise UsageError(f"option --sections={shown(sections)!r} is not allowed: letters from abcdefghij")
    if not args.json:
        return bench_main(quick=args.quick, smoke=args.smoke, sections=sections)
    from stokes_cradle.runners.json_out import bench_record

    collected: dict = {}
    code = bench_main(quick=args.quick, smoke=args.smoke, sections=sections,
                      out=lambda line="": print(line, file=sys.stderr, flush=True), collect=collected)
    _emit(bench_record(collected.get("mode"), collected.get("sections", []), collected.get("failures", 0),
                       collected.get("wall_s", 0.0)))
    return code


def cmd_validate(args) -> int:
    from stokes_cradle.runners.validate.cli_command import cmd_validate as validate_command

    return validate_command(args)


# ------------------------------------------------------------------ the parser
def build_parser(only: str | None = None):
    """The ``cradle`` parser with this module's commands (:mod:`.cli_parser`; ``only``: the
    one subcommand to build, :func:`~stokes_cradle.runners.cli_parser.build_parser`)."""
    return _build_parser({"scenes": cmd_scenes, "params": cmd_params, "run": cmd_run, "export": cmd_export,
                          "inspect": cmd_inspect, "demo": cmd_demo, "bench": cmd_bench, "validate": cmd_validate},
                         only=only)


def _main(argv: list[str], ctx: _Context) -> int:
    argv = log_value_fix(argv)
    parser = build_parser(only=command_word(argv))
    args = parser.parse_args(argv)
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


#: True once :func:`main` reports interruptions itself: the console script's own guard
#: (:mod:`stokes_cradle.runners.cli_entry`) then writes no JSON object of its own, so a
#: signal after ``main`` has written one (as its handlers are put back) cannot add a second
REPORTING = {"interruptions": False}


def main(argv: list[str] | None = None) -> int:
    REPORTING["interruptions"] = False  # (a process may call main more than once)
    restore = process.install_signal_handlers()
    argv = list(sys.argv[1:] if argv is None else argv)
    ctx = _Context(argv)
    try:
        REPORTING["interruptions"] = True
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
        except ImportError as exc:  # a Ctrl-C inside `import mujoco` comes wrapped in one
            interruption = process.interruption_behind(exc)
            if interruption is None:
                raise
            raise interruption from None
        except (EngineUnstable, RunUnstable) as exc:  # an unstable run carries its own diagnostic
            print(f"cradle: run unstable: {exc}", file=sys.stderr)
            if ctx.json and hasattr(exc, "result"):
                from stokes_cradle.runners.json_out import unstable_record

                log = getattr(ctx.log, "path", None)
                _emit(unstable_record(exc, ctx.inputs, str(log) if log is not None and Path(log).exists() else None))
            return process.EXIT_UNSTABLE
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM (process.Interrupted); the log is closed by now
        code, name = process.exit_code_of(exc)
        try:
            log_path = getattr(ctx.log, "path", None)
            if log_path is not None and not Path(log_path).exists():
                # a verified run logs its reported level, run again at the end: nothing was logged yet
                print(f"cradle: interrupted before any step was logged: no log written at {log_path}", file=sys.stderr)
            elif log_path is not None:
                print(f"cradle: interrupted; the log {log_path} holds the run up to where it stopped (marked "
                      f"incomplete; cradle inspect {log_path})", file=sys.stderr)
            else:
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
