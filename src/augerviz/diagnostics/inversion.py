"""Direct inversion of the exact models: measured frequencies → fault parameters.

Paper Sec. III.D.3: "Using these characteristic equations directly to solve the model
parameters and fault probabilities ... is very cumbersome and time consuming", which is why the
paper trains networks. This module does it anyway, as the exact reference the networks are
benchmarked against (speed ratio, accuracy difference) and as an optional slow diagnostic.

For a measured ``(f1, f2)`` at a known depth and auger length, each condition's parameters —
severity ``s ∈ [0, 1]``, location ``L′`` on the embedded part (binding, jamming), optionally
the foundation modulus ``κD`` in a range — are those minimising the misfit

    r = sqrt(½ Σ_i log²(f_i,model / f_i,measured)),     i = 1, 2,

found by a batched zoom search in the unit cube of the parameters: a coarse grid (which holds
``s = 0`` and ``s = 1`` exactly; ``s = 1`` is an infinite spring, exact in the solver), then
repeated finer grids around the best point, each level one vectorised call of the exact
solver (:func:`augerviz.models.faults.batch_frequencies_hz`).

Two frequencies determine at most two parameters: binding and jamming (``s``, ``L′``) and any
condition with ``fit_kd`` can be under-determined, and the returned point is then one of a
valley of equally good fits.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, batch_frequencies_hz, beam_batch
from augerviz.models.tube import PAPER_BS_NM_PER_RAD, PAPER_KD_N_PER_M2, PAPER_KS_N_PER_M

__all__ = ["InversionFit", "InversionResult", "invert", "invert_condition"]

#: Coarse grid points per parameter (severity, location, κD) and zoom grid points per level.
_COARSE = {"severity": 25, "location": 9, "kd": 9}
_ZOOM_POINTS = 7


@dataclass(frozen=True)
class InversionFit:
    """The best-fitting parameters of one condition (``location_m`` from the drill head; None
    where it does not apply) and the misfit ``r`` (≈ relative frequency error)."""

    condition: str
    severity: float
    location_m: float | None
    kd_n_per_m2: float
    frequencies_hz: tuple[float, float]
    misfit: float
    parameters: int
    evaluations: int


@dataclass(frozen=True)
class InversionResult:
    """The fits of every inverted condition."""

    fits: dict[str, InversionFit]

    def plausible(self, tolerance: float = 2e-3) -> list[InversionFit]:
        """Conditions that explain the measurement to within ``tolerance`` (log misfit)."""
        return [f for f in self.fits.values() if f.misfit <= tolerance]

    def best(self, tolerance: float = 2e-3) -> InversionFit:
        """The diagnosis: among the plausible conditions the one with fewest free parameters
        (nominal first: every fault contains it at ``s = 0``), then the smallest misfit; if
        none is plausible, the smallest misfit."""
        pool = self.plausible(tolerance) or list(self.fits.values())
        return min(pool, key=lambda f: (f.parameters, f.misfit, CONDITIONS.index(f.condition)))

    def probabilities(self, tolerance: float = 2e-3) -> dict[str, float]:
        """Network-like output: a plausible fault's fitted severity (others 0), nominal
        ``1 − max``."""
        out = {name: 0.0 for name in self.fits}
        for fit in self.plausible(tolerance):
            if fit.condition != "nominal":
                out[fit.condition] = fit.severity
        if "nominal" in out:
            out["nominal"] = 1.0 - max((v for k, v in out.items() if k != "nominal"), default=0)
        return out


def _check(f1_hz: float, f2_hz: float, depth_m: float, length_m: float) -> None:
    values = (f1_hz, f2_hz, depth_m, length_m)
    if not all(math.isfinite(v) for v in values):
        raise InputError("frequencies, depth and length must be finite")
    if f1_hz <= 0 or f2_hz <= 0:
        raise InputError(f"frequencies {f1_hz:g}, {f2_hz:g} Hz: must be > 0")
    if length_m <= 0 or not 0 <= depth_m <= length_m:
        raise InputError(f"depth {depth_m:g} m must be between 0 and the length {length_m:g} m")


def invert_condition(
    condition: str,
    f1_hz: float,
    f2_hz: float,
    depth_m: float,
    length_m: float,
    *,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
    fit_kd: bool = False,
    kd_range_n_per_m2: tuple[float, float] = (0.6 * PAPER_KD_N_PER_M2, 1.4 * PAPER_KD_N_PER_M2),
    ks_n_per_m: float = PAPER_KS_N_PER_M,
    bs_nm_per_rad: float = PAPER_BS_NM_PER_RAD,
    levels: int = 8,
) -> InversionFit:
    """Fit one condition's parameters to ``(f1, f2)`` (module docstring). ``fit_kd`` also
    fits ``κD`` log-uniformly in ``kd_range_n_per_m2`` instead of fixing ``kd_n_per_m2``."""
    if condition not in CONDITIONS:
        raise InputError(f"fault {condition!r} is unknown; choose one of {', '.join(CONDITIONS)}")
    _check(f1_hz, f2_hz, depth_m, length_m)
    dims = [] if condition == "nominal" else ["severity"]
    if condition in LOCATED_CONDITIONS and depth_m > 0:
        dims.append("location")
    if fit_kd:
        dims.append("kd")
    target = np.log([f1_hz, f2_hz])
    log_kd = np.log(kd_range_n_per_m2)

    def solve(u: FloatArray) -> tuple[FloatArray, FloatArray]:
        col = {d: u[:, i] for i, d in enumerate(dims)}
        n = u.shape[0]
        s = col.get("severity", np.zeros(n))
        loc = length_m - col["location"] * depth_m if "location" in col else np.full(n, np.nan)
        kd = np.exp(log_kd[0] + col["kd"] * np.diff(log_kd)) if "kd" in col else kd_n_per_m2
        f = batch_frequencies_hz(
            beam_batch(
                length_m,
                depth_m,
                condition,
                s,
                loc,
                kd_n_per_m2=kd,
                ks_n_per_m=ks_n_per_m,
                bs_nm_per_rad=bs_nm_per_rad,
            ),
            n_modes=2,
        )
        r = np.sqrt(np.mean((np.log(f) - target) ** 2, axis=1))
        return np.where(np.isfinite(r), r, np.inf), f

    axes = [np.linspace(0.0, 1.0, _COARSE[d]) for d in dims]
    spacing = np.array([1.0 / (_COARSE[d] - 1) for d in dims])
    evaluations = 0
    best_u, best_r, best_f = np.zeros(len(dims)), math.inf, np.full(2, np.nan)
    for level in range(levels if dims else 1):
        if level:
            axes = [
                np.unique(np.clip(c + np.linspace(-h, h, _ZOOM_POINTS), 0.0, 1.0))
                for c, h in zip(best_u, spacing, strict=True)
            ]
            spacing = spacing * 2.0 / (_ZOOM_POINTS - 1)
        u = np.array(list(itertools.product(*axes))) if dims else np.zeros((1, 0))
        r, f = solve(u)
        evaluations += u.shape[0]
        i = int(np.argmin(r))
        if r[i] <= best_r:
            best_u, best_r, best_f = u[i], float(r[i]), f[i]
    col = dict(zip(dims, best_u, strict=True))
    kd = float(np.exp(log_kd[0] + col["kd"] * np.diff(log_kd)[0])) if fit_kd else kd_n_per_m2
    location = None
    if condition in LOCATED_CONDITIONS:
        location = float(length_m - col.get("location", 0.0) * depth_m)
    return InversionFit(
        condition=condition,
        severity=float(col.get("severity", 0.0)),
        location_m=location,
        kd_n_per_m2=kd,
        frequencies_hz=(float(best_f[0]), float(best_f[1])),
        misfit=best_r,
        parameters=len(dims),
        evaluations=evaluations,
    )


def invert(
    f1_hz: float,
    f2_hz: float,
    depth_m: float,
    length_m: float,
    *,
    conditions: tuple[str, ...] = CONDITIONS,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
    fit_kd: bool = False,
    kd_range_n_per_m2: tuple[float, float] = (0.6 * PAPER_KD_N_PER_M2, 1.4 * PAPER_KD_N_PER_M2),
    ks_n_per_m: float = PAPER_KS_N_PER_M,
    bs_nm_per_rad: float = PAPER_BS_NM_PER_RAD,
    levels: int = 8,
) -> InversionResult:
    """:func:`invert_condition` for every condition of ``conditions``."""
    fits = {
        c: invert_condition(
            c,
            f1_hz,
            f2_hz,
            depth_m,
            length_m,
            kd_n_per_m2=kd_n_per_m2,
            fit_kd=fit_kd,
            kd_range_n_per_m2=kd_range_n_per_m2,
            ks_n_per_m=ks_n_per_m,
            bs_nm_per_rad=bs_nm_per_rad,
            levels=levels,
        )
        for c in conditions
    }
    return InversionResult(fits)
