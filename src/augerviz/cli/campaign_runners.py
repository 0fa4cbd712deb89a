"""Where a campaign's recordings are diagnosed: this process, local processes
(:class:`concurrent.futures.ProcessPoolExecutor`) or a Dask distributed cluster.

Every runner calls :func:`augerviz.diagnostics.campaign.campaign_row` with a file path and the
:class:`~augerviz.diagnostics.campaign.CampaignSettings` (both picklable: no open file crosses
a process), and yields ``(index, row)`` as the rows complete. Closing the generator (the
command stopped, Ctrl-C) stops the work: the local workers see a shared event at their next
2-s chunk and end their recording there; the Dask tasks not yet finished are cancelled.

The parallel runners hand out the recordings longest first (:func:`longest_first`, by file
size: a recording's samples are most of its file), so that the last recording started is a
short one and the workers finish together (LPT scheduling); the rows still come back under
their input index. Each local worker runs its numerical libraries on one thread
(:func:`one_thread_each`): the workers are the parallelism, and a BLAS or OpenMP pool per
worker only oversubscribes the cores.

Before the diagnoses, a first parallel pass solves the depth nodes the campaign will visit
once each (:mod:`augerviz.diagnostics.campaign_nodes`): the workers name each recording's
nodes, then solve the campaign's nodes, split between them. The local runner installs the
tables in the command's caches and forks the diagnosing workers after (they share them
copy-on-write); the Dask runner scatters them to every worker, where each task installs them.
Without it, every worker solves the nodes of the depths it sees, and the nodes two workers
both visit (every recording starts near the surface) are solved twice.
"""

from __future__ import annotations

import gc
import os
import signal
from collections.abc import Generator, Sequence
from typing import Any

from augerviz.diagnostics.campaign import CampaignRow, CampaignSettings, campaign_row
from augerviz.diagnostics.campaign_nodes import (
    CampaignNodes,
    NodeTables,
    recording_nodes,
    solve_nodes,
)
from augerviz.errors import InputError

__all__ = ["THREAD_VARIABLES", "longest_first", "one_thread_each", "run_dask", "run_local"]

#: The environment variables that size the BLAS and OpenMP thread pools numpy and scipy use.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

#: A worker process's stop event (``"stop"``), set by the parent to stop the campaign.
_WORKER: dict[str, Any] = {}


class _Stopped(KeyboardInterrupt):
    """Raised in a worker when the parent stopped the campaign (not an error row)."""


def longest_first(paths: Sequence[str]) -> list[int]:
    """The indices of ``paths`` by decreasing file size (ties, and files that cannot be
    read, which give error rows at once, in input order)."""

    def size(i: int) -> int:
        try:
            return os.path.getsize(paths[i])
        except OSError:
            return 0

    return sorted(range(len(paths)), key=lambda i: (-size(i), i))


def one_thread_each() -> None:
    """Size this process's BLAS and OpenMP pools to one thread: the environment for what it
    loads from now on (a spawned worker, before numpy) and, where ``threadpoolctl`` is
    installed, the pools already loaded (a forked worker inherits the parent's numpy)."""
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    _WORKER["threads"] = threadpool_limits(limits=1)  # kept: the limit lasts while it lives


def _restore(saved: dict[str, str | None]) -> None:
    for name, value in saved.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def _init_worker(stop: Any, tables: NodeTables | None) -> None:
    one_thread_each()
    _WORKER["stop"] = stop
    if tables is not None:
        tables.install()
    # The parent handles Ctrl-C for the whole campaign and tells the workers through `stop`.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _check_stop(_: float) -> None:
    stop = _WORKER.get("stop")
    if stop is not None and stop.is_set():
        raise _Stopped


def _worker_row(path: str, settings: CampaignSettings) -> CampaignRow:
    return campaign_row(path, settings, progress=_check_stop)


def _installed_row(path: str, settings: CampaignSettings, tables: NodeTables) -> CampaignRow:
    tables.install()  # a dictionary update: cheap on every task
    return campaign_row(path, settings)


def _shares(found: Sequence[CampaignNodes], workers: int) -> list[CampaignNodes]:
    """The campaign's nodes, each once, in shares for ``workers`` (several each: a worker
    that ends its share early takes the next)."""
    everything = CampaignNodes()
    for nodes in found:
        everything = everything | nodes
    return everything.split(4 * workers)


def run_local(
    paths: Sequence[str], settings: CampaignSettings, jobs: int
) -> Generator[tuple[int, CampaignRow]]:
    """The rows of ``paths`` on ``jobs`` processes (``jobs == 1``: in this process)."""
    if jobs == 1:
        for i, path in enumerate(paths):
            yield i, campaign_row(path, settings)
        return
    import importlib
    import multiprocessing
    import threading
    from concurrent.futures import ProcessPoolExecutor, as_completed

    for module in (
        "augerviz.diagnostics.pipeline",
        "augerviz.diagnostics.scorecard",
        "augerviz.recording.source",
    ):
        importlib.import_module(module)  # loaded once here, shared by the forks

    # fork: a worker starts with this process's modules and loaded networks (a spawned one
    # imports numpy, scipy, h5py and loads the networks again, seconds each). Only from a
    # single-threaded parent: a fork copies no thread, and a lock another thread held stays
    # locked in the child.
    fork = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    context = multiprocessing.get_context("fork" if fork else "spawn")
    stop = context.Event()
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    for name in THREAD_VARIABLES:  # a spawned worker reads them before it imports numpy
        os.environ[name] = "1"

    def pool_of(initargs: tuple[Any, ...]) -> ProcessPoolExecutor:
        # A forked worker's collections would write the header of every object it inherited,
        # copying the pages they sit on: the command's objects are frozen out of them.
        gc.freeze()
        return ProcessPoolExecutor(
            max_workers=jobs, mp_context=context, initializer=_init_worker, initargs=initargs
        )

    pool = pool_of((stop, None))
    try:
        # First pass: the nodes, solved once and split between the workers.
        found = list(pool.map(recording_nodes, paths, [settings] * len(paths)))
        tables = NodeTables()
        for solved in pool.map(solve_nodes, _shares(found, jobs)):
            tables = tables | solved
        pool.shutdown(wait=True)
        # Forked after the install, the workers share the tables; spawned ones get them once.
        tables.install()
        pool = pool_of((stop, None if fork else tables))
        # Submitted longest first: the pool's queue hands them out in this order.
        futures = {pool.submit(_worker_row, paths[i], settings): i for i in longest_first(paths)}
        _restore(saved)
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        _restore(saved)
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)
        gc.unfreeze()


def run_dask(
    paths: Sequence[str], settings: CampaignSettings, address: str
) -> Generator[tuple[int, CampaignRow]]:
    """The rows of ``paths`` on the Dask distributed scheduler at ``address``
    (``tcp://HOST:PORT``); the workers must see the same paths."""
    try:
        import distributed
    except ImportError:
        raise InputError(
            "--scheduler needs Dask distributed (pip install 'augerviz[dask]')"
        ) from None
    try:
        connect: Any = distributed.Client
        client: Any = connect(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({exc})") from None
    futures: list[Any] = []
    try:
        # First pass: the nodes, solved once, split between the workers, then on every worker.
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        futures = client.map(recording_nodes, paths, settings=settings, pure=False)
        found = client.gather(futures)
        futures = client.map(solve_nodes, _shares(found, workers), pure=False)
        tables = NodeTables()
        for solved in client.gather(futures):
            tables = tables | solved
        shared = client.scatter(tables, broadcast=True)
        order = longest_first(paths)
        futures = [None] * len(paths)
        for rank, i in enumerate(order):  # the longest first: Dask runs higher priority first
            futures[i] = client.submit(
                _installed_row,
                paths[i],
                settings,
                shared,
                key=f"campaign-{i}-{paths[i]}",
                pure=False,
                priority=len(paths) - rank,
            )
        index = {future.key: i for i, future in enumerate(futures)}
        completed: Any = distributed.as_completed
        with client.as_current():  # as_completed collects through the current client
            for future in completed(futures):
                i = index[future.key]
                try:
                    row = future.result()
                except Exception as exc:  # a worker lost, or a task that raised anyway
                    row = CampaignRow(paths[i], error=f"{type(exc).__name__}: {exc}")
                yield i, row
    finally:
        client.cancel(futures)
        client.close()
