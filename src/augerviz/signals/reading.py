"""The drill state over an analysis window, read from the telemetry."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from augerviz.recording.reader import Telemetry

__all__ = ["DrillReading", "drill_reading"]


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
