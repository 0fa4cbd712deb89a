"""Ground truth of synthetic recordings in the ``augerviz.recording`` format, version 1: the
``/truth`` table (:class:`Truth`) and the condition holding at one time (:class:`TruthState`).

Pure numpy, no h5py. Every array is float64 and read-only once wrapped.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.recording.columns import (
    TRUTH_CONDITIONS,
    check_increasing,
    check_no_inf,
    frozen_vector,
)

__all__ = ["Truth", "TruthState"]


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
        time_s = frozen_vector("truth time_s", self.time_s)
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
        severity = frozen_vector("truth severity", self.severity)
        location = frozen_vector("truth location_m", self.location_m)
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
