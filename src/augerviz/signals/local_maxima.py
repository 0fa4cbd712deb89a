"""Local maxima of an amplitude spectrum, refined to sub-bin frequency.

Peaks are local maxima of the (filtered, averaged) amplitude spectrum (``find_peaks``): the edge
of a search range that cuts a slope is not a peak. The frequency is refined by a parabola
through the log-amplitudes of the three bins (exact for a Gaussian-shaped peak, close for the
Hann-smoothed resonance), clamped to ±½ bin, and then (:func:`refine_peak`) by a least-squares
log-parabola over the peak's half-power bins. Used by the paper's picker
(:mod:`augerviz.signals.peaks`); :func:`parabola_vertex` also by the default's peaks
(:mod:`augerviz.signals.identification`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray

__all__ = ["Peak", "interpolated_peaks", "parabola_vertex", "peaks_in_range", "refine_peak"]


#: At most this many candidates per range enter the joint pairing (O(k²)).
_MAX_CANDIDATES = 32
#: Half-span (bins) of the least-squares peak fit.
_MAX_FIT_BINS = 6


class Peak(NamedTuple):
    frequency_hz: float
    amplitude: float
    # The spectrum bin of the local maximum; -1 for a harmonic or NaN pick. The field shadows
    # tuple.index, which no caller uses on a peak.
    index: int = -1  # type: ignore[assignment]


def parabola_vertex(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Vertex of the parabola through three equally spaced values ``a, b, c`` (the middle one
    the maximum): its offset from the middle in bins, clamped to ±½ (0 where the three are
    not concave), and its height."""
    a, b, c = (np.asarray(v, dtype=np.float64) for v in (a, b, c))
    curvature = a - 2.0 * b + c
    safe = np.where(curvature < 0.0, curvature, -1.0)
    delta = np.where(curvature < 0.0, np.clip(0.5 * (a - c) / safe, -0.5, 0.5), 0.0)
    return delta, b - 0.25 * (a - c) * delta


def interpolated_peaks(
    freq: FloatArray, amp: FloatArray, band: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Local maxima inside ``band``: 3-bin log-parabolic frequency and amplitude, and bin."""
    idx = np.flatnonzero(band)
    k = np.empty(0, dtype=np.intp)
    if idx.size >= 3:
        first, last = idx[0], idx[-1]  # the band is an interval of a sorted axis
        local, _ = scipy.signal.find_peaks(amp[first : last + 1])
        k = local + first
    if k.size == 0:
        return np.empty(0), np.empty(0), k
    left, mid, right = amp[k - 1], amp[k], amp[k + 1]
    positive = (left > 0.0) & (right > 0.0)
    # log-amplitudes where possible (a Hann-smoothed peak is near-Gaussian), else linear.
    a = np.where(positive, np.log(np.where(positive, left, 1.0)), left)
    b = np.where(positive, np.log(np.where(positive, mid, 1.0)), mid)
    c = np.where(positive, np.log(np.where(positive, right, 1.0)), right)
    delta, top = parabola_vertex(a, b, c)
    f_peak = freq[k] + delta * 0.5 * (freq[k + 1] - freq[k - 1])
    a_peak = np.where(positive, np.exp(top), top)
    return f_peak, a_peak, k


def peaks_in_range(
    peaks: tuple[FloatArray, FloatArray, NDArray[np.intp]], lo: float, hi: float
) -> list[Peak]:
    f_peak, a_peak, bins = peaks
    sel = np.flatnonzero((f_peak >= lo) & (f_peak <= hi))
    order = sel[np.argsort(-a_peak[sel], kind="stable")][:_MAX_CANDIDATES]
    return [Peak(float(f_peak[i]), float(a_peak[i]), int(bins[i])) for i in order]


def refine_peak(freq: FloatArray, amp: FloatArray, peak: Peak) -> Peak:
    """Least-squares log-parabola over the peak's half-power bins (≤ ±6 bins).

    The 3-bin parabola uses the three noisiest-possible samples of a Welch estimate; a
    resonance spans several bins (half-power width 2ζf, 2.2 Hz at 111.8 Hz, ζ = 0.01), and
    fitting all of them cut the frequency error of the synthetic tests by ≈ 10–25 % RMS.
    Falls back to the 3-bin result when the fit is not a maximum.
    """
    k = peak.index
    floor = amp[k] / np.sqrt(2.0)
    lo = k - 1
    while lo > 0 and k - lo < _MAX_FIT_BINS and amp[lo - 1] >= floor:
        lo -= 1
    hi = k + 1
    while hi < amp.size - 1 and hi - k < _MAX_FIT_BINS and amp[hi + 1] >= floor:
        hi += 1
    if hi - lo < 3 or np.any(amp[lo : hi + 1] <= 0.0):  # three bins: the 3-bin result stands
        return peak
    x = freq[lo : hi + 1] - freq[k]
    c2, c1, c0 = np.polyfit(x, np.log(amp[lo : hi + 1]), 2)
    if c2 >= 0.0:
        return peak
    # Within one bin of the local maximum: farther, the fit is following a skirt (a notch edge,
    # a neighbour), not the peak.
    step = 0.5 * (freq[min(k + 1, freq.size - 1)] - freq[max(k - 1, 0)])
    vertex = float(np.clip(-c1 / (2.0 * c2), max(x[0], -step), min(x[-1], step)))
    return Peak(float(freq[k] + vertex), float(np.exp(c0 + vertex * (c1 + c2 * vertex))), k)
