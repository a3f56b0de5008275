"""The executor: every task of any kind, on Dask, into one store.

One `Executor` runs state points of every kind (`foamshear.workflow.tasks.KINDS`): the packings
they need first (made once, shared), then the points, longest first, each writing its own record
atomically.  Points already complete in the store are skipped; a point that raises is recorded
with its ``error.json`` and reported while the others go on.  Only plain parameters travel to the
workers (`foamshear.workflow.tasks.run_task`); they return small dicts.

Where the tasks run (always Dask futures, one code path):

* ``executor="dask"`` (default): a new ``LocalCluster`` of ``n_workers`` single-threaded worker
  processes (default: the cores this process may use; the numba cache shared through
  ``NUMBA_CACHE_DIR``), or, with ``scheduler="tcp://host:port"``, the workers of a running
  scheduler (started by hand, by dask-jobqueue on a batch system, ...).  The store must then be
  on a file system every worker shares.
* ``executor="local"``: an in-process cluster with one worker thread, so the tasks run one after
  the other in this process (tests, debugging, machines where processes cannot be spawned).

A worker that dies (killed, out of memory) loses its running task; the scheduler gives it to
another worker, and a task that kills workers repeatedly is recorded as failed ("worker
failure").  Records are written by rename, so a killed writer leaves nothing but a temporary
directory, which the next run clears.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal

from foamshear._kernels._cache import cache_base
from foamshear.workflow.store import Store
from foamshear.workflow.tasks import (
    STOPPING,
    StatePoint,
    error_info,
    estimate_cost,
    now,
    run_task,
)

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["EXECUTORS", "Executor", "ExecutorName", "ProgressCallback", "RunResult", "run_tasks"]

ExecutorName = Literal["dask", "local"]
#: The allowed values of ``executor``.
EXECUTORS: tuple[ExecutorName, ...] = ("dask", "local")

#: Progress callback: ``progress(done, total, result)`` after each point run now.
ProgressCallback = Callable[[int, int, dict[str, Any]], None]

#: Dask priority of the packing tasks: above any point's cost.
_PACKING_PRIORITY = 2**62


@dataclass
class RunResult:
    """What `Executor.run` did.

    Attributes
    ----------
    store : Store
    points : list of StatePoint
        Every point asked for.
    results : list of dict
        One per point that was run now (the task results: key, status, error, timings).
    skipped : list of str
        Keys of the points that were already complete (or failed, without retry).
    packing_results : list of dict
        Results of the packings made for the points (not themselves asked for).
    wall_time_s : float
        Wall time of the run (s).
    executor : str
        "dask" or "local".
    n_workers : int
        Workers that ran the tasks.
    """

    store: Store
    points: list[StatePoint]
    results: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    packing_results: list[dict[str, Any]] = field(default_factory=list)
    wall_time_s: float = 0.0
    executor: str = "dask"
    n_workers: int = 1

    @property
    def failed(self) -> list[dict[str, Any]]:
        """Results of the points that failed (each with its one-line ``error``)."""
        return [r for r in self.results if r["status"] == "failed"]

    @property
    def completed(self) -> list[dict[str, Any]]:
        """Results of the points completed by this call."""
        return [r for r in self.results if r["status"] == "complete"]

    def dataset(self) -> xr.Dataset:
        """`foamshear.workflow.collect.collect` of the points."""
        from foamshear.workflow.collect import collect

        return collect(self.points, self.store)


@contextmanager
def _children_ignore_sigint() -> Iterator[None]:
    """Processes started inside inherit SIGINT ignored.

    Ctrl-C in a terminal reaches the whole process group; the workers of a LocalCluster are this
    process's to stop (it closes the cluster), so they must not die of it with a traceback each.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class Executor:
    """Runs state points of any kind on Dask (see the module docstring).

    Parameters
    ----------
    executor : {"dask", "local"}
        "dask": a ``LocalCluster`` of worker processes, or the scheduler at ``scheduler``;
        "local": one worker thread in this process.
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``"tcp://10.0.0.1:8786"`` (needs "dask").
    n_workers : int, optional
        Worker processes of the LocalCluster (default: the cores this process may use; "local"
        always has one worker thread).

    Notes
    -----
    The cluster starts at the first `run` that has something to do and is closed by `close`
    (or at the end of a ``with`` block), so that several runs share it.

    Examples
    --------
    >>> with Executor("local") as ex:  # doctest: +SKIP
    ...     result = ex.run(points, "store")
    """

    def __init__(
        self,
        executor: ExecutorName = "dask",
        scheduler: str | None = None,
        n_workers: int | None = None,
    ) -> None:
        if executor not in EXECUTORS:
            raise ValueError(f"executor={executor!r} is not known; allowed: {', '.join(EXECUTORS)}")
        if n_workers is not None and int(n_workers) < 1:
            raise ValueError(f"n_workers={n_workers} must be >= 1")
        if scheduler is not None and executor != "dask":
            raise ValueError("scheduler= needs executor='dask'")
        self.executor: ExecutorName = executor
        self.scheduler = scheduler
        self.requested_workers = None if n_workers is None else int(n_workers)
        self._client: Any = None
        self._cluster: Any = None

    def __repr__(self) -> str:
        where = self.scheduler or ("in-process" if self.executor == "local" else "LocalCluster")
        return f"Executor({self.executor!r}, {where})"

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect from the scheduler and stop a cluster this executor started.

        Dask's own messages while it shuts down (a task cancelled by Ctrl-C, a heartbeat that
        finds the scheduler gone) are not shown: the store already says what is complete.
        """
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if client is None and cluster is None:
            return
        STOPPING.set()  # in-process tasks broken by the shutdown leave their points missing
        logger = logging.getLogger("distributed")
        level = logger.level
        logger.setLevel(logging.CRITICAL)
        try:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        finally:
            logger.setLevel(level)

    @property
    def planned_workers(self) -> int:
        """Workers a LocalCluster would start (1 for "local"; unknown for a scheduler: 0)."""
        if self.executor == "local":
            return 1
        if self.scheduler is not None:
            return 0
        return self.requested_workers or len(os.sched_getaffinity(0))

    def _connect(self, store: Store) -> Any:
        if self._client is not None:
            return self._client
        from dask.distributed import Client, LocalCluster

        if self.scheduler is not None:
            self._client = Client(self.scheduler, timeout="30s")
        elif self.executor == "local":
            self._cluster = LocalCluster(
                n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
            )
            self._client = Client(self._cluster)
        else:
            # the workers compile into this process's cache (`_kernels._cache.cache_base`)
            cache = os.environ.get("NUMBA_CACHE_DIR") or str(cache_base())
            os.environ.setdefault("NUMBA_CACHE_DIR", cache)
            # the cores shared out: a large run's threaded kernels get cores / workers threads
            kernel_threads = str(max(1, len(os.sched_getaffinity(0)) // self.planned_workers))
            with _children_ignore_sigint():
                self._cluster = LocalCluster(
                    n_workers=self.planned_workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # any free port: no clash with other clusters
                    env={
                        "NUMBA_CACHE_DIR": cache,
                        "NUMBA_NUM_THREADS": kernel_threads,
                        "OMP_NUM_THREADS": "1",
                        "MKL_NUM_THREADS": "1",
                        # one BLAS thread: OpenBLAS's own threads made a loaded machine's
                        # linear scans 40 times slower
                        "OPENBLAS_NUM_THREADS": "1",
                    },
                )
            self._client = Client(self._cluster)
        return self._client

    def run(
        self,
        points: Sequence[StatePoint],
        store: Store | str | os.PathLike[str],
        retry_failed: bool = True,
        progress: ProgressCallback | None = None,
    ) -> RunResult:
        """Run every point that is not complete in the store (its packing first).

        Parameters
        ----------
        points : sequence of StatePoint
            Points of any kind (`foamshear.workflow.spec.expand` of a specification).
        store : Store or path
            Created if it does not exist.
        retry_failed : bool
            Run again the points whose record holds an ``error.json`` (default True).
        progress : callable, optional
            ``progress(done, total, result)`` after every point run now.

        Returns
        -------
        RunResult
        """
        t0 = time.perf_counter()
        STOPPING.clear()
        if not isinstance(store, Store):
            store = Store(store)
        points = list(points)
        store.clean_tmp()
        todo: list[StatePoint] = []
        skipped: list[str] = []
        for p in points:
            st = store.status(p.key, p.kind.folder)
            if st == "complete" or (st == "failed" and not retry_failed):
                skipped.append(p.key)
            else:
                todo.append(p)
        todo.sort(key=estimate_cost, reverse=True)  # longest first: a shorter makespan
        asked = {p.key: p for p in todo if p.protocol == "packing"}
        needed: dict[str, StatePoint] = {}
        for p in todo:
            if p.kind.needs_packing and p.packing_key not in asked:
                if store.status(p.packing_key, "packings") != "complete":
                    needed.setdefault(p.packing_key, p.packing_point())
        result = RunResult(store=store, points=points, skipped=skipped, executor=self.executor)
        if todo:
            self._submit(result, todo, asked, needed, progress)
        result.wall_time_s = time.perf_counter() - t0
        return result

    def _submit(
        self,
        result: RunResult,
        todo: list[StatePoint],
        asked: dict[str, StatePoint],
        needed: dict[str, StatePoint],
        progress: ProgressCallback | None,
    ) -> None:
        from dask.distributed import as_completed

        store = result.store
        client = self._connect(store)
        workers = len(client.scheduler_info().get("workers", {}))
        result.n_workers = workers or self.planned_workers or 1
        root = str(store.root.resolve())
        pfuts = {
            k: client.submit(
                run_task,
                root,
                p.params(),
                key=f"packing-{k}",
                pure=False,
                priority=_PACKING_PRIORITY,
            )
            for k, p in {**needed, **asked}.items()
        }
        futures = {}
        for p in todo:
            if p.protocol == "packing":
                fut = pfuts[p.key]
            else:
                fut = client.submit(
                    run_task,
                    root,
                    p.params(),
                    pfuts.get(p.packing_key),
                    key=f"{p.protocol}-{p.key}",
                    pure=False,
                    priority=int(estimate_cost(p)),
                )
            futures[fut.key] = (fut, p)
        done = 0
        for fut in as_completed([f for f, _ in futures.values()]):
            p = futures[fut.key][1]
            try:
                r = fut.result()
            except Exception as exc:  # the worker died (killed, out of memory): record it here
                info = error_info(exc, now())
                info["error"] = f"worker failure: {info['error']}"
                store.write_error(p.key, p.record_params(), info, kind=p.kind.folder)
                r = {"key": p.key, "status": "failed", "error": info["error"]}
            result.results.append(r)
            done += 1
            if progress is not None:
                progress(done, len(todo), r)
        for k, f in pfuts.items():
            if k in asked:
                continue
            try:
                result.packing_results.append(f.result())
            except Exception as exc:
                result.packing_results.append({"key": k, "status": "failed", "error": str(exc)})


def run_tasks(
    points: Sequence[StatePoint],
    store: Store | str | os.PathLike[str],
    executor: ExecutorName = "dask",
    scheduler: str | None = None,
    n_workers: int | None = None,
    retry_failed: bool = True,
    progress: ProgressCallback | None = None,
) -> RunResult:
    """`Executor.run` on an executor made for this call (and closed after it).

    Parameters are those of `Executor` and `Executor.run`.
    """
    with Executor(executor, scheduler=scheduler, n_workers=n_workers) as ex:
        return ex.run(points, store, retry_failed=retry_failed, progress=progress)
