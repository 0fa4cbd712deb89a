"""Live recordings: the v1 format written append-wise while the drill turns (HDF5 SWMR).

A :class:`LiveRecordingWriter` (``RecordingWriter.live(path, header)``) is what acquisition
code uses::

    with RecordingWriter.live("live.h5", header) as w:
        for ldv_block, telemetry_rows in daq:
            w.append(ldv_block, telemetry_rows)

The layout is the v1 layout of :mod:`augerviz.recording.reader` (chunked, resizable datasets)
in an HDF5 ``libver="latest"`` file in single-writer/multiple-reader mode, plus the root
attribute ``complete``: 0 while it is written, 1 once closed cleanly (files without it were
written in one go and are complete). SWMR forbids creating attributes once it is on, so
``complete`` is created (0) before and only its value is set at the close.

Appended data is buffered and written at *flush points*: at least every ``flush_every_s`` of
LDV data (default 1 s), on :meth:`~LiveRecordingWriter.flush` and at the close. A flush
writes the telemetry, then the truth, then the LDV, and ``fsync`` s the file, so at every flush
point the file on disk is a valid v1 recording (``complete = 0``) whose telemetry holds every
row timed before the end of its LDV: a follower can diagnose a window as soon as its last
sample is in the file. The file appears under its name (renamed from a hidden temporary in
the same directory) at the first flush holding a sample and a telemetry row, so the reader
never sees an empty file. A writer killed at any moment leaves the data of its last flush
(SIGKILL or power loss: at most ``flush_every_s`` of data plus the block being appended).

Everything appended is checked with the reader's own checks and messages
(:mod:`augerviz.recording.validation`), the header as :mod:`augerviz.recording.header`
describes; a refused block raises :class:`~augerviz.errors.InputError` and leaves the file as
it was. A file whose writer died is made an ordinary complete file by
:func:`~augerviz.recording.repair.repair_recording`.
"""

from __future__ import annotations

import math
import os
import secrets
import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, NoReturn

import h5py
import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from augerviz.errors import InputError
from augerviz.recording.header import RecordingHeader, check_header, create_header_layout
from augerviz.recording.layout import COMPRESSION, create_truth_tables
from augerviz.recording.repair import fsync_directory, repair_recording
from augerviz.recording.types import (
    TELEMETRY_FIELDS,
    Telemetry,
    TelemetrySample,
    Truth,
    check_increasing,
    check_no_inf,
)
from augerviz.recording.validation import COMPLETE, check_velocity_block

__all__ = ["DEFAULT_FLUSH_EVERY_S", "LiveRecordingWriter", "RecordingHeader", "repair_recording"]

#: Data seconds between flush points (the issue's bound is 2 s of data lost on a crash).
DEFAULT_FLUSH_EVERY_S = 1.0
_TIME = "/telemetry/time_s"
_COLUMNS = ("time_s", *TELEMETRY_FIELDS)


def _columns_of(
    rows: Telemetry | TelemetrySample | Sequence[TelemetrySample],
) -> dict[str, NDArray[np.float64]]:
    """Telemetry rows as float64 columns, not yet checked (the reader's checks follow)."""
    if isinstance(rows, Telemetry):
        return rows.columns()
    if isinstance(rows, TelemetrySample):
        rows = (rows,)
    try:
        return {
            name: np.array([float(getattr(r, name)) for r in rows], dtype=np.float64)
            for name in _COLUMNS
        }
    except (AttributeError, TypeError, ValueError) as exc:
        raise InputError(f"telemetry rows must be TelemetrySample s ({exc})") from None


class LiveRecordingWriter:
    """Append-wise SWMR writer of a live recording (see the module docstring).

    ``truth=True`` creates the ``/truth`` table (synthetic sessions: :meth:`append` then takes
    ``truth`` rows). As a context manager, a normal exit closes cleanly (``complete = 1``); an
    exception flushes what was accepted and closes with ``complete = 0`` (the recording is
    valid but was cut short). Bad arguments or data raise :class:`InputError` ``"<path>: …"``.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        header: RecordingHeader,
        *,
        truth: bool = False,
        flush_every_s: float = DEFAULT_FLUSH_EVERY_S,
        compression: bool = True,
        ldv_dtype: DTypeLike = np.float32,
    ) -> None:
        self.path = Path(path)
        self.header = header
        dtype = np.dtype(ldv_dtype)
        if dtype not in (np.dtype(np.float32), np.dtype(np.float64)):
            self._fail(f"ldv_dtype must be float32 or float64, got {dtype}")
        if not (math.isfinite(flush_every_s) and flush_every_s > 0.0):
            self._fail(f"flush_every_s must be finite and > 0, got {flush_every_s}")
        try:
            check_header(header, dtype)
        except InputError as exc:
            self._fail(str(exc))
        self._dtype = dtype
        self._rate_hz = float(header.sample_rate_hz)
        self._start_s = float(header.start_time_s)
        self._n_channels = len(header.channel_names)
        self._flush_samples = max(1, round(flush_every_s * self._rate_hz))
        self._tmp = self.path.with_name(f".{self.path.name}.{secrets.token_hex(4)}.tmp")
        try:
            self._file = h5py.File(self._tmp, "x", libver="latest")
        except OSError as exc:
            self._fail(f"cannot create {self._tmp} ({exc})")
        try:
            filters = dict(COMPRESSION) if compression else {}
            create_header_layout(self._file, header, dtype, filters)
            if truth:
                create_truth_tables(self._file, filters)
            self._file.attrs[COMPLETE] = np.int64(0)
            self._file.swmr_mode = True  # no new objects or attributes from here on
        except BaseException:
            self._file.close()
            self._tmp.unlink(missing_ok=True)
            raise
        self._has_truth = truth
        self._published = False
        self._ldv: list[NDArray[Any]] = []
        self._telemetry: list[dict[str, NDArray[np.float64]]] = []
        self._truth: list[Truth] = []
        self._buffered = 0
        #: Accepted so far (flushed or buffered).
        self.n_samples = 0
        self.telemetry_rows = 0
        self.truth_rows = 0
        #: Written to disk at the last flush point.
        self.flushed_samples = 0
        self.flushed_wall_s: float | None = None
        self._last_telemetry_s = -math.inf
        self._last_truth_s = -math.inf

    # ----------------------------------------------------------------- checks
    def _fail(self, problem: str) -> NoReturn:
        raise InputError(f"{self.path}: {problem}")

    def _require_open(self) -> h5py.File:
        if not self._file.id.valid:
            raise RuntimeError(f"LiveRecordingWriter for {self.path} is already closed")
        return self._file

    @property
    def end_time_s(self) -> float:
        """Time just after the last accepted LDV sample."""
        return self._start_s + self.n_samples / self._rate_hz

    def _checked_ldv(self, block: ArrayLike) -> NDArray[Any]:
        try:
            array = np.asarray(block, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"LDV block is not numeric ({exc})") from None
        if array.ndim == 1 and self._n_channels == 1:
            array = array[:, np.newaxis]
        if array.ndim != 2 or array.shape[1] != self._n_channels:
            raise InputError(f"LDV block has shape {array.shape}, expected (n, {self._n_channels})")
        with np.errstate(over="ignore"):
            stored = array.astype(self._dtype)
        check_velocity_block(stored, self.n_samples, self._rate_hz, self._start_s)
        return stored

    def _checked_telemetry(self, rows: dict[str, NDArray[np.float64]]) -> None:
        time_s = np.concatenate(([self._last_telemetry_s], rows["time_s"]))
        if self.telemetry_rows == 0:
            time_s = time_s[1:]
        check_increasing(_TIME, time_s, offset=max(0, self.telemetry_rows - 1))
        for name in TELEMETRY_FIELDS:
            check_no_inf(f"/telemetry/{name}", rows[name], offset=self.telemetry_rows)
        first_s = float(rows["time_s"][0])
        if first_s < self.end_time_s:
            raise InputError(
                f"{_TIME} row {self.telemetry_rows} at {first_s!r} s is before the end of the "
                f"LDV already appended ({self.end_time_s!r} s): append each telemetry row with "
                "(or before) the LDV block its time falls in"
            )

    def _checked_truth(self, rows: Truth) -> None:
        if not self._has_truth:
            raise InputError("truth rows given, but the writer was opened without truth=True")
        time_s = np.concatenate(([self._last_truth_s], rows.time_s))
        if self.truth_rows == 0:
            time_s = time_s[1:]
        check_increasing("/truth/time_s", time_s, offset=max(0, self.truth_rows - 1))

    # ----------------------------------------------------------------- writing
    def append(
        self,
        ldv: ArrayLike | None = None,
        telemetry: Telemetry | TelemetrySample | Sequence[TelemetrySample] | None = None,
        truth: Truth | None = None,
    ) -> None:
        """Append an ``(n, channels)`` LDV block in m/s (NaN marks a dropout) and the telemetry
        rows timed in it (or before its end); flushes once ``flush_every_s`` of LDV is buffered.

        Telemetry rows must not be timed before the end of LDV appended by earlier calls (a
        follower relies on it). Nothing of a refused call is kept."""
        self._require_open()
        try:
            rows = None if telemetry is None else _columns_of(telemetry)
            if rows is not None and not rows["time_s"].size:
                rows = None
            if rows is not None:
                self._checked_telemetry(rows)
            if truth is not None and len(truth):
                self._checked_truth(truth)
            stored = None if ldv is None else self._checked_ldv(ldv)
        except InputError as exc:
            self._fail(str(exc))
        if rows is not None:
            self._telemetry.append(rows)
            self.telemetry_rows += rows["time_s"].size
            self._last_telemetry_s = float(rows["time_s"][-1])
        if truth is not None and len(truth):
            self._truth.append(truth)
            self.truth_rows += len(truth)
            self._last_truth_s = float(truth.time_s[-1])
        if stored is not None and stored.shape[0]:
            self._ldv.append(stored)
            self._buffered += stored.shape[0]
            self.n_samples += stored.shape[0]
        if self._buffered >= self._flush_samples:
            self.flush()

    @staticmethod
    def _extend(ds: h5py.Dataset, values: ArrayLike) -> None:
        block = np.asarray(values)
        start = ds.shape[0]
        ds.resize(start + block.shape[0], axis=0)
        ds[start:] = block
        ds.flush()

    def flush(self) -> None:
        """Write everything buffered (telemetry, truth, then LDV) and ``fsync``; publish the
        file under its name at the first flush with a sample and a telemetry row."""
        f = self._require_open()
        if self._telemetry:
            for name in _COLUMNS:
                column = np.concatenate([rows[name] for rows in self._telemetry])
                self._extend(f[f"telemetry/{name}"], column)
            self._telemetry.clear()
        if self._truth:
            for rows in self._truth:
                self._extend(f["truth/time_s"], rows.time_s)
                self._extend(f["truth/condition"], np.array(rows.condition, dtype=object))
                self._extend(f["truth/severity"], rows.severity)
                self._extend(f["truth/location_m"], rows.location_m)
            self._truth.clear()
        if self._ldv:
            self._extend(f["ldv/velocity"], np.concatenate(self._ldv))
            self._ldv.clear()
            self._buffered = 0
        f.flush()
        os.fsync(f.id.get_vfd_handle())
        self.flushed_samples = self.n_samples
        self.flushed_wall_s = time.time()
        if not self._published and self.n_samples and self.telemetry_rows:
            os.replace(self._tmp, self.path)
            fsync_directory(self.path.parent)
            self._published = True

    def close(self, *, complete: bool = True) -> Path:
        """Flush, mark the file complete (``complete=False``: leave it marked incomplete) and
        close. A recording without a sample or a telemetry row is refused and discarded."""
        f = self._require_open()
        try:
            self.flush()
        except BaseException:
            self._abandon()
            raise
        if not self._published:
            problem = "no LDV samples" if not self.n_samples else "no telemetry rows"
            self._abandon()
            self._fail(f"{problem} were written")
        if complete:
            f.attrs[COMPLETE] = np.int64(1)
        f.close()
        return self.path

    def _abandon(self) -> None:
        if self._file.id.valid:
            self._file.close()
        if not self._published:
            self._tmp.unlink(missing_ok=True)

    @property
    def closed(self) -> bool:
        return not self._file.id.valid

    def __enter__(self) -> LiveRecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self.closed:
            return
        if exc_type is None:
            self.close()
            return
        try:  # keep what was accepted: the acquisition so far is a valid, cut-short recording
            self.close(complete=False)
        except (InputError, OSError):
            self._abandon()
