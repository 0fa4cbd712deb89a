"""Atomic writing of ``augerviz.recording`` HDF5 files (format in :mod:`augerviz.recording.reader`).

Everything goes to a hidden temporary file in the destination directory
(``.NAME.<random>.tmp``); only a complete file is renamed onto the final name with
``os.replace``, so an interrupted or failed write never leaves a partial file there and never
touches an existing one. :class:`RecordingWriter` appends LDV blocks, telemetry rows and truth
rows to resizable datasets (a live session); :func:`write_recording` writes arrays in one go.
"""

from __future__ import annotations

import math
import os
import secrets
import weakref
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, NoReturn

import h5py
import numpy as np
from numpy.typing import ArrayLike, DTypeLike

from augerviz.errors import InputError
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.layout import (
    COMPRESSION,
    LDV_CHUNK_ROWS,
    create_layout,
    create_truth_tables,
)
from augerviz.recording.types import (
    DEFAULT_GEAR_TEETH,
    TELEMETRY_FIELDS,
    Telemetry,
    TelemetrySample,
    Truth,
)

if TYPE_CHECKING:
    from augerviz.recording.header import RecordingHeader
    from augerviz.recording.live import LiveRecordingWriter

__all__ = ["RecordingWriter", "write_recording"]


def _discard(file: h5py.File, temporary: Path) -> None:
    """Close ``file`` if open and delete ``temporary`` (abort, or a writer never closed)."""
    try:
        if file.id.valid:
            file.close()
    finally:
        temporary.unlink(missing_ok=True)


class RecordingWriter:
    """Incremental, atomic writer: ``append_*`` while recording, :meth:`close` to publish.

    Used as a context manager, an exception inside the block aborts: the temporary file is
    deleted and nothing appears under ``path`` (an existing file there is left as it was).
    Bad arguments or data raise :class:`~augerviz.errors.InputError` naming ``path``.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        sample_rate_hz: float,
        channel_names: Sequence[str],
        sensor_position_m: float,
        title: str,
        site: str,
        gear_teeth: int = DEFAULT_GEAR_TEETH,
        start_time_s: float = 0.0,
        compression: bool = True,
        ldv_dtype: DTypeLike = np.float32,
        drill_profile: DrillProfile | None = None,
    ) -> None:
        self.path = Path(path)
        names = tuple(channel_names)
        dtype = np.dtype(ldv_dtype)
        for what, text in (("title", title), ("site", site), *(("channel name", n) for n in names)):
            self._check_text(what, text)
        self._check_arguments(sample_rate_hz, names, sensor_position_m, gear_teeth, start_time_s)
        if dtype not in (np.dtype(np.float32), np.dtype(np.float64)):
            self._fail(f"ldv_dtype must be float32 or float64, got {dtype}")
        self._dtype = dtype
        self._n_channels = len(names)
        self._filters = dict(COMPRESSION) if compression else {}
        self._tmp = self.path.with_name(f".{self.path.name}.{secrets.token_hex(4)}.tmp")
        try:
            self._file = h5py.File(self._tmp, "x")
        except OSError as exc:
            self._fail(f"cannot create {self._tmp} ({exc})")
        self._finalizer = weakref.finalize(self, _discard, self._file, self._tmp)
        try:
            create_layout(
                self._file,
                names=names,
                rate_hz=sample_rate_hz,
                position_m=sensor_position_m,
                title=title,
                site=site,
                teeth=gear_teeth,
                start_s=start_time_s,
                dtype=self._dtype,
                filters=self._filters,
                drill_profile=drill_profile,
            )
        except BaseException:
            self.abort()
            raise
        self.n_samples = 0
        self.telemetry_rows = 0
        self.truth_rows = 0
        self._last_telemetry_s = -math.inf
        self._last_truth_s = -math.inf

    def _fail(self, problem: str) -> NoReturn:
        raise InputError(f"{self.path}: {problem}")

    def _check_text(self, what: str, text: object) -> None:
        if not isinstance(text, str) or "\x00" in text:
            self._fail(f"{what} must be a string without NUL characters, got {text!r}")
        try:
            text.encode("utf-8")
        except UnicodeEncodeError:
            self._fail(f"{what} {text!r} is not encodable as UTF-8")

    def _check_arguments(
        self, rate_hz: float, names: tuple[str, ...], position_m: float, teeth: int, start_s: float
    ) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0.0):
            self._fail(f"sample_rate_hz must be finite and > 0, got {rate_hz}")
        if not names or len(set(names)) != len(names) or not all(names):
            self._fail(f"channel_names must be distinct, non-empty and ≥ 1, got {names}")
        if not (math.isfinite(position_m) and position_m >= 0.0):
            self._fail(f"sensor_position_m must be finite and ≥ 0, got {position_m}")
        if isinstance(teeth, bool) or int(teeth) != teeth or teeth < 1:
            self._fail(f"gear_teeth must be a positive integer, got {teeth}")
        if not math.isfinite(start_s):
            self._fail(f"start_time_s must be finite, got {start_s}")

    def _require_open(self) -> h5py.File:
        if not self._finalizer.alive:
            raise RuntimeError(f"RecordingWriter for {self.path} is already closed")
        return self._file

    @staticmethod
    def _extend(ds: h5py.Dataset, values: ArrayLike) -> None:
        block = np.asarray(values)
        start = ds.shape[0]
        ds.resize(start + block.shape[0], axis=0)
        ds[start:] = block

    def append_ldv(self, block: ArrayLike) -> None:
        """Append ``(n, channels)`` velocity samples in m/s (a 1-D block if one channel).
        NaN marks a dropout; Inf (also a value beyond float32 range) is refused."""
        f = self._require_open()
        array = np.asarray(block, dtype=np.float64)
        if array.ndim == 1 and self._n_channels == 1:
            array = array[:, np.newaxis]
        if array.ndim != 2 or array.shape[1] != self._n_channels:
            self._fail(f"LDV block has shape {array.shape}, expected (n, {self._n_channels})")
        with np.errstate(over="ignore"):
            stored = array.astype(self._dtype)
        bad = np.argwhere(np.isinf(stored))
        if bad.size:
            row, col = (int(v) for v in bad[0])
            reason = "is Inf" if np.isinf(array[row, col]) else f"exceeds the {self._dtype} range"
            self._fail(f"LDV sample {self.n_samples + row}, channel {col} {reason}")
        self._extend(f["ldv/velocity"], stored)
        self.n_samples += stored.shape[0]

    def append_telemetry(self, rows: Telemetry | TelemetrySample) -> None:
        """Append telemetry rows; times must keep increasing across calls."""
        f = self._require_open()
        if isinstance(rows, TelemetrySample):
            rows = Telemetry(
                **{n: np.array([getattr(rows, n)]) for n in ("time_s", *TELEMETRY_FIELDS)}
            )
        if len(rows) == 0:
            return
        first_s = float(rows.time_s[0])
        if first_s <= self._last_telemetry_s:
            self._fail(f"telemetry time {first_s!r} s does not follow {self._last_telemetry_s!r} s")
        for name, column in rows.columns().items():
            self._extend(f[f"telemetry/{name}"], column)
        self._last_telemetry_s = float(rows.time_s[-1])
        self.telemetry_rows += len(rows)

    def append_truth(self, rows: Truth) -> None:
        """Append ground-truth rows (synthetic sessions); ``/truth`` exists once any is added."""
        f = self._require_open()
        if len(rows) == 0:
            return
        first_s = float(rows.time_s[0])
        if first_s <= self._last_truth_s:
            self._fail(f"truth time {first_s!r} s does not follow {self._last_truth_s!r} s")
        if "truth" not in f:
            create_truth_tables(f, self._filters)
        self._extend(f["truth/time_s"], rows.time_s)
        self._extend(f["truth/condition"], np.array(rows.condition, dtype=object))
        self._extend(f["truth/severity"], rows.severity)
        self._extend(f["truth/location_m"], rows.location_m)
        self._last_truth_s = float(rows.time_s[-1])
        self.truth_rows += len(rows)

    def append_truth_row(
        self, time_s: float, condition: str, severity: float, location_m: float = math.nan
    ) -> None:
        """Append one ground-truth row: ``condition`` holds from ``time_s`` on."""
        try:
            rows = Truth.from_rows([(time_s, condition, severity, location_m)])
        except InputError as exc:
            self._fail(str(exc))
        self.append_truth(rows)

    @classmethod
    def live(
        cls, path: str | os.PathLike[str], header: RecordingHeader, **options: Any
    ) -> LiveRecordingWriter:
        """A growing recording readable while it is written (HDF5 SWMR), for acquisition code:
        see :class:`augerviz.recording.live.LiveRecordingWriter` (``options`` go to it)."""
        from augerviz.recording.live import LiveRecordingWriter

        return LiveRecordingWriter(path, header, **options)

    def close(self) -> Path:
        """Check completeness, flush, and atomically move the file to :attr:`path`."""
        f = self._require_open()
        problem = None
        if self.n_samples == 0:
            problem = "no LDV samples were written"
        elif self.telemetry_rows == 0:
            problem = "no telemetry rows were written"
        if problem is not None:
            self.abort()
            self._fail(problem)
        try:
            f.flush()
            f.close()
            with open(self._tmp, "rb") as handle:
                os.fsync(handle.fileno())
            os.replace(self._tmp, self.path)
        except OSError as exc:
            self.abort()
            self._fail(f"cannot write ({exc})")
        self._finalizer.detach()
        return self.path

    def abort(self) -> None:
        """Discard everything written; nothing appears under :attr:`path`. Idempotent."""
        self._finalizer()

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            self.abort()
        elif not self.closed:
            self.close()


def write_recording(
    path: str | os.PathLike[str],
    *,
    ldv: ArrayLike,
    sample_rate_hz: float,
    channel_names: Sequence[str],
    sensor_position_m: float,
    telemetry: Telemetry,
    truth: Truth | None = None,
    title: str,
    site: str,
    gear_teeth: int = DEFAULT_GEAR_TEETH,
    start_time_s: float = 0.0,
    compression: bool = True,
    ldv_dtype: DTypeLike = np.float32,
    drill_profile: DrillProfile | None = None,
) -> Path:
    """Write a complete recording atomically; ``ldv`` is ``(n_samples, n_channels)`` in m/s.

    ``ldv_dtype`` float32 (default, half the size) or float64; ``compression`` gzip+shuffle.
    Returns ``Path(path)``. Bad input raises :class:`InputError` and writes nothing.
    """
    samples = np.asarray(ldv)
    if samples.ndim != 2:
        raise InputError(f"{path}: ldv must be 2-D (samples, channels), got {samples.shape}")
    with RecordingWriter(
        path,
        sample_rate_hz=sample_rate_hz,
        channel_names=channel_names,
        sensor_position_m=sensor_position_m,
        title=title,
        site=site,
        gear_teeth=gear_teeth,
        start_time_s=start_time_s,
        compression=compression,
        ldv_dtype=ldv_dtype,
        drill_profile=drill_profile,
    ) as writer:
        step = 16 * LDV_CHUNK_ROWS
        for lo in range(0, samples.shape[0], step):
            writer.append_ldv(samples[lo : lo + step])
        writer.append_telemetry(telemetry)
        if truth is not None:
            writer.append_truth(truth)
        return writer.close()
