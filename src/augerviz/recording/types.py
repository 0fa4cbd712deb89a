"""Value types of the ``augerviz.recording`` HDF5 format, version 1 (see
:mod:`augerviz.recording.reader`).

Pure numpy, no h5py: telemetry and truth tables, a telemetry sample, the NaN-gap report, the
recording summary and one LDV window. Every array is float64 and read-only once wrapped.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.errors import InputError

__all__ = [
    "DEFAULT_GEAR_TEETH",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_REPORTED_RUNS",
    "TELEMETRY_FIELDS",
    "TRUTH_CONDITIONS",
    "LdvWindow",
    "NanGaps",
    "RecordingInfo",
    "Telemetry",
    "TelemetrySample",
    "Truth",
    "TruthState",
]

FORMAT_NAME = "augerviz.recording"
FORMAT_VERSION = 1
DEFAULT_GEAR_TEETH = 90
#: Telemetry columns besides ``time_s``, in file order (names are the file contract).
TELEMETRY_FIELDS: tuple[str, ...] = (
    "depth_m",
    "auger_length_m",
    "rotation_speed_rpm",
    "auger_torque_Nm",
    "bit_torque_Nm",
    "downhole_force_N",
    "rate_of_penetration_mm_s",
)
#: Condition names allowed in ``/truth/condition`` (format contract, version 1).
TRUTH_CONDITIONS: tuple[str, ...] = (
    "nominal",
    "binding",
    "choking",
    "bit_inclusion",
    "jamming",
    "hard_material",
    "corkscrewing",
)
#: NaN runs listed individually in a :class:`NanGaps` report (all of them are counted).
MAX_REPORTED_RUNS = 1000

FloatArray = NDArray[np.float64]


def _frozen_vector(name: str, values: ArrayLike) -> FloatArray:
    try:
        array = np.array(values, dtype=np.float64, ndmin=1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} is not a numeric array ({exc})") from None
    if array.ndim != 1:
        raise InputError(f"{name} must be 1-D, got shape {array.shape}")
    array.flags.writeable = False
    return array


def check_increasing(name: str, time_s: FloatArray, offset: int = 0) -> None:
    """Raise :class:`InputError` unless ``time_s`` is free of NaN/Inf and strictly increasing.

    ``offset``: index of ``time_s[0]`` in the whole column (a block appended to a table is
    checked with its predecessor row in front, and reported at its index in the table)."""
    bad = np.flatnonzero(~np.isfinite(time_s))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{name} has a non-finite value at index {i + offset}: {time_s[i]!s}")
    steps = np.flatnonzero(np.diff(time_s) <= 0.0)
    if steps.size:
        i = int(steps[0]) + 1
        raise InputError(
            f"{name} is not strictly increasing "
            f"(index {i + offset}: {float(time_s[i])!r} after {float(time_s[i - 1])!r})"
        )


def check_no_inf(name: str, values: FloatArray, offset: int = 0) -> None:
    """Raise :class:`InputError` if ``values`` holds ±Inf (NaN is a missing sample, allowed);
    ``offset`` as in :func:`check_increasing`."""
    bad = np.flatnonzero(np.isinf(values))
    if bad.size:
        raise InputError(f"{name} contains Inf at index {int(bad[0]) + offset}")


@dataclass(frozen=True)
class TelemetrySample:
    """One telemetry row; NaN marks a missing value. ``downhole_force_N`` > 0 is compression."""

    time_s: float
    depth_m: float
    auger_length_m: float
    rotation_speed_rpm: float
    # Mixed-case unit suffixes (N·m, N) are the file's column names.
    auger_torque_Nm: float  # noqa: N815
    bit_torque_Nm: float  # noqa: N815
    downhole_force_N: float  # noqa: N815
    rate_of_penetration_mm_s: float

    @property
    def has_gap(self) -> bool:
        """True if any telemetry value (or the time itself) is missing."""
        return any(math.isnan(getattr(self, f.name)) for f in fields(self))


@dataclass(frozen=True, eq=False)
class Telemetry:
    """Drill telemetry on the LDV clock: one row per time, NaN marks a missing sample.

    All arrays are float64, read-only and of the same length; ``time_s`` is strictly
    increasing and finite, the other columns are finite or NaN.
    """

    time_s: FloatArray
    depth_m: FloatArray
    auger_length_m: FloatArray
    rotation_speed_rpm: FloatArray
    auger_torque_Nm: FloatArray  # noqa: N815
    bit_torque_Nm: FloatArray  # noqa: N815
    downhole_force_N: FloatArray  # noqa: N815
    rate_of_penetration_mm_s: FloatArray

    def __post_init__(self) -> None:
        time_s = _frozen_vector("telemetry time_s", self.time_s)
        object.__setattr__(self, "time_s", time_s)
        check_increasing("telemetry time_s", time_s)
        for name in TELEMETRY_FIELDS:
            column = _frozen_vector(f"telemetry {name}", getattr(self, name))
            if column.shape != time_s.shape:
                raise InputError(
                    f"telemetry {name} has {column.size} rows, time_s has {time_s.size}"
                )
            check_no_inf(f"telemetry {name}", column)
            object.__setattr__(self, name, column)

    @classmethod
    def constant(
        cls,
        time_s: ArrayLike,
        *,
        depth_m: float,
        auger_length_m: float,
        rotation_speed_rpm: float,
        auger_torque_Nm: float = math.nan,
        bit_torque_Nm: float = math.nan,
        downhole_force_N: float = math.nan,
        rate_of_penetration_mm_s: float = math.nan,
    ) -> Telemetry:
        """Rows at ``time_s`` holding the same values (unknown quantities default to NaN)."""
        times = np.array(time_s, dtype=np.float64, ndmin=1)
        values = {
            "depth_m": depth_m,
            "auger_length_m": auger_length_m,
            "rotation_speed_rpm": rotation_speed_rpm,
            "auger_torque_Nm": auger_torque_Nm,
            "bit_torque_Nm": bit_torque_Nm,
            "downhole_force_N": downhole_force_N,
            "rate_of_penetration_mm_s": rate_of_penetration_mm_s,
        }
        return cls(time_s=times, **{k: np.full(times.shape, v) for k, v in values.items()})

    @classmethod
    def from_columns(cls, columns: Mapping[str, ArrayLike]) -> Telemetry:
        """Build from a mapping holding ``time_s`` and every name of :data:`TELEMETRY_FIELDS`."""
        missing = [n for n in ("time_s", *TELEMETRY_FIELDS) if n not in columns]
        if missing:
            raise InputError(f"telemetry lacks column(s) {', '.join(missing)}")
        return cls(**{n: columns[n] for n in ("time_s", *TELEMETRY_FIELDS)})

    @classmethod
    def from_rows(cls, rows: Iterable[Any]) -> Telemetry:
        """Build from row objects with the column names as attributes (e.g.
        :class:`TelemetrySample`, or the generator's own rows)."""
        table = list(rows)
        return cls.from_columns(
            {
                n: np.array([getattr(r, n) for r in table], float)
                for n in ("time_s", *TELEMETRY_FIELDS)
            }
        )

    def __len__(self) -> int:
        return int(self.time_s.size)

    def columns(self) -> dict[str, FloatArray]:
        """``{"time_s": …, "depth_m": …, …}`` in file order."""
        return {n: getattr(self, n) for n in ("time_s", *TELEMETRY_FIELDS)}

    def row(self, index: int) -> TelemetrySample:
        """Row ``index`` as a :class:`TelemetrySample`."""
        return TelemetrySample(**{n: float(a[index]) for n, a in self.columns().items()})

    def at(self, time_s: float) -> TelemetrySample:
        """The latest row at or before ``time_s`` (sample and hold). Before the first row every
        value, the time included, is NaN."""
        index = int(np.searchsorted(self.time_s, time_s, side="right")) - 1
        if index < 0:
            return TelemetrySample(**{n: math.nan for n in ("time_s", *TELEMETRY_FIELDS)})
        return self.row(index)

    def interpolate(self, time_s: float) -> TelemetrySample:
        """Linear interpolation between the two rows around ``time_s``; a value is NaN if either
        row misses it or ``time_s`` lies outside the telemetry span."""
        t = self.time_s
        if t.size == 0 or not t[0] <= time_s <= t[-1]:
            return TelemetrySample(time_s=time_s, **{n: math.nan for n in TELEMETRY_FIELDS})
        hi = min(int(np.searchsorted(t, time_s, side="left")), t.size - 1)
        lo = hi - 1 if t[hi] > time_s else hi
        weight = 0.0 if lo == hi else (time_s - t[lo]) / (t[hi] - t[lo])
        values = {}
        for name in TELEMETRY_FIELDS:
            column = getattr(self, name)
            values[name] = float(column[lo] + weight * (column[hi] - column[lo]))
        return TelemetrySample(time_s=time_s, **values)

    def window(self, start_s: float, stop_s: float) -> Telemetry:
        """The rows with ``start_s <= time_s < stop_s`` (possibly none)."""
        lo = int(np.searchsorted(self.time_s, start_s, side="left"))
        hi = max(int(np.searchsorted(self.time_s, stop_s, side="left")), lo)
        return Telemetry(**{n: a[lo:hi] for n, a in self.columns().items()})

    def has_gap(self, start_s: float, stop_s: float) -> bool:
        """True if a value is missing in the row holding at ``start_s`` or any row up to
        ``stop_s`` (exclusive), or if ``start_s`` precedes the first row."""
        lo = int(np.searchsorted(self.time_s, start_s, side="right")) - 1
        if lo < 0:
            return True
        hi = max(int(np.searchsorted(self.time_s, stop_s, side="left")), lo + 1)
        return any(bool(np.isnan(getattr(self, n)[lo:hi]).any()) for n in TELEMETRY_FIELDS)


class TruthState(NamedTuple):
    """The true drill condition holding at one time (synthetic recordings)."""

    condition: str
    severity: float
    location_m: float


@dataclass(frozen=True, eq=False)
class Truth:
    """Ground truth of a synthetic recording: row ``i`` holds from ``time_s[i]`` until
    ``time_s[i + 1]`` (the last until the end). ``location_m`` is NaN where not applicable."""

    time_s: FloatArray
    condition: tuple[str, ...]
    severity: FloatArray
    location_m: FloatArray

    def __post_init__(self) -> None:
        time_s = _frozen_vector("truth time_s", self.time_s)
        object.__setattr__(self, "time_s", time_s)
        check_increasing("truth time_s", time_s)
        conditions = tuple(str(c) for c in self.condition)
        object.__setattr__(self, "condition", conditions)
        for i, name in enumerate(conditions):
            if name not in TRUTH_CONDITIONS:
                raise InputError(
                    f"truth condition {name!r} at index {i} is unknown "
                    f"(expected one of {', '.join(TRUTH_CONDITIONS)})"
                )
        severity = _frozen_vector("truth severity", self.severity)
        location = _frozen_vector("truth location_m", self.location_m)
        for name, n in (
            ("condition", len(conditions)),
            ("severity", severity.size),
            ("location_m", location.size),
        ):
            if n != time_s.size:
                raise InputError(f"truth {name} has {n} rows, time_s has {time_s.size}")
        bad = np.flatnonzero(~((severity >= 0.0) & (severity <= 1.0)))
        if bad.size:
            raise InputError(
                f"truth severity {float(severity[bad[0]])!r} at index {bad[0]} is outside 0–1"
            )
        check_no_inf("truth location_m", location)
        object.__setattr__(self, "severity", severity)
        object.__setattr__(self, "location_m", location)

    @classmethod
    def from_rows(cls, rows: Iterable[tuple[float, str, float, float]]) -> Truth:
        """Build from ``(time_s, condition, severity, location_m)`` rows."""
        table = list(rows)
        return cls(
            time_s=np.array([r[0] for r in table], dtype=np.float64),
            condition=tuple(r[1] for r in table),
            severity=np.array([r[2] for r in table], dtype=np.float64),
            location_m=np.array([r[3] for r in table], dtype=np.float64),
        )

    def __len__(self) -> int:
        return int(self.time_s.size)

    def at(self, time_s: float) -> TruthState | None:
        """The condition holding at ``time_s``, or ``None`` before the first row."""
        index = int(np.searchsorted(self.time_s, time_s, side="right")) - 1
        if index < 0:
            return None
        return TruthState(
            self.condition[index], float(self.severity[index]), float(self.location_m[index])
        )

    def episodes(self, end_time_s: float) -> list[tuple[float, float, TruthState]]:
        """``(start_s, stop_s, state)`` per row, the last one ending at ``end_time_s``."""
        if len(self) == 0:
            return []
        stops = [*self.time_s[1:].tolist(), max(end_time_s, float(self.time_s[-1]))]
        return [
            (
                float(self.time_s[i]),
                stops[i],
                TruthState(self.condition[i], float(self.severity[i]), float(self.location_m[i])),
            )
            for i in range(len(self))
        ]


@dataclass(frozen=True)
class NanGaps:
    """NaN runs in one signal: the NaN values counted, the runs (maximal stretches of samples
    with a missing value) counted, and the first :data:`MAX_REPORTED_RUNS` runs as
    ``(start_s, stop_s)``: the time of the first missing sample and of the next sample after
    the run (LDV: ``start_time_s + stop / sample_rate_hz`` even past the end; telemetry: the
    next row's time, or the last row's if the run reaches the end)."""

    nan_values: int = 0
    run_count: int = 0
    runs_s: tuple[tuple[float, float], ...] = ()

    @property
    def any(self) -> bool:
        return self.nan_values > 0


@dataclass(frozen=True)
class RecordingInfo:
    """Summary of a validated recording (everything but the samples)."""

    path: str
    title: str
    site: str
    gear_teeth: int
    sample_rate_hz: float
    channel_names: tuple[str, ...]
    sensor_position_m: float
    start_time_s: float
    n_samples: int
    ldv_dtype: str
    telemetry_rows: int
    truth_rows: int | None
    ldv_dropouts: NanGaps = NanGaps()
    telemetry_gaps: Mapping[str, NanGaps] = field(default_factory=dict)
    #: False while a live recording is being written, or if its writer stopped before a
    #: clean close (root attribute ``complete = 0``); files without the attribute are complete.
    complete: bool = True

    @property
    def n_channels(self) -> int:
        return len(self.channel_names)

    @property
    def duration_s(self) -> float:
        """``n_samples / sample_rate_hz``."""
        return self.n_samples / self.sample_rate_hz

    @property
    def end_time_s(self) -> float:
        """Time just after the last LDV sample."""
        return self.start_time_s + self.duration_s

    @property
    def has_truth(self) -> bool:
        return self.truth_rows is not None

    @property
    def has_telemetry_gaps(self) -> bool:
        return any(g.any for g in self.telemetry_gaps.values())


@dataclass(frozen=True, eq=False)
class LdvWindow:
    """A block of consecutive LDV samples, ``(n, channels)`` float64 in m/s."""

    start_index: int
    start_time_s: float
    samples: FloatArray
    sample_rate_hz: float
    has_dropout: bool
    has_telemetry_gap: bool

    @property
    def n_samples(self) -> int:
        return int(self.samples.shape[0])

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.sample_rate_hz

    @property
    def stop_time_s(self) -> float:
        """Time just after the window's last sample."""
        return self.start_time_s + self.duration_s
