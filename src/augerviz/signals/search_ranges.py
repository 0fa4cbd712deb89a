"""The paper's frequency search ranges for the first two modes (Sec. III.D.2).

The paper searches one range per mode "based on the current drill depth and developed
structural dynamic models". Here: the envelope, over all seven conditions (three severities,
three locations for binding and jamming, a spread of foundation moduli), of the first two
modes the LDV at the sensor position can see (:func:`augerviz.models.modes.observed_modes`),
with a 6 % margin. ``method="paper"`` searches these; the default method ranks candidates by
:mod:`augerviz.signals.prior` instead.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch
from augerviz.models.modes import observed_modes
from augerviz.models.tube import PAPER_KD_N_PER_M2

__all__ = ["Ranges", "search_ranges_hz"]

Ranges = tuple[tuple[float, float], tuple[float, float]]
_SEVERITIES = (0.5, 0.9, 1.0)
_LOCATIONS = (0.05, 0.5, 0.95)
_KD_SPREAD = (0.6, 1.0, 1.5)
#: Ranges are computed on a 5 cm grid of depth and length (they carry a 6 % margin).
_GRID_M = 0.05
_MARGIN = 0.06


@functools.lru_cache(maxsize=4096)
def _ranges_cached(length_cm: int, depth_cm: int, sensor_cm: int, kd_kilo: int) -> Ranges:
    length, depth, sensor, kd = length_cm / 100, depth_cm / 100, sensor_cm / 100, kd_kilo * 1e3
    rows: list[tuple[str, float, float, float]] = []
    for name in CONDITIONS:
        severities = (0.0,) if name == "nominal" else _SEVERITIES
        spreads = _KD_SPREAD if name == "nominal" else _KD_SPREAD[::2]
        fractions = _LOCATIONS if name in LOCATED_CONDITIONS else (math.nan,)
        for s in severities:
            for frac in fractions:
                loc = length - depth + frac * depth if math.isfinite(frac) else math.nan
                rows.extend((name, s, loc, kd * spread) for spread in spreads)
    names, sev, locs, kds = zip(*rows, strict=True)
    batch = beam_batch(length, depth, list(names), sev, locs, kd_n_per_m2=kds)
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
