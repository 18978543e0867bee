"""The ``cradle sweep``, ``cradle plot`` and ``cradle compare`` subcommands (a thin face
over :func:`stokes_cradle.runners.api.sweep`, ``plot`` and ``compare``).

    cradle sweep SCENE --vary NAME=START:STOP:N[:log] [--vary NAME=v1,v2,...] [--engine E[,E...]]
                 [--preset P] [--set NAME=VALUE ...] --out FILE.parquet|FILE.csv
                 [--workers N] [--dask ADDRESS|local] [--force] [--no-verify] [--tol T] [--kernel K]
                 [--dt-policy adaptive|fixed] [--dt S] [--numerics NAME=VALUE ...] [--quiet]
                 [--budget NAME=VALUE,...] [--log DIR] [--json]
    cradle plot FILE --x NAME --y NAME [--color outcome|NAME] [--where NAME=VALUE ...]
                [-o FILE.png|.pdf|.svg] [--dpi N] [--size WxH] [--json]
    cradle compare FILE [FILE2] [--by strings|engine|NAME] [--on NAME[,NAME]] [-o FILE.png|.pdf|.svg]
                   [--table FILE.csv] [--tol-e 0.02] [--tol-theta 0.05] [--no-shares] [--dpi N] [--size WxH]
                   [--json]
"""
from __future__ import annotations

import sys
from pathlib import Path

from stokes_cradle.runners.errors import WorkersCannotStart
from stokes_cradle.scenes.params import UsageError


#: ``--executor``'s choices: executors.EXECUTORS (not imported here: the parser is built at
#: every start-up, the executors import multiprocessing)
SWEEP_EXECUTORS = ("inline", "pool", "threads")


def _pairs(items, option: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UsageError(f"{option} {item!r} is not NAME=VALUE")
        name, value = (t.strip() for t in item.split("=", 1))
        if name in out:
            raise UsageError(f"{option}: {name} is given twice")
        out[name] = value
    return out


def _say(args, line: str) -> None:
    """A progress or summary line: stdout, or stderr under --json (stdout holds the object)."""
    print(line, file=sys.stderr if getattr(args, "json", False) else sys.stdout, flush=True)


def _emit(record: dict) -> None:
    import json

    print(json.dumps(record), flush=True)


def _sweep_inputs(args) -> dict:
    return {"scene": args.scene, "vary": list(args.vary or []), "engine": args.engine, "preset": args.preset,
            "set": _pairs(args.set, "--set"), "out": args.out, "log": args.log, "tol": args.tol,
            "budget": args.budget, "verify": not args.no_verify, "workers": args.workers, "dask": args.dask,
            "executor": args.executor, "share_swing": not args.no_share_swing}


def cmd_sweep(args) -> int:
    from stokes_cradle.runners.api import sweep_plan
    from stokes_cradle.runners.sweep.grid import parse_vary_option
    from stokes_cradle.runners.sweep.journal import journal_path
    from stokes_cradle.runners.sweep.csv_rows import outcome_counts
    from stokes_cradle.runners.sweep.run import check_output, check_log_dir, run_sweep

    args.ctx.inputs = _sweep_inputs(args)
    vary = [parse_vary_option(v) for v in args.vary or []]
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"option --workers={args.workers} is not allowed: a whole number >= 1")
    grid, settings, run_options = sweep_plan(
        args.scene, vary, args.engine, args.preset, verify=not args.no_verify, tol=args.tol, budget=args.budget,
        dt_policy=args.dt_policy, dt=args.dt, numerics=_pairs(args.numerics, "--numerics"), kernel=args.kernel,
        **_pairs(args.set, "--set"))
    out = Path(args.out)
    check_output(grid, out, args.force)  # every input checked before the plan is printed or a point run
    log_dir = check_log_dir(Path(args.log)) if args.log else None
    if not args.quiet:
        _say(args, f"sweep {grid.describe()}")
    try:
        rows, report = run_sweep(grid, out, workers=args.workers, dask=args.dask, force=args.force, settings=settings,
                               run_options=run_options, progress=not args.quiet, log_dir=log_dir,
                               share_swing=not args.no_share_swing, executor=args.executor, frame=False)
    except KeyboardInterrupt:
        print(f"cradle: sweep interrupted; every finished row is kept in {journal_path(out)}: "
              "run the same command again to compute the rest", file=sys.stderr)
        raise
    except WorkersCannotStart as exc:  # one line, exit 1; the rows that finished are in the journal
        print(f"cradle: error: {exc}", file=sys.stderr)
        rows, report = exc.frame, exc.report
        if not args.json:
            return 1
    counts = outcome_counts(rows)
    code = 1 if report.rows_lost else 0
    if args.json:
        from stokes_cradle.runners.json_commands import sweep_record

        _emit(sweep_record(grid, report, {str(k): int(v) for k, v in dict(counts).items()}, args.ctx.inputs,
                           log_dir, code))
        return code
    for line in report.lines():
        print(line)
    if len(counts):
        print("sweep: outcomes " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if log_dir is not None:
        print(f"sweep: one Rerun recording per row in {log_dir} (column 'log'); open them side by side: "
              f"rerun {log_dir}/*.rrd")
    return code


def cmd_plot(args) -> int:
    from stokes_cradle.runners.sweep.figure_style import check_dpi, check_figure_name, parse_size
    from stokes_cradle.runners.sweep.plots import plot_file
    from stokes_cradle.runners.sweep.table import read_table

    args.ctx.inputs = {"file": args.file, "x": args.x, "y": args.y, "color": args.color, "output": args.output}
    out = Path(args.output) if args.output else Path(args.file).with_name(f"{Path(args.file).stem}-{args.y}-{args.x}.png")
    check_figure_name(out, "-o")
    size, dpi = parse_size(args.size) if args.size else None, check_dpi(args.dpi)
    df = read_table(args.file)
    logx = {"x": True, "xy": True}.get(args.log, False) if args.log else None
    logy = {"y": True, "xy": True}.get(args.log, False) if args.log else None
    path = plot_file(df, args.x, args.y, out, args.color, where=_pairs(args.where, "--where"), logx=logx, logy=logy,
                dpi=dpi, size=size)
    if args.json:
        from stokes_cradle.runners.json_commands import figure_record

        _emit(figure_record("plot", path, args.ctx.inputs, dpi, size))
    else:
        print(f"wrote {path}")
    return 0


def cmd_compare(args) -> int:
    from stokes_cradle.runners.sweep.compare import compare, compare_plot, format_table, strings_reading
    from stokes_cradle.runners.sweep.figure_style import check_dpi, check_figure_name, parse_size
    from stokes_cradle.runners.sweep.table import read_table, table_format, write_table

    args.ctx.inputs = {"file": args.file, "file2": args.file2, "by": args.by, "on": args.on, "output": args.output,
                       "table": args.table}
    out = Path(args.output) if args.output else Path(args.file).with_name(f"{Path(args.file).stem}-compare.png")
    check_figure_name(out, "-o")
    if args.table:
        table_format(Path(args.table))
    size, dpi = parse_size(args.size) if args.size else None, check_dpi(args.dpi)
    df = read_table(args.file)
    other = read_table(args.file2) if args.file2 else None
    on = [t.strip() for t in args.on.split(",")] if args.on else None
    table = compare(df, by=None if other is not None else args.by, other=other, on=on, tol_e=args.tol_e,
                    tol_theta=args.tol_theta, shares=False if args.no_shares else None)
    # the files first: what the user asked for is written even if nobody reads stdout to the end
    picture = compare_plot(table, out, dpi=dpi, size=size)
    if args.table:
        write_table(table, Path(args.table))
    if args.json:
        from stokes_cradle.runners.json_commands import compare_record

        _emit(compare_record(table, picture, args.table, args.ctx.inputs, dpi, size))
        return 0
    for line in format_table(table, limit=args.limit):
        print(line)
    if table.attrs["by"] == "strings" and table.attrs.get("scene") == "oblique-pendulum":
        print("reading of Fig. 5.7 (Donahue 2011, ch. 5.5.1):")
        for line in strings_reading(table):
            print("  " + line)
    print(f"wrote {picture}")
    if args.table:
        print(f"wrote {args.table}")
    return 0


def _figure_args(p) -> None:
    p.add_argument("--dpi", type=float, help="resolution of a PNG in dots per inch (default 200; PDF and SVG are "
                   "vector)")
    p.add_argument("--size", metavar="WxH", help="figure size in inches, width x height (e.g. 3.4x2.6 for one "
                   "journal column; default 6.4x4.8 per panel)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout (docs/json-schema.md)")


def _sweep_parser(sub, engines, raw) -> None:
    """The ``cradle sweep`` subcommand (``raw``: the help formatter that keeps the examples)."""
    p = sub.add_parser("sweep", help="run a scene over a grid of parameters (table of results, resumable)",
                       description="Run a scene over the cartesian product of the --vary axes on each engine and "
                                   "write one row per point and engine (.parquet or .csv; a rerun computes only "
                                   "the missing rows). Parameters in SI, angles in degrees.",
                       epilog="examples:\n  cradle sweep stokes-cradle --preset hmu_cs_tk --vary v_imp=0.4:2:9 "
                              "--vary xf_23=1e-5,1534e-6 --engine theory,mujoco --out st.parquet --workers 2",
                       formatter_class=raw)
    p.add_argument("scene", help="scene name (see `cradle scenes`) or a scene file FILE.toml (docs/scene-files.md)")
    p.add_argument("--vary", action="append", metavar="NAME=SPEC", required=True,
                   help="an axis: NAME=START:STOP:N (linear), NAME=START:STOP:N:log, or NAME=v1,v2,... "
                        "(SI units, theta0 in degrees); repeat for a cartesian product")
    p.add_argument("--engine", default="theory", help=f"one or more of {', '.join(engines)}, comma-separated (default theory)")
    p.add_argument("--preset", help="named preset of the scene (see `cradle params SCENE`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a fixed parameter, SI units; repeatable")
    p.add_argument("--out", required=True, metavar="FILE", help="the table: FILE.parquet or FILE.csv "
                   "(FILE.journal beside it holds finished rows while the sweep runs)")
    p.add_argument("--workers", type=int, help="worker processes (default: the cores available)")
    p.add_argument("--dask", metavar="ADDRESS|local", help="run on a Dask cluster: a scheduler address "
                   "(tcp://host:8786), or 'local' for a LocalCluster on 127.0.0.1 (the dask extra: pip install distributed)")
    p.add_argument("--executor", choices=SWEEP_EXECUTORS, help="where the points run on this machine: inline (this "
                   "process), pool (--workers processes) or threads (--workers threads of this process); default: "
                   "threads when every engine is mujoco on the compiled loop (its stepping releases the GIL), "
                   "else pool; inline for one worker or one task (docs/sweeps.md)")
    p.add_argument("--no-share-swing", action="store_true", help="rig engines: step every point's release swing "
                   "(default: points that differ only in mu take it from the first of them; the same rows)")
    p.add_argument("--force", action="store_true", help="overwrite a different sweep's FILE and journal")
    p.add_argument("--no-verify", action="store_true", help="rig engines: skip the accuracy check of each run")
    p.add_argument("--tol", metavar="TOL", help="rig engines: what each run must meet, as `cradle run --tol`: a number "
                   "for all, or v=FRACTION_OF_V_IMP,e=RESTITUTION,theta_R=RELATIVE (default v=0.01,e=0.01,theta_R=0.01)")
    p.add_argument("--kernel", choices=("python", "compiled"), help="rig engines with our physics: who takes the "
                   "steps (default compiled where it is built; the same rows either way; the -native engines and "
                   "the theory ignore it)")
    p.add_argument("--dt-policy", choices=("adaptive", "fixed"), help="time-step policy of rig engines")
    p.add_argument("--dt", help="time step in s (the fixed step, or the free-flight step of adaptive)")
    p.add_argument("--numerics", action="append", metavar="NAME=VALUE", help="a setting of the adaptive dt policy; repeatable")
    p.add_argument("--budget", metavar="NAME=VALUE,...", help="rig engines: what each run's refinement may spend, "
                   "as `cradle run --budget`: levels=N, steps=N, wall=S (s); default levels=10,steps=4e6,wall=60")
    p.add_argument("--log", metavar="DIR", help="also write one Rerun recording per row into DIR "
                   "(<point>-<engine>.rrd; recording properties = the point's parameters and outcome; the table's "
                   "'log' column names each file)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no plan line")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout (the plan and "
                   "progress go to stderr; docs/json-schema.md)")
    p.set_defaults(func=cmd_sweep)


def add_parsers(sub, engines) -> None:
    """Register the three subcommands on the ``cradle`` parser's subparsers."""
    import argparse

    raw = argparse.RawDescriptionHelpFormatter
    _sweep_parser(sub, engines, raw)

    p = sub.add_parser("plot", help="draw a sweep table: regime map or curves (PNG, PDF or SVG by the file name)",
                       description="Draw a sweep table: a regime map when --y is an input, curves when it is a "
                                   "result, one per value of --color (needs the plots extra: matplotlib).",
                       epilog="examples:\n  cradle plot fig3.6.parquet --x St --y xf_23 -o fig3.6-theory.png",
                       formatter_class=raw)
    p.add_argument("file", help="a sweep table (.parquet or .csv)")
    p.add_argument("--x", required=True, help="column on the x axis (e.g. St, theta0, v_imp)")
    p.add_argument("--y", required=True, help="column on the y axis: an input (regime map, e.g. xf_23, p_gt) "
                   "or a result (curves, e.g. e_w, e_n, theta_R)")
    p.add_argument("--color", default="outcome", help="'outcome' (default) or a column: the curves' groups "
                   "(e.g. theta0), or a map's shading")
    p.add_argument("--where", action="append", metavar="NAME=VALUE", help="keep only rows with this value; repeatable")
    p.add_argument("--log", choices=("x", "y", "xy", "none"), help="log scales (default: automatic)")
    p.add_argument("-o", "--output", metavar="FILE", help="the picture: .png, .pdf or .svg by the name (default "
                   "FILE-Y-X.png beside the table)")
    _figure_args(p)
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("compare", help="side by side: strings against free, engines against the theory, two tables",
                       description="Put the sides of a sweep table side by side (--by strings or engine), or two "
                                   "tables matched on --on: outcomes, restitution differences, disagreements.",
                       epilog="examples:\n  cradle compare fig57.parquet --by strings -o fig57-compare.png",
                       formatter_class=raw)
    p.add_argument("file", help="a sweep table (.parquet or .csv)")
    p.add_argument("file2", nargs="?", help="a second table to compare with (matched on --on)")
    p.add_argument("--by", default="strings", help="the column whose values are the sides (strings, engine, ...)")
    p.add_argument("--on", help="with two tables: the inputs to match on, comma-separated (default: the shared axes)")
    p.add_argument("--tol-e", type=float, default=0.02, help="restitution difference that counts as disagreeing (-)")
    p.add_argument("--tol-theta", type=float, default=0.05, help="relative theta_R difference that counts (-)")
    p.add_argument("--no-shares", action="store_true", help="skip the string tension's share (theory integrations)")
    p.add_argument("--limit", type=int, default=60, help="print every row up to this many, else the disagreeing ones")
    p.add_argument("-o", "--output", metavar="FILE", help="the picture: .png, .pdf or .svg by the name (default "
                   "FILE-compare.png)")
    p.add_argument("--table", metavar="FILE.csv", help="also write the comparison table (.csv or .parquet)")
    _figure_args(p)
    p.set_defaults(func=cmd_compare)
