"""Value types of the ``augerviz.recording`` HDF5 format, version 1 (see
:mod:`augerviz.recording.reader`).

Pure numpy, no h5py: the format's name and version, the NaN-gap report, the recording summary
and one LDV window. The column names and checks (:mod:`augerviz.recording.columns`), the
telemetry table and sample (:mod:`augerviz.recording.telemetry`) and the truth table
(:mod:`augerviz.recording.truth`) live in their own modules and are re-exported here. Every
array is float64 and read-only once wrapped.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from augerviz._types import FloatArray
from augerviz.recording.columns import (
    TELEMETRY_FIELDS,
    TRUTH_CONDITIONS,
    check_increasing,
    check_no_inf,
)
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.telemetry import Telemetry, TelemetrySample
from augerviz.recording.truth import Truth, TruthState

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
    "check_increasing",
    "check_no_inf",
]

FORMAT_NAME = "augerviz.recording"
FORMAT_VERSION = 1
DEFAULT_GEAR_TEETH = 90
#: NaN runs listed individually in a :class:`NanGaps` report (all of them are counted).
MAX_REPORTED_RUNS = 1000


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
    #: The drill the recording came from (the optional ``/drill_profile`` group), or None.
    drill_profile: DrillProfile | None = None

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
