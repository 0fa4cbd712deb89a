"""The spectrogram tab's maps: what is drawn of a recording, computed once per content.

:func:`recording_map` is the one way from a recording file to its map: the LDV read in
:data:`BLOCK_SAMPLES` blocks through :meth:`~augerviz.recording.reader.Recording.read_samples`
(never whole) into :func:`~augerviz.signals.spectrogram.spectrogram_of_blocks`, the gear-mesh
harmonics over it (:func:`~augerviz.signals.spectrogram.harmonic_tracks_hz`, Eq. 11, from the
telemetry rpm and the recording's ``gear_teeth``) and its Campbell view. :class:`MapCache`
computes each in a background daemon thread (one at a time in the process, at the lowest CPU
priority the system grants a thread: a seek's catch-up through the pipeline, which the user
waits for, goes first) and keeps them by file content, bounded in bytes; :data:`MAPS` is the
one every session shares.
:class:`LiveMap` is a growing recording's map, built from the chunks a live view feeds.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.models.faults import DrillState, natural_frequencies_hz
from augerviz.recording.reader import Recording
from augerviz.signals.spectrogram import (
    CampbellMap,
    Spectrogram,
    SpectrogramBuilder,
    campbell_map,
    harmonic_tracks_hz,
    rpm_at,
    segment_length,
    spectrogram_of_blocks,
)

__all__ = [
    "BLOCK_SAMPLES",
    "CACHE_BYTES",
    "LIVE_SPAN_S",
    "MAPS",
    "LiveMap",
    "MapCache",
    "MapJob",
    "RecordingMap",
    "display_top_hz",
    "recording_map",
    "with_overlays",
]

#: Samples read from the file per block (a 3-channel block is 1.5 MB of float64).
BLOCK_SAMPLES = 1 << 16
#: Bytes of maps the process keeps (a 720-column, 1024-bin map is 3 MB).
CACHE_BYTES = 64 * 1024 * 1024
#: Seconds of a live recording the map keeps.
LIVE_SPAN_S = 600.0
#: The displayed band, as the default identification caps its own
#: (:func:`~augerviz.signals.identification.modal_band_hz`): this many times the highest
#: nominal second natural frequency of the drill states the recording's telemetry reaches
#: (the models, :func:`~augerviz.models.faults.natural_frequencies_hz`), at least 60 Hz, at
#: most 0.45 × the sample rate.
BAND_FACTOR = 2.5
_DEPTH_SAMPLES = 24
#: The ``nice`` value of the thread computing a map (Linux: per thread; elsewhere ignored).
MAP_THREAD_NICE = 19
#: rpm bins of the Campbell view, and how many must hold columns for it to be shown.
CAMPBELL_BINS = 60
MIN_CAMPBELL_SPEEDS = 12


def display_top_hz(telemetry: Any, sample_rate_hz: float) -> float:
    """The top of the displayed band for a recording's drill (:data:`BAND_FACTOR`), over at
    most ``_DEPTH_SAMPLES`` of its telemetry rows; 0.45 × the rate without usable rows."""
    ceiling = 0.45 * float(sample_rate_hz)
    length = np.asarray(telemetry.auger_length_m, float)
    depth = np.asarray(telemetry.depth_m, float)
    ok = np.flatnonzero(np.isfinite(length) & np.isfinite(depth) & (length > 0))
    f2 = []
    for i in ok[np.linspace(0, ok.size - 1, min(ok.size, _DEPTH_SAMPLES)).astype(int)]:
        try:
            state = DrillState(float(length[i]), float(min(max(depth[i], 0.0), length[i])))
            f2.append(float(natural_frequencies_hz(state, None, 2)[1]))
        except InputError:
            continue
    finite = [f for f in f2 if math.isfinite(f)]
    top = max(BAND_FACTOR * max(finite), 60.0) if finite else ceiling
    return float(min(ceiling, top))


@dataclass(frozen=True)
class RecordingMap:
    """What the tab shows of one recording: its map, the harmonics over it and its
    Campbell view (``None``: the drill turned at fewer than :data:`MIN_CAMPBELL_SPEEDS` of
    :data:`CAMPBELL_BINS` speeds)."""

    spectrogram: Spectrogram
    #: ``k Q f_r`` per column, shape ``(orders, columns)``.
    tracks_hz: FloatArray
    #: Rotation speed at each column.
    rpm: FloatArray
    campbell: CampbellMap | None
    max_frequency_hz: float
    gear_teeth: int
    compute_s: float
    #: The time span drawn: the recording's, or a live map's so far.
    span_s: tuple[float, float]

    @property
    def nbytes(self) -> int:
        extra = 0 if self.campbell is None else int(self.campbell.level_db.nbytes)
        return self.spectrogram.nbytes + int(self.tracks_hz.nbytes) + extra


class _CancelledError(Exception):
    """Nobody waits for the map any more (:meth:`MapCache.release`)."""


def _blocks(
    rec: Recording, start: int, stop: int, cancel: threading.Event | None = None
) -> Iterator[FloatArray]:
    for lo in range(start, stop, BLOCK_SAMPLES):
        if cancel is not None and cancel.is_set():
            raise _CancelledError
        yield rec.read_samples(lo, min(lo + BLOCK_SAMPLES, stop))


def with_overlays(
    spec: Spectrogram,
    *,
    telemetry_time_s: Any,
    rpm: Any,
    gear_teeth: int,
    top_hz: float,
    compute_s: float,
    span_s: tuple[float, float] | None = None,
) -> RecordingMap:
    """The map ``spec`` with its harmonic tracks (``k Q f_r`` per column), the rpm per
    column and its Campbell view, for the band up to ``top_hz``."""
    tracks = harmonic_tracks_hz(
        spec.time_s, telemetry_time_s, rpm, gear_teeth, max_frequency_hz=top_hz
    )
    speed = rpm_at(spec.time_s, telemetry_time_s, rpm)
    finite = speed[np.isfinite(speed)]
    campbell = None
    if finite.size and float(finite.max() - finite.min()) >= 1.0:
        try:
            campbell = campbell_map(spec, telemetry_time_s, rpm, bins=CAMPBELL_BINS)
        except InputError:
            campbell = None
    if campbell is not None and int((campbell.columns > 0).sum()) < MIN_CAMPBELL_SPEEDS:
        campbell = None  # a drill run at a few speeds: a map of grey gaps says nothing
    span = (spec.start_time_s, spec.end_time_s) if span_s is None else span_s
    return RecordingMap(spec, tracks, speed, campbell, top_hz, gear_teeth, compute_s, span)


def recording_map(
    path: str | os.PathLike[str],
    *,
    max_columns: int = 720,
    progress: Callable[[float], None] | None = None,
    cancel: threading.Event | None = None,
) -> RecordingMap:
    """The map of the recording at ``path`` over its whole span (the explorer's and the
    benchmark's one way to it): the LDV streamed in :data:`BLOCK_SAMPLES` blocks (``cancel``
    set: it stops at the next block, the file closed)."""
    t0 = time.perf_counter()
    with Recording.open(path) as rec:
        info, tel = rec.info, rec.telemetry
        top = display_top_hz(tel, info.sample_rate_hz)
        spec = spectrogram_of_blocks(
            _blocks(rec, 0, info.n_samples, cancel),
            info.sample_rate_hz,
            info.n_samples,
            start_time_s=info.start_time_s,
            max_columns=max_columns,
            max_frequency_hz=top,
            progress=progress,
        )
    return with_overlays(
        spec,
        telemetry_time_s=tel.time_s,
        rpm=tel.rotation_speed_rpm,
        gear_teeth=info.gear_teeth,
        top_hz=top,
        compute_s=time.perf_counter() - t0,
        span_s=(info.start_time_s, info.end_time_s),
    )


def _lower_priority() -> None:
    """This thread at :data:`MAP_THREAD_NICE` (Linux schedules each thread by its own
    ``nice``; where a thread cannot be singled out, nothing changes)."""
    if not hasattr(os, "setpriority") or not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), MAP_THREAD_NICE)


def _content_key(path: Path) -> tuple[Any, ...]:
    st = path.stat()
    return (str(path.resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


class MapJob:
    """One recording's map: computing (``progress`` 0–1), or done with ``result`` or
    ``error``. ``users``: the panels showing it (:meth:`MapCache.request` /
    :meth:`MapCache.release`); with none left, a computation under way is cancelled."""

    def __init__(self) -> None:
        self.done = threading.Event()
        self.progress = 0.0
        self.result: RecordingMap | None = None
        self.error: str | None = None
        self.users = 0
        self.cancel = threading.Event()
        self.thread: threading.Thread | None = None

    def wait_ended(self, timeout: float) -> bool:
        """Wait until the computing thread has ended (the recording closed); True if it
        has, or never ran."""
        thread = self.thread
        if thread is None or thread is threading.current_thread():
            return True
        thread.join(timeout)
        return not thread.is_alive()


class MapCache:
    """Recording maps by file content (path, device, inode, size, modification time): each
    computed once, in its own daemon thread (one at a time: the explorer shares two cores),
    kept while the maps total at most ``max_bytes`` (least recently used dropped). A map
    every requester has released before it is done is cancelled at its next block (a closing
    server never leaves a thread inside the file)."""

    def __init__(self, max_bytes: int = CACHE_BYTES) -> None:
        self.max_bytes = int(max_bytes)
        self._lock = threading.Lock()
        self._jobs: OrderedDict[tuple[Any, ...], MapJob] = OrderedDict()
        self._compute = threading.Semaphore(1)
        self.computed = 0

    def request(self, path: Path) -> MapJob:
        """The job for ``path``'s map: running, done, or started now (one more user: give
        it back with :meth:`release`)."""
        key = _content_key(path)
        with self._lock:
            job = self._jobs.get(key)
            if job is not None:
                self._jobs.move_to_end(key)
                job.users += 1
                return job
            job = self._jobs[key] = MapJob()
            job.users = 1
            job.thread = threading.Thread(
                target=self._run, args=(key, path, job), name="augerviz-spectrogram", daemon=True
            )
        job.thread.start()
        return job

    def release(self, job: MapJob) -> None:
        """One user of ``job`` is done with it; the last one cancels it if it is still being
        computed (a later request computes it again)."""
        with self._lock:
            job.users -= 1
            if job.users > 0 or job.done.is_set():
                return
            job.cancel.set()
            for key, held in list(self._jobs.items()):
                if held is job:
                    del self._jobs[key]

    def _run(self, key: tuple[Any, ...], path: Path, job: MapJob) -> None:
        _lower_priority()
        with self._compute:
            try:
                if job.cancel.is_set():
                    raise _CancelledError
                job.result = recording_map(
                    path, progress=lambda f: setattr(job, "progress", f), cancel=job.cancel
                )
                self.computed += 1
            except _CancelledError:
                job.error = "cancelled"
            except InputError as exc:
                job.error = str(exc)
            except Exception as exc:  # a bug must not hang the tab on "computing"
                job.error = f"{type(exc).__name__}: {exc}"
            finally:
                job.done.set()
        with self._lock:
            if job.error is not None and self._jobs.get(key) is job:
                del self._jobs[key]  # a later request tries again
            self._evict()

    def _evict(self) -> None:
        def size() -> int:
            return sum(j.result.nbytes for j in self._jobs.values() if j.result is not None)

        while size() > self.max_bytes and len(self._jobs) > 1:
            oldest = next(k for k, j in self._jobs.items() if j.done.is_set())
            del self._jobs[oldest]

    @property
    def nbytes(self) -> int:
        with self._lock:
            return sum(j.result.nbytes for j in self._jobs.values() if j.result is not None)


#: The maps of every session of the process.
MAPS = MapCache()


class LiveMap:
    """A growing recording's map, from the chunks its live player feeds (the last
    :data:`LIVE_SPAN_S`)."""

    def __init__(self, rate: float, gear_teeth: int, top_hz: Callable[[], float], start_s: float):
        n = segment_length(rate)
        hop_s = n / 2 / rate
        group = max(1, math.ceil(LIVE_SPAN_S / hop_s / 720))
        self.builder = SpectrogramBuilder(
            rate,
            start_time_s=start_s,
            segment_samples=n,
            segments_per_column=group,
            keep_columns=math.ceil(LIVE_SPAN_S / hop_s / group),
        )
        self.gear_teeth, self.rate = gear_teeth, rate
        self.top_of = top_hz
        self._lock = threading.Lock()
        self._snapshot: tuple[int, RecordingMap] | None = None
        self._top: float | None = None
        self.next_s = start_s
        self.rows: deque[tuple[float, float]] = deque(maxlen=4096)
        self.version = 0

    def feed(self, chunk: Any) -> None:
        with self._lock:
            self._feed(chunk)

    def _feed(self, chunk: Any) -> None:
        for row in chunk.telemetry:
            self.rows.append((float(row.time_s), float(row.rotation_speed_rpm)))
        samples = np.asarray(chunk.samples, float)
        if samples.size == 0:
            return
        if abs(chunk.start_time_s - self.next_s) > 0.5 / self.rate:
            return  # not the continuation (a seek): the owner starts a new map
        self.builder.feed(samples)
        self.next_s = chunk.start_time_s + samples.shape[0] / self.rate
        self.version += 1

    @property
    def top_hz(self) -> float:
        """The displayed band (the models' search ranges: computed once, when first drawn)."""
        if self._top is None:
            self._top = self.top_of()
        return self._top

    def snapshot(self) -> RecordingMap | None:
        """The map so far (built again only after new samples)."""
        if self.builder.segments == 0:
            return None
        if self._snapshot is not None and self._snapshot[0] == self.version:
            return self._snapshot[1]
        with self._lock:  # the player's thread feeds, the painter's reads
            version = self.version
            spec = self.builder.spectrogram()
            rows = np.array(self.rows, float).reshape(-1, 2)
        snap = with_overlays(
            spec,
            telemetry_time_s=rows[:, 0],
            rpm=rows[:, 1],
            gear_teeth=self.gear_teeth,
            top_hz=self.top_hz,
            compute_s=0.0,
        )
        self._snapshot = (version, snap)
        return snap
