"""Import LDV measurements exported by modal-test equipment into an ``augerviz.recording`` file.

CSV (:func:`read_ldv_csv`, :func:`import_csv`)
    UTF-8 text, comma separated (semicolon or tab if the header has no comma). Blank lines and
    lines starting with ``#`` are skipped. The first other line is the header: a ``time_s``
    column and one column per LDV channel, named by its header (e.g.
    ``lateral_x,lateral_y,axial``), velocity in m/s (multiplied by ``velocity_scale``, e.g.
    ``1e-3`` for mm/s). An empty cell or ``nan`` is a dropout (NaN); ``inf`` is refused.
    ``time_s`` (seconds) must be uniform: the rate is ``(n − 1) / (t_last − t_first)``, a whole
    number of hertz if that fits the stamps as well as their printed rounding does, and no stamp
    may be more than ``time_tolerance`` sample periods (default 0.1) off that grid — a skipped
    or repeated sample is an error. The first time is the recording's ``start_time_s``::

        # SigLab export, LDV 1-3
        time_s,lateral_x,lateral_y,axial
        0.0000,1.2e-4,-3.1e-5,2.0e-6
        0.0005,1.1e-4,-2.9e-5,
        ...

Telemetry CSV (:func:`read_telemetry_csv`), optional for both formats
    Same layout: ``time_s`` (strictly increasing, same clock as the LDV) and any of
    ``depth_m``, ``auger_length_m``, ``rotation_speed_rpm``, ``auger_torque_Nm``,
    ``bit_torque_Nm``, ``downhole_force_N`` (positive = compression), ``rate_of_penetration_mm_s``;
    other columns are ignored. A column it lacks takes the caller's constant if given
    (``depth_m``, ``auger_length_m``, ``rotation_speed_rpm``), else NaN (missing). Without a
    telemetry file the caller must give those three constants; the recording then holds two
    telemetry rows (first and last LDV sample) with torques, force and rate of penetration NaN.

Universal File Format dataset 58 (:mod:`augerviz.recording.uff58`), ASCII or binary
    Read with ``pyuff``. Every dataset-58 function of type 1 (time response) is one channel;
    other datasets and function types (FRFs, spectra) are ignored. All must share the length
    and abscissa (even spacing: ``1 / abscissa_inc`` is the rate — snapped to a whole number of
    hertz when within the format's 6-digit precision; uneven: inferred as for CSV), abscissa
    minimum = ``start_time_s``. Ordinates must be velocity (specific data type 11, or 0/1
    unknown/general). Channel names follow the response direction: ±X → ``lateral_x``,
    ±Y → ``lateral_y``, ±Z → ``axial`` (a negative direction is negated to the + axis),
    others ``node<N>_dir<D>``; repeated names get ``_2``, ``_3`` … (or pass ``channel_names``).

Everything is loaded into memory, then written with
:func:`augerviz.recording.reader.write_recording`.
Bad input raises :class:`~augerviz.errors.InputError` ``"<file>: <problem>"``.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import DTypeLike, NDArray

from augerviz.errors import InputError
from augerviz.recording.reader import (
    DEFAULT_GEAR_TEETH,
    TELEMETRY_FIELDS,
    RecordingInfo,
    Telemetry,
    validate_recording,
    write_recording,
)

__all__ = [
    "DEFAULT_TIME_TOLERANCE",
    "ImportOptions",
    "LdvSignals",
    "import_csv",
    "read_ldv_csv",
    "read_telemetry_csv",
]

PathLike = str | os.PathLike[str]
#: Largest deviation of a time stamp from the uniform grid, in sample periods.
DEFAULT_TIME_TOLERANCE = 0.1


@dataclass(frozen=True, eq=False)
class LdvSignals:
    """LDV channels read from an export: ``samples`` is ``(n, channels)`` float64 m/s."""

    samples: NDArray[np.float64]
    sample_rate_hz: float
    channel_names: tuple[str, ...]
    start_time_s: float


def _check_scale(path: PathLike, velocity_scale: float) -> None:
    if not (math.isfinite(velocity_scale) and velocity_scale != 0.0):
        raise InputError(
            f"{path}: velocity_scale must be finite and non-zero, got {velocity_scale}"
        )


def _read_csv_table(path: PathLike) -> tuple[list[str], NDArray[np.float64], list[int]]:
    """Header names, ``(rows, columns)`` values (empty/``nan`` → NaN) and each row's line."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as handle:
            first = handle.readline()
            while first and (not first.strip() or first.lstrip().startswith("#")):
                first = handle.readline()
            delimiter = ","
            if "," not in first:
                delimiter = ";" if ";" in first else ("\t" if "\t" in first else ",")
            handle.seek(0)
            reader = csv.reader(handle, delimiter=delimiter)
            header: list[str] | None = None
            rows: list[list[float]] = []
            lines: list[int] = []
            for row in reader:
                if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                    continue
                if header is None:
                    header = [cell.strip() for cell in row]
                    continue
                if len(row) != len(header):
                    raise InputError(
                        f"{path}: line {reader.line_num} has {len(row)} fields, "
                        f"the header has {len(header)}"
                    )
                rows.append([_cell(path, reader.line_num, header[i], c) for i, c in enumerate(row)])
                lines.append(reader.line_num)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: cannot read CSV ({' '.join(str(exc).split())})") from None
    if header is None:
        raise InputError(f"{path}: no header line")
    if len(set(header)) != len(header) or not all(header):
        raise InputError(f"{path}: header columns must be distinct and non-empty: {header}")
    if not rows:
        raise InputError(f"{path}: no data rows")
    return header, np.array(rows, dtype=np.float64), lines


def _cell(path: PathLike, line: int, column: str, text: str) -> float:
    text = text.strip()
    if not text or text.lower() == "nan":
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise InputError(
            f"{path}: line {line}, column {column!r}: {text!r} is not a number"
        ) from None
    if math.isinf(value):
        raise InputError(f"{path}: line {line}, column {column!r}: {text!r} is not finite")
    return value


def _time_column(
    path: PathLike, header: list[str], values: NDArray[np.float64], lines: list[int]
) -> NDArray[np.float64]:
    if "time_s" not in header:
        raise InputError(f"{path}: no 'time_s' column (header: {', '.join(header)})")
    time_s = values[:, header.index("time_s")]
    missing = np.flatnonzero(np.isnan(time_s))
    if missing.size:
        raise InputError(f"{path}: line {lines[missing[0]]}: time_s is empty")
    steps = np.flatnonzero(np.diff(time_s) <= 0.0)
    if steps.size:
        i = int(steps[0]) + 1
        raise InputError(
            f"{path}: time_s is not strictly increasing (line {lines[i]}: {float(time_s[i])!r} "
            f"after {float(time_s[i - 1])!r})"
        )
    return time_s


def _grid_deviation(time_s: NDArray[np.float64], rate_hz: float) -> NDArray[np.float64]:
    """Deviation of each time from ``t0 + i / rate``, in sample periods."""
    return (time_s - time_s[0]) * rate_hz - np.arange(time_s.size)


def _uniform_rate(
    path: PathLike, time_s: NDArray[np.float64], lines: Sequence[int] | None, tolerance: float
) -> float:
    """Sample rate of uniformly spaced ``time_s`` (snapped to whole hertz when that fits)."""
    if time_s.size < 2:
        raise InputError(f"{path}: at least 2 samples are needed to infer the sample rate")
    steps = np.diff(time_s)
    typical = float(np.median(steps))
    odd = np.flatnonzero(np.abs(steps - typical) > tolerance * typical)
    if odd.size:  # a skipped, repeated or jittered sample, located at its own line
        i = int(odd[0]) + 1
        where = f"line {lines[i]}" if lines is not None else f"sample {i}"
        raise InputError(
            f"{path}: time is not uniformly sampled ({where}: step {float(steps[i - 1]):.6g} s, "
            f"typical {typical:.6g} s; tolerance {tolerance:g} of a step)"
        )
    rate = (time_s.size - 1) / (time_s[-1] - time_s[0])
    deviation = np.abs(_grid_deviation(time_s, rate))
    whole = float(round(rate))
    if whole > 0:  # whole hertz if it explains the stamps as well as their own rounding does
        whole_deviation = np.abs(_grid_deviation(time_s, whole))
        if whole_deviation.max() <= min(tolerance, max(2.0 * deviation.max(), 1e-6)):
            rate, deviation = whole, whole_deviation
    worst = int(np.argmax(deviation))
    if deviation[worst] > tolerance:
        where = f"line {lines[worst]}" if lines is not None else f"sample {worst}"
        raise InputError(
            f"{path}: time is not uniformly sampled ({where}, t = {float(time_s[worst])!r} s, is "
            f"{deviation[worst]:.3g} sample periods off the {rate:.6g} Hz grid; "
            f"tolerance {tolerance:g})"
        )
    return float(rate)


def read_ldv_csv(
    path: PathLike, *, velocity_scale: float = 1.0, time_tolerance: float = DEFAULT_TIME_TOLERANCE
) -> LdvSignals:
    """Read an LDV CSV export (layout in the module docstring)."""
    _check_scale(path, velocity_scale)
    header, values, lines = _read_csv_table(path)
    time_s = _time_column(path, header, values, lines)
    rate = _uniform_rate(path, time_s, lines, time_tolerance)
    channels = [i for i, name in enumerate(header) if name != "time_s"]
    if not channels:
        raise InputError(f"{path}: no LDV channel column besides time_s")
    return LdvSignals(
        samples=values[:, channels] * velocity_scale,
        sample_rate_hz=rate,
        channel_names=tuple(header[i] for i in channels),
        start_time_s=float(time_s[0]),
    )


def read_telemetry_csv(path: PathLike, *, defaults: dict[str, float] | None = None) -> Telemetry:
    """Read a telemetry CSV; absent columns take ``defaults[name]`` or NaN."""
    header, values, lines = _read_csv_table(path)
    time_s = _time_column(path, header, values, lines)
    known = [name for name in TELEMETRY_FIELDS if name in header]
    if not known:
        raise InputError(
            f"{path}: no telemetry column (expected some of {', '.join(TELEMETRY_FIELDS)})"
        )
    columns: dict[str, Any] = {"time_s": time_s}
    for name in TELEMETRY_FIELDS:
        if name in header:
            columns[name] = values[:, header.index(name)]
        else:
            columns[name] = np.full(time_s.size, (defaults or {}).get(name, math.nan))
    return Telemetry.from_columns(columns)


@dataclass(frozen=True)
class ImportOptions:
    """What an export lacks: where the laser pointed, the drill state, the recording's labels.

    ``telemetry_csv`` gives the drill telemetry; without it ``depth_m``, ``auger_length_m`` and
    ``rotation_speed_rpm`` are required (constants; with it they fill its absent columns).
    ``title`` defaults to the input file's stem.
    """

    sensor_position_m: float
    telemetry_csv: PathLike | None = None
    depth_m: float | None = None
    auger_length_m: float | None = None
    rotation_speed_rpm: float | None = None
    title: str | None = None
    site: str = ""
    gear_teeth: int = DEFAULT_GEAR_TEETH
    ldv_dtype: DTypeLike = np.float32

    def telemetry(self, signals: LdvSignals, source: PathLike) -> Telemetry:
        """The telemetry CSV, or constant rows at the first and last LDV sample."""
        constants = {
            "depth_m": self.depth_m,
            "auger_length_m": self.auger_length_m,
            "rotation_speed_rpm": self.rotation_speed_rpm,
        }
        given = {k: float(v) for k, v in constants.items() if v is not None}
        for name, value in given.items():
            if not math.isfinite(value):
                raise InputError(f"{source}: {name} must be finite, got {value}")
        if self.telemetry_csv is not None:
            return read_telemetry_csv(self.telemetry_csv, defaults=given)
        missing = [k for k in constants if k not in given]
        if missing:
            raise InputError(
                f"{source}: no telemetry file, so {', '.join(missing)} must be given "
                "(the drill state during the measurement)"
            )
        n = signals.samples.shape[0]
        last_s = signals.start_time_s + (n - 1) / signals.sample_rate_hz
        times = [signals.start_time_s] if n == 1 else [signals.start_time_s, last_s]
        return Telemetry.constant(times, **given)  # type: ignore[arg-type]

    def write(self, signals: LdvSignals, source: PathLike, output_path: PathLike) -> RecordingInfo:
        """Write ``signals`` read from ``source`` as a recording; return its summary."""
        write_recording(
            output_path,
            ldv=signals.samples,
            sample_rate_hz=signals.sample_rate_hz,
            channel_names=signals.channel_names,
            sensor_position_m=self.sensor_position_m,
            telemetry=self.telemetry(signals, source),
            title=Path(source).stem if self.title is None else self.title,
            site=self.site,
            gear_teeth=self.gear_teeth,
            start_time_s=signals.start_time_s,
            ldv_dtype=self.ldv_dtype,
        )
        return validate_recording(output_path)


def import_csv(
    csv_path: PathLike,
    output_path: PathLike,
    options: ImportOptions,
    *,
    velocity_scale: float = 1.0,
    time_tolerance: float = DEFAULT_TIME_TOLERANCE,
) -> RecordingInfo:
    """Convert an LDV CSV (and ``options.telemetry_csv``) to a recording at ``output_path``;
    returns the written file's summary."""
    signals = read_ldv_csv(csv_path, velocity_scale=velocity_scale, time_tolerance=time_tolerance)
    return options.write(signals, csv_path, output_path)
