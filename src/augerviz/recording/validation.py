"""Validation of an open ``augerviz.recording`` HDF5 file (format in
:mod:`augerviz.recording.reader`).

:func:`load_header` checks the whole file — root attributes, ``/ldv/velocity`` (its shape, dtype
and attributes, then every sample, streamed in blocks, for Inf and NaN dropouts), the
``/telemetry`` table (the drill it describes must be physical: an auger length > 0, a depth
within the auger, the sensor on it) and the optional ``/truth`` table — and returns the summary
with the (small) telemetry and truth tables. What a dataset declares is checked against what it
stores before anything is read (:mod:`augerviz.recording.storage`), so the work is bounded by
the file's size; the scan can be stopped between blocks (``should_stop``). Problems raise
:class:`~augerviz.errors.InputError` with a one-line message that names the dataset but not
the file: :class:`augerviz.recording.reader.Recording` prefixes the path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import h5py
import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.recording.bounds import check_drill, check_sample_rate
from augerviz.recording.drill_profile import read_profile
from augerviz.recording.storage import (
    MAX_CHANNELS,
    MAX_LDV_VALUES,
    MAX_TABLE_ROWS,
    ValidationCancelled,
    check_attribute_size,
    check_link,
    check_stored,
)
from augerviz.recording.types import (
    DEFAULT_GEAR_TEETH,
    FORMAT_NAME,
    FORMAT_VERSION,
    MAX_REPORTED_RUNS,
    TELEMETRY_FIELDS,
    NanGaps,
    RecordingInfo,
    Telemetry,
    Truth,
    check_increasing,
    check_no_inf,
)

__all__ = [
    "TABLES",
    "NanRunCounter",
    "check_velocity_block",
    "common_rows",
    "load_header",
    "read_complete",
    "scan_block_rows",
]

VELOCITY = "/ldv/velocity"
COMPLETE = "complete"
_ROOT = "the root group"
_SCAN_VALUES = 1 << 21  # values per block when streaming the samples (16 MB as float64)

StopCheck = Callable[[], bool]


class NanRunCounter:
    """Counts NaN values and runs of rows holding a NaN, fed block by block (runs crossing a
    block boundary are merged); keeps the first :data:`MAX_REPORTED_RUNS` runs as index pairs
    ``[start, stop)``."""

    def __init__(self) -> None:
        self.nan_values = 0
        self.run_count = 0
        self.runs: list[tuple[int, int]] = []
        self._open: int | None = None
        self._end = 0

    def feed(self, row_has_nan: NDArray[np.bool_], offset: int, nan_values: int) -> None:
        n = int(row_has_nan.size)
        self.nan_values += nan_values
        self._end = offset + n
        if n == 0:
            return
        edges = np.diff(np.concatenate(([False], row_has_nan, [False])).astype(np.int8))
        starts = np.flatnonzero(edges == 1) + offset
        stops = np.flatnonzero(edges == -1) + offset
        if self._open is not None:
            if row_has_nan[0]:
                starts[0] = self._open
            else:
                self._emit(np.array([self._open]), np.array([offset]))
            self._open = None
        if stops.size and stops[-1] == offset + n:
            self._open = int(starts[-1])
            starts, stops = starts[:-1], stops[:-1]
        self._emit(starts, stops)

    def _emit(self, starts: NDArray[np.intp], stops: NDArray[np.intp]) -> None:
        self.run_count += int(starts.size)
        room = MAX_REPORTED_RUNS - len(self.runs)
        if room > 0:
            self.runs.extend(zip(starts[:room].tolist(), stops[:room].tolist(), strict=True))

    def finish(self) -> None:
        if self._open is not None:
            self._emit(np.array([self._open]), np.array([self._end]))
            self._open = None


def _attr(obj: h5py.HLObject, name: str, where: str, default: Any = None) -> Any:
    if name in obj.attrs:
        check_attribute_size(obj, name, where)
        value = obj.attrs[name]
        if isinstance(value, np.ndarray) and value.shape in ((), (1,)):
            value = value.reshape(()).item()
        return value
    if default is None:
        raise InputError(f"missing attribute '{name}' on {where}")
    return default


def _shown(value: Any) -> str:
    """``value`` on one short line (an array attribute prints over several)."""
    text = repr(value) if isinstance(value, str | bytes) else " ".join(str(value).split())
    return text if len(text) <= 80 else text[:77] + "…"


def _text(value: Any, what: str) -> str:
    if isinstance(value, bytes | np.bytes_):
        try:
            return bytes(value).decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{what} is not UTF-8 text") from None
    if isinstance(value, str):
        return value
    raise InputError(f"{what} must be a string, got {_shown(value)}")


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        raise InputError(f"{what} must be a number, got {_shown(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise InputError(f"{what} must be finite, got {number}")
    return number


def _root(f: h5py.File) -> tuple[str, str, int]:
    fmt = _text(_attr(f, "format", _ROOT), "root attribute 'format'")
    if fmt != FORMAT_NAME:
        raise InputError(f"root attribute 'format' is {fmt!r}, expected {FORMAT_NAME!r}")
    version = _number(_attr(f, "format_version", _ROOT), "root attribute 'format_version'")
    if version != FORMAT_VERSION:
        raise InputError(
            f"unsupported format_version {version:g} (this reader supports {FORMAT_VERSION})"
        )
    title = _text(_attr(f, "title", _ROOT), "root attribute 'title'")
    site = _text(_attr(f, "site", _ROOT), "root attribute 'site'")
    teeth = _number(
        _attr(f, "gear_teeth", _ROOT, DEFAULT_GEAR_TEETH), "root attribute 'gear_teeth'"
    )
    if teeth != int(teeth) or teeth < 1:
        raise InputError(f"root attribute 'gear_teeth' must be a positive integer, got {teeth:g}")
    return title, site, int(teeth)


def _dataset(f: h5py.File, name: str) -> h5py.Dataset:
    check_link(f, name)
    obj = f.get(name)
    if obj is None:
        raise InputError(f"missing dataset {name}")
    if not isinstance(obj, h5py.Dataset):
        raise InputError(f"{name} is not a dataset")
    return obj


def _require_float(ds: h5py.Dataset) -> None:
    if ds.dtype.kind != "f" or ds.dtype.itemsize not in (4, 8):
        raise InputError(f"{ds.name} has dtype {ds.dtype}, expected float32 or float64")


def _channel_names(ds: h5py.Dataset, n_channels: int) -> tuple[str, ...]:
    if "channel_names" not in ds.attrs:
        raise InputError(f"missing attribute 'channel_names' on {VELOCITY}")
    check_attribute_size(ds, "channel_names", VELOCITY)
    raw = ds.attrs["channel_names"]
    items = [raw] if isinstance(raw, str | bytes) else list(np.asarray(raw).reshape(-1))
    names = tuple(_text(v, f"{VELOCITY} channel name") for v in items)
    if len(names) != n_channels:
        raise InputError(
            f"{VELOCITY} has {n_channels} channel(s) but 'channel_names' lists {len(names)}"
        )
    if len(set(names)) != len(names) or not all(names):
        raise InputError(f"{VELOCITY} channel_names must be distinct and non-empty: {names}")
    return names


def scan_block_rows(ds: h5py.Dataset) -> int:
    """Rows per streaming block: about :data:`_SCAN_VALUES` values, whole chunks."""
    rows = max(1, _SCAN_VALUES // max(1, ds.shape[1]))
    if ds.chunks:
        rows = max(1, rows // ds.chunks[0]) * ds.chunks[0]
    return rows


def _read_block(ds: h5py.Dataset, start: int, stop: int) -> NDArray[np.floating]:
    """One streamed block of the scan (the unit of its work; tests count the calls)."""
    block: NDArray[np.floating] = ds[start:stop]
    return block


def _scan_velocity(
    ds: h5py.Dataset, rate_hz: float, start_s: float, should_stop: StopCheck | None
) -> NanGaps:
    counter = NanRunCounter()
    step = scan_block_rows(ds)
    for lo in range(0, ds.shape[0], step):
        if should_stop is not None and should_stop():
            raise ValidationCancelled(f"validation stopped at sample {lo} of {ds.shape[0]}")
        block = _read_block(ds, lo, lo + step)
        finite = np.isfinite(block)
        if finite.all():
            counter.feed(np.zeros(block.shape[0], dtype=bool), lo, 0)
            continue
        check_velocity_block(block, lo, rate_hz, start_s)
        nan = ~finite
        counter.feed(nan.any(axis=1), lo, int(nan.sum()))
    counter.finish()
    runs = tuple((start_s + a / rate_hz, start_s + b / rate_hz) for a, b in counter.runs)
    return NanGaps(counter.nan_values, counter.run_count, runs)


def check_velocity_block(
    block: NDArray[np.floating[Any]], offset: int, rate_hz: float, start_s: float
) -> None:
    """Raise the reader's :class:`InputError` if ``block`` (samples ``offset…`` of
    ``/ldv/velocity``, as stored) holds ±Inf; NaN dropouts are allowed."""
    inf = np.argwhere(np.isinf(block))
    if inf.size:
        row, col = (int(v) for v in inf[0])
        raise InputError(
            f"{VELOCITY} contains Inf (sample {offset + row}, channel {col}, "
            f"t = {start_s + (offset + row) / rate_hz:.6g} s)"
        )


def read_complete(f: h5py.File) -> bool:
    """The root attribute ``complete`` (0 while a live recording is being written or after
    its writer died, 1 once closed cleanly); a file without it was written in one go."""
    if COMPLETE not in f.attrs:
        return True
    value = _number(_attr(f, COMPLETE, _ROOT), f"root attribute '{COMPLETE}'")
    if value not in (0.0, 1.0):
        raise InputError(f"root attribute '{COMPLETE}' must be 0 or 1, got {value:g}")
    return value == 1.0


def _gaps(column: NDArray[np.float64], time_s: NDArray[np.float64]) -> NanGaps:
    counter = NanRunCounter()
    nan = np.isnan(column)
    counter.feed(nan, 0, int(nan.sum()))
    counter.finish()
    last = time_s.size - 1
    runs = tuple((float(time_s[a]), float(time_s[min(b, last)])) for a, b in counter.runs)
    return NanGaps(counter.nan_values, counter.run_count, runs)


def _vector(
    f: h5py.File, name: str, rows: int | None, live_rows: int | None = None
) -> NDArray[np.float64]:
    ds = _dataset(f, name)
    if ds.ndim != 1:
        raise InputError(f"{name} must be 1-D, got shape {ds.shape}")
    if live_rows is not None:
        _require_float(ds)
        return np.asarray(ds[:live_rows], dtype=np.float64)
    if rows is not None and ds.shape[0] != rows:
        raise InputError(f"{name} has {ds.shape[0]} rows, expected {rows} (as time_s)")
    _require_float(ds)
    check_stored(ds, MAX_TABLE_ROWS)
    return np.asarray(ds[()], dtype=np.float64)


#: The tables and their columns, which a live writer extends one after the other.
TABLES: dict[str, tuple[str, ...]] = {
    "/telemetry": ("time_s", *TELEMETRY_FIELDS),
    "/truth": ("time_s", "condition", "severity", "location_m"),
}


def common_rows(f: h5py.File, group: str) -> int | None:
    """The common length of the 1-D columns of table ``group`` (:data:`TABLES`) that ``f``
    holds; None if it holds none."""
    lengths = []
    for name in TABLES[group]:
        ds = f.get(f"{group}/{name}")
        if isinstance(ds, h5py.Dataset) and ds.ndim == 1:
            lengths.append(ds.shape[0])
    return min(lengths) if lengths else None


def _live_rows(f: h5py.File, group: str, complete: bool) -> int | None:
    """Rows to read of a table of an incomplete (live) file: its columns are extended one
    after the other (and a killed writer may stop between two), so up to their common
    length; None for a complete file, whose columns must agree."""
    return None if complete else common_rows(f, group)


def _telemetry(f: h5py.File, complete: bool = True) -> tuple[Telemetry, dict[str, NanGaps]]:
    live = _live_rows(f, "/telemetry", complete)
    time_s = _vector(f, "/telemetry/time_s", None, live)
    if time_s.size == 0:
        raise InputError("/telemetry/time_s has zero rows")
    check_increasing("/telemetry/time_s", time_s)
    columns = {"time_s": time_s}
    gaps: dict[str, NanGaps] = {}
    for name in TELEMETRY_FIELDS:
        column = _vector(f, f"/telemetry/{name}", time_s.size, live)
        check_no_inf(f"/telemetry/{name}", column)
        columns[name] = column
        gaps[name] = _gaps(column, time_s)
    return Telemetry.from_columns(columns), gaps


def _truth(f: h5py.File, complete: bool = True) -> Truth | None:
    if "truth" not in f:
        return None
    live = _live_rows(f, "/truth", complete)
    time_s = _vector(f, "/truth/time_s", None, live)
    check_increasing("/truth/time_s", time_s)
    severity = _vector(f, "/truth/severity", time_s.size, live)
    location = _vector(f, "/truth/location_m", time_s.size, live)
    ds = _dataset(f, "/truth/condition")
    if h5py.check_string_dtype(ds.dtype) is None or ds.ndim != 1:
        raise InputError(f"/truth/condition must be a 1-D string dataset, got {ds.dtype}")
    if live is None and ds.shape[0] != time_s.size:
        raise InputError(f"/truth/condition has {ds.shape[0]} rows, expected {time_s.size}")
    check_stored(ds, MAX_TABLE_ROWS)
    try:
        condition = tuple(str(c) for c in ds.asstr()[: time_s.size])
    except UnicodeDecodeError:
        raise InputError("/truth/condition is not UTF-8 text") from None
    try:
        return Truth(time_s=time_s, condition=condition, severity=severity, location_m=location)
    except InputError as exc:
        # "truth severity 2.0 at index 3 …" → "/truth/severity 2.0 at index 3 …"
        raise InputError(str(exc).replace("truth ", "/truth/", 1)) from None


def load_header(
    f: h5py.File,
    path: str,
    *,
    should_stop: StopCheck | None = None,
    max_values: int = MAX_LDV_VALUES,
) -> tuple[RecordingInfo, Telemetry, Truth | None]:
    """Validate everything in ``f``; return the summary, the telemetry and the truth (or None).

    ``should_stop`` is called between blocks of the LDV scan; when it returns True the scan
    raises :class:`~augerviz.recording.storage.ValidationCancelled`. ``max_values`` caps the
    LDV values (samples × channels) the file may declare (a server can lower it).
    Raises :class:`InputError` (message without the path) on the first problem found;
    h5py's ``OSError`` for unreadable data propagates.
    """
    title, site, gear_teeth = _root(f)
    complete = read_complete(f)
    ds = _dataset(f, VELOCITY)
    if ds.ndim != 2 or ds.shape[1] < 1:
        raise InputError(f"{VELOCITY} must be 2-D (samples, channels ≥ 1), got shape {ds.shape}")
    if ds.shape[1] > MAX_CHANNELS:
        raise InputError(f"{VELOCITY} has {ds.shape[1]} channels, at most {MAX_CHANNELS}")
    _require_float(ds)
    if ds.shape[0] == 0:
        raise InputError(f"{VELOCITY} has zero samples")
    check_stored(ds, max_values)
    rate_hz = _number(_attr(ds, "sample_rate_hz", VELOCITY), f"{VELOCITY} sample_rate_hz")
    check_sample_rate(rate_hz, f"{VELOCITY} sample_rate_hz")
    names = _channel_names(ds, ds.shape[1])
    where = f"{VELOCITY} sensor_position_m"
    position_m = _number(_attr(ds, "sensor_position_m", VELOCITY), where)
    if position_m < 0.0:
        raise InputError(f"{where} must be ≥ 0 (a distance from the head), got {position_m:g}")
    start_s = _number(_attr(ds, "start_time_s", VELOCITY, 0.0), f"{VELOCITY} start_time_s")
    telemetry, telemetry_gaps = _telemetry(f, complete)
    check_drill(telemetry, position_m)
    truth = _truth(f, complete)
    profile = read_profile(f)
    dropouts = _scan_velocity(ds, rate_hz, start_s, should_stop)
    info = RecordingInfo(
        path=path,
        title=title,
        site=site,
        gear_teeth=gear_teeth,
        sample_rate_hz=rate_hz,
        channel_names=names,
        sensor_position_m=position_m,
        start_time_s=start_s,
        n_samples=int(ds.shape[0]),
        ldv_dtype=str(ds.dtype),
        telemetry_rows=len(telemetry),
        truth_rows=None if truth is None else len(truth),
        ldv_dropouts=dropouts,
        telemetry_gaps=telemetry_gaps,
        complete=complete,
        drill_profile=profile,
    )
    return info, telemetry, truth
