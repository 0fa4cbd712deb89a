"""The explorer's *Live* mode: Replay of a growing recording, every decision from its start.

A recording not marked complete (being written by ``augerviz simulate --realtime`` or an
acquisition using :class:`~augerviz.recording.live.LiveRecordingWriter`, picked in Replay or
given to ``augerviz serve --follow``, which waits for the file to appear) is played from a
:class:`~augerviz.recording.follower.FollowSource` instead of a
:class:`~augerviz.recording.source.RecordingSource`: from the file's start, each chunk fed as
soon as it is in the file (an unpaced player), so the page catches up with what was written
before it opened and then keeps pace — every decision ``augerviz diagnose`` gives on the
finished file reaches the timeline and the counts, whatever the browser's pace (the
timeline is a log the page redraws from, not a latest value). The truth is re-read as the
file grows (:class:`LiveTruth`), and the title, the duration and the truth marks are taken
from the finished file once the writer closes it. Every browser has its own follower (its own
SWMR reader), so several may watch one file. :func:`live_start_s` is where a view pinned to
the newest data would start (two analysis windows before it).
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.errors import InputError
from augerviz.recording.follower import FollowSource
from augerviz.recording.reader import Recording, RecordingInfo
from augerviz.recording.truth import Truth
from augerviz.signals.analysis import DEFAULT_WINDOW_S

__all__ = ["LIVE_LEAD_WINDOWS", "LIVE_SPEED", "LiveStream", "LiveTruth", "live_start_s"]

#: Analysis windows of data before the newest sample where a live view starts (the first
#: window's signal diagnosis comes right away, the second one live).
LIVE_LEAD_WINDOWS = 2
#: Replay speed of a live view: far above real time, so no chunk waits for the clock.
LIVE_SPEED = 100.0
#: A live view whose file stops growing this long ends (its writer died).
LIVE_IDLE_TIMEOUT_S = 60.0


def live_start_s(info: RecordingInfo, newest_s: float | None = None) -> float:
    """Where a live view of ``info``'s file starts: ``LIVE_LEAD_WINDOWS`` windows before
    ``newest_s`` (default: the file's end), on a whole 2 s chunk, not before the start."""
    newest = info.end_time_s if newest_s is None else newest_s
    lead = newest - info.start_time_s - LIVE_LEAD_WINDOWS * DEFAULT_WINDOW_S
    return info.start_time_s + max(0.0, 2.0 * math.floor(lead / 2.0))


class LiveStream:
    """One browser's live view: a follower of the file from ``start_s`` and its pipeline."""

    def __init__(self, path: Path, start_s: float, networks: Any) -> None:
        self.cancel = threading.Event()
        self.source = FollowSource(
            path, start_s=start_s, idle_timeout_s=LIVE_IDLE_TIMEOUT_S, cancel=self.cancel
        )
        self.source.wait()
        self.pipeline = Pipeline.for_source(self.source, networks=networks)

    def stream(self) -> tuple[Any, Pipeline]:
        return self.source.chunks(), self.pipeline

    def close(self) -> None:
        self.cancel.set()

    def status(self, position_s: float) -> str:
        """``live · 1.2 s behind the newest sample (t = 123.4 s written)``, or how it ended."""
        src = self.source
        newest = src.newest_time_s
        if src.complete or src.closed:
            return f"live recording finished at {newest:.1f} s"
        if src.stale:
            return f"live recording stopped growing at {newest:.1f} s (its writer died?)"
        behind = max(0.0, newest - position_s)
        return f"live · {behind:.1f} s behind the newest sample ({newest:.1f} s written)"


class LiveTruth:
    """The truth of a growing recording (a synthetic one writes its truth as it goes), as
    ``at(t)`` → ``(condition, severity)`` or ``None``: re-read from the file when asked about
    a time past the last row read, at most every ``reload_s`` of wall time."""

    def __init__(self, path: Path, truth: Truth | None, reload_s: float = 5.0) -> None:
        self.path = path
        self.truth = truth
        self._reload_s = reload_s
        self._loaded_at = time.monotonic()
        self._lock = threading.Lock()

    def reload(self) -> Truth | None:
        """Read the file's truth again (the old one stays if the file cannot be read)."""
        try:
            with Recording.open(self.path) as recording:
                truth = recording.truth
        except InputError:
            truth = self.truth
        with self._lock:
            self.truth, self._loaded_at = truth, time.monotonic()
        return truth

    def __call__(self, time_s: float) -> tuple[str, float] | None:
        with self._lock:
            truth, due = self.truth, time.monotonic() - self._loaded_at >= self._reload_s
        stale = truth is None or len(truth) == 0 or time_s > float(truth.time_s[-1])
        if stale and due:
            truth = self.reload()
        state = None if truth is None else truth.at(time_s)
        return None if state is None else (state.condition, state.severity)
