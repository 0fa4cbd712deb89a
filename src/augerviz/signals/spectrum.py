"""Averaged spectrum of one LDV window (paper Sec. III.D.2, the input of the peak picking).

The automated signal analysis picks the natural frequencies as the "most probable peaks
(maximum amplitudes) in the signal" after the harmonic filter (Sec. III.D.1–2). A single
periodogram of a randomly excited, lightly damped tube is too noisy for that, so the window is
reduced to a Welch average (Hann segments, 50 % overlap); with the default 0.25 Hz resolution a
20 s window gives 9 averaged 4 s segments.

Amplitude convention: per channel the linear amplitude spectrum ``sqrt(PSD · Δf)`` — the RMS
amplitude per frequency bin, in the signal's unit (m/s for the LDV). A pure sinusoid of amplitude
``A`` shows ``≈ A/√3`` at its bin (Hann, equivalent noise bandwidth 1.5 bins). Peak picking uses
amplitudes, not PSD, because the paper's 30 % rule (Sec. III.D.2) speaks of peak "magnitude"
and "maximum amplitude" (its field plots, Fig. 20, are autospectra in V²rms: 30 % in amplitude
is 9 % in power, so the convention matters and is fixed here).

Channel combination: at JPL (Sec. IV.B) three LDVs (two lateral, one axial) "proved to increase
the accuracy", so the lateral channels are pooled; the axial one only on request, since it sees
axial modes rather than the lateral ones the beam models predict. Each channel's PSD is divided
by its own maximum inside the band of interest, so a channel with a higher gain (or a closer
sensor) does not dominate, and the normalised PSDs are averaged; ``combined = sqrt(mean)`` is
again an amplitude, dimensionless, at most 1 inside the band, and a mode seen strongly by any
one channel keeps a peak.

Decimation (:func:`decimate_for_band`, used by :func:`augerviz.signals.harmonics.filter_window`
and the default identification). The band of interest (the models' first two modes) lies well
under 300 Hz while the LDVs sample at 1–10 kHz, so the window is first decimated to a rate of
≥ 4× the top of the band: a linear-phase (zero-phase once its delay is taken out) Kaiser FIR,
passband to the band top, stopband from the first alias (``rate/q − top``), 90 dB, evaluated
at the kept samples only (polyphase, :func:`scipy.signal.upfirdn`; the window's ends
odd-reflected, as ``sosfiltfilt`` pads). That makes the notches cheaper and better conditioned
(higher normalised frequency), and costs a third of the 8th-order Butterworth ``sosfiltfilt``
it replaced, which filtered every sample twice to keep one in ``q``.

No I/O, no printing: numpy and scipy only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError

__all__ = [
    "DEFAULT_OVERLAP",
    "DEFAULT_RESOLUTION_HZ",
    "Spectrum",
    "averaged_spectrum",
    "combine_amplitudes",
    "decimate_for_band",
    "design_grid_hz",
    "fill_dropouts",
    "select_channels",
    "zero_phase_filter",
]


#: Welch frequency resolution: 4 s segments, 9 averages in 20 s. Fine bins suit low, sharp
#: modes; for broad ones it under-averages: on synthetic 20 s windows (ζ = 0.01, 111.8 Hz) the
#: RMS error of the picked peak is ≈ 0.4 Hz at 0.25 Hz and ≈ 0.25 Hz at ``resolution_hz=0.5``.
DEFAULT_RESOLUTION_HZ = 0.25
#: Welch segment overlap (fraction): 50 % is the usual choice for a Hann window.
DEFAULT_OVERLAP = 0.5
#: Decimate to at least this many times the top of the band of interest.
_OVERSAMPLE = 4.0
#: Anti-alias stopband attenuation (dB): aliases of harmonics 40 dB over the floor stay
#: 50 dB under it.
_ANTI_ALIAS_DB = 90.0


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Welch-averaged spectrum of one window. Arrays are float64 and read-only.

    ``amplitude[:, c] = sqrt(PSD_c · resolution_hz)`` (signal units, RMS per bin);
    ``combined = sqrt(mean_c(PSD_c / max_band PSD_c))`` over ``combined_channels``
    (dimensionless). ``dropout_fraction`` is the fraction of NaN/Inf input samples (all
    channels), which were linearly interpolated before the transform.
    """

    frequency_hz: FloatArray
    amplitude: FloatArray
    combined: FloatArray
    channel_names: tuple[str, ...]
    combined_channels: tuple[int, ...]
    resolution_hz: float
    n_segments: int
    band_hz: tuple[float, float]
    dropout_fraction: float
    channel_dropout_fraction: tuple[float, ...]

    @property
    def psd(self) -> FloatArray:
        """Power spectral density per channel, (signal unit)²/Hz."""
        return self.amplitude**2 / self.resolution_hz


def _as_2d(samples: ArrayLike) -> FloatArray:
    try:
        x = np.asarray(samples, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"samples is not a numeric array ({exc})") from None
    if x.ndim == 1:
        x = x[:, np.newaxis]
    if x.ndim != 2:
        raise InputError(f"samples must be (n,) or (n, channels), got shape {x.shape}")
    return x


def _check_rate(sample_rate_hz: float) -> float:
    rate = float(sample_rate_hz)
    if not np.isfinite(rate) or rate <= 0.0:
        raise InputError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz}")
    return rate


def fill_dropouts(samples: ArrayLike) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Replace NaN/Inf samples (LDV dropout) by linear interpolation along time.

    Returns ``(filled, mask)`` with the input's shape; ``mask`` marks the replaced samples.
    Gaps at the window ends take the nearest valid value (``np.interp``); a channel without any
    valid sample becomes zeros. Interpolation rather than zeroing because a zeroed gap is a step
    that would excite the narrow notch filters and leak broadband energy into the spectrum.
    """
    x = np.array(samples, dtype=np.float64, copy=True)
    mask = ~np.isfinite(x)
    if not mask.any():
        return x, mask
    view = x[:, np.newaxis] if x.ndim == 1 else x
    bad = mask[:, np.newaxis] if x.ndim == 1 else mask
    index = np.arange(view.shape[0], dtype=np.float64)
    for c in np.flatnonzero(bad.any(axis=0)):
        good = ~bad[:, c]
        if good.any():
            view[bad[:, c], c] = np.interp(index[bad[:, c]], index[good], view[good, c])
        else:
            view[:, c] = 0.0
    return x, mask


def zero_phase_filter(sos: FloatArray, x: FloatArray) -> FloatArray:
    """``sosfiltfilt`` along axis 0, tolerant of windows shorter than the default padding."""
    n = x.shape[0]
    if sos.shape[0] == 0 or n < 2:
        return np.array(x, dtype=np.float64, copy=True)
    padlen = min(3 * (2 * sos.shape[0] + 1), n - 1)
    # A writable copy: scipy's Cython sosfilt refuses the read-only cached designs.
    filtered: FloatArray = scipy.signal.sosfiltfilt(
        np.array(sos, copy=True), x, axis=0, padlen=padlen
    )
    return filtered


@functools.lru_cache(maxsize=64)  # ~30–300 taps each; a band top of 0.1 Hz at 10 kHz: 285,000
def _anti_alias_taps(sample_rate_hz: float, q: int, top_hz: float) -> FloatArray:
    """Kaiser lowpass taps (odd count): passband to ``top_hz``, ``_ANTI_ALIAS_DB`` down from
    the first frequency that aliases into it after keeping one sample in ``q``."""
    stop_hz = sample_rate_hz / q - top_hz
    count, beta = scipy.signal.kaiserord(
        _ANTI_ALIAS_DB, (stop_hz - top_hz) / (0.5 * sample_rate_hz)
    )
    taps = scipy.signal.firwin(
        count | 1, 0.5 * (top_hz + stop_hz), window=("kaiser", beta), fs=sample_rate_hz
    )
    taps = np.asarray(taps, dtype=np.float64)
    taps.flags.writeable = False
    return taps


def decimate_for_band(
    samples: ArrayLike,
    sample_rate_hz: float,
    max_frequency_hz: float,
    *,
    oversample: float = _OVERSAMPLE,
) -> tuple[FloatArray, float, int]:
    """Decimate by the largest integer ``q`` keeping the rate ≥ ``oversample`` (default 4) ×
    ``max_frequency_hz``.

    Returns ``(samples, new_rate_hz, q)``; ``q = 1`` returns a copy. Output sample ``i`` is
    the anti-aliased input at sample ``i q`` (module doc: a zero-phase Kaiser FIR, 90 dB
    from ``rate/q − f_max``, the first frequency that aliases into ``[0, f_max]``). Input must
    be free of NaN.
    """
    rate = _check_rate(sample_rate_hz)
    top = float(max_frequency_hz)
    if not (np.isfinite(top) and top > 0.0):
        raise InputError(f"max_frequency_hz must be finite and > 0, got {max_frequency_hz}")
    x = np.asarray(samples, dtype=np.float64)
    q = int(rate // (oversample * top))
    if q < 2 or x.shape[0] < 4 * q:
        return np.array(x, copy=True), rate, 1
    taps = _anti_alias_taps(rate, q, round(top, 6))
    delay = (taps.size - 1) // 2
    # Enough extra lead that the centre of kept output i (input sample i q) falls on upfirdn's
    # grid of every q-th full-rate output.
    lead = delay + (-2 * delay) % q
    widths = ((lead, delay),) + ((0, 0),) * (x.ndim - 1)
    padded = np.pad(x, widths, mode="reflect", reflect_type="odd")
    kept = scipy.signal.upfirdn(taps, padded, down=q, axis=0)
    first = (lead + delay) // q
    return np.ascontiguousarray(kept[first : first + -(-x.shape[0] // q)]), rate / q, q


def design_grid_hz(frequency_hz: float) -> float:
    """``frequency_hz`` rounded up to a grid of 1/100 decade (≈ 2.3 % steps): a band top that
    moves with the depth then reuses the cached anti-alias designs of
    :func:`decimate_for_band` instead of designing a filter per window."""
    if not (math.isfinite(frequency_hz) and frequency_hz > 0.0):
        return frequency_hz
    # The tolerance keeps a grid point itself; one a hair above it goes up a step (never down).
    step = math.ceil(math.log10(frequency_hz) * 100.0 - 1e-9)
    grid = float(10.0 ** (step / 100.0))
    return grid if grid >= frequency_hz else float(10.0 ** ((step + 1) / 100.0))


def select_channels(
    channel_names: Sequence[str] | None, n_channels: int, *, include_axial: bool = False
) -> tuple[int, ...]:
    """Indices of the channels pooled into the combined spectrum.

    Channels whose name starts with ``lateral`` (plus ``axial`` ones when ``include_axial``);
    all channels when no names are given, or when none of the names matches (a recording with
    other naming must not silently produce an empty spectrum).
    """
    if channel_names is None:
        return tuple(range(n_channels))
    prefixes = ("lateral", "axial") if include_axial else ("lateral",)
    chosen = tuple(i for i, name in enumerate(channel_names) if name.lower().startswith(prefixes))
    return chosen or tuple(range(n_channels))


def combine_amplitudes(amplitude: FloatArray, in_band: NDArray[np.bool_]) -> FloatArray:
    """``sqrt(mean_c(A_c² / max_band A_c²))`` over the columns of ``amplitude`` (m, channels).

    Columns without power in the band (dead or fully dropped-out channel) are left out rather
    than divided by zero; with none left the result is all zeros.
    """
    power = np.nan_to_num(amplitude, nan=0.0) ** 2
    if power.ndim == 1:
        power = power[:, np.newaxis]
    peak = power[in_band].max(axis=0) if in_band.any() else np.zeros(power.shape[1])
    live = peak > 0.0
    if not live.any():
        return np.zeros(power.shape[0])
    level: FloatArray = np.sqrt(np.mean(power[:, live] / peak[live], axis=1))
    return level


def averaged_spectrum(
    samples: ArrayLike,
    sample_rate_hz: float,
    *,
    channel_names: Sequence[str] | None = None,
    resolution_hz: float = DEFAULT_RESOLUTION_HZ,
    overlap: float = DEFAULT_OVERLAP,
    band_hz: tuple[float, float] | None = None,
    include_axial: bool = False,
) -> Spectrum:
    """Welch spectrum (Hann, ``nperseg = ceil(rate / resolution_hz)``) of a window.

    ``samples`` is ``(n,)`` or ``(n, channels)``. The segment is shortened to the window when
    the window is shorter (coarser resolution, one segment). ``band_hz`` is the band of
    interest used to normalise the channels before pooling; default: every bin above 0 Hz.
    NaN samples are interpolated (:func:`fill_dropouts`) and counted in ``dropout_fraction``.
    """
    x = _as_2d(samples)
    rate = _check_rate(sample_rate_hz)
    n, n_channels = x.shape
    if n < 2 or n_channels < 1:
        raise InputError(f"samples needs ≥ 2 samples and ≥ 1 channel, got shape {x.shape}")
    if not (np.isfinite(resolution_hz) and resolution_hz > 0.0):
        raise InputError(f"resolution_hz must be finite and > 0, got {resolution_hz}")
    if not 0.0 <= overlap < 1.0:
        raise InputError(f"overlap must be in [0, 1), got {overlap}")
    if channel_names is not None and len(channel_names) != n_channels:
        raise InputError(
            f"channel_names lists {len(channel_names)} name(s) for {n_channels} channel(s)"
        )
    filled, mask = fill_dropouts(x)
    nperseg = min(n, int(np.ceil(rate / resolution_hz)))
    noverlap = min(round(overlap * nperseg), nperseg - 1)
    frequency_hz, psd = scipy.signal.welch(
        filled,
        fs=rate,
        window="hann",
        nperseg=nperseg,
        noverlap=noverlap,
        axis=0,
        detrend="constant",
        scaling="density",
    )
    df = rate / nperseg
    amplitude = np.sqrt(np.maximum(psd, 0.0) * df)
    nyquist = rate / 2.0
    lo, hi = (0.0, nyquist) if band_hz is None else (float(band_hz[0]), float(band_hz[1]))
    if not lo < hi:
        raise InputError(f"band_hz must be (low, high) with low < high, got {band_hz}")
    # Open at 0 Hz: the DC bin carries the LDV offset/drift, never a mode.
    in_band = (frequency_hz > lo if lo <= 0.0 else frequency_hz >= lo) & (frequency_hz <= hi)
    chosen = select_channels(channel_names, n_channels, include_axial=include_axial)
    combined = combine_amplitudes(amplitude[:, list(chosen)], in_band)
    names = (
        tuple(channel_names)
        if channel_names is not None
        else tuple(f"channel_{i}" for i in range(n_channels))
    )
    for array in (frequency_hz, amplitude, combined):
        array.flags.writeable = False
    return Spectrum(
        frequency_hz=frequency_hz,
        amplitude=amplitude,
        combined=combined,
        channel_names=names,
        combined_channels=chosen,
        resolution_hz=df,
        n_segments=1 + (n - nperseg) // (nperseg - noverlap),
        band_hz=(lo, hi),
        dropout_fraction=float(mask.mean()),
        channel_dropout_fraction=tuple(float(v) for v in mask.mean(axis=0)),
    )
