"""A single-degree-of-freedom resonance fitted around a spectral peak.

The paper takes "the peaks in the dynamic response" as the natural frequencies, the damping
being small (Sec. III.B). A Welch estimate is noisy: the highest bin of a resonance wanders by
a fraction of its half-power width ``2ζf`` and noise splits one resonance into two maxima on its
flanks. Fitting the resonance itself uses every bin of it:

    ``S(f) = A / ((1 − (f/f₀)²)² + (2ζ f/f₀)²) + B``

(the power response of a lightly damped mode to broadband excitation, plus a local floor ``B``)
by least squares on ``ln S`` (the log of a Welch estimate has a nearly constant variance),
giving a sub-bin ``f₀``, the damping ratio ``ζ``, and the standard error of ``f₀`` from the
Jacobian (scaled by the residual variance; bins of a 50 %-overlap Hann estimate are correlated,
so it is a lower bound by about √1.5). Bins listed in ``exclude_hz`` (residual harmonic lines)
are left out of the fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray

__all__ = ["Resonance", "excluded_bins", "fit_resonance", "resonance_psd"]


_ZETA_BOUNDS = (2e-4, 0.3)
_MAX_ITERATIONS = 15


@dataclass(frozen=True)
class Resonance:
    """A fitted mode: ``frequency_hz`` ± ``frequency_sd_hz``, ``damping_ratio``, peak PSD above
    the floor (``peak``), the floor ``floor``, ``snr = (peak + floor)/floor``, whether the
    least-squares converged inside the fit range (else the input peak is kept), and the
    detected peak's ``prominence``."""

    frequency_hz: float
    damping_ratio: float
    frequency_sd_hz: float
    peak: float
    floor: float
    snr: float
    converged: bool
    #: A detected peak's height over the higher of the two minima that separate it from
    #: higher ground (its topographic prominence), as a power ratio; NaN when not measured.
    prominence: float = math.nan


def resonance_psd(
    frequency_hz: ArrayLike, f0_hz: float, damping_ratio: float, amplitude: float, floor: float
) -> FloatArray:
    """``A / ((1 − r²)² + (2ζr)²) + B`` with ``r = f/f₀`` (module doc)."""
    r = np.asarray(frequency_hz, dtype=np.float64) / f0_hz
    return amplitude / ((1.0 - r * r) ** 2 + (2.0 * damping_ratio * r) ** 2) + floor


def excluded_bins(
    frequency_hz: FloatArray, exclude_hz: ArrayLike, exclude_width_hz: float
) -> NDArray[np.bool_]:
    """The bins of ``frequency_hz`` that :func:`fit_resonance` leaves out: closer than
    ``exclude_width_hz`` to any of ``exclude_hz``."""
    f = np.asarray(frequency_hz, dtype=np.float64)
    excluded = np.asarray(exclude_hz, dtype=np.float64).ravel()
    if not excluded.size or exclude_width_hz <= 0.0:
        return np.zeros(f.shape, dtype=bool)
    near_excluded: NDArray[np.bool_] = (
        np.abs(f[:, None] - excluded[None, :]).min(axis=1) < exclude_width_hz
    )
    return near_excluded


def fit_resonance(
    frequency_hz: FloatArray,
    psd: FloatArray,
    peak_hz: float,
    floor: float,
    *,
    damping_guess: float = 0.02,
    exclude_hz: ArrayLike = (),
    exclude_width_hz: float = 0.0,
) -> Resonance:
    """Fit the resonance around ``peak_hz`` on ``(frequency_hz, psd)`` (module doc).

    ``floor``: a first estimate of the local noise floor (e.g. a running median).
    """
    df = float(frequency_hz[1] - frequency_hz[0])
    k = int(np.clip(round((peak_hz - frequency_hz[0]) / df), 0, psd.size - 1))
    top = float(psd[k])
    floor = float(max(floor, 1e-300))
    # Half-power width from the bins, as a first guess (≥ one bin).
    half = 0.5 * (top + floor)
    lo = k
    while lo > 0 and psd[lo - 1] > half and k - lo < 200:
        lo -= 1
    hi = k
    while hi < psd.size - 1 and psd[hi + 1] > half and hi - k < 200:
        hi += 1
    width = max((hi - lo + 1) * df, df)
    zeta0 = float(np.clip(width / (2.0 * peak_hz), _ZETA_BOUNDS[0] * 2, 0.2))
    if not math.isfinite(zeta0):
        zeta0 = damping_guess
    # At least ±4 % of f₀ (three half-power widths at ζ ≈ 0.7 %): a noise spike at the top
    # must not make the fit local.
    span = max(3.0 * width, 8.0 * df, 0.04 * peak_hz)
    span = min(span, 0.3 * peak_hz) if peak_hz > 20.0 * df else span
    sel = (frequency_hz >= peak_hz - span) & (frequency_hz <= peak_hz + span) & (psd > 0.0)
    sel &= ~excluded_bins(frequency_hz, exclude_hz, exclude_width_hz)
    f = frequency_hz[sel]
    y = np.log(psd[sel])
    fallback = Resonance(
        float(peak_hz), zeta0, float(0.5 * df), max(top - floor, 0.0), floor, top / floor, False
    )
    if f.size < 6:
        return fallback
    amp0 = max(top - floor, 1e-300) * (2.0 * zeta0) ** 2
    x0 = np.array([peak_hz, math.log(zeta0), math.log(amp0), math.log(floor)])
    x0[0] = float(np.clip(x0[0], f[0] + 1e-9, f[-1] - 1e-9))

    result = _levenberg_marquardt(f, y, x0, (f[0], f[-1]))
    if result is None:
        return fallback
    p, residual, jac = result
    f0, zeta = float(p[0]), math.exp(float(p[1]))
    amplitude, b = math.exp(float(p[2])), math.exp(float(p[3]))
    if not (f[0] < f0 < f[-1]):
        return fallback
    dof = max(f.size - 4, 1)
    s2 = float(residual @ residual) / dof
    try:
        cov = np.linalg.pinv(jac.T @ jac) * s2
        sd = float(math.sqrt(max(cov[0, 0], 0.0)))
    except np.linalg.LinAlgError:
        sd = float("nan")
    peak = amplitude / (2.0 * zeta) ** 2
    return Resonance(f0, zeta, sd, peak, b, (peak + b) / b, True)


def _model(f: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``ln S`` of the module's model and its Jacobian in ``(f₀, ln ζ, ln A, ln B)``."""
    f0, zeta, amp, floor = p[0], math.exp(p[1]), math.exp(p[2]), math.exp(p[3])
    r = f / f0
    d = (1.0 - r * r) ** 2 + (2.0 * zeta * r) ** 2
    u = 1.0 / d
    m = amp * u + floor
    dd_dr = -4.0 * r * (1.0 - r * r) + 8.0 * zeta * zeta * r
    jac = np.empty((f.size, 4))
    jac[:, 0] = amp * u * u * dd_dr * r / f0
    jac[:, 1] = -amp * u * u * 8.0 * zeta * zeta * r * r
    jac[:, 2] = amp * u
    jac[:, 3] = floor
    jac /= m[:, None]
    return np.log(m), jac


def _levenberg_marquardt(
    f: FloatArray, y: FloatArray, x0: FloatArray, f0_bounds: tuple[float, float]
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """Least squares of ``ln S − y`` (analytic Jacobian) within bounds: ``f₀`` in
    ``f0_bounds``, ``ζ`` in ``_ZETA_BOUNDS``, the amplitude within e^±12 of the first guess
    and the floor within e^(−2…+3) of the running-percentile estimate (a fit must not explain
    the floor away). A parameter on a bound that the descent pushes outward is held there and
    the step solved for the others (an active set): clipping the full step instead turns the
    remaining ones' steps into a zigzag that had not converged in 15 iterations on half the
    fits."""
    lower = np.array([f0_bounds[0], math.log(_ZETA_BOUNDS[0]), x0[2] - 12.0, x0[3] - 2.0])
    upper = np.array([f0_bounds[1], math.log(_ZETA_BOUNDS[1]), x0[2] + 12.0, x0[3] + 3.0])
    p = np.clip(x0.astype(np.float64), lower, upper)
    model, jac = _model(f, p)
    r = model - y
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(_MAX_ITERATIONS):
        a = jac.T @ jac
        g = jac.T @ r
        free = ~(((p <= lower) & (g > 0.0)) | ((p >= upper) & (g < 0.0)))
        if not free.any():
            break
        a_free = a[np.ix_(free, free)]
        damping = np.diag(np.diag(a_free) + 1e-12)
        step_ok = False
        for _ in range(8):
            step = np.zeros(4)
            try:
                step[free] = np.linalg.solve(a_free + lam * damping, -g[free])
            except np.linalg.LinAlgError:
                return None
            q = np.clip(p + step, lower, upper)
            m_new, j_new = _model(f, q)
            r_new = m_new - y
            c_new = float(r_new @ r_new)
            if np.isfinite(c_new) and c_new <= cost:
                # 10⁻⁷ of the cost moves f₀ by far less than its standard error.
                done = cost - c_new < 1e-7 * max(cost, 1e-300)
                p, r, jac, cost = q, r_new, j_new, c_new
                lam = max(lam / 3.0, 1e-9)
                step_ok = True
                break
            lam *= 4.0
        if not step_ok or done:
            break
    if not np.all(np.isfinite(p)):
        return None
    return p, r, jac
