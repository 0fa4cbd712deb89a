"""Automated signal analysis of one LDV window (Sec. III.D.1–2), pure orchestration.

Per window: the drill state from the telemetry (depth, auger length, rotation speed), the
gear-mesh harmonics of that rotation speed removed (:mod:`augerviz.signals.harmonics`), the averaged
spectrum (:mod:`augerviz.signals.spectrum`), frequency search ranges for the first two modes from
the
models at that depth and auger length — the envelope over all seven conditions, their
severities, locations and a spread of foundation moduli, of the modes the LDV at the sensor
position can see (:func:`augerviz.models.modes.observed_modes`) — and the peak picking with the
paper's 30 % / nearest-harmonic rule (:mod:`augerviz.signals.peaks`). In the search ranges the
*first* pair of peaks above the 30 % threshold is taken (``selection="first"``), matching
the models' definition of the observed modes: on a long, deeply embedded auger the third mode
can be stronger at the sensor than the second.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch
from augerviz.models.modes import observed_modes
from augerviz.models.tube import PAPER_KD_N_PER_M2
from augerviz.recording.reader import Telemetry
from augerviz.signals.harmonics import filter_window
from augerviz.signals.peaks import PeakPick, pick_natural_frequencies
from augerviz.signals.rotation import rpm_per_sample
from augerviz.signals.spectrum import Spectrum, averaged_spectrum

__all__ = [
    "DEFAULT_WINDOW_S",
    "DrillReading",
    "WindowAnalysis",
    "analyse_window",
    "drill_reading",
    "search_ranges_hz",
]

#: The paper's analysis window: the signal is "recorded and averaged" over 20–25 s.
DEFAULT_WINDOW_S = 20.0
#: LDV dropout above this fraction of a window marks its diagnosis degraded.
DEGRADED_DROPOUT = 0.05
_SEVERITIES = (0.5, 0.9, 1.0)
_LOCATIONS = (0.05, 0.5, 0.95)
_KD_SPREAD = (0.6, 1.0, 1.5)
#: Ranges are computed on a 5 cm grid of depth and length (they carry a 6 % margin).
_GRID_M = 0.05
_MARGIN = 0.06
#: Two picks closer than this are one resonance (its skirt, split by noise), not "two
#: distinct frequencies" (a ζ = 1.5 % mode at 85 Hz is 2.6 Hz wide at half power).
MIN_SEPARATION_HZ = 5.0

FloatArray = NDArray[np.float64]
Ranges = tuple[tuple[float, float], tuple[float, float]]


@functools.lru_cache(maxsize=4096)
def _ranges_cached(length_cm: int, depth_cm: int, sensor_cm: int, kd_kilo: int) -> Ranges:
    length, depth, sensor, kd = length_cm / 100, depth_cm / 100, sensor_cm / 100, kd_kilo * 1e3
    rows = []
    for name in CONDITIONS:
        severities = (0.0,) if name == "nominal" else _SEVERITIES
        spreads = _KD_SPREAD if name == "nominal" else _KD_SPREAD[::2]
        fractions = _LOCATIONS if name in LOCATED_CONDITIONS else (math.nan,)
        for s in severities:
            for frac in fractions:
                loc = length - depth + frac * depth if math.isfinite(frac) else math.nan
                rows.extend((name, s, loc, kd * spread) for spread in spreads)
    names, sev, loc, kds = zip(*rows, strict=True)
    batch = beam_batch(length, depth, list(names), sev, loc, kd_n_per_m2=kds)
    seen = observed_modes(batch, sensor).observed_hz
    f1, f2 = seen[:, 0], seen[:, 1]
    lo1, hi1 = np.nanmin(f1), np.nanmax(f1)
    lo2, hi2 = np.nanmin(f2), np.nanmax(f2)
    return (
        (float(lo1 * (1 - _MARGIN)), float(hi1 * (1 + _MARGIN))),
        (float(lo2 * (1 - _MARGIN)), float(hi2 * (1 + _MARGIN))),
    )


def search_ranges_hz(
    length_m: float,
    depth_m: float,
    sensor_position_m: float,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
) -> Ranges:
    """Search ranges ``((lo₁, hi₁), (lo₂, hi₂))`` in Hz for the first two observed modes at
    this depth and auger length: the envelope over all conditions (cached on a 5 cm grid)."""
    length = max(_GRID_M, round(length_m / _GRID_M) * _GRID_M)
    depth = min(max(round(depth_m / _GRID_M) * _GRID_M, 0.0), length)
    sensor = min(max(sensor_position_m, 0.0), length - depth)
    return _ranges_cached(
        round(length * 100), round(depth * 100), round(sensor * 100), round(kd_n_per_m2 / 1e3)
    )


@dataclass(frozen=True)
class DrillReading:
    """The drill state over a window from the telemetry (NaN-means of its rows; the last
    valid row before it when the window has none). ``gap``: a value had to be borrowed."""

    depth_m: float
    auger_length_m: float
    rotation_speed_rpm: float
    gap: bool


def drill_reading(telemetry: Telemetry, start_s: float, stop_s: float) -> DrillReading:
    """Depth, auger length and rotation speed over ``[start_s, stop_s)``."""
    window = telemetry.window(start_s, stop_s)
    values = []
    gap = len(window) == 0
    for name in ("depth_m", "auger_length_m", "rotation_speed_rpm"):
        col = getattr(window, name) if len(window) else np.array([])
        finite = col[np.isfinite(col)]
        gap = gap or finite.size < col.size
        if finite.size:
            values.append(float(finite.mean()))
            continue
        history = getattr(telemetry, name)[telemetry.time_s < stop_s]
        history = history[np.isfinite(history)]
        values.append(float(history[-1]) if history.size else math.nan)
        gap = True
    return DrillReading(values[0], values[1], values[2], gap)


@dataclass(frozen=True, eq=False)
class WindowAnalysis:
    """One analysed window. ``time_s`` is the window centre."""

    time_s: float
    start_time_s: float
    duration_s: float
    reading: DrillReading
    harmonics_hz: FloatArray
    search_ranges_hz: Ranges
    pick: PeakPick
    raw: Spectrum
    filtered: Spectrum
    dropout_fraction: float

    @property
    def f1_hz(self) -> float:
        return self.pick.f1_hz

    @property
    def f2_hz(self) -> float:
        return self.pick.f2_hz

    @property
    def rules(self) -> tuple[str, ...]:
        return self.pick.rules

    @property
    def degraded(self) -> bool:
        """Data gaps or LDV dropout weakened this window."""
        return (
            self.reading.gap
            or self.dropout_fraction > DEGRADED_DROPOUT
            or not (math.isfinite(self.f1_hz) and math.isfinite(self.f2_hz))
        )


def analyse_window(
    samples: ArrayLike,
    sample_rate_hz: float,
    start_time_s: float,
    telemetry: Telemetry,
    *,
    channel_names: Sequence[str] | None,
    sensor_position_m: float,
    gear_teeth: int = 90,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
    track_rpm: bool = True,
) -> WindowAnalysis:
    """Harmonic filter, spectrum and peak picking of one window (Sec. III.D.1–2).

    ``track_rpm``: notch each run of nearly constant rotation speed inside the window with its
    own harmonics (:mod:`augerviz.signals.rotation`); ``False`` notches the harmonics of the
    window's
    mean rpm only, as the paper describes its filter (kept for comparison:
    ``benchmarks/bench_rpm_ramp.py``).
    """
    x = np.asarray(samples, dtype=float)
    duration = x.shape[0] / sample_rate_hz
    reading = drill_reading(telemetry, start_time_s, start_time_s + duration)
    length = reading.auger_length_m if math.isfinite(reading.auger_length_m) else 1.0
    depth = reading.depth_m if math.isfinite(reading.depth_m) else 0.0
    ranges = search_ranges_hz(length, min(depth, length), sensor_position_m, kd_n_per_m2)
    top = min(max(ranges[1][1] * 1.25, 60.0), 0.45 * sample_rate_hz)
    band = (max(0.5 * ranges[0][0], 1.0), top)
    rpm: float | FloatArray = reading.rotation_speed_rpm
    if track_rpm:  # held from row to row, from the last row before the window on
        rpm = rpm_per_sample(
            telemetry.time_s,
            telemetry.rotation_speed_rpm,
            start_time_s,
            x.shape[0],
            sample_rate_hz,
            fallback_rpm=reading.rotation_speed_rpm,
        )
    filtered = filter_window(x, sample_rate_hz, rpm, gear_teeth, top)
    raw = averaged_spectrum(x, sample_rate_hz, channel_names=channel_names, band_hz=band)
    spec = averaged_spectrum(
        filtered.samples, filtered.sample_rate_hz, channel_names=channel_names, band_hz=band
    )
    pick = pick_natural_frequencies(
        spec.frequency_hz,
        spec.combined,
        ranges,
        filtered.harmonics_hz,
        analysis_band_hz=band,
        min_separation_hz=MIN_SEPARATION_HZ,
        selection="first",
    )
    return WindowAnalysis(
        time_s=start_time_s + 0.5 * duration,
        start_time_s=start_time_s,
        duration_s=duration,
        reading=reading,
        harmonics_hz=filtered.harmonics_hz,
        search_ranges_hz=ranges,
        pick=pick,
        raw=raw,
        filtered=spec,
        dropout_fraction=filtered.dropout_fraction,
    )
