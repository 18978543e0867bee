"""Where a sweep's tasks run: in this process, on its threads, a local process pool, or a Dask cluster.

Every executor takes the same tasks (:mod:`stokes_cradle.runners.sweep.tasks`) and yields
``(task, rows)`` as tasks finish, in any order; a task whose worker died yields
``(task, exc)`` (its points are not journaled, so a rerun retries them).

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

import logging
import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Iterable, Iterator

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


class PoolExecutor:
    """A local pool of ``workers`` long-lived processes."""

    name = "pool"

    def __init__(self, workers: int, engines: Iterable[str] = ()):
        self.workers = int(workers)
        self.engines = tuple(engines)
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(preload_modules(self.engines))
        return ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=warm_up, initargs=(self.engines,))

    def run(self, tasks: list[dict]) -> Iterator[tuple[dict, object]]:
        from concurrent.futures.process import BrokenProcessPool

        queue = list(reversed(tasks))
        running: dict = {}
        while queue or running:
            while queue and len(running) < 2 * self.workers:
                task = queue.pop()
                running[self._pool.submit(run_task, task)] = task
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = False
            for fut in done:
                task = running.pop(fut)
                try:
                    yield task, fut.result()
                except BrokenProcessPool as exc:
                    broken = True
                    yield task, exc
            if broken:  # a worker died (e.g. killed): the pool is gone, with its other tasks
                for fut, task in list(running.items()):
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
    (:func:`steps_without_the_gil`, with the runs' ``kernel``), else a pool of ``workers``
    processes (default: the cores this process may use)."""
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
    if kind == "threads" or (kind is None and steps_without_the_gil(engines, kernel)):
        return ThreadExecutor(min(n, max(n_tasks, 1)), engines)
    return PoolExecutor(min(n, max(n_tasks, 1)), engines)
