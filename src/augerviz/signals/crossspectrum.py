"""Cross-spectral matrix of the LDV channels and its first singular value (FDD).

Frequency-domain decomposition (Brincker et al., operational modal analysis): with several
channels seeing the same modes, the Welch cross-spectral matrix ``G(f) = E[X(f) X(f)ᴴ]`` near
a mode is dominated by one rank-one term, the mode shape times its modal response; its first
singular value ``s₁(f)`` is the modal response of whichever mode dominates at ``f``, with the
channels' noise averaged away. The paper's three LDVs (Sec. IV.B) "increase the accuracy"; FDD
is the standard way to let them. Each channel is first divided by its median PSD in the band
(≈ its noise floor), so a channel with a higher gain does not dominate and a channel that sees a
mode with a higher signal-to-noise ratio does.

Hann segments, 50 % overlap, as :func:`augerviz.signals.spectrum.averaged_spectrum`, but each
segment rounded up to a fast FFT length (factors 2, 3 and 5: a 6,667-sample segment costs four
times a 6,750-sample one, the resolution moving by ≤ 2 %); ``s₁`` is a PSD in units of the
normalised channels (dimensionless per hertz).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.signal
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.signals.spectrum import DEFAULT_OVERLAP, DEFAULT_RESOLUTION_HZ

__all__ = ["CrossSpectrum", "cross_spectrum"]


@dataclass(frozen=True, eq=False)
class CrossSpectrum:
    """Welch cross-spectral matrix of a window (channels normalised, module doc).

    ``psd``: the per-channel auto-spectra before normalisation, ``(bins, channels)`` in
    (signal unit)²/Hz; ``singular_values``: ``(bins, channels)``, descending, of the normalised
    matrix; ``first`` = ``singular_values[:, 0]``.
    """

    frequency_hz: FloatArray
    psd: FloatArray
    singular_values: FloatArray
    resolution_hz: float
    n_segments: int
    channels: tuple[int, ...]

    @property
    def first(self) -> FloatArray:
        return self.singular_values[:, 0]


def cross_spectrum(
    samples: ArrayLike,
    sample_rate_hz: float,
    *,
    channels: tuple[int, ...] | None = None,
    resolution_hz: float = DEFAULT_RESOLUTION_HZ,
    overlap: float = DEFAULT_OVERLAP,
    band_hz: tuple[float, float] | None = None,
    decompose: bool = True,
) -> CrossSpectrum:
    """Cross-spectral matrix and singular values of ``samples`` ``(n, channels)`` (no NaN).

    ``channels``: the columns combined (default all); ``band_hz``: where the median PSD that
    normalises each channel is taken (default every bin above 0 Hz); ``decompose=False``
    skips the matrix: ``singular_values`` is then the mean normalised auto-spectrum (one
    column), enough for a display.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 4:
        raise InputError(f"samples must be (n ≥ 4, channels), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("samples must be free of NaN/Inf (fill the dropout first)")
    rate = float(sample_rate_hz)
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz}")
    chosen = tuple(range(x.shape[1])) if channels is None else tuple(channels)
    n = x.shape[0]
    nperseg = min(n, scipy.fft.next_fast_len(int(np.ceil(rate / resolution_hz)), real=True))
    step = max(1, nperseg - round(overlap * nperseg))
    window = scipy.signal.get_window("hann", nperseg)
    segments = sliding_window_view(x, nperseg, axis=0)[::step]  # (k, channels, nperseg)
    spectra = np.fft.rfft(segments * window, axis=2)  # (k, channels, bins)
    _remove_segment_means(spectra, x, nperseg, step, window)
    scale = 2.0 / (rate * float(window @ window))
    frequency = np.fft.rfftfreq(nperseg, 1.0 / rate).astype(np.float64, copy=False)
    psd = scale * np.mean(np.abs(spectra) ** 2, axis=0).T  # (bins, channels)
    lo, hi = (0.0, rate / 2.0) if band_hz is None else band_hz
    in_band = (frequency > lo) & (frequency <= hi)
    if not in_band.any():
        in_band = frequency > 0.0
    sub = spectra[:, list(chosen), :]
    floor = np.median(psd[in_band][:, list(chosen)], axis=0)
    weight = 1.0 / np.sqrt(np.where(floor > 0.0, floor, 1.0))
    sub = sub * weight[None, :, None]
    if len(chosen) == 1 or not decompose:
        values = scale * np.mean(np.abs(sub) ** 2, axis=(0, 1))[:, None]
    else:
        # Decomposed in the band only (nothing is searched outside it; a display there gets
        # the normalised auto-spectra, largest first): half the bins or fewer, the costliest
        # step of a 3-channel window.
        values = np.sort(scale * np.mean(np.abs(sub) ** 2, axis=0).T, axis=1)[:, ::-1]
        where = in_band if band_hz is not None else np.ones_like(in_band)
        values[where] = scale * _singular_values(sub[:, :, where])
    return CrossSpectrum(
        frequency_hz=frequency,
        psd=psd,
        singular_values=np.maximum(values, 0.0),
        resolution_hz=rate / nperseg,
        n_segments=segments.shape[0],
        channels=chosen,
    )


def _singular_values(sub: NDArray[np.complex128]) -> FloatArray:
    """Descending singular values of the Welch matrix of scaled segment spectra
    ``(k, channels, bins)`` at each bin, ``(bins, channels)``."""
    matrix = np.einsum("kif,kjf->fij", sub, sub.conj()) / sub.shape[0]
    if sub.shape[1] == 2:
        # [[a, b], [b̄, d]]: λ = (a + d)/2 ± √(((a − d)/2)² + |b|²), closed form.
        a, d = matrix[:, 0, 0].real, matrix[:, 1, 1].real
        root = np.sqrt(0.25 * (a - d) ** 2 + np.abs(matrix[:, 0, 1]) ** 2)
        return np.stack([0.5 * (a + d) + root, 0.5 * (a + d) - root], axis=1)
    return np.linalg.eigvalsh(matrix)[:, ::-1]  # Hermitian PSD: singular = eigen


def _remove_segment_means(
    spectra: NDArray[np.complex128],
    x: FloatArray,
    nperseg: int,
    step: int,
    window: FloatArray,
) -> None:
    """Welch's constant detrend, applied to the segment spectra in place: the spectrum of
    ``(segment − mean) · w`` is that of ``segment · w`` less ``mean · W``, and a periodic Hann
    window's ``W`` is non-zero on two bins only — two bins to correct instead of a pass over
    every (strided) sample of every segment. The means come from one running sum."""
    total = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    starts = np.arange(spectra.shape[0]) * step
    means = (total[starts + nperseg] - total[starts]) / nperseg  # (k, channels)
    w = np.fft.rfft(window)
    bins = np.flatnonzero(np.abs(w) > 1e-12 * np.abs(w[0]))
    spectra[:, :, bins] -= means[:, :, None] * w[None, None, bins]
