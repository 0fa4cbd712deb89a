"""Physical bounds of a recording: a sample rate that holds the analysis band, a drill that
exists (auger length, depth within it, the sensor on it). Checked by the reader
(:mod:`augerviz.recording.validation`) and, before anything is written, by the importers and
the scenarios, so every command refuses the same files with the same message.
"""

from __future__ import annotations

import math

import numpy as np

from augerviz.errors import InputError
from augerviz.recording.types import Telemetry

__all__ = [
    "ANALYSIS_BAND_HZ",
    "MAX_AUGER_LENGTH_M",
    "MAX_SAMPLE_RATE_HZ",
    "MIN_SAMPLE_RATE_HZ",
    "check_drill",
    "check_sample_rate",
]

VELOCITY = "/ldv/velocity"
#: The band every analysis window needs (signals.analysis: from 1 Hz up to at least 60 Hz,
#: the first two bending modes, kept below 0.45 × the sample rate for the filters' roll-off).
ANALYSIS_BAND_HZ = (1.0, 60.0)
_BAND_FRACTION_OF_RATE = 0.45
#: Slowest sample rate that holds :data:`ANALYSIS_BAND_HZ` (133.3 Hz).
MIN_SAMPLE_RATE_HZ = ANALYSIS_BAND_HZ[1] / _BAND_FRACTION_OF_RATE
#: Fastest sample rate accepted: an LDV needs no more, and a 20 s window of 3 channels at
#: 1 MHz is already 480 MB as float64.
MAX_SAMPLE_RATE_HZ = 1e6
#: Longest auger (drill string) accepted, m: the paper's rigs reach 3.75 m.
MAX_AUGER_LENGTH_M = 100.0


def check_sample_rate(rate_hz: float, what: str) -> None:
    """Refuse a sample rate that cannot hold the analysis band, or is beyond any LDV."""
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise InputError(f"{what} must be > 0, got {rate_hz:g}")
    if rate_hz < MIN_SAMPLE_RATE_HZ:
        lo, hi = ANALYSIS_BAND_HZ
        raise InputError(
            f"{what} = {rate_hz:g} Hz cannot hold the analysis band {lo:g}–{hi:g} Hz (the first "
            f"bending modes): it needs at least {MIN_SAMPLE_RATE_HZ:.4g} Hz"
        )
    if rate_hz > MAX_SAMPLE_RATE_HZ:
        raise InputError(f"{what} = {rate_hz:g} Hz is above {MAX_SAMPLE_RATE_HZ:g} Hz (1 MHz)")


def check_drill(telemetry: Telemetry, position_m: float) -> None:
    """The drill the telemetry describes is physical: 0 < auger length ≤
    :data:`MAX_AUGER_LENGTH_M`, 0 ≤ depth ≤ auger length, the sensor on the auger (NaN rows,
    missing samples, are skipped)."""
    time_s, length, depth = telemetry.time_s, telemetry.auger_length_m, telemetry.depth_m
    with np.errstate(invalid="ignore"):
        bad_length = np.flatnonzero((length <= 0.0) | (length > MAX_AUGER_LENGTH_M))
        bad_depth = np.flatnonzero((depth < 0.0) | (depth > length))
    if bad_length.size:
        i = int(bad_length[0])
        raise InputError(
            f"/telemetry/auger_length_m = {length[i]:g} m at t = {time_s[i]:g} s (row {i}) "
            f"must be > 0 and ≤ {MAX_AUGER_LENGTH_M:g} m"
        )
    if bad_depth.size:
        i = int(bad_depth[0])
        raise InputError(
            f"/telemetry/depth_m = {depth[i]:g} m at t = {time_s[i]:g} s (row {i}) must be "
            f"between 0 and the auger length ({length[i]:g} m)"
        )
    known = length[~np.isnan(length)]
    if known.size and position_m > known.min():
        i = int(np.nanargmin(length))
        raise InputError(
            f"{VELOCITY} sensor_position_m = {position_m:g} m is beyond the auger "
            f"(/telemetry/auger_length_m = {length[i]:g} m at t = {time_s[i]:g} s)"
        )
