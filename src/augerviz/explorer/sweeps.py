"""The model sweeps the explorer's plots show (:mod:`augerviz.explorer.plots`).

- *f vs depth* (paper Fig. 11): nominal f1, f2 over a depth sweep ``0…L`` for the current
  auger length, κD and head springs, with Table 1's measured points for that length;
- *Jam sensitivity* (Fig. 13): f1 and f2 under jamming, normalised by nominal, against jam
  strength ``0…1`` for jam locations spread over the embedded part.

The sweeps are library calls (:func:`~augerviz.models.faults.batch_frequencies_hz` on a
:func:`~augerviz.models.faults.beam_batch`), one batched solve each.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.explorer.settings import Settings
from augerviz.models.faults import batch_frequencies_hz, beam_batch
from augerviz.models.measurements import TABLE1
from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = [
    "DepthSweep",
    "JamSensitivity",
    "depth_sweep",
    "foundation_cutoff_hz",
    "jam_sensitivity",
]


@dataclass(frozen=True)
class DepthSweep:
    """Nominal f1, f2 against depth; measured and current points are nan elsewhere."""

    depth_m: FloatArray
    model_hz: FloatArray  # (n, 2)
    measured_hz: FloatArray  # (n, 2)
    current_hz: FloatArray  # (n, 2)


def depth_sweep(settings: Settings, current_hz: ArrayLike | None = None, n: int = 81) -> DepthSweep:
    """The depth sweep of the current settings (one batched solve)."""
    L = settings.length_m
    rows = [r for r in TABLE1 if abs(r.length_m - L) < 1e-9]
    grid = np.unique(
        np.round(
            np.concatenate([np.linspace(0.0, L, n), [r.depth_m for r in rows], [settings.depth_m]]),
            9,
        )
    )
    grid = grid[(grid >= 0) & (grid <= L)]
    batch = beam_batch(
        L,
        grid,
        "nominal",
        kd_n_per_m2=settings.kd_n_per_m2,
        ks_n_per_m=settings.ks_n_per_m,
        bs_nm_per_rad=settings.bs_nm_per_rad,
    )
    model = batch_frequencies_hz(batch, 2)
    measured = np.full_like(model, np.nan)
    for r in rows:
        i = int(np.argmin(np.abs(grid - r.depth_m)))
        measured[i] = (r.mode1_hz, r.mode2_hz)
    current = np.full_like(model, np.nan)
    if current_hz is not None:
        i = int(np.argmin(np.abs(grid - settings.depth_m)))
        current[i] = np.asarray(current_hz, float)[:2]
    return DepthSweep(grid, model, measured, current)


def foundation_cutoff_hz(kd_n_per_m2: float, tube: AugerTube = DEFAULT_TUBE) -> float:
    """``√(κD/m) / 2π``: the frequency of a rigid slice of tube on the Winkler foundation
    alone. Deep in the ground the buried part of every mode rings near it, so the f vs depth
    curves level off there (93.6 Hz for the paper's κD = 1333 kN/m²)."""
    return math.sqrt(max(kd_n_per_m2, 0.0) / tube.mass_per_length_kg_per_m) / (2.0 * math.pi)


@dataclass(frozen=True)
class JamSensitivity:
    """``ratio[k, j, m]``: mode ``m`` at jam strength ``strength[j]``, location
    ``locations_m[k]``, over nominal."""

    strength: FloatArray
    locations_m: FloatArray
    ratio: FloatArray


def jam_sensitivity(
    settings: Settings, n_strength: int = 26, n_locations: int = 4
) -> JamSensitivity:
    """Fig. 13 for the current length, depth and supports (one batched solve)."""
    L, depth = settings.length_m, settings.depth_m
    strength = np.linspace(0.0, 1.0, n_strength)
    locations = np.linspace(L - depth, L, n_locations)
    s_grid, loc_grid = np.meshgrid(strength, locations)
    supports = functools.partial(
        beam_batch,
        kd_n_per_m2=settings.kd_n_per_m2,
        ks_n_per_m=settings.ks_n_per_m,
        bs_nm_per_rad=settings.bs_nm_per_rad,
    )
    jam = batch_frequencies_hz(supports(L, depth, "jamming", s_grid.ravel(), loc_grid.ravel()), 2)
    nominal = batch_frequencies_hz(supports(L, depth, "nominal"), 2)[0]
    ratio = (jam / nominal).reshape(n_locations, n_strength, 2)
    return JamSensitivity(strength, locations, ratio)
