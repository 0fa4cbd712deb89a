"""Calibration of the model constants from the paper's data (Sec. III.C).

- ``κs``, ``βs``: the two head springs that make the base model's first two frequencies equal
  the stationary 9 Hz and 95 Hz, by solving the closed-form Eq. (5) at both (two equations,
  two unknowns; Newton on the logarithms).
- ``κD``: for every Table 1 row with a depth, the foundation modulus whose nominal model
  (Eq. 6–9, same head springs for the 1 m and the 2 m auger) reproduces that row's first
  mode; the calibrated value is their mean, as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, fsolve

from augerviz.errors import InputError
from augerviz.models.closedform import base_frequencies_hz
from augerviz.models.faults import DrillState, natural_frequencies_hz
from augerviz.models.measurements import STATIONARY_MODES_HZ, TABLE1, Table1Row
from augerviz.models.tube import DEFAULT_TUBE, PAPER_BS_NM_PER_RAD, PAPER_KS_N_PER_M, AugerTube

__all__ = [
    "Calibration",
    "Table1Fit",
    "calibrate",
    "calibrate_foundation",
    "calibrate_supports",
    "fit_foundation_to_mode1",
]


def calibrate_supports(
    f1_hz: float = STATIONARY_MODES_HZ[0],
    f2_hz: float = STATIONARY_MODES_HZ[1],
    length_m: float = 1.0,
    tube: AugerTube = DEFAULT_TUBE,
) -> tuple[float, float]:
    """``(κs [N/m], βs [N·m/rad])`` whose base model has first modes ``f1_hz``, ``f2_hz``."""
    if not 0 < f1_hz < f2_hz:
        raise InputError(f"stationary modes {f1_hz:g}, {f2_hz:g} Hz: need 0 < f1 < f2")
    target = np.array([f1_hz, f2_hz])

    def residual(x: np.ndarray) -> np.ndarray:
        f = base_frequencies_hz(float(np.exp(x[0])), float(np.exp(x[1])), length_m, 2, tube)
        if f.size < 2:
            return np.array([1.0, 1.0])
        misfit: np.ndarray = f / target - 1.0
        return misfit

    x0 = np.log([PAPER_KS_N_PER_M, PAPER_BS_NM_PER_RAD])
    x, _, ok, msg = fsolve(residual, x0, xtol=1e-12, full_output=True)
    if ok != 1 or np.max(np.abs(residual(x))) > 1e-8:
        raise InputError(f"stationary modes {f1_hz:g}, {f2_hz:g} Hz: no spring pair fits ({msg})")
    return float(np.exp(x[0])), float(np.exp(x[1]))


def fit_foundation_to_mode1(
    row: Table1Row, ks_n_per_m: float, bs_nm_per_rad: float, tube: AugerTube = DEFAULT_TUBE
) -> float:
    """``κD`` (N/m²) whose nominal model reproduces ``row.mode1_hz`` (nan when none does)."""

    def gap(kd: float) -> float:
        state = DrillState(row.length_m, row.depth_m, kd, ks_n_per_m, bs_nm_per_rad, tube)
        return float(natural_frequencies_hz(state, n_modes=1)[0]) - row.mode1_hz

    lo, hi = 1e2, 1e9
    if gap(lo) > 0 or gap(hi) < 0:
        return float("nan")
    return float(brentq(gap, lo, hi, xtol=1e-3, rtol=1e-10))


@dataclass(frozen=True)
class Table1Fit:
    """One Table 1 row against the calibrated nominal model."""

    row: Table1Row
    kd_fit_n_per_m2: float
    model_mode1_hz: float
    model_mode2_hz: float


@dataclass(frozen=True)
class Calibration:
    """Calibrated constants and the model-vs-measured table."""

    ks_n_per_m: float
    bs_nm_per_rad: float
    kd_n_per_m2: float
    table1: tuple[Table1Fit, ...]


def calibrate_foundation(
    ks_n_per_m: float,
    bs_nm_per_rad: float,
    rows: tuple[Table1Row, ...] = TABLE1,
    tube: AugerTube = DEFAULT_TUBE,
) -> tuple[float, list[float]]:
    """Mean of the per-row ``κD`` fits over the rows with a depth, and the fits."""
    fits = [
        fit_foundation_to_mode1(r, ks_n_per_m, bs_nm_per_rad, tube) if r.depth_m > 0 else np.nan
        for r in rows
    ]
    used = [f for f in fits if np.isfinite(f)]
    if not used:
        raise InputError("Table 1: no row with a depth could be fitted")
    return float(np.mean(used)), fits


def calibrate(tube: AugerTube = DEFAULT_TUBE) -> Calibration:
    """The paper's calibration: supports from 9 / 95 Hz, then ``κD`` from Table 1."""
    ks, bs = calibrate_supports(tube=tube)
    kd, fits = calibrate_foundation(ks, bs, TABLE1, tube)
    table = []
    for row, fit in zip(TABLE1, fits, strict=True):
        state = DrillState(row.length_m, row.depth_m, kd, ks, bs, tube)
        f = natural_frequencies_hz(state, n_modes=2)
        table.append(Table1Fit(row, fit, float(f[0]), float(f[1])))
    return Calibration(ks, bs, kd, tuple(table))
