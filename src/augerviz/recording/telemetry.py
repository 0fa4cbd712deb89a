"""Drill telemetry of the ``augerviz.recording`` format, version 1: the ``/telemetry`` table
(:class:`Telemetry`) and one row of it (:class:`TelemetrySample`).

Pure numpy, no h5py. Every array is float64 and read-only once wrapped.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.recording.columns import (
    TELEMETRY_FIELDS,
    check_increasing,
    check_no_inf,
    frozen_vector,
)

__all__ = ["Telemetry", "TelemetrySample"]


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
        time_s = frozen_vector("telemetry time_s", self.time_s)
        object.__setattr__(self, "time_s", time_s)
        check_increasing("telemetry time_s", time_s)
        for name in TELEMETRY_FIELDS:
            column = frozen_vector(f"telemetry {name}", getattr(self, name))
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
        return cls(
            **{n: np.asarray(columns[n], dtype=np.float64) for n in ("time_s", *TELEMETRY_FIELDS)}
        )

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
