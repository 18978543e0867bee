"""Where a sweep's tasks run: in this process, on its threads, a local process pool, or a Dask cluster.

Every executor takes the same tasks (:mod:`stokes_cradle.runners.sweep.tasks`) and yields
``(task, rows)`` as tasks finish, in any order; a task whose worker died yields
``(task, exc)`` (its points are not journaled, so a rerun retries them); a pool whose
workers all died before any of them started raises :class:`WorkersCannotStart` instead
(:func:`start_worker`, :func:`stop_a_starting_worker`: a script without the ``__main__`` guard).

- :class:`InlineExecutor`: one after another in this process (one worker, or one task);
- :class:`PoolExecutor`: ``--workers N`` long-lived worker processes
  (``concurrent.futures.ProcessPoolExecutor``, forkserver start with the run path and the
  sweep's engines preloaded: :func:`tasks.preload_modules`, imported once in the fork server);
  each worker has the engines once (:func:`tasks.warm_up`) and then runs
  task after task, so no point pays for imports; at most 2 N tasks are in flight;
- :class:`ThreadExecutor`: ``--executor threads``, N threads of this process (the
  compiled MuJoCo loop releases the GIL while it steps);
- :class:`DaskExecutor`: ``--dask ADDRESS`` (a running scheduler, e.g. one started by
  dask-jobqueue on Slurm or PBS) or ``--dask local``: a ``distributed.LocalCluster`` of N
  single-threaded worker processes whose scheduler, workers and dashboard listen on
  127.0.0.1 only.  Needs the ``dask`` extra (``pip install distributed``; docs/install.md).
"""
from __future__ import annotations

import os
import sys
from typing import Iterable, Iterator

from stokes_cradle.runners.errors import WorkersCannotStart
from stokes_cradle.runners.process import starting_as_a_worker
from stokes_cradle.runners.sweep.tasks import preload_modules, run_task, warm_up
from stokes_cradle.scenes.params import UsageError

LOOPBACK = "127.0.0.1"


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


class InlineExecutor:
    """Tasks one after another in this process."""

    name = "inline"

    def __init__(self, engines: Iterable[str] = ()):
        self.engines = tuple(engines)

    def run(self, tasks: list[dict]) -> Iterator[tuple[dict, object]]:
        warm_up(self.engines)
        for task in tasks:
            yield task, run_task(task)

    def close(self) -> None:
        pass


class ThreadExecutor:
    """Tasks on ``workers`` threads of this process: no start-up, no pickling.  Only the
    compiled MuJoCo loop steps with the GIL released, so the threads overlap that part of
    a run and take turns on the rest (set-up, the end of the run): on the 2-core machine
    the fastest executor for a MuJoCo sweep, level with the pool verified, and slower than
    the pool for the theory and PyBullet, whose work holds the GIL (docs/sweeps.md,
    docs/benchmarks.md section g)."""

    name = "threads"

    def __init__(self, workers: int, engines: Iterable[str] = ()):
        from concurrent.futures import ThreadPoolExecutor

        self.workers = int(workers)
        self.engines = tuple(engines)
        warm_up(self.engines)
        self._pool = ThreadPoolExecutor(self.workers, thread_name_prefix="cradle-sweep")

    def run(self, tasks: list[dict]) -> Iterator[tuple[dict, object]]:
        from concurrent.futures import as_completed

        futures = {self._pool.submit(run_task, task): task for task in tasks}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


#: what a sweep says when its pool's workers died before any of them started
WORKERS_CANNOT_START = (
    "sweep: the pool's worker processes died before any of them started (the usual cause: a script that runs "
    "the sweep outside `if __name__ == \"__main__\":`, which each worker re-runs as it starts; docs/sweeps.md); "
    "add the guard, or run on threads or inline (executor='threads' or 'inline'; --executor threads|inline)")


#: why a worker re-running its parent's script stops there (:func:`stop_a_starting_worker`)
WORKER_RERUNS_A_SWEEP = (
    "stokes_cradle: this worker process is starting by re-running its parent's script, which runs a sweep at its "
    "top level: put the script's code under `if __name__ == \"__main__\":` (docs/sweeps.md); this worker stops here")


#: what a pool sweep says when its workers could not re-run the main script (read from stdin)
WORKERS_CANNOT_READ_THE_SCRIPT = (
    "sweep: a pool's worker processes cannot start here: each re-runs the main script as it starts, and "
    "{script} is not a file (a script read from standard input); save the script to a file with its code under "
    "`if __name__ == \"__main__\":`, or run on threads or inline (executor='threads' or 'inline'; "
    "--executor threads|inline)")


def unreadable_main_script() -> str | None:
    """The main script's name if pool workers cannot re-run it as they start (read from
    standard input: ``python - < script``, whose ``__file__`` is ``<stdin>``), else None."""
    main = sys.modules.get("__main__")
    script = getattr(main, "__file__", None)
    if getattr(main, "__spec__", None) is None and script is not None and not os.path.isfile(script):
        return str(script)
    return None


def stop_a_starting_worker() -> None:
    """Stop a sweep asked for by a worker that is re-running its parent's script as it
    starts (:func:`~stokes_cradle.runners.process.starting_as_a_worker`: the script lacks
    the ``__main__`` guard): its own pool could never start (Python refuses, with a
    traceback per worker), and a sweep on threads or inline would run the parent's sweep
    again in every worker, on the same output file.  ``SystemExit`` ends the worker quietly (a fork-server worker prints
    nothing; a spawned one prints :data:`WORKER_RERUNS_A_SWEEP`); the parent's pool sees
    its workers die before they started and says why (:data:`WORKERS_CANNOT_START`)."""
    if starting_as_a_worker():
        raise SystemExit(WORKER_RERUNS_A_SWEEP)


def start_worker(started, engines: tuple) -> None:
    """A pool worker's initialiser: the engines imported (:func:`tasks.warm_up`), then
    ``started`` (a shared flag) set, so the sweep can tell workers that never started
    (:data:`WORKERS_CANNOT_START`: stop) from a started one that died (its points lost,
    the others go on)."""
    warm_up(engines)
    started.value = 1


class PoolExecutor:
    """A local pool of ``workers`` long-lived processes.  A worker that dies (killed, out
    of memory) loses the tasks in flight (the pool breaks with them; a new one runs the
    rest); workers that die before any of them started raise :class:`WorkersCannotStart`
    at once, since a new pool would die the same way."""

    name = "pool"

    def __init__(self, workers: int, engines: Iterable[str] = ()):
        self.workers = int(workers)
        self.engines = tuple(engines)
        self._pool = self._new_pool()

    def _new_pool(self):
        """A ``concurrent.futures.ProcessPoolExecutor`` on the fork server (imported here:
        ~13 ms of a command whose sweep runs on threads or inline)."""
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(preload_modules(self.engines))
        self._started = ctx.RawValue("b", 0)
        return ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=start_worker,
                                   initargs=(self._started, self.engines))

    def _submit(self, queue: list, running: dict) -> bool:
        """Up to 2 ``workers`` tasks in flight; False if the pool is broken."""
        from concurrent.futures.process import BrokenProcessPool

        while queue and len(running) < 2 * self.workers:
            try:
                running[self._pool.submit(run_task, queue[-1])] = queue[-1]
            except BrokenProcessPool:  # it broke since the last wait
                return False
            queue.pop()
        return True

    def run(self, tasks: list[dict]) -> Iterator[tuple[dict, object]]:
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        queue = list(reversed(tasks))
        running: dict = {}
        while queue or running:
            broken = not self._submit(queue, running)
            done, _ = wait(running, return_when=FIRST_COMPLETED) if running else (set(), set())
            died = []
            for fut in done:
                task = running.pop(fut)
                try:
                    rows = fut.result()
                except BrokenProcessPool as exc:
                    died.append((task, exc))
                    continue
                yield task, rows
            if died or broken:
                yield from self._restart(died, running)

    def _restart(self, died: list, running: dict) -> Iterator[tuple[dict, object]]:
        """After the pool broke: stop if its workers never started; else the tasks it held
        are lost (yielded with their error) and a new pool runs the rest."""
        if not self._started.value:
            raise WorkersCannotStart(WORKERS_CANNOT_START)
        yield from died
        for task in running.values():
            yield task, RuntimeError("a worker process died while running this task")
        running.clear()
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    """Tasks on a Dask cluster: ``address`` of a running scheduler, or 'local'."""

    def __init__(self, address: str, workers: int, engines: Iterable[str] = ()):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise UsageError("option --dask needs Dask's distributed scheduler: pip install distributed (the dask extra, docs/install.md)") from None
        self.cluster = None
        if address == "local":
            import logging

            self.cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, host=LOOPBACK,
                                        dashboard_address=f"{LOOPBACK}:0", worker_dashboard_address=None,
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout=30)
            except (OSError, TimeoutError, ValueError) as exc:
                raise UsageError(f"option --dask {address}: cannot reach a Dask scheduler there ({exc})") from None
        self.client.run(warm_up, tuple(engines))
        self.engines = tuple(engines)

    @property
    def name(self) -> str:
        n = len(self.client.scheduler_info().get("workers", {}))
        dash = f", dashboard {self.dashboard}" if self.dashboard else ""
        return f"dask ({'LocalCluster ' if self.cluster else ''}{self.address}, {n} workers{dash})"

    @property
    def address(self) -> str:
        return self.client.scheduler.address

    @property
    def dashboard(self) -> str | None:
        """The dashboard's address, if one runs (it needs bokeh)."""
        try:
            info = self.client.scheduler_info().get("services", {})
        except Exception:  # noqa: BLE001
            return None
        return f"{self.address.split('://')[-1].rsplit(':', 1)[0]}:{info['dashboard']}" if "dashboard" in info else None

    def run(self, tasks: list[dict]) -> Iterator[tuple[dict, object]]:
        from distributed import as_completed

        n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        queue = list(reversed(tasks))
        running = {}
        first = []
        while queue and len(first) < 2 * n_workers:
            task = queue.pop()
            fut = self.client.submit(run_task, task, pure=False)
            running[fut.key] = task
            first.append(fut)
        pending = as_completed(first)
        for fut in pending:
            task = running.pop(fut.key)
            try:
                yield task, fut.result()
            except Exception as exc:  # noqa: BLE001 - a killed worker (KilledWorker), a lost connection
                yield task, exc
            fut.release()
            if queue:
                nxt = queue.pop()
                nf = self.client.submit(run_task, nxt, pure=False)
                running[nf.key] = nxt
                pending.add(nf)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


#: the ``--executor`` choices on one machine (Dask: ``--dask``)
EXECUTORS = ("inline", "pool", "threads")


def steps_without_the_gil(engines: Iterable[str], kernel: str | None = None) -> bool:
    """Whether every engine of a sweep steps its runs with Python's GIL released: MuJoCo
    through the compiled loop (``kernel`` not 'python' and the compiled driver usable), whose
    C stepping is most of a point; threads then overlap that part, with no pool to start and
    nothing to pickle (docs/sweeps.md: the fastest executor for such a sweep on two cores)."""
    engines = tuple(engines)
    if kernel == "python" or not engines or any(e != "mujoco" for e in engines):
        return False
    from stokes_cradle.runners.engines.native.loader import mujoco_status

    return mujoco_status()[0]


def make_executor(*, workers: int | None, dask: str | None, engines: Iterable[str], n_tasks: int,
                  kind: str | None = None, kernel: str | None = None):
    """The executor a sweep asks for: Dask if ``dask`` is given; else ``kind`` ('inline',
    'pool', 'threads'); by default in-process when one worker or one task would do, else
    ``workers`` threads for a sweep whose engines all step without the GIL
    (:func:`steps_without_the_gil`, with the runs' ``kernel``) or for a main script read
    from standard input (:func:`unreadable_main_script`: pool workers cannot start from
    it; asked for, the pool raises :class:`WorkersCannotStart` at once), else a pool of
    ``workers`` processes (default: the cores this process may use)."""
    if workers is not None and int(workers) < 1:
        raise UsageError(f"option --workers={workers} is not allowed: a whole number >= 1")
    if kind is not None and kind not in EXECUTORS:
        raise UsageError(f"option --executor={kind} is not allowed: one of {', '.join(EXECUTORS)}")
    n = default_workers() if workers is None else int(workers)
    if dask:
        if kind is not None:
            raise UsageError(f"option --executor={kind} is not allowed with --dask (Dask runs the tasks)")
        return DaskExecutor(dask, n, engines)
    if kind == "inline" or (kind is None and (n == 1 or n_tasks <= 1)):
        return InlineExecutor(engines)
    script = unreadable_main_script()
    if kind == "pool" and script is not None:  # its workers would die with a traceback each
        raise WorkersCannotStart(WORKERS_CANNOT_READ_THE_SCRIPT.format(script=script))
    if kind == "threads" or (kind is None and (steps_without_the_gil(engines, kernel) or script is not None)):
        return ThreadExecutor(min(n, max(n_tasks, 1)), engines)
    return PoolExecutor(min(n, max(n_tasks, 1)), engines)
