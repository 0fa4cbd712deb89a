"""Where a campaign's recordings are diagnosed: this process, local processes
(:class:`concurrent.futures.ProcessPoolExecutor`) or a Dask distributed cluster.

Every runner calls :func:`augerviz.diagnostics.campaign.campaign_row` with a file path and the
:class:`~augerviz.diagnostics.campaign.CampaignSettings` (both picklable: no open file crosses
a process), and yields ``(index, row)`` as the rows complete. Closing the generator (the
command stopped, Ctrl-C) stops the work: the local workers see a shared event at their next
2-s chunk and end their recording there; the Dask tasks not yet finished are cancelled.
"""

from __future__ import annotations

import signal
from collections.abc import Generator, Sequence
from typing import Any

from augerviz.diagnostics.campaign import CampaignRow, CampaignSettings, campaign_row
from augerviz.errors import InputError

__all__ = ["run_dask", "run_local"]

#: A worker process's stop event (``"stop"``), set by the parent to stop the campaign.
_WORKER: dict[str, Any] = {}


class _Stopped(KeyboardInterrupt):
    """Raised in a worker when the parent stopped the campaign (not an error row)."""


def _init_worker(stop: Any) -> None:
    _WORKER["stop"] = stop
    # The parent handles Ctrl-C for the whole campaign and tells the workers through `stop`.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _check_stop(_: float) -> None:
    stop = _WORKER.get("stop")
    if stop is not None and stop.is_set():
        raise _Stopped


def _worker_row(path: str, settings: CampaignSettings) -> CampaignRow:
    return campaign_row(path, settings, progress=_check_stop)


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

    for module in ("augerviz.diagnostics.pipeline", "augerviz.recording.source"):
        importlib.import_module(module)  # loaded once here, shared by the forks

    # fork: a worker starts with this process's modules and loaded networks (a spawned one
    # imports numpy, scipy, h5py and loads the networks again, seconds each). Only from a
    # single-threaded parent: a fork copies no thread, and a lock another thread held stays
    # locked in the child.
    fork = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    context = multiprocessing.get_context("fork" if fork else "spawn")
    stop = context.Event()
    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=context, initializer=_init_worker, initargs=(stop,)
    )
    try:
        futures = {pool.submit(_worker_row, path, settings): i for i, path in enumerate(paths)}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)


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
        futures = [
            client.submit(campaign_row, path, settings, key=f"campaign-{i}-{path}", pure=False)
            for i, path in enumerate(paths)
        ]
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
