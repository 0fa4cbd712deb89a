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

A CSV import is streamed (:func:`import_csv`: memory holds the time stamps, 12 bytes a row
with their line numbers, and a few arrays of that size while the rate is checked);
a UFF file is read whole by ``pyuff``. Nothing is written before the whole input is checked:
every cell, the sample rate (it must hold the analysis band), the drill state.
Bad input raises :class:`~augerviz.errors.InputError` ``"<file>: <problem>"``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import DTypeLike, NDArray

from augerviz.errors import InputError
from augerviz.recording.bounds import check_drill, check_sample_rate
from augerviz.recording.csv_table import csv_chunks, csv_header, read_csv_table
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.layout import LDV_CHUNK_ROWS
from augerviz.recording.reader import (
    DEFAULT_GEAR_TEETH,
    TELEMETRY_FIELDS,
    RecordingInfo,
    Telemetry,
    validate_recording,
)
from augerviz.recording.writer import RecordingWriter

__all__ = [
    "DEFAULT_TIME_TOLERANCE",
    "ImportOptions",
    "LdvSignals",
    "check_scale",
    "import_csv",
    "read_ldv_csv",
    "read_telemetry_csv",
    "uniform_rate",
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


def check_scale(path: PathLike, velocity_scale: float) -> None:
    """Refuse a velocity scale that is not finite or is zero (it would erase the signal)."""
    if not (math.isfinite(velocity_scale) and velocity_scale != 0.0):
        raise InputError(
            f"{path}: velocity_scale must be finite and non-zero, got {velocity_scale}"
        )


def _time_index(path: PathLike, header: list[str]) -> int:
    if "time_s" not in header:
        raise InputError(f"{path}: no 'time_s' column (header: {', '.join(header)})")
    return header.index("time_s")


def _time_column(
    path: PathLike, header: list[str], values: NDArray[np.float64], lines: Sequence[int]
) -> NDArray[np.float64]:
    return _checked_time(path, values[:, _time_index(path, header)], lines)


def _checked_time(
    path: PathLike, time_s: NDArray[np.float64], lines: Sequence[int] | NDArray[np.integer]
) -> NDArray[np.float64]:
    """``time_s`` if every stamp is given and they strictly increase (else the line named)."""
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
    deviation: NDArray[np.float64] = (time_s - time_s[0]) * rate_hz - np.arange(time_s.size)
    return deviation


def uniform_rate(
    path: PathLike,
    time_s: NDArray[np.float64],
    lines: Sequence[int] | NDArray[np.integer] | None,
    tolerance: float,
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
    span = float(time_s[-1] - time_s[0])
    if not (math.isfinite(span) and span > 0.0):
        raise InputError(
            f"{path}: time does not advance ({float(time_s[0])!r} to {float(time_s[-1])!r} s), "
            "so it gives no sample rate"
        )
    rate = (time_s.size - 1) / span
    if not math.isfinite(rate):
        raise InputError(
            f"{path}: time steps of {span / (time_s.size - 1):g} s give no sample rate"
        )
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
    check_scale(path, velocity_scale)
    header, values, lines = read_csv_table(path)
    time_s = _time_column(path, header, values, lines)
    rate = uniform_rate(path, time_s, lines, time_tolerance)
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
    header, values, lines = read_csv_table(path)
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
    #: The drill the data came from (stored as the recording's ``/drill_profile``).
    drill_profile: DrillProfile | None = None

    def telemetry(self, signals: LdvSignals, source: PathLike) -> Telemetry:
        """The telemetry CSV, or constant rows at the first and last LDV sample."""
        return self.telemetry_for(
            signals.samples.shape[0], signals.start_time_s, signals.sample_rate_hz, source
        )

    def telemetry_for(
        self, n_samples: int, start_time_s: float, sample_rate_hz: float, source: PathLike
    ) -> Telemetry:
        """:meth:`telemetry` for ``n_samples`` LDV samples from ``start_time_s``."""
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
        n = n_samples
        last_s = start_time_s + (n - 1) / sample_rate_hz
        times = [start_time_s] if n == 1 else [start_time_s, last_s]
        return Telemetry.constant(times, **given)

    def check(self, sample_rate_hz: float, telemetry: Telemetry, source: PathLike) -> None:
        """What the reader would refuse, refused before anything is written: a sample rate
        that cannot hold the analysis band, an unphysical drill, the sensor off the auger."""
        try:
            check_sample_rate(sample_rate_hz, "sample rate")
            check_drill(telemetry, self.sensor_position_m)
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None

    def writer(
        self,
        output_path: PathLike,
        source: PathLike,
        rate_hz: float,
        names: Sequence[str],
        t0: float,
    ) -> RecordingWriter:
        """A :class:`RecordingWriter` for a recording imported from ``source``."""
        return RecordingWriter(
            output_path,
            sample_rate_hz=rate_hz,
            channel_names=names,
            sensor_position_m=self.sensor_position_m,
            title=Path(source).stem if self.title is None else self.title,
            site=self.site,
            gear_teeth=self.gear_teeth,
            start_time_s=t0,
            ldv_dtype=self.ldv_dtype,
            drill_profile=self.drill_profile,
        )

    def write(self, signals: LdvSignals, source: PathLike, output_path: PathLike) -> RecordingInfo:
        """Write ``signals`` read from ``source`` as a recording; return its summary."""
        telemetry = self.telemetry(signals, source)
        self.check(signals.sample_rate_hz, telemetry, source)
        rate, names, t0 = signals.sample_rate_hz, signals.channel_names, signals.start_time_s
        with self.writer(output_path, source, rate, names, t0) as writer:
            step = 16 * LDV_CHUNK_ROWS
            for lo in range(0, signals.samples.shape[0], step):
                writer.append_ldv(signals.samples[lo : lo + step])
            writer.append_telemetry(telemetry)
            writer.close()
        return validate_recording(output_path)


def import_csv(
    csv_path: PathLike,
    output_path: PathLike,
    options: ImportOptions,
    *,
    velocity_scale: float = 1.0,
    time_tolerance: float = DEFAULT_TIME_TOLERANCE,
    progress: Callable[[int, int], None] | None = None,
) -> RecordingInfo:
    """Convert an LDV CSV (and ``options.telemetry_csv``) to a recording at ``output_path``;
    returns the written file's summary.

    Streamed in two passes of :data:`~augerviz.recording.csv_table.CHUNK_ROWS` rows: the
    first checks every cell and keeps only the time stamps (and their lines: 12 bytes a row) for
    the rate, the second appends the velocities to the file. ``progress(rows_done, 2 × rows)``
    is called after each chunk (the command line stops there on Ctrl-C)."""
    check_scale(csv_path, velocity_scale)
    header = csv_header(csv_path)
    t = _time_index(csv_path, header)
    channels = [i for i, name in enumerate(header) if name != "time_s"]
    if not channels:
        raise InputError(f"{csv_path}: no LDV channel column besides time_s")
    times, lines, done = [], [], 0
    for chunk in csv_chunks(csv_path):
        times.append(chunk.values[:, t].copy())
        lines.append(chunk.lines.astype(np.int32))  # half the memory; 2³¹ lines is 100 GB
        done += chunk.lines.size
        if progress is not None:
            progress(done, 0)
    time_s = np.concatenate(times)
    del times
    line_of = np.concatenate(lines)
    del lines
    time_s = _checked_time(csv_path, time_s, line_of)
    rate = uniform_rate(csv_path, time_s, line_of, time_tolerance)
    n, t0 = time_s.size, float(time_s[0])
    telemetry = options.telemetry_for(n, t0, rate, csv_path)
    options.check(rate, telemetry, csv_path)
    names = tuple(header[i] for i in channels)
    with options.writer(output_path, csv_path, rate, names, t0) as writer:
        for chunk in csv_chunks(csv_path):
            writer.append_ldv(chunk.values[:, channels] * velocity_scale)
            if progress is not None:
                progress(n + writer.n_samples, 2 * n)
        if writer.n_samples != n:
            raise InputError(f"{csv_path}: the file changed while it was being imported")
        writer.append_telemetry(telemetry)
        writer.close()
    return validate_recording(output_path)
