"""Automated picking of the first two natural frequencies (paper Sec. III.D.2).

The paper's algorithm: a search range per mode (from the drill depth and the structural
models), the most probable peak (maximum amplitude) in each, and one rule — "if two distinct
auger frequencies are not found or if the magnitude of either peak is less than 30 % of the
maximum amplitude in the signal, it is assumed that the actual auger frequency was
unintentionally filtered and the designated auger frequency is set equal to the nearest
harmonic frequency" (the harmonic filter of Sec. III.D.1 removes a mode sitting on a harmonic).

Implementation choices:

- Peaks are local maxima of the (filtered, averaged) amplitude spectrum, refined to sub-bin
  frequency (:mod:`augerviz.signals.local_maxima`).
- "Most probable" = highest. Search ranges may overlap, so the two modes are chosen jointly:
  the pair ``f1 < f2`` (at least ``min_separation_hz`` apart, default 1.5 bins) with the largest
  summed amplitude; for disjoint ranges that is the highest peak of each. Without such a pair
  the two frequencies are not distinct: the best single peak stays with the mode whose range
  centre it is nearer (relative to the range width) and the other mode falls to the rule.
- "Maximum amplitude in the signal" = maximum over the analysis band (default every bin above
  0 Hz; the DC bin is drift, not signal).
- "Nearest harmonic" = the notched harmonic (pass the filter's ``harmonics_hz``) nearest to the
  mode's search range (distance 0 inside it, ties to the range centre), not already used by the
  other mode. Only harmonics inside the analysis band count, at most ``max_harmonics`` of them
  (a denser grid means the drill has all but stopped and the filter skipped it).
- Local maxima within ``notch_guard_hz`` of a notched harmonic are dropped: a notch cuts a mode
  sitting on a harmonic into two shoulders at its stop-band edges, and those (and the noise
  bumps on their skirts) would otherwise pass as peaks. Default 3 Hz, the distance beyond which
  the filter is designed to keep ≥ 90 % of a mode (:mod:`augerviz.signals.harmonics`); nearer, a
  mode
  is "close to the gear mesh frequencies" in the paper's sense and takes the harmonic. On a
  harmonic grid finer than 12 Hz the guard shrinks to a quarter of the spacing, so that half of
  the spectrum stays eligible.
- With no harmonic (rotation stopped, grid skipped) the rule cannot apply: the best in-range
  candidate is kept even if weak, else NaN — and ``rules`` says so.

Rule names in :attr:`PeakPick.rules` (machine-readable, in the order they fired):
``peak_f1``/``peak_f2`` (a genuine peak was taken), ``no_distinct_peaks``, ``below_30_percent``
(the paper's rule, whatever ``threshold_fraction`` is), ``nearest_harmonic_f1``/``_f2``,
``no_harmonic_available``, ``dense_harmonics_ignored``, ``notch_shoulder`` (a range's highest
maximum was a notch shoulder and was dropped), ``best_candidate_f1``/``_f2``,
``no_candidate_f1``/``_f2`` (NaN), ``reordered`` (f1/f2 swapped to keep f1 ≤ f2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.signals.harmonics import DEFAULT_HALF_WIDTH_HZ
from augerviz.signals.local_maxima import Peak as _Peak
from augerviz.signals.local_maxima import interpolated_peaks as _interpolated_peaks
from augerviz.signals.local_maxima import peaks_in_range as _in_range
from augerviz.signals.local_maxima import refine_peak as _refine
from augerviz.signals.spectrum import combine_amplitudes

__all__ = ["DEFAULT_THRESHOLD_FRACTION", "ModePick", "PeakPick", "pick_natural_frequencies"]


#: The paper's 30 % rule (Sec. III.D.2).
DEFAULT_THRESHOLD_FRACTION = 0.30


@dataclass(frozen=True)
class ModePick:
    """How one natural frequency was chosen.

    ``chosen_by``: ``"peak"``, ``"nearest_harmonic"``, ``"best_candidate"`` or ``"none"``;
    ``trigger``: ``""`` or the rule that rejected the peak (``"no_distinct_peaks"``,
    ``"below_30_percent"``); ``candidate_*``: the genuine peak considered for the mode (NaN if
    none), kept for diagnostics even when the rule replaced it.
    """

    frequency_hz: float
    amplitude: float
    chosen_by: str
    trigger: str
    search_range_hz: tuple[float, float]
    candidate_hz: float
    candidate_amplitude: float


@dataclass(frozen=True)
class PeakPick:
    """The first two natural frequencies of one window (Sec. III.D.2), ``f1_hz ≤ f2_hz``
    when both are finite. ``amplitudes`` are spectrum amplitudes at ``f1``/``f2``;
    ``threshold_amplitude = threshold_fraction · max_amplitude``."""

    f1_hz: float
    f2_hz: float
    amplitudes: tuple[float, float]
    rules: tuple[str, ...]
    modes: tuple[ModePick, ModePick]
    max_amplitude: float
    threshold_amplitude: float

    @property
    def chosen_by(self) -> tuple[str, str]:
        """Per mode, the rule that chose it (see :class:`ModePick`)."""
        return (self.modes[0].chosen_by, self.modes[1].chosen_by)


def _first_pair(
    c1: list[_Peak], c2: list[_Peak], min_sep: float, threshold: float
) -> tuple[_Peak, _Peak] | None:
    """The lowest ``f1 < f2`` pair whose peaks both pass the 30 % threshold."""
    s1 = sorted((p for p in c1 if p.amplitude >= threshold), key=lambda p: p.frequency_hz)
    s2 = sorted((p for p in c2 if p.amplitude >= threshold), key=lambda p: p.frequency_hz)
    for a in s1:
        for b in s2:
            if b.frequency_hz - a.frequency_hz >= min_sep:
                return a, b
    return None


def _best_pair(c1: list[_Peak], c2: list[_Peak], min_sep: float) -> tuple[_Peak, _Peak] | None:
    if not c1 or not c2:
        return None
    f1 = np.array([p.frequency_hz for p in c1])
    f2 = np.array([p.frequency_hz for p in c2])
    score = np.array([p.amplitude for p in c1])[:, None] + np.array([p.amplitude for p in c2])
    score = np.where(f2[None, :] - f1[:, None] >= min_sep, score, -np.inf)
    i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    return (c1[i], c2[j]) if np.isfinite(score[i, j]) else None


def _relative_offset(peak: _Peak, lo: float, hi: float) -> float:
    return abs(peak.frequency_hz - 0.5 * (lo + hi)) / max(hi - lo, 1e-12)


def _nearest_harmonic(
    harmonics: FloatArray, lo: float, hi: float, avoid: float, min_sep: float
) -> float | None:
    h = harmonics
    if np.isfinite(avoid):
        h = h[np.abs(h - avoid) >= min_sep]
    if h.size == 0:
        return None
    distance = np.maximum(np.maximum(lo - h, h - hi), 0.0)
    best = np.lexsort((np.abs(h - 0.5 * (lo + hi)), distance))[0]
    return float(h[best])


def _usable_harmonics(
    harmonics_hz: ArrayLike, band_freq: FloatArray, max_harmonics: int, rules: list[str]
) -> FloatArray:
    """Sorted finite harmonics inside the analysis band; none if there are > ``max_harmonics``."""
    h = np.unique(np.asarray(harmonics_hz, dtype=np.float64).ravel())
    h = h[np.isfinite(h) & (h > 0.0)]
    if h.size and band_freq.size:
        h = h[(h >= band_freq[0]) & (h <= band_freq[-1])]
    if h.size > max_harmonics:
        rules.append("dense_harmonics_ignored")
        h = h[:0]
    return h


def _drop_shoulders(
    maxima: tuple[FloatArray, FloatArray, NDArray[np.intp]],
    h: FloatArray,
    notch_guard_hz: float,
    ranges: tuple[tuple[float, float], ...],
    rules: list[str],
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Remove local maxima within the guard of a notched harmonic (module docstring).

    A notch splits a mode sitting on a harmonic into two shoulders at its stop-band edges;
    those maxima are the filter's artefact, not modes.
    """
    f_max, a_max, bins = maxima
    if h.size == 0 or f_max.size == 0:
        return maxima
    below = np.clip(np.searchsorted(h, f_max), 1, h.size) - 1
    above = np.minimum(below + 1, h.size - 1)
    gap = np.minimum(np.abs(f_max - h[below]), np.abs(f_max - h[above]))
    # On a dense grid (slow rotation) the guard must leave room between the notches.
    guard = notch_guard_hz if h.size < 2 else min(notch_guard_hz, 0.25 * np.median(np.diff(h)))
    shoulder = gap < guard
    for lo, hi in ranges:
        inside = (f_max >= lo) & (f_max <= hi)
        if inside.any() and shoulder[inside][np.argmax(a_max[inside])]:
            rules.append("notch_shoulder")
            break
    return f_max[~shoulder], a_max[~shoulder], bins[~shoulder]


def _check_inputs(
    freq: FloatArray, amp: FloatArray, ranges: tuple[tuple[float, float], ...], threshold: float
) -> None:
    if freq.ndim != 1 or freq.size < 3 or not np.all(np.isfinite(freq)):
        raise InputError("spectrum_frequency_hz must be a finite 1-D array of ≥ 3 bins")
    if np.any(np.diff(freq) <= 0.0):
        raise InputError("spectrum_frequency_hz must be strictly increasing")
    if amp.shape[0] != freq.size:
        raise InputError(f"amplitude has {amp.shape[0]} bins, frequency axis has {freq.size}")
    if len(ranges) != 2:
        raise InputError(f"search_ranges_hz needs two (low, high) ranges, got {len(ranges)}")
    for lo, hi in ranges:
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InputError(f"search range ({lo}, {hi}) must be finite with low < high")
    if not 0.0 <= threshold <= 1.0:
        raise InputError(f"threshold_fraction must be in [0, 1], got {threshold}")


def pick_natural_frequencies(
    spectrum_frequency_hz: ArrayLike,
    amplitude: ArrayLike,
    search_ranges_hz: tuple[tuple[float, float], tuple[float, float]],
    harmonics_hz: ArrayLike = (),
    threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION,
    *,
    analysis_band_hz: tuple[float, float] | None = None,
    min_separation_hz: float | None = None,
    max_harmonics: int = 256,
    notch_guard_hz: float = 4.0 * DEFAULT_HALF_WIDTH_HZ,
    selection: str = "strongest",
) -> PeakPick:
    """Pick ``f1``, ``f2`` from an amplitude spectrum by the Sec. III.D.2 rules (module doc).

    ``amplitude`` is 1-D (e.g. :attr:`Spectrum.combined`) or ``(bins, channels)``, combined
    then like the spectrum's channels. ``search_ranges_hz`` are the modes' (low, high) ranges;
    ``harmonics_hz`` the harmonics the filter removed (:attr:`FilteredWindow.harmonics_hz`).
    ``selection``: ``"strongest"`` — the highest pair (the paper's "maximum amplitudes") —
    or ``"first"`` — the lowest pair whose peaks both pass the 30 % threshold (the *first*
    two natural frequencies: a higher mode can be the stronger one at the sensor), falling
    back to the strongest pair.
    """
    if selection not in ("strongest", "first"):
        raise InputError(f"selection must be 'strongest' or 'first', got {selection!r}")
    freq = np.asarray(spectrum_frequency_hz, dtype=np.float64)
    amp = np.asarray(amplitude, dtype=np.float64)
    ranges = tuple((float(lo), float(hi)) for lo, hi in search_ranges_hz)
    _check_inputs(freq, amp, ranges, float(threshold_fraction))
    if analysis_band_hz is None:
        band = freq > 0.0
    else:
        band = (freq >= analysis_band_hz[0]) & (freq <= analysis_band_hz[1])
    amp = np.nan_to_num(amp, nan=0.0, posinf=0.0, neginf=0.0)
    if amp.ndim == 2:
        amp = combine_amplitudes(amp, band)
    elif amp.ndim != 1:
        raise InputError(f"amplitude must be (bins,) or (bins, channels), got {amp.shape}")
    min_sep = (
        1.5 * float(np.median(np.diff(freq)))
        if min_separation_hz is None
        else float(min_separation_hz)
    )
    max_amp = float(amp[band].max()) if band.any() else 0.0
    threshold = float(threshold_fraction) * max_amp
    rules: list[str] = []

    h = _usable_harmonics(harmonics_hz, freq[band], max_harmonics, rules)
    maxima = _drop_shoulders(_interpolated_peaks(freq, amp, band), h, notch_guard_hz, ranges, rules)
    cands = [_in_range(maxima, lo, hi) for lo, hi in ranges]
    pair = _first_pair(cands[0], cands[1], min_sep, threshold) if selection == "first" else None
    pair = pair or _best_pair(cands[0], cands[1], min_sep)
    picks: list[_Peak | None]
    triggers = ["", ""]
    if pair is not None:
        picks = list(pair)
    else:
        rules.append("no_distinct_peaks")
        picks = [c[0] if c else None for c in cands]
        p1, p2 = picks
        if p1 is not None and p2 is not None:  # the same or overlapping peak: keep one
            drop = int(_relative_offset(p2, *ranges[1]) < _relative_offset(p1, *ranges[0]))
            picks[drop] = None
        triggers = ["no_distinct_peaks" if p is None else "" for p in picks]
    picks = [_refine(freq, amp, p) if p is not None else None for p in picks]
    candidates = list(picks)
    for i, p in enumerate(picks):
        if p is not None and p.amplitude < threshold:
            triggers[i] = "below_30_percent"
            if "below_30_percent" not in rules:
                rules.append("below_30_percent")
            picks[i] = None

    chosen: list[str] = ["peak" if p is not None else "" for p in picks]
    final: list[_Peak | None] = list(picks)
    for i in (0, 1):
        if chosen[i] == "peak":
            rules.append(f"peak_f{i + 1}")
    for i in (0, 1):
        if chosen[i]:
            continue
        other = final[1 - i]
        avoid = other.frequency_hz if other is not None else float("nan")
        harmonic = _nearest_harmonic(h, *ranges[i], avoid, min_sep)
        if harmonic is not None:
            final[i] = _Peak(harmonic, float(np.interp(harmonic, freq, amp)))
            chosen[i] = "nearest_harmonic"
            rules.append(f"nearest_harmonic_f{i + 1}")
            continue
        if "no_harmonic_available" not in rules:
            rules.append("no_harmonic_available")
        candidate = candidates[i]
        weak = [candidate] if candidate is not None else []
        spare = [p for p in weak + cands[i] if not abs(p.frequency_hz - avoid) < min_sep]
        if spare:
            final[i], chosen[i] = _refine(freq, amp, spare[0]), "best_candidate"
            rules.append(f"best_candidate_f{i + 1}")
        else:
            final[i], chosen[i] = _Peak(float("nan"), float("nan")), "none"
            rules.append(f"no_candidate_f{i + 1}")

    modes: list[ModePick] = []
    for i in (0, 1):
        p, c = final[i], candidates[i]
        assert p is not None  # every mode was resolved above
        modes.append(
            ModePick(
                frequency_hz=p.frequency_hz,
                amplitude=p.amplitude,
                chosen_by=chosen[i],
                trigger=triggers[i],
                search_range_hz=ranges[i],
                candidate_hz=c.frequency_hz if c is not None else float("nan"),
                candidate_amplitude=c.amplitude if c is not None else float("nan"),
            )
        )
    if modes[0].frequency_hz > modes[1].frequency_hz:  # False when either is NaN
        modes.reverse()
        rules.append("reordered")
    return PeakPick(
        f1_hz=modes[0].frequency_hz,
        f2_hz=modes[1].frequency_hz,
        amplitudes=(modes[0].amplitude, modes[1].amplitude),
        rules=tuple(rules),
        modes=(modes[0], modes[1]),
        max_amplitude=max_amp,
        threshold_amplitude=threshold,
    )
