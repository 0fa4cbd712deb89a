"""The explorer's *Live* mode: Replay pinned to the newest data of a growing recording.

A recording not marked complete (being written by ``augerviz simulate --realtime`` or an
acquisition using :class:`~augerviz.recording.live.LiveRecordingWriter`, picked in Replay or
given to ``augerviz serve --follow``) is played from a
:class:`~augerviz.recording.follower.FollowSource` instead of a
:class:`~augerviz.recording.source.RecordingSource`: it starts two analysis windows before
the newest sample and plays at the top speed, so each chunk is fed as soon as it is in the
file — the timeline, the spectrum and the tube colours update as windows complete. Every
browser has its own follower (its own SWMR reader), so several may watch one file.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.follower import FollowSource
from augerviz.recording.reader import RecordingInfo
from augerviz.signals.analysis import DEFAULT_WINDOW_S

__all__ = ["LIVE_LEAD_WINDOWS", "LIVE_SPEED", "LiveStream", "live_start_s"]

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
