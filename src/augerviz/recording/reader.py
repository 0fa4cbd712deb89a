"""The ``augerviz.recording`` HDF5 format, version 1: LDV velocities, drill telemetry, truth.

Other tools write these files, so every name below is a contract. Extra datasets and
attributes are allowed and ignored.

Root attributes
    ``format = "augerviz.recording"``, ``format_version = 1``, ``title`` (str), ``site`` (str),
    ``gear_teeth`` (int, the gearbox tooth count Q of paper Eq. 11; default 90),
    ``complete`` (optional, 0 or 1: a live recording written append-wise is 0 while it is
    written or if its writer died, 1 once closed cleanly; a file without it is complete —
    see :mod:`augerviz.recording.live`). In an incomplete file the columns of a table may
    have grown to different lengths (they are extended one after the other): it is read to
    their common length.
``/ldv/velocity``
    float32 or float64, shape ``(n_samples, n_channels)``, m/s, ``n_samples ≥ 1``, NaN marks
    a dropout, Inf is invalid. Attributes: ``sample_rate_hz`` (float > 0), ``channel_names``
    (strings, one per channel, e.g. ``lateral_x``, ``lateral_y``, ``axial``),
    ``sensor_position_m`` (distance of the laser spot from the drill head, ≥ 0),
    ``start_time_s`` (time of sample 0, default 0). Sample ``i`` is at
    ``start_time_s + i / sample_rate_hz``.
``/telemetry``
    ``time_s`` (float64, strictly increasing, the LDV clock, ≥ 1 row) and float arrays of the
    same length: ``depth_m``, ``auger_length_m``, ``rotation_speed_rpm``, ``auger_torque_Nm``,
    ``bit_torque_Nm``, ``downhole_force_N`` (positive = compression on the bit, negative =
    tension), ``rate_of_penetration_mm_s``. NaN marks a missing sample.
``/truth`` (optional, synthetic recordings)
    ``time_s`` (strictly increasing), ``condition`` (strings: ``nominal``, ``binding``,
    ``choking``, ``bit_inclusion``, ``jamming``, ``hard_material``, ``corkscrewing``),
    ``severity`` (0–1), ``location_m`` (NaN where not applicable); each row holds from its
    time until the next row's.

:meth:`Recording.open` validates all of it — every LDV sample too, streamed in blocks, after
checking that the file stores what it declares (:mod:`augerviz.recording.storage`) — and
rejects a bad file with one :class:`~augerviz.errors.InputError` line ``"<path>: <problem>"``.
NaN gaps are tolerated and reported (:attr:`RecordingInfo.ldv_dropouts`,
:attr:`RecordingInfo.telemetry_gaps`, :attr:`LdvWindow.has_dropout`). Only telemetry and truth
are held in memory; LDV samples are read on demand by h5py slicing (:meth:`Recording.windows`,
:meth:`Recording.read_ldv`). Writing (:mod:`augerviz.recording.writer`) is
atomic: a temporary file in the same directory, renamed with ``os.replace`` once complete.
Files are opened for SWMR reading, so a live recording opens while it is written, and after
its writer was killed (its superblock still says "open for write", which ordinary HDF5 opens
refuse; ``augerviz info --repair`` rewrites such a file). The validation and every read are
made under the file's :class:`FileGuard`, which lets a follower of the growing file in the same
process (:mod:`augerviz.recording.follower`) close the recording's LDV dataset before it
refreshes its own (the recording opens it again at its next read).
"""

from __future__ import annotations

import math
import os
import threading
import weakref
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from types import TracebackType

import h5py
import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.recording.storage import MAX_LDV_VALUES
from augerviz.recording.types import (
    DEFAULT_GEAR_TEETH,
    FORMAT_NAME,
    FORMAT_VERSION,
    TELEMETRY_FIELDS,
    TRUTH_CONDITIONS,
    LdvWindow,
    NanGaps,
    RecordingInfo,
    Telemetry,
    TelemetrySample,
    Truth,
    TruthState,
)
from augerviz.recording.validation import VELOCITY, StopCheck, load_header

__all__ = [
    "DEFAULT_GEAR_TEETH",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "TELEMETRY_FIELDS",
    "TRUTH_CONDITIONS",
    "LdvWindow",
    "NanGaps",
    "Recording",
    "RecordingInfo",
    "Telemetry",
    "TelemetrySample",
    "Truth",
    "TruthState",
    "validate_recording",
]

_INDEX_TOLERANCE = 1e-6  # samples: a time within this of a sample instant counts as on it

_Header = tuple[RecordingInfo, Telemetry, Truth | None]
#: Headers of files validated in this process, by file identity (device, inode, size,
#: modification time): re-opening an unchanged file — every seek of the explorer's replay —
#: skips the scan of every LDV sample; a rewritten or replaced file is validated again. Only
#: an open that has the file to itself in this process stores one (see :func:`_alone`).
_VALIDATED: OrderedDict[tuple[int, int, int, int], _Header] = OrderedDict()
_VALIDATED_MAX = 16
_VALIDATED_LOCK = threading.Lock()


class FileGuard:
    """This process's guard of one file (device, inode).

    HDF5 shares one open file per process, and a SWMR refresh of a dataset that is open more
    than once in it leaves the other opens with a stale chunk geometry (HDF5 reloads the
    extent and the layout, not the chunk counts): their reads fail with "can't insert duplicate
    key" or return another chunk's samples. So datasets of a file that may grow are opened,
    read and closed with :attr:`lock` held, and a refresh is made with it held after
    :meth:`close_readers`."""

    def __init__(self) -> None:
        self.lock = threading.RLock()
        self._readers: weakref.WeakSet[Recording] = weakref.WeakSet()

    def close_readers(self) -> None:
        """Close the LDV dataset the recordings of the file hold open (each opens it again at
        its next read). Call with :attr:`lock` held."""
        for recording in list(self._readers):
            recording._drop_velocity()


_GUARDS: weakref.WeakValueDictionary[tuple[int, int], FileGuard] = weakref.WeakValueDictionary()
_GUARDS_LOCK = threading.Lock()


def file_guard(identity: tuple[int, int]) -> FileGuard:
    """The :class:`FileGuard` of the file with this (device, inode) in this process (kept
    while someone holds it)."""
    with _GUARDS_LOCK:
        guard = _GUARDS.get(identity)
        if guard is None:
            guard = _GUARDS[identity] = FileGuard()
        return guard


def _guard_of(file: h5py.File) -> FileGuard:
    """:func:`file_guard` of an open file (a guard of its own if its inode is not known)."""
    try:
        st = os.fstat(file.id.get_vfd_handle())
    except (OSError, TypeError, ValueError):
        return FileGuard()
    return file_guard((st.st_dev, st.st_ino))


def _identity(target: Path) -> tuple[int, int, int, int] | None:
    try:
        st = target.stat()
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


def _alone(file: h5py.File) -> bool:
    """Whether nothing else of this file is open in this process (a follower's handle, another
    recording, a writer). HDF5 shares one open file per process: an open of a file held open
    elsewhere is shown the holders' view of it — their cached metadata, from when they opened
    it — not the file as it is now. A live file finished since, say, reads as it was then:
    19000 of 20000 rows and ``complete = 0``, which must not be cached under the finished
    file's size and time. (Reading the cache stays right: an entry for the file as it is now
    was stored by an open that had it to itself after its last change, so whatever holds it
    open in this process now opened it after that, and sees it as it is.)"""
    try:
        return int(h5py.h5f.get_obj_count(file.id, h5py.h5f.OBJ_ALL)) == 1
    except (OSError, RuntimeError, ValueError):
        return False  # cannot tell: do not cache


def _header(
    file: h5py.File,
    label: str,
    key: tuple[int, int, int, int] | None,
    should_stop: StopCheck | None,
    max_values: int,
    *,
    store: bool,
) -> _Header:
    """:func:`load_header`, or the cached header of the same unchanged file; ``store``: cache
    what was loaded."""
    with _VALIDATED_LOCK:
        cached = _VALIDATED.get(key) if key is not None else None
        if cached is not None and key is not None:
            _VALIDATED.move_to_end(key)
    if cached is not None and cached[0].n_samples * cached[0].n_channels <= max_values:
        info, telemetry, truth = cached
        return replace(info, path=label), telemetry, truth
    header = load_header(file, label, should_stop=should_stop, max_values=max_values)
    if key is not None and store:
        with _VALIDATED_LOCK:
            _VALIDATED[key] = header
            while len(_VALIDATED) > _VALIDATED_MAX:
                _VALIDATED.popitem(last=False)
    return header


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class Recording:
    """An open, validated recording. Use :meth:`open`, preferably as a context manager."""

    def __init__(
        self, file: h5py.File, info: RecordingInfo, telemetry: Telemetry, truth: Truth | None
    ) -> None:
        self._file = file
        self._guard = _guard_of(file)
        #: The LDV dataset while it is open (see :class:`FileGuard`).
        self._velocity: h5py.Dataset | None = None
        self.info = info
        self.telemetry = telemetry
        self.truth = truth

    @classmethod
    def open(
        cls,
        path: str | os.PathLike[str],
        *,
        should_stop: StopCheck | None = None,
        max_values: int = MAX_LDV_VALUES,
    ) -> Recording:
        """Open and validate ``path``; raise :class:`InputError` ``"<path>: <problem>"``.

        A file already validated in this process and unchanged since (same device, inode,
        size and modification time) is not scanned again. ``should_stop`` (called between
        blocks of the scan) and ``max_values`` bound the work: see
        :func:`~augerviz.recording.validation.load_header`; a stop raises
        :class:`~augerviz.recording.storage.ValidationCancelled`."""
        label = os.fspath(path)
        target = Path(path)
        if not target.exists():
            raise InputError(f"{label}: no such file")
        if not target.is_file():
            raise InputError(f"{label}: not a regular file")
        try:
            is_hdf5 = h5py.is_hdf5(target)
        except OSError as exc:
            raise InputError(f"{label}: cannot read ({_one_line(exc)})") from None
        if not is_hdf5:
            raise InputError(f"{label}: not an HDF5 file")
        before = _identity(target)
        try:
            # SWMR reading: a live recording being written (or whose writer was killed,
            # leaving HDF5's "open for write" flag set) opens as well as a finished one.
            file = h5py.File(target, "r", swmr=True)
        except OSError as exc:
            raise InputError(
                f"{label}: cannot open the HDF5 file, truncated or corrupt ({_one_line(exc)})"
            ) from None
        # The cache is only trusted if the file did not change while it was being opened.
        key = before if before is not None and _identity(target) == before else None
        guard = _guard_of(file)  # (held: the registry keeps a guard only while it is held)
        with guard.lock:  # every dataset the validation opens is closed inside
            try:
                info, telemetry, truth = _header(
                    file, label, key, should_stop, max_values, store=_alone(file)
                )
                return cls(file, info, telemetry, truth)
            except InputError as exc:
                file.close()
                raise type(exc)(f"{label}: {_one_line(exc)}") from None
            except (OSError, KeyError, RuntimeError, ValueError) as exc:
                file.close()
                raise InputError(
                    f"{label}: cannot read the HDF5 data, truncated or corrupt ({_one_line(exc)})"
                ) from None
            except BaseException:
                file.close()
                raise

    @property
    def path(self) -> str:
        return self.info.path

    @property
    def sample_rate_hz(self) -> float:
        return self.info.sample_rate_hz

    @property
    def n_samples(self) -> int:
        return self.info.n_samples

    def close(self) -> None:
        with self._guard.lock:
            self._drop_velocity()
            self._file.close()

    def _drop_velocity(self) -> None:
        """Close the LDV dataset (call with the guard's lock held)."""
        velocity, self._velocity = self._velocity, None
        self._guard._readers.discard(self)
        if velocity is not None and velocity.id.valid:
            velocity.id.close()

    @property
    def closed(self) -> bool:
        return not self._file.id.valid

    def __enter__(self) -> Recording:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        i = self.info
        return (
            f"Recording({i.path!r}, {i.n_samples} samples × {i.n_channels} channels "
            f"at {i.sample_rate_hz:g} Hz, {len(self.telemetry)} telemetry rows)"
        )

    def sample_index(self, time_s: float) -> int:
        """Index of the first sample at or after ``time_s``, clamped to ``[0, n_samples]``."""
        position = (time_s - self.info.start_time_s) * self.info.sample_rate_hz
        if math.isnan(position):
            raise InputError(f"{self.path}: time is NaN")
        if math.isinf(position):
            return 0 if position < 0 else self.n_samples
        return min(max(math.ceil(position - _INDEX_TOLERANCE), 0), self.n_samples)

    def read_samples(self, start: int, stop: int) -> NDArray[np.float64]:
        """Samples ``start:stop`` (``0 ≤ start ≤ stop ≤ n_samples``) as float64 m/s."""
        if not 0 <= start <= stop <= self.n_samples:
            raise InputError(f"{self.path}: sample range {start}:{stop} outside 0:{self.n_samples}")
        if self.closed:
            raise InputError(f"{self.path}: recording is closed")
        with self._guard.lock:
            if self._velocity is None:
                self._velocity = self._file[VELOCITY]
                self._guard._readers.add(self)
            return np.asarray(self._velocity[start:stop], dtype=np.float64)

    def read_ldv(
        self, start_s: float | None = None, stop_s: float | None = None
    ) -> NDArray[np.float64]:
        """``(n, channels)`` float64 samples timed in ``[start_s, stop_s)`` (default: all)."""
        start = 0 if start_s is None else self.sample_index(start_s)
        stop = self.n_samples if stop_s is None else self.sample_index(stop_s)
        return self.read_samples(start, max(start, stop))

    def window_at(self, start: int, stop: int) -> LdvWindow:
        """Samples ``start:stop`` as an :class:`LdvWindow` with its gap flags."""
        samples = self.read_samples(start, stop)
        rate = self.info.sample_rate_hz
        t0 = self.info.start_time_s + start / rate
        return LdvWindow(
            start_index=start,
            start_time_s=t0,
            samples=samples,
            sample_rate_hz=rate,
            has_dropout=bool(np.isnan(samples).any()),
            has_telemetry_gap=self.telemetry.has_gap(t0, t0 + (stop - start) / rate),
        )

    def windows(
        self,
        window_s: float,
        hop_s: float | None = None,
        *,
        start_s: float | None = None,
        stop_s: float | None = None,
        include_partial: bool = True,
    ) -> Iterator[LdvWindow]:
        """Stream windows of ``window_s`` every ``hop_s`` (default ``window_s``: back to back,
        covering every sample exactly once), each read from disk as it is yielded.

        Lengths are rounded to whole samples. With ``include_partial`` the last window may be
        shorter and reaches the end; without it, only full windows are yielded.
        """
        rate = self.info.sample_rate_hz
        size = round(window_s * rate) if math.isfinite(window_s) else 0
        hop_value = window_s if hop_s is None else hop_s
        hop = round(hop_value * rate) if math.isfinite(hop_value) else 0
        if size < 1 or hop < 1:
            raise InputError(
                f"{self.path}: window {window_s} s / hop {hop_value} s is shorter than "
                f"one sample at {rate:g} Hz"
            )
        first = 0 if start_s is None else self.sample_index(start_s)
        end = self.n_samples if stop_s is None else self.sample_index(stop_s)
        for lo in range(first, end, hop):
            hi = lo + size
            if hi > end and not include_partial:
                return
            yield self.window_at(lo, min(hi, end))
            if hi >= end:
                return


def validate_recording(
    path: str | os.PathLike[str],
    *,
    should_stop: StopCheck | None = None,
    max_values: int = MAX_LDV_VALUES,
) -> RecordingInfo:
    """Validate ``path`` fully and return its summary (raises :class:`InputError`)."""
    with Recording.open(path, should_stop=should_stop, max_values=max_values) as recording:
        return recording.info
