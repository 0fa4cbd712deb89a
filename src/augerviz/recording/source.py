"""What the SHM loop consumes: a stream's parameters and its :class:`Chunk` s.

A :class:`Source` yields chunks — a stretch of LDV samples and the telemetry rows timed in
it — in time order. :class:`RecordingSource` replays a finished recording in 2 s chunks,
streamed window by window from the file; the follower of a growing file
(:class:`~augerviz.recording.follower.FollowSource`) yields the same chunks while the file is
written, and the synthetic stream
(:class:`~augerviz.simulation.synthetic_source.SyntheticSource`) yields the generator's blocks.
The pipeline (:class:`~augerviz.diagnostics.pipeline.Pipeline`) takes any of them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from augerviz._types import FloatArray
from augerviz.recording.reader import Recording, RecordingInfo, Telemetry, TelemetrySample, Truth

__all__ = ["Chunk", "RecordingSource", "Source"]


@dataclass(frozen=True)
class Chunk:
    """LDV samples starting at ``start_time_s`` and the telemetry rows of the same span."""

    start_time_s: float
    samples: FloatArray
    telemetry: tuple[TelemetrySample, ...]


class Source(Protocol):
    """What the pipeline consumes: the stream's parameters (read-only) and its chunks."""

    @property
    def sample_rate_hz(self) -> float: ...

    @property
    def channel_names(self) -> tuple[str, ...]: ...

    @property
    def sensor_position_m(self) -> float: ...

    @property
    def gear_teeth(self) -> int: ...

    def chunks(self) -> Iterator[Chunk]: ...


class RecordingSource:
    """Replay a recording in 2 s chunks, streamed window by window from the file."""

    def __init__(self, path: str | Path, chunk_s: float = 2.0, start_s: float | None = None):
        self.path = Path(path)
        with Recording.open(self.path) as rec:  # validates once, up front
            self.info: RecordingInfo = rec.info
            self.telemetry: Telemetry = rec.telemetry
            self.truth: Truth | None = rec.truth
        self.sample_rate_hz = self.info.sample_rate_hz
        self.channel_names = tuple(self.info.channel_names)
        self.sensor_position_m = self.info.sensor_position_m
        self.gear_teeth = self.info.gear_teeth
        self.chunk_s = chunk_s
        self.start_s = self.info.start_time_s if start_s is None else start_s

    @property
    def duration_s(self) -> float:
        return self.info.duration_s

    def chunks(self) -> Iterator[Chunk]:
        rate = self.sample_rate_hz
        step = max(1, round(self.chunk_s * rate))
        t_tel = self.telemetry.time_s
        with Recording.open(self.path) as rec:
            first = max(0, round((self.start_s - self.info.start_time_s) * rate))
            for i in range(first, self.info.n_samples, step):
                stop = min(i + step, self.info.n_samples)
                t0 = self.info.start_time_s + i / rate
                t1 = self.info.start_time_s + stop / rate
                if stop == self.info.n_samples:
                    t1 = math.inf
                idx = np.flatnonzero((t_tel >= t0) & (t_tel < t1))
                yield Chunk(
                    t0, rec.read_samples(i, stop), tuple(self.telemetry.row(int(k)) for k in idx)
                )
