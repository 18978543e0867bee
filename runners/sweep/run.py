"""Run a sweep: plan the missing rows, run them on an executor, journal them as they
finish, consolidate the table.

    grid  --(what OUT and OUT.journal already hold)-->  missing (point, engine) rows
          --(chunks)--> tasks --(executor)--> rows as they finish --> journal + progress bar
          --> DataFrame (sorted by point, engine) --> OUT (atomic) ; journal removed

Theory tasks carry many points (one vectorised call per group of points,
:mod:`stokes_cradle.runners.sweep.theory_batch`), rig-engine tasks one point each, so the
progress bar moves with every finished run and a worker never holds much unfinished work.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from stokes_cradle.runners.errors import WorkersCannotStart
from stokes_cradle.runners.sweep.grid import Grid
from stokes_cradle.runners.sweep.journal import Journal
from stokes_cradle.runners.sweep.table import package_version, read_table, table_format, to_frame, write_table
from stokes_cradle.runners.sweep.tasks import BATCH_RETRIED, SWINGS
from stokes_cradle.scenes.params import UsageError

#: points per theory task: large enough that the vectorised path pays, small enough that
#: the bar moves and every worker gets several tasks
THEORY_CHUNK = {"wet-pair": 4000, "stokes-cradle": 1000, "oblique-pendulum": 200, "oblique-free": 200,
                "newtons-cradle": 20, "wet-wall": 20}


@dataclass
class SweepReport:
    """What a sweep did: rows already there, computed now, lost (a worker died), by status."""

    out: Path | None
    rows_total: int
    rows_before: int = 0
    rows_computed: int = 0
    rows_lost: int = 0
    status: dict[str, int] = field(default_factory=dict)
    executor: str = ""
    wall_s: float = 0.0
    lost_reasons: list[str] = field(default_factory=list)
    #: (points, why) of every theory batch that failed and was computed point by point
    batch_retries: list[tuple[int, str]] = field(default_factory=list)
    #: rig runs that took a shared swing, and that stepped their own (verified points: every level)
    swings_shared: int = 0
    swings_stepped: int = 0

    def take_notes(self, row: dict) -> None:
        """Take a task's notes off its row (a failed theory batch, the shared swings)."""
        retried = row.pop(BATCH_RETRIED, None)
        if retried is not None:
            self.batch_retries.append(tuple(retried))
        shared = row.pop(SWINGS, None)
        if shared is not None:
            self.swings_shared += shared[0]
            self.swings_stepped += shared[1]

    def lost_message(self) -> str:
        """One line for a sweep that lost rows with a worker (what ``sc.sweep`` raises):
        how many, why, where the finished rows are, what to do."""
        finished = self.rows_total - self.rows_lost
        where = (f"kept in {self.out} and its journal: the same sweep again computes only the lost rows" if self.out
                 else "in this error's .frame; give out=FILE to keep them across runs (the same sweep again then "
                      "computes only the lost rows)")
        return (f"sweep: {self.rows_lost} of {self.rows_total} rows lost with a worker process that died "
                f"({self.lost_reasons[0]}); the {finished} finished rows are {where}")

    def lines(self) -> list[str]:
        where = f" -> {self.out}" if self.out else ""
        out = [f"sweep: {self.rows_total} rows{where}: {self.rows_before} already there, {self.rows_computed} computed "
               f"now on {self.executor} in {self.wall_s:.1f} s"]
        bad = {k: v for k, v in self.status.items() if k != "ok"}
        if bad:
            out.append("sweep: points that gave no result (recorded with their reason in 'error'): "
                       + ", ".join(f"{v} {k}" for k, v in sorted(bad.items())))
        if self.swings_shared:
            out.append(f"sweep: {self.swings_shared} of {self.swings_shared + self.swings_stepped} rig runs took the "
                       "swing to the first film from a point that differs only in mu (the same steps; "
                       "--no-share-swing steps each)")
        if self.batch_retries:
            n = sum(k for k, _ in self.batch_retries)
            out.append(f"sweep: the theory's vectorised batch failed for {n} points ({self.batch_retries[0][1]}); "
                       "they were computed one at a time (same results, slower)")
        if self.rows_lost:
            out.append(f"sweep: {self.rows_lost} rows lost with a worker ({self.lost_reasons[0]}); "
                       "run the same command again to compute them")
        return out


def _existing(grid: Grid, out: Path, force: bool) -> list[dict]:
    """Rows of this sweep that OUT holds already (none with ``force``); refuses a
    different sweep's file."""
    if not out.exists() or force:
        return []
    df = read_table(out)
    if not len(df):  # a table with no rows (every row of a sweep lost) holds nothing to keep
        return []
    ids = set(df["sweep_id"].dropna().unique()) if "sweep_id" in df.columns else set()
    if ids != {grid.sweep_id}:
        other = ", ".join(sorted(map(str, ids))) or "none"
        raise UsageError(f"output {out} exists and holds a different sweep (id {other}, this one {grid.sweep_id}); "
                         "give --force to overwrite it, or choose another --out")
    return [{k: v for k, v in r.items()} for r in df.to_dict("records")]


def check_output(grid: Grid, out: Path, force: bool) -> None:
    """Refuse a bad output name before any work: the suffix (.parquet or .csv), a folder
    in the way, a different sweep's file (unless ``force``), a folder that cannot be
    created."""
    table_format(out)  # the name must end in .parquet or .csv
    if out.exists() and not out.is_file():
        raise UsageError(f"output {out} is not a file")
    _existing(grid, out, force)
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"output {out}: {parent} is a file, not a folder")


def check_log_dir(log_dir: Path) -> Path:
    """The folder of a sweep's per-row Rerun recordings (``--log DIR``): created now, so a
    bad name costs no run."""
    if log_dir.suffix.lower() == ".rrd" or (log_dir.exists() and not log_dir.is_dir()):
        raise UsageError(f"option --log {log_dir}: a sweep writes one recording per row: give a folder, not a file")
    try:
        log_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"option --log {log_dir}: cannot create the folder ({exc.strerror or exc})") from None
    return log_dir


def _chunks(seq: list, size: int) -> list[list]:
    return [seq[i:i + size] for i in range(0, len(seq), size)]


#: most points in one rig task sharing a swing (the bar moves, the workers get several tasks)
SWING_CHUNK = 64
#: a group is cut in pieces no smaller than this
SWING_PIECE = 8


def _swing_groups(todo: list, share: bool, workers: int) -> list[list]:
    """A rig engine's points, one task each, or with ``share`` one task per group of points
    that differ only in parameters the swing does not read (they share it:
    :mod:`stokes_cradle.runners.rig.shared_swing`), in grid order; a group larger than
    every worker's share of four tasks (at least :data:`SWING_PIECE`, at most
    :data:`SWING_CHUNK`) is cut in pieces, each stepping the swing once."""
    if not share:
        return [[p] for p in todo]
    from stokes_cradle.runners.rig.shared_swing import SWING_FREE

    groups: dict = {}
    for i, values in todo:
        key = tuple((k, repr(v)) for k, v in values.items() if k not in SWING_FREE)
        groups.setdefault(key, []).append((i, values))
    size = min(SWING_CHUNK, max(SWING_PIECE, math.ceil(len(todo) / (4 * max(workers, 1)))))
    return [piece for group in groups.values() for piece in _chunks(group, size)]


def plan_tasks(grid: Grid, done: set[tuple[int, str]], *, settings, run_options: dict, workers: int,
               log_dir: Path | None = None, share_swing: bool = True) -> list[dict]:
    """Tasks for the rows not in ``done``: theory first (fast), then each rig engine;
    with ``log_dir`` every task carries one point and logs it there.  A rig engine's task
    carries one point, or with ``share_swing`` the points that share a swing."""
    context = {"scene": grid.scene, "sweep_id": grid.sweep_id, "axes": ",".join(grid.names), "version": package_version()}
    points = list(grid.points())
    tasks = []
    for engine in grid.engines:
        todo = [(i, v) for i, v in points if (i, engine) not in done]
        if not todo:
            continue
        if engine == "theory" and log_dir is None:
            per = max(1, min(THEORY_CHUNK[grid.scene], math.ceil(len(todo) / (4 * max(workers, 1)))))
            chunks = _chunks(todo, per)
        else:
            chunks = _swing_groups(todo, share_swing and log_dir is None, workers)
        for chunk in chunks:
            tasks.append({"scene": grid.scene, "preset": grid.preset, "fixed": dict(grid.fixed), "base": dict(grid.base), "body": grid.body,
                          "engine": engine,
                          "points": chunk, "settings": settings if engine != "theory" else None,
                          "run_options": run_options if engine != "theory" else {}, "context": context,
                          "log_dir": str(log_dir) if log_dir is not None else None, "share_swing": share_swing})
    return tasks


def _check_executor(executor: str | None, dask: str | None) -> None:
    """Refuse an unknown ``--executor``, or one given with ``--dask``, before any work."""
    from stokes_cradle.runners.sweep.executors import EXECUTORS

    if executor is not None and executor not in EXECUTORS:
        raise UsageError(f"option --executor={executor} is not allowed: one of {', '.join(EXECUTORS)}")
    if executor is not None and dask:
        raise UsageError(f"option --executor={executor} is not allowed with --dask (the Dask cluster runs the points)")


def _progress(total: int, grid: Grid, enabled: bool | None):
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, desc=f"sweep {grid.scene}", unit="pt", file=sys.stderr, disable=not enabled,
                mininterval=0.5, dynamic_ncols=True, smoothing=0.1)


def run_sweep(grid: Grid, out: Path | None = None, *, workers: int | None = None, dask: str | None = None,
              force: bool = False, settings=None, run_options: dict | None = None, progress: bool | None = None,
              log_dir: Path | None = None, share_swing: bool = True, executor: str | None = None,
              frame: bool = True):
    """Compute every row of ``grid`` that ``out`` (and its journal) does not hold yet;
    returns (DataFrame of all the sweep's rows, :class:`SweepReport`).  ``log_dir``: one
    Rerun recording per computed row there (:mod:`stokes_cradle.runners.sweep.tasks`).
    ``share_swing``: a rig engine's points that differ only in mu share their swing
    (:mod:`stokes_cradle.runners.rig.shared_swing`; the same rows); ``executor``: 'inline',
    'pool', 'threads' or None (:func:`stokes_cradle.runners.sweep.executors.make_executor`).
    ``frame=False`` (the command line): the rows are returned as a list of dicts in the
    table's order instead of a DataFrame, and a fresh CSV is written without pandas
    (:mod:`stokes_cradle.runners.sweep.csv_rows`, the same bytes; a Parquet file or a
    resumed sweep still goes through pandas)."""
    from stokes_cradle.runners.sweep.executors import default_workers, make_executor, stop_a_starting_worker

    stop_a_starting_worker()  # before any file is touched: a script without the __main__ guard
    _check_executor(executor, dask)
    kind = executor
    t0 = time.perf_counter()
    run_options = dict(run_options or {})
    before: list[dict] = []
    journal = None
    if out is not None:
        out = Path(out)
        check_output(grid, out, force)
        before = _existing(grid, out, force)
        journal = Journal(out, grid.sweep_id, grid.identity(), force=force)
        seen = {(r["point"], r["engine"]) for r in before}
        before += [r for r in journal.rows if (r["point"], r["engine"]) not in seen]
    done = {(int(r["point"]), str(r["engine"])) for r in before}
    n_workers = default_workers() if workers is None else int(workers)
    if log_dir is not None:
        log_dir = check_log_dir(Path(log_dir))
    tasks = plan_tasks(grid, done, settings=settings, run_options=run_options, workers=n_workers, log_dir=log_dir,
                       share_swing=share_swing)
    report = SweepReport(out, grid.n_rows, rows_before=len(done))
    new: list[dict] = []
    executor = None
    inputs = grid.names + tuple(k for k in grid.fixed if k not in grid.names)
    try:
        if tasks:
            executor = make_executor(workers=workers, dask=dask, engines=grid.engines, n_tasks=len(tasks), kind=kind,
                                     kernel=run_options.get("kernel"))
            report.executor = executor.name + (f" ({executor.workers} workers)" if hasattr(executor, "workers") else "")
            _run_tasks(executor, tasks, grid, journal, new, report, progress)
        else:
            report.executor = "nothing to compute"
    except WorkersCannotStart as exc:
        raise _cannot_start(exc, report, before + new, len(new), journal, t0,
                            to_frame(before + new, inputs, grid.engines) if frame else before + new) from None
    finally:
        if executor is not None:
            executor.close()
        if journal is not None:
            journal.close()
    rows = before + new
    if not frame and not before and (out is None or table_format(out) == "csv"):
        return _rows_out(rows, inputs, grid, out, new, force, journal, report, t0)
    df, report = _frame_out(rows, inputs, grid, out, new, force, journal, report, t0)
    return (df if frame else df.to_dict("records")), report


def _run_tasks(executor, tasks: list[dict], grid: Grid, journal, new: list, report: SweepReport, progress) -> None:
    """Run ``tasks`` on ``executor``: every finished task's rows journaled and added to
    ``new``, its notes taken, the bar moved; a task lost with a worker counted in the report."""
    bar = _progress(sum(len(t["points"]) for t in tasks), grid, progress)
    try:
        for task, rows in executor.run(tasks):
            if isinstance(rows, BaseException):
                report.rows_lost += len(task["points"])
                report.lost_reasons.append(f"{type(rows).__name__}: {rows}")
                bar.update(len(task["points"]))
                continue
            for row in rows:
                report.take_notes(row)
            if journal is not None:
                journal.append(rows)
            new.extend(rows)
            bar.update(len(rows))
    finally:
        bar.close()


def _cannot_start(exc: WorkersCannotStart, report: SweepReport, rows: list, computed: int, journal, t0,
                  frame) -> WorkersCannotStart:
    """The pool's workers never started: the report filled in (every row not there is lost),
    the message told where the finished rows are kept (the journal, kept: OUT is not
    written), the rows that finished handed on as ``frame``."""
    report.rows_computed = computed
    report.rows_lost = report.rows_total - len(rows)
    report.lost_reasons.append(str(exc))
    report.wall_s = time.perf_counter() - t0
    kept = (f"; the {len(rows)} rows finished so far are kept ({report.out} and its journal), and the same sweep "
            "again computes only the rest") if rows and journal is not None else ""
    return WorkersCannotStart(f"{exc}{kept}", report=report, frame=frame)


def _frame_out(rows, inputs, grid: Grid, out: Path | None, new: list, force: bool, journal, report, t0):
    """The end of :func:`run_sweep` with a DataFrame: the table written by
    :func:`write_table`, the journal removed, the report filled in; returns (the
    DataFrame, the report)."""
    df = to_frame(rows, inputs, grid.engines)
    df.attrs["sweep_id"] = grid.sweep_id
    df.attrs["axes"] = list(grid.names)
    df.attrs["scene"] = grid.scene
    if out is not None and (new or not out.exists() or force):
        write_table(df, out)
    if journal is not None and not report.rows_lost:
        journal.remove()
    report.rows_computed = len(new)
    for s in df["status"] if "status" in df.columns else []:
        report.status[s] = report.status.get(s, 0) + 1
    report.wall_s = time.perf_counter() - t0
    return df, report


def _rows_out(rows, inputs, grid: Grid, out: Path | None, new: list, force: bool, journal, report, t0):
    """The end of :func:`run_sweep` without a DataFrame: the CSV written by
    :func:`csv_rows.write_csv`, the journal removed, the report filled in; returns
    (the rows in the table's order, the report)."""
    from stokes_cradle.runners.sweep.csv_rows import ordered, write_csv

    if out is not None and (new or not out.exists() or force):
        write_csv(rows, out, inputs, grid.engines)
    if journal is not None and not report.rows_lost:
        journal.remove()
    report.rows_computed = len(new)
    _, rows = ordered(rows, inputs, grid.engines)
    for r in rows:
        s = r.get("status")
        if s is not None:
            report.status[s] = report.status.get(s, 0) + 1
    report.wall_s = time.perf_counter() - t0
    return rows, report
