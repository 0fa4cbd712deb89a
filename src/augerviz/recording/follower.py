"""Following a recording while it is written: the chunks of a live file as they arrive.

:class:`FollowSource` is a :class:`~augerviz.recording.source.Source` over a live
recording (:mod:`augerviz.recording.live`, HDF5 SWMR): it polls the file, and yields exactly
the chunks :class:`~augerviz.recording.source.RecordingSource` yields for the finished
file — 2 s of LDV and the telemetry rows timed in them, the last chunk taking every later row —
each as soon as its data is in the file, so a :class:`~augerviz.diagnostics.pipeline.Pipeline`
fed by it emits the same events as ``augerviz diagnose`` on the finished file, live. Telemetry
rows are handed on as they arrive (a chunk without samples) whenever that keeps the order of
the finished file's chunks.

It relies on the live writer's promise that at every flush point the telemetry holds every row
timed before the end of the LDV (see :class:`~augerviz.recording.live.LiveRecordingWriter`).
A row that arrives later than that (a foreign writer) is handed on late and counted in
:attr:`FollowSource.late_rows`; the events may then differ from ``diagnose``.

It waits for a file that does not exist yet or has no sample or telemetry row yet. It ends
when the file is marked complete or its writer closed it, or — the writer died or stalled —
after ``idle_timeout_s``
without growth (``None``: wait for ever): then :attr:`FollowSource.stale` is set and the file
is finished as it is (the same events as ``diagnose`` on it). A file that is not a v1
recording, whose header changes, that shrinks or is replaced by another, or whose new rows are
invalid raises :class:`~augerviz.errors.InputError` ``"<path>: <problem>"``, and so does a read
that fails (``"<path>: cannot read the growing file (…)"``). Memory is bounded: only the rows not
yet handed on and one chunk are held.

Several followers of one file in a process (the explorer's browsers, each in its own thread)
share one read handle of it (:mod:`augerviz.recording.shared_file`), with each dataset
opened once, and take turns on the file's lock (:class:`~augerviz.recording.reader.FileGuard`)
for every refresh-and-read: HDF5 shares one open file per process, and refreshing a dataset
that is open more than once there leaves the other opens' chunk geometry stale (HDF5's
``H5D_mult_refresh_reopen`` reloads the extent and the layout but not the chunk counts) —
reads then fail with "can't insert duplicate key" or, worse, return another chunk's samples.
The reader's :class:`~augerviz.recording.reader.Recording` (the validation in
:meth:`FollowSource.wait`, the explorer opening the growing file) and the readiness probe use
the same lock, and a refresh first closes the recordings' LDV dataset.
"""

from __future__ import annotations

import math
import os
import threading
import time
import weakref
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from augerviz.errors import InputError
from augerviz.recording.reader import Recording, RecordingInfo, TelemetrySample, Truth
from augerviz.recording.shared_file import (
    SharedFile,
    attach,
    file_identity,
    guarded,
    release,
)
from augerviz.recording.source import Chunk
from augerviz.recording.types import TELEMETRY_FIELDS, check_increasing, check_no_inf
from augerviz.recording.validation import COMPLETE, VELOCITY, check_velocity_block

__all__ = ["DEFAULT_IDLE_TIMEOUT_S", "DEFAULT_POLL_S", "FollowSource"]

#: Seconds between looks at the file (the latency floor of a live event).
DEFAULT_POLL_S = 0.1
#: Seconds without growth after which a file still marked incomplete is taken as finished
#: (its writer died): telemetry comes every 2 s, so 30 s of silence is no hiccup.
DEFAULT_IDLE_TIMEOUT_S = 30.0
_COLUMNS = ("time_s", *TELEMETRY_FIELDS)
#: Seconds between looks at whether the writer closed the file while it does not change.
_RECHECK_S = 0.25
_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_WRITE_FLAGS = 0x01 | 0x04  # opened for writing, opened for SWMR writing


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _open_for_write(path: Path) -> bool | None:
    """Whether a writer has ``path`` open, from the file consistency flags of its version
    2/3 superblock (``libver="latest"``; set while a writer has it open, and left set by one
    that was killed); None if the superblock does not tell."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(12)
    except OSError:
        return None
    if len(head) < 12 or head[:8] != _SIGNATURE or head[8] not in (2, 3):
        return None
    return bool(head[11] & _WRITE_FLAGS)


def _header_attrs(f: h5py.File, velocity: h5py.Dataset) -> dict[str, Any]:
    """Every header attribute (root and LDV) but ``complete``, comparable across opens."""
    out: dict[str, Any] = {}
    for where, obj in (("/", f), (VELOCITY, velocity)):
        for key, value in obj.attrs.items():
            if where == "/" and key == COMPLETE:
                continue
            out[f"{where}:{key}"] = np.asarray(value).tolist()
    out["shape[1]"] = velocity.shape[1]
    out["dtype"] = str(velocity.dtype)
    return out


class FollowSource:
    """A growing recording as a pipeline source (see the module docstring).

    Call :meth:`wait` first (it blocks until the file holds a valid start of a recording and
    sets :attr:`info` and the stream parameters), then iterate :meth:`chunks`. ``status``
    receives one-line progress messages (waiting, stale) for a human. ``start_s``: start at
    that time (as :class:`RecordingSource`); setting ``cancel`` ends :meth:`chunks` at its next
    look."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        chunk_s: float = 2.0,
        start_s: float | None = None,
        poll_s: float = DEFAULT_POLL_S,
        idle_timeout_s: float | None = DEFAULT_IDLE_TIMEOUT_S,
        status: Callable[[str], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        cancel: threading.Event | None = None,
    ) -> None:
        if not (math.isfinite(poll_s) and poll_s > 0):
            raise ValueError(f"poll_s = {poll_s}: must be > 0")
        self.path = Path(path)
        self.label = os.fspath(path)
        self.chunk_s = chunk_s
        self.start_s = start_s
        self._cancel = cancel or threading.Event()
        self.poll_s = poll_s
        self.idle_timeout_s = idle_timeout_s
        self._status = status or (lambda _message: None)
        self._clock = clock
        self._sleep = sleep
        self.info: RecordingInfo | None = None
        self.complete = False
        #: The writer closed the file (marked complete or not): no more data will come.
        self.closed = False
        self.stale = False
        self.late_rows = 0
        #: Samples and telemetry rows in the file at the last look.
        self.n_samples = 0
        self.telemetry_rows = 0
        self._shared: SharedFile | None = None
        self._detach: weakref.finalize[[SharedFile], FollowSource] | None = None
        self._identity: tuple[int, int] | None = None
        self._stat: tuple[int, int] | None = None
        self._header: dict[str, Any] = {}
        self._pending: deque[TelemetrySample] = deque()
        self._last_time_s = -math.inf
        self._last_growth = clock()
        self._checked_complete = clock()
        self._handed_until_s = -math.inf

    # ----------------------------------------------------------------- parameters
    def _require_info(self) -> RecordingInfo:
        if self.info is None:
            raise RuntimeError("FollowSource.wait() first")
        return self.info

    @property
    def sample_rate_hz(self) -> float:
        return self._require_info().sample_rate_hz

    @property
    def channel_names(self) -> tuple[str, ...]:
        return tuple(self._require_info().channel_names)

    @property
    def sensor_position_m(self) -> float:
        return self._require_info().sensor_position_m

    @property
    def gear_teeth(self) -> int:
        return self._require_info().gear_teeth

    @property
    def newest_time_s(self) -> float:
        """Time just after the newest LDV sample in the file."""
        info = self._require_info()
        return info.start_time_s + self.n_samples / info.sample_rate_hz

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.sample_rate_hz

    def _fail(self, problem: str) -> InputError:
        return InputError(f"{self.label}: {problem}")

    def _idle_for(self) -> float:
        return self._clock() - self._last_growth

    def _timed_out(self) -> bool:
        return self.idle_timeout_s is not None and self._idle_for() > self.idle_timeout_s

    # ----------------------------------------------------------------- waiting
    def _ready(self) -> str | None:
        """None once the file holds a sample and a telemetry row (or is complete); else what
        is being waited for."""
        try:
            size = self.path.stat().st_size
        except FileNotFoundError:
            return f"waiting for {self.label} to appear"
        except OSError:
            return None  # let the reader name the problem
        if size == 0:
            return f"waiting: {self.label} is still empty"
        try:
            # The lock first: the file's datasets are closed (with it) before it is let go.
            with guarded(self.path), h5py.File(self.path, "r", swmr=True) as f:
                if f.attrs.get(COMPLETE, 1) != 0:
                    return None
                velocity, time_s = f.get(VELOCITY), f.get("/telemetry/time_s")
                if not isinstance(velocity, h5py.Dataset) or not isinstance(time_s, h5py.Dataset):
                    return None
                if velocity.shape[0] == 0 or time_s.shape[0] == 0:
                    return f"waiting for the first samples of {self.label}"
        except (OSError, KeyError, ValueError):
            return None
        return None

    def wait(self) -> RecordingInfo:
        """Block until the file holds the start of a valid recording; validate it with the
        reader (every sample so far) and return its summary."""
        said = None
        while (waiting := self._ready()) is not None:
            if waiting != said:
                self._status(waiting)
                said = waiting
            if self._timed_out():
                raise self._fail(f"nothing to follow after {self.idle_timeout_s:g} s ({waiting})")
            self._sleep(self.poll_s)
        with Recording.open(self.path) as recording:
            info = recording.info
        self.info = info
        self.complete = info.complete
        self._open()
        self._last_growth = self._clock()
        return info

    def _open(self, *, fresh: bool = False) -> bool:
        """Take the shared handle of the file now at the path (another file: another handle)
        and check its header against the one followed so far; ``fresh``: open the handle
        again first. Returns the root attribute ``complete`` (1 if absent) as seen now."""
        try:
            shared = attach(self.path)
        except OSError as exc:
            raise self._fail(f"cannot follow ({_one_line(exc)})") from None
        self.close()
        self._shared = shared
        self._detach = weakref.finalize(self, release, shared)
        with shared.lock:
            try:
                f = shared.reopen() if fresh else shared.file()
                header = _header_attrs(f, shared.dataset(VELOCITY))
                complete = bool(f.attrs.get(COMPLETE, 1))
            except (OSError, KeyError) as exc:
                raise self._fail(f"cannot follow ({_one_line(exc)})") from None
        if self._header and header != self._header:
            keys = header.keys() | self._header.keys()
            changed = sorted(k for k in keys if header.get(k) != self._header.get(k))
            raise self._fail(f"the header changed while following ({', '.join(changed)})")
        self._header = header
        self._identity = shared.identity
        return complete

    def close(self) -> None:
        """Let go of the shared handle (the last follower of the file closes it)."""
        detach, self._detach, self._shared = self._detach, None, None
        if detach is not None:
            detach()

    # ----------------------------------------------------------------- looking
    def _look(self) -> None:
        """Refresh the view of the file: LDV extent first, then the telemetry (the writer
        flushes telemetry before LDV, so every row timed before the LDV end is seen)."""
        try:
            st = self.path.stat()
            stat: tuple[int, int] | None = (st.st_size, st.st_mtime_ns)
        except OSError:
            stat = None
        recheck = self._clock() - self._checked_complete > _RECHECK_S
        if stat == self._stat and not (recheck and not self.complete):
            return  # unchanged since the last look
        self._stat = stat
        if self._shared is None or file_identity(self.path) not in (None, self._identity):
            self._open()  # replaced by another file: the header check decides
        shared = self._shared
        assert shared is not None
        with shared.lock:  # the other followers of the file refresh and read it in turn
            try:
                shared.guard.close_readers()  # then no dataset is open twice while refreshed
                velocity = shared.dataset(VELOCITY)
                velocity.refresh()
                n = int(velocity.shape[0])
                tables = [shared.dataset(f"/telemetry/{c}") for c in _COLUMNS]
                for ds in tables:
                    ds.refresh()
                m = min(int(ds.shape[0]) for ds in tables)
            except (OSError, KeyError) as exc:
                raise self._fail(f"cannot read the growing file ({_one_line(exc)})") from None
            if n < self.n_samples or m < self.telemetry_rows:
                raise self._fail(
                    f"the file shrank ({self.n_samples} → {n} samples, "
                    f"{self.telemetry_rows} → {m} telemetry rows): replaced or rewritten?"
                )
            if m > self.telemetry_rows:
                self._take_rows(tables, self.telemetry_rows, m)
        grew = n > self.n_samples or m > self.telemetry_rows
        self.n_samples, self.telemetry_rows = n, m
        if grew:
            self._last_growth = self._clock()
        elif not self.complete:
            # No growth: perhaps the writer closed the file. Its superblock says so at once;
            # the root attribute ``complete`` shows only on a fresh open — and not even then
            # while this process has the file open elsewhere (HDF5 shares one open file per
            # process, with its cached metadata): the followers' shared handle is opened
            # again, but another open of the file in this process still hides it.
            writing = _open_for_write(self.path)
            if writing is not True:
                self.complete = self._open(fresh=True)
                self.closed = writing is False
            self._checked_complete = self._clock()

    def _take_rows(self, tables: list[h5py.Dataset], start: int, stop: int) -> None:
        """Rows ``start:stop`` of the telemetry (call with the shared lock held)."""
        try:
            columns = {
                c: np.asarray(ds[start:stop], dtype=np.float64)
                for c, ds in zip(_COLUMNS, tables, strict=True)
            }
        except OSError as exc:
            raise self._fail(f"cannot read the growing file ({_one_line(exc)})") from None
        if any(column.shape[0] != stop - start for column in columns.values()):
            raise self._fail("the file shrank while being read: replaced or rewritten?")
        time_s = columns["time_s"]
        try:
            if start:
                joined = np.concatenate(([self._last_time_s], time_s))
                check_increasing("/telemetry/time_s", joined, start - 1)
            else:
                check_increasing("/telemetry/time_s", time_s)
            for name in TELEMETRY_FIELDS:
                check_no_inf(f"/telemetry/{name}", columns[name], start)
        except InputError as exc:
            raise self._fail(str(exc)) from None
        self._last_time_s = float(time_s[-1])
        self.late_rows += int((time_s < self._handed_until_s).sum())
        for k in range(stop - start):
            self._pending.append(TelemetrySample(**{c: float(columns[c][k]) for c in _COLUMNS}))

    # ----------------------------------------------------------------- chunks
    def _rows_before(self, t1: float) -> tuple[TelemetrySample, ...]:
        rows = []
        while self._pending and self._pending[0].time_s < t1:
            rows.append(self._pending.popleft())
        return tuple(rows)

    def _samples(self, start: int, stop: int) -> np.ndarray:
        shared = self._shared
        assert shared is not None and self.info is not None
        with shared.lock:
            try:
                block = np.asarray(shared.dataset(VELOCITY)[start:stop], dtype=np.float64)
            except (OSError, KeyError) as exc:
                raise self._fail(f"cannot read the growing file ({_one_line(exc)})") from None
        if block.shape[0] != stop - start:
            raise self._fail("the file shrank while being read: replaced or rewritten?")
        try:
            check_velocity_block(block, start, self.info.sample_rate_hz, self.info.start_time_s)
        except InputError as exc:
            raise self._fail(str(exc)) from None
        return block

    def chunks(self) -> Iterator[Chunk]:
        """The chunks of :class:`RecordingSource` over the finished file, each as soon as the
        file holds its data; ends when the file is complete (or stale)."""
        info = self._require_info()
        rate = info.sample_rate_hz
        start_s = info.start_time_s
        step = max(1, round(self.chunk_s * rate))
        empty = np.zeros((0, info.n_channels))
        i = 0 if self.start_s is None else max(0, round((self.start_s - start_s) * rate))
        first_s = start_s + i / rate
        try:
            self._look()
            while self._pending and self._pending[0].time_s < first_s:
                self._pending.popleft()  # before the first chunk: never in one
            while True:
                done = self.complete or self.closed or self.stale
                n = self.n_samples
                if i >= n and done:
                    return
                t0 = start_s + i / rate
                t1 = start_s + (i + step) / rate
                # Chunk i is whole and not the last. If the file ends exactly at its end it
                # may still be the last, which takes every later row: while such a row is
                # there, wait for the next sample (or the end) to tell.
                later_row = bool(self._pending) and self._pending[-1].time_s >= t1
                if i < n and (n > i + step or (n == i + step and not done and not later_row)):
                    yield Chunk(t0, self._samples(i, i + step), self._rows_before(t1))
                    self._handed_until_s = t1
                    i += step
                    continue
                if i < n and done:  # the last chunk takes every remaining row
                    rows = tuple(self._pending)
                    self._pending.clear()
                    yield Chunk(t0, self._samples(i, n), rows)
                    i = n
                    continue
                if i < n:
                    rows = self._rows_before(t1)  # rows of this chunk: safe to hand on now
                    if rows:
                        yield Chunk(t0, empty, rows)
                if not done and self._timed_out():
                    self.stale = True
                    self._status(
                        f"{self.label}: no new data for {self._idle_for():.0f} s and not marked "
                        "complete (its writer stopped?): finishing with what is there"
                    )
                    continue
                if self._cancel.is_set():
                    return
                self._sleep(self.poll_s)
                self._look()
        finally:
            self.close()

    def truth(self) -> Truth | None:
        """The truth table now in the file (for the scorecard at the end)."""
        with Recording.open(self.path) as recording:
            return recording.truth
