"""What each condition predicts for the picked ``(f1, f2)`` at one drill state.

The signal-based diagnosis judges a window against the models at the window's depth and
auger length: nominal drilling over the foundation modulus' uncertainty, and every fault over
its severity, location and ``κD``. This module lays those predictions out as a *cloud*:
points ``log f = (log f1, log f2)`` of the first two modes the LDV sees
(:func:`augerviz.diagnostics.database.observed_frequencies_hz`, the networks' own
definition), each with its condition and a prior weight.

Grid (documented, fixed):

- ``κD`` log-uniform over ``KD_FACTOR_RANGE`` × the calibrated modulus — the networks'
  training range (:class:`augerviz.diagnostics.database.DatabaseSpec`, ±40 %). Nominal:
  ``NOMINAL_KD_NODES`` solved points, interpolated linearly in ``log κD`` to
  ``NOMINAL_KD_POINTS`` (the nominal curve must be smooth on the scale of the pick noise);
  faults: ``FAULT_KD_FACTORS``.
- fault severity ``s`` on ``SEVERITIES`` (``s = 1`` is the rigid limit), location (binding,
  jamming) at ``LOCATION_FRACTIONS`` of the embedded part below the surface.

Solved on a depth grid of ``DEPTH_GRID_M`` (cached per auger length, sensor position and
``κD``) and interpolated linearly in depth: ~40 ms per grid node, a node serves 5 cm of
drilling (≈ 100 s at the library's rates of penetration).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from augerviz.diagnostics.database import observed_frequencies_hz
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch

__all__ = [
    "DEPTH_GRID_M",
    "KD_FACTOR_RANGE",
    "SEVERITIES",
    "ConditionCloud",
    "condition_cloud",
]

FloatArray = NDArray[np.float64]

#: The networks' training range of ``κD`` around the calibrated value (DatabaseSpec).
KD_FACTOR_RANGE = (0.6, 1.4)
NOMINAL_KD_NODES = 9
NOMINAL_KD_POINTS = 41
FAULT_KD_FACTORS = (0.6, 0.92, 1.4)
SEVERITIES = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
LOCATION_FRACTIONS = (0.03, 0.2, 0.5, 0.8)
DEPTH_GRID_M = 0.05


@dataclass(frozen=True, eq=False)
class ConditionCloud:
    """Model predictions at one drill state: point ``k`` is condition ``condition[k]``
    (index into :data:`CONDITIONS`) at ``severity[k]`` with ``log_f_hz[k] = (log f1, log f2)``
    and a prior weight ``weight[k]`` (the weights of one condition sum to 1)."""

    condition: NDArray[np.int64]
    severity: FloatArray
    log_f_hz: FloatArray
    weight: FloatArray

    @property
    def nominal(self) -> NDArray[np.bool_]:
        return self.condition == 0


def _grid() -> tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray]:
    """``(condition, severity, location fraction, κD factor)`` of every fault point."""
    rows = []
    for index, name in enumerate(CONDITIONS[1:], start=1):
        fractions = LOCATION_FRACTIONS if name in LOCATED_CONDITIONS else (math.nan,)
        for s in SEVERITIES:
            for frac in fractions:
                for k in FAULT_KD_FACTORS:
                    rows.append((index, s, frac, k))
    a = np.array(rows, dtype=float)
    return a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3]


_FAULT_GRID = _grid()
_NOMINAL_KD = np.exp(np.linspace(*np.log(KD_FACTOR_RANGE), NOMINAL_KD_NODES))
_NOMINAL_KD_FINE = np.exp(np.linspace(*np.log(KD_FACTOR_RANGE), NOMINAL_KD_POINTS))


@functools.lru_cache(maxsize=512)
def _node(length_cm: int, depth_cm: int, sensor_mm: int, kd_kilo: int) -> FloatArray:
    """``log f`` of every cloud point (nominal first) at one grid node, ``(P, 2)``."""
    length, depth = length_cm / 100.0, min(depth_cm / 100.0, length_cm / 100.0)
    sensor, kd = sensor_mm / 1000.0, kd_kilo * 1e3
    n = _NOMINAL_KD.size
    f = observed_frequencies_hz(
        beam_batch(np.full(n, length), np.full(n, depth), 0, kd_n_per_m2=kd * _NOMINAL_KD),
        np.full(n, sensor),
    )
    log_nominal = np.stack(
        [np.interp(np.log(_NOMINAL_KD_FINE), np.log(_NOMINAL_KD), np.log(f[:, i])) for i in (0, 1)],
        axis=1,
    )
    cond, sev, frac, kdf = _FAULT_GRID
    out = np.empty((cond.size, 2))
    surface = length - depth
    for index in np.unique(cond):
        rows = np.flatnonzero(cond == index)
        location = surface + frac[rows] * depth
        batch = beam_batch(
            np.full(rows.size, length),
            np.full(rows.size, depth),
            int(index),
            sev[rows],
            location,
            kd_n_per_m2=kd * kdf[rows],
        )
        out[rows] = np.log(observed_frequencies_hz(batch, np.full(rows.size, sensor)))
    return np.concatenate([log_nominal, out])


def _weights(condition: NDArray[np.int64], good: NDArray[np.bool_]) -> FloatArray:
    w = good.astype(float)
    for c in np.unique(condition):
        m = condition == c
        total = w[m].sum()
        w[m] = w[m] / total if total > 0 else 0.0
    return w


def condition_cloud(
    length_m: float, depth_m: float, sensor_position_m: float, kd_n_per_m2: float
) -> ConditionCloud:
    """The model cloud at this drill state (module docstring), interpolated in depth."""
    length_cm = max(1, round(length_m * 100.0))
    length = length_cm / 100.0
    depth = min(max(depth_m, 0.0), length)
    step = DEPTH_GRID_M
    lo = math.floor(depth / step) * step
    hi = min(lo + step, length)
    key = (round(sensor_position_m * 1000.0), round(kd_n_per_m2 / 1e3))
    a = _node(length_cm, round(lo * 100.0), *key)
    if hi - lo < 1e-9:
        log_f = a
    else:
        t = (depth - lo) / (hi - lo)
        log_f = (1.0 - t) * a + t * _node(length_cm, round(hi * 100.0), *key)
    cond = np.concatenate([np.zeros(NOMINAL_KD_POINTS, np.int64), _FAULT_GRID[0]])
    severity = np.concatenate([np.zeros(NOMINAL_KD_POINTS), _FAULT_GRID[1]])
    good = np.isfinite(log_f).all(axis=1)
    log_f = np.where(good[:, None], log_f, 0.0)
    return ConditionCloud(cond, severity, log_f, _weights(cond, good))
