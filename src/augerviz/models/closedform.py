"""The paper's closed-form characteristic equation of the base model, Eq. (5).

Kept apart from :mod:`augerviz.models.beam` as an independent check of the general solver: a
spring-supported (κs, βs) cantilever, free at the bit, no foundation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = ["base_frequencies_hz", "eq5_residual", "support_numbers"]


def support_numbers(
    ks_n_per_m: float, bs_nm_per_rad: float, length_m: float, tube: AugerTube = DEFAULT_TUBE
) -> tuple[float, float]:
    """``S_K = κs L³/EI`` and ``S_B = βs L/EI`` (Eq. 5)."""
    ei = tube.flexural_rigidity_nm2
    return ks_n_per_m * length_m**3 / ei, bs_nm_per_rad * length_m / ei


def eq5_residual(alpha: ArrayLike, sk: float, sb: float) -> NDArray[np.float64]:
    """Left-hand side of Eq. (5):

    ``α⁴ − (α⁴ − S_K S_B) cosh α cos α + (α S_K − α³ S_B) sinh α cos α
    − (α S_K + α³ S_B) cosh α sin α + S_K S_B``.
    """
    a = np.asarray(alpha, dtype=float)
    ch, sh, c, s = np.cosh(a), np.sinh(a), np.cos(a), np.sin(a)
    value: NDArray[np.float64] = (
        a**4
        - (a**4 - sk * sb) * ch * c
        + (a * sk - a**3 * sb) * sh * c
        - (a * sk + a**3 * sb) * ch * s
        + sk * sb
    )
    return value


def base_frequencies_hz(
    ks_n_per_m: float,
    bs_nm_per_rad: float,
    length_m: float = 1.0,
    n_modes: int = 2,
    tube: AugerTube = DEFAULT_TUBE,
) -> NDArray[np.float64]:
    """Roots of Eq. (5) by a fine scan and Brent's method, as Hz (``α⁴ = ω² m L⁴/EI``)."""
    sk, sb = support_numbers(ks_n_per_m, bs_nm_per_rad, length_m, tube)

    # Eq. (5) grows like e^α; divide by cosh α so the scan stays in range.
    def f(a: float) -> float:
        return float(eq5_residual(a, sk, sb)) / math.cosh(a)

    grid = np.linspace(1e-3, 4.0 * (n_modes + 1), 4000 * (n_modes + 1))
    vals = eq5_residual(grid, sk, sb) / np.cosh(grid)
    idx = np.flatnonzero(np.signbit(vals[:-1]) != np.signbit(vals[1:]))[:n_modes]
    alphas = np.array([brentq(f, grid[i], grid[i + 1], xtol=1e-14) for i in idx])
    scale = math.sqrt(tube.flexural_rigidity_nm2 / (tube.mass_per_length_kg_per_m * length_m**4))
    frequencies_hz: NDArray[np.float64] = alphas**2 * scale / (2.0 * math.pi)
    return frequencies_hz
