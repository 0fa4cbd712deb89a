"""The plots' background worker: the latest submitted job only, once a slider drag settles.

:class:`~augerviz.explorer.plots.PlotPanel` runs its sweeps (:mod:`augerviz.explorer.sweeps`)
off the GUI thread through a :class:`LatestOnlyWorker`, so a slider drag never waits for a
plot.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

__all__ = ["LatestOnlyWorker"]


class LatestOnlyWorker:
    """One background thread running the most recently submitted job, ``delay`` seconds
    after the last submission (older pending jobs are dropped): plots follow a slider drag
    once it settles, without queueing up or competing with the drag for the interpreter."""

    def __init__(self, name: str = "augerviz-plots", delay_s: float = 0.12) -> None:
        self._cv = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._due = 0.0
        self._delay = delay_s
        self._busy = False
        self._closed = False
        self.errors: list[BaseException] = []
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        with self._cv:
            self._job = job
            self._due = time.monotonic() + self._delay
            self._cv.notify_all()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Wait until no job is pending or running."""
        with self._cv:
            return self._cv.wait_for(lambda: self._job is None and not self._busy, timeout)

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._job = None
            self._cv.notify_all()
        self._thread.join(timeout=5.0)

    def _take(self) -> Callable[[], None] | None:
        """The next job once it is due (``None``: closed)."""
        with self._cv:
            while True:
                self._cv.wait_for(lambda: self._job is not None or self._closed)
                if self._closed:
                    return None
                wait = self._due - time.monotonic()
                if wait <= 0:
                    job, self._job, self._busy = self._job, None, True
                    return job
                self._cv.wait(wait)  # a newer submission pushes the due time

    def _run(self) -> None:
        while (job := self._take()) is not None:
            try:
                job()
            except Exception as exc:  # keep the worker alive; surfaced to tests via .errors
                self.errors.append(exc)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()
