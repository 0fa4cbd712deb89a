"""Operational modal identification of the first two observed modes (the default method).

Beyond the paper's picker (:mod:`augerviz.signals.peaks`, kept as ``method="paper"``), per
window:

1. Dropout interpolated, decimated to ≥ 4× the top of the band
   (:func:`~augerviz.signals.spectrum.decimate_for_band`).
2. The gear-mesh harmonics of Eq. (11) *subtracted*, their phase tracked from the telemetry
   rpm and refined on the signal (:mod:`augerviz.signals.order_tracking`): no notches, so a
   mode next to a harmonic keeps its peak and a wandering speed leaves no skirts.
3. The lateral channels combined through their cross-spectral matrix, first singular value
   ``s₁(f)`` (:mod:`augerviz.signals.crossspectrum`, frequency-domain decomposition).
4. Peaks: local maxima of ``s₁`` averaged over ±0.5 % of the frequency (a damped mode is
   ≥ 2 % wide, ``2ζf`` with ζ ≥ 1 %, and the average keeps a Welch estimate's scatter from
   splitting one resonance into several maxima), with a prominence of ≥ 3 dB and ≥ 4 dB over
   the local noise floor (a running 30th percentile over ±15 Hz), not a fraction of the
   global maximum: a mode at 5 % of the strongest peak is still a mode. Maxima within 1.5 %
   of a stronger one are its flanks.
5. The pair ``f1 < f2`` (either may be unseen) maximising
   ``ln p(f1, f2, the other peaks | depth) + ½ (e₁ + e₂) − 2 Σ max(0, ln 6 − ln SNRᵢ)
   + ln prior from the previous window``, with ``eᵢ = min(ln SNRᵢ, ln 300)``: a chosen peak
   under 7.8 dB is as likely a noise maximum as a mode and pays for it, and above 25 dB more
   SNR says nothing about which slot a mode fills (a long auger's lowest mode, unseen by the
   definition but strong on the spectrum, would otherwise outbid the true pair). ``p`` is the
   ranked condition prior (:meth:`~augerviz.signals.prior.ModePrior.log_pair_density`,
   nominal with the κD uncertainty first); each of its rows explains the peaks on *any* of
   its modes (a buried mode still shows a small peak) and pays ``ln min(SNR, prominence)``
   for each peak it leaves unexplained — the prominence, because a maximum on the skirt of a
   strong resonance stands high over the floor but little over its own base. So the pair is
   read off the condition that accounts for the whole spectrum. The previous window's modes,
   when given, weigh ``0.3 + 0.7 exp(−½ ((f − f_prev)/σ)²)`` per mode, ``σ = 2 % f + 0.5 Hz``
   (frequencies drift slowly; a fault onset is a jump the evidence must pay for).
6. A resonance fitted to the two chosen peaks only (:mod:`augerviz.signals.resonance`):
   sub-bin frequency, damping ratio, standard error. Under an SNR of 20 (13 dB) the frequency
   is the mean of the fitted centre and the detected maximum, which errs less than either
   alone at that SNR; above it the fit alone is best. A chosen peak narrower than the
   resolution is a line (a sideband, pickup), dropped, and the pair chosen again — unless the
   fit could not see it: on a harmonic of a comb under 5 bins apart, or at a bin the fit left
   out beside a harmonic, the detected peak stands. Each chosen peak's carrier lock at its
   nearest mesh order is reported (``ModeEstimate.carrier_lock``,
   :mod:`augerviz.signals.mesh_residue`): whether it keeps the phase of the order's carrier
   (the order's residue) or not (a mode). It is not used to drop a peak: a mode *on* a
   harmonic shares its band with the harmonic's residue, and dropping locked peaks lost
   those modes; the anomaly test uses it to trust a pick on a mesh order.
7. An unseen mode takes the nearest harmonic only when the prior puts it within 1.5 Hz of a
   subtracted harmonic (the evidence that it sits "inside the notch"); otherwise it is NaN
   (``no_candidate_f1``/``_f2``).

Rule names: ``resonance_f1``/``_f2``, ``merged_flanks`` (a candidate was a flank of a stronger
resonance), ``spectral_line`` (a candidate narrower than the resolution: a line, not a mode),
``nearest_harmonic_f1``/``_f2``, ``no_candidate_f1``/``_f2``, ``no_harmonics``
(rotation stopped or unknown), ``previous_window_prior``, ``no_data`` (no finite sample).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.ndimage
import scipy.signal
from numpy.typing import ArrayLike

from augerviz._types import FloatArray, MethodName
from augerviz.signals.crossspectrum import CrossSpectrum, cross_spectrum
from augerviz.signals.local_maxima import parabola_vertex
from augerviz.signals.mesh_residue import carrier_lock, nearest_order
from augerviz.signals.order_tracking import OrderTrack, subtract_orders
from augerviz.signals.prior import ModePrior, model_sd_hz
from augerviz.signals.resonance import Resonance, excluded_bins, fit_resonance
from augerviz.signals.spectrum import (
    decimate_for_band,
    design_grid_hz,
    fill_dropouts,
    select_channels,
)

__all__ = [
    "DEFAULT_METHOD",
    "METHODS",
    "ModalIdentification",
    "ModeEstimate",
    "identify_modes",
    "modal_band_hz",
]


#: The identification methods: ``"oma"`` (this module, the default) and ``"paper"``.
METHODS: tuple[MethodName, ...] = ("oma", "paper")
DEFAULT_METHOD: MethodName = "oma"
_PROMINENCE = math.log(10 ** (3.0 / 10))
_MIN_SNR = 10 ** (4.0 / 10)
_FLOOR_HALF_WIDTH_HZ = 15.0
_FLOOR_PERCENTILE = 30
_MAX_CANDIDATES = 16
_EVIDENCE_WEIGHT = 0.5
#: The evidence bonus stops growing at an SNR of 300 (24.8 dB; module doc, step 5).
_EVIDENCE_CAP = math.log(300.0)
_MIN_SEPARATION_HZ = 1.0
_NOTCH_EVIDENCE_HZ = 1.5
_LINE_WIDTH_BINS = 1.2
_LINE_ZETA = 0.005
#: The resonance fit leaves out the bins within this many bins of a subtracted harmonic.
_EXCLUDE_BINS = 1.01
#: Harmonics closer than this many bins leave a resonance fit blind around each of them.
_DENSE_COMB_BINS = 5.0
_SMOOTH_REL = 0.01
#: Under this SNR (13 dB) a peak's frequency is the mean of the fit's and the detected
#: maximum's (module doc, step 6).
_FIT_MIN_SNR = 20.0
_MERGE_REL = 0.015
_EXPLAIN_WEIGHT = 1.0
#: Below this SNR (7.8 dB) a chosen peak pays ``_WEAK_PENALTY`` per unit of ``ln SNR`` short.
_WEAK_LOG_SNR = math.log(6.0)
_WEAK_PENALTY = 2.0


@dataclass(frozen=True)
class ModeEstimate:
    """One identified mode: frequency ± ``frequency_sd_hz`` (NaN if unseen), damping ratio,
    SNR over the local floor, and how it was chosen (``"resonance"``, ``"nearest_harmonic"``,
    ``"none"``)."""

    frequency_hz: float
    damping_ratio: float
    frequency_sd_hz: float
    snr: float
    chosen_by: str
    #: The carrier lock of a resonance at the nearest mesh order
    #: (:func:`~augerviz.signals.mesh_residue.carrier_lock`: ≈ 1 for a harmonic's residue,
    #: ≈ 0 for a mode or noise); NaN without harmonics or for an unseen mode.
    carrier_lock: float = math.nan


@dataclass(frozen=True, eq=False)
class ModalIdentification:
    """The default method's result for one window (module doc)."""

    modes: tuple[ModeEstimate, ModeEstimate]
    candidates: tuple[Resonance, ...]
    rules: tuple[str, ...]
    cross: CrossSpectrum | None
    raw: CrossSpectrum | None
    track: OrderTrack | None
    band_hz: tuple[float, float]
    likely_condition: str

    @property
    def f1_hz(self) -> float:
        return self.modes[0].frequency_hz

    @property
    def f2_hz(self) -> float:
        return self.modes[1].frequency_hz


def modal_band_hz(prior: ModePrior, sample_rate_hz: float) -> tuple[float, float]:
    """Band searched: below the lowest f1 of the prior, up to its highest f2 but not beyond
    2.5× the nominal top (a rigid jam far up costs a faster rate for every window)."""
    (lo1, _), (_, hi2) = prior.envelope_hz
    nominal_hi2 = prior.nominal_ranges_hz[1][1]
    top = min(hi2 * 1.05, max(2.5 * nominal_hi2, 60.0)) if math.isfinite(nominal_hi2) else hi2
    top = min(top, 0.45 * sample_rate_hz)
    return (max(0.5 * lo1, 1.0), top)


def _none(rule: str, band: tuple[float, float]) -> ModalIdentification:
    unseen = ModeEstimate(math.nan, math.nan, math.nan, math.nan, "none")
    return ModalIdentification((unseen, unseen), (), (rule,), None, None, None, band, "")


def _smooth_constant_q(s: FloatArray, f: FloatArray, df: float) -> FloatArray:
    """Mean of ``s`` over ``±½ · _SMOOTH_REL · f`` around each bin (module doc, step 4)."""
    half = np.floor(0.5 * _SMOOTH_REL * f / df).astype(np.int64)
    c = np.concatenate([[0.0], np.cumsum(s)])
    idx = np.arange(s.size)
    lo = np.clip(idx - half, 0, s.size)
    hi = np.clip(idx + half + 1, 0, s.size)
    return np.asarray((c[hi] - c[lo]) / (hi - lo), dtype=np.float64)


def _peaks(cs: CrossSpectrum, band: tuple[float, float], rules: list[str]) -> list[Resonance]:
    """Detected peaks, strongest first (module doc, step 4), not yet fitted."""
    f = cs.frequency_hz
    df = cs.resolution_hz
    inside = np.flatnonzero((f >= band[0]) & (f <= band[1]) & (cs.first > 0))
    if inside.size < 8:
        return []
    a, b = inside[0], inside[-1] + 1
    ls = np.log(np.maximum(_smooth_constant_q(cs.first, f, df)[a:b], 1e-300))
    size = max(5, 2 * round(_FLOOR_HALF_WIDTH_HZ / df) + 1)
    floor = scipy.ndimage.percentile_filter(ls, _FLOOR_PERCENTILE, size=size, mode="nearest")
    peaks, found = scipy.signal.find_peaks(ls, prominence=_PROMINENCE)
    inner = (peaks > 0) & (peaks < ls.size - 1)
    peaks, prominence = peaks[inner], found["prominences"][inner]
    snr = np.exp(ls[peaks] - floor[peaks])
    keep = snr >= _MIN_SNR
    peaks, snr, prominence = peaks[keep], snr[keep], prominence[keep]
    out: list[Resonance] = []
    for i in np.argsort(-snr):
        k = int(peaks[i])
        # Sub-bin maximum of the parabola through the three log bins.
        delta, _ = parabola_vertex(ls[k - 1], ls[k], ls[k + 1])
        fk = float(f[a + k] + float(delta) * df)
        if any(abs(fk - p.frequency_hz) < _MERGE_REL * fk + df for p in out):
            if "merged_flanks" not in rules:
                rules.append("merged_flanks")
            continue
        level = float(np.exp(floor[k]))
        peak = level * (float(snr[i]) - 1.0)
        out.append(
            Resonance(
                fk, math.nan, 0.5 * df, peak, level, float(snr[i]), False, math.exp(prominence[i])
            )
        )
        if len(out) == _MAX_CANDIDATES:
            break
    return out


def _fit(
    cs: CrossSpectrum, band: tuple[float, float], peak: Resonance, harmonics_hz: FloatArray
) -> Resonance | None:
    """The resonance fitted at a detected peak (module doc, step 6); ``None`` for a line."""
    f = cs.frequency_hz
    df = cs.resolution_hz
    sel = (f >= band[0]) & (f <= band[1])
    grid = f[sel]
    fit = fit_resonance(
        grid,
        cs.first[sel],
        peak.frequency_hz,
        peak.floor,
        exclude_hz=harmonics_hz,
        exclude_width_hz=_EXCLUDE_BINS * df,
    )
    width_hz = 2.0 * fit.damping_ratio * fit.frequency_hz
    if fit.converged and fit.damping_ratio < _LINE_ZETA and width_hz < _LINE_WIDTH_BINS * df:
        if not (
            _blind_on_harmonic(peak.frequency_hz, harmonics_hz, df)
            or _in_excluded_bin(fit.frequency_hz, grid, harmonics_hz, df)
        ):
            return None  # narrower than the analysis resolves: a line (a sideband, pickup)
        return dataclasses.replace(peak, damping_ratio=fit.damping_ratio)
    if (
        not fit.converged
        or abs(fit.frequency_hz - peak.frequency_hz) > _MERGE_REL * (peak.frequency_hz) + 2.0 * df
    ):
        # The fit wandered to another peak: the detected maximum stands.
        return dataclasses.replace(peak, damping_ratio=fit.damping_ratio)
    if peak.snr < _FIT_MIN_SNR:
        # A weak peak's fitted centre and its smoothed maximum err about equally and partly
        # independently: their mean errs less than either (module doc, step 6).
        centre = 0.5 * (fit.frequency_hz + peak.frequency_hz)
        return dataclasses.replace(
            fit, frequency_hz=centre, snr=peak.snr, prominence=peak.prominence
        )
    # The evidence is the detected peak over the local floor, not the fit's own floor.
    return dataclasses.replace(fit, snr=peak.snr, prominence=peak.prominence)


def _in_excluded_bin(
    frequency_hz: float, grid_hz: FloatArray, harmonics_hz: FloatArray, df: float
) -> bool:
    """Whether the bin nearest ``frequency_hz`` on ``grid_hz`` is one the fit left out beside
    a harmonic: a fitted needle there has no bin to contradict its narrowness (module doc,
    step 6)."""
    if grid_hz.size == 0:
        return False
    k = int(np.clip(round((frequency_hz - float(grid_hz[0])) / df), 0, grid_hz.size - 1))
    return bool(excluded_bins(grid_hz[k : k + 1], harmonics_hz, _EXCLUDE_BINS * df)[0])


def _blind_on_harmonic(frequency_hz: float, harmonics_hz: FloatArray, df: float) -> bool:
    """A peak on a subtracted harmonic of a comb denser than ``_DENSE_COMB_BINS``: the fit
    leaves out the bins beside every harmonic (most of them, in such a comb), so its
    "narrower than the resolution" is no evidence of a line there. At 0.5–0.7 rpm the low
    mode of a long auger sits on one harmonic or another, and was dropped as a line."""
    if harmonics_hz.size < 2 or float(harmonics_hz[1] - harmonics_hz[0]) >= _DENSE_COMB_BINS * df:
        return False
    return bool(np.abs(harmonics_hz - frequency_hz).min() < _EXCLUDE_BINS * df)


def _explained_evidence(peaks: list[Resonance]) -> FloatArray:
    """What leaving each peak unexplained costs a prior row, ``ln min(SNR, prominence)``
    (module doc, step 5): a maximum on the skirt of a strong resonance stands high over the
    local floor but little over its own base, and is no evidence of a mode of its own."""
    out = np.empty(len(peaks))
    for k, r in enumerate(peaks):
        height = min(r.snr, r.prominence) if math.isfinite(r.prominence) else r.snr
        out[k] = math.log(max(height, 1.0))
    return out


def _choose(
    peaks: list[Resonance],
    prior: ModePrior,
    previous_hz: tuple[float, float] | None,
) -> tuple[int, int]:
    """Indices of the (f1, f2) peaks, −1 for unseen (module doc, step 5)."""
    f = np.array([r.frequency_hz for r in peaks] + [math.nan])
    ev = np.array([math.log(max(r.snr, 1.0)) for r in peaks] + [0.0])
    i, j = np.meshgrid(np.arange(f.size), np.arange(f.size), indexing="ij")
    a, b = f[i], f[j]
    valid = (i != j) | (i == f.size - 1)
    valid &= ~(np.isfinite(a) & np.isfinite(b) & (b - a < _MIN_SEPARATION_HZ))
    density = prior.log_pair_density(f[:-1], _explained_evidence(peaks), _EXPLAIN_WEIGHT)
    # A weak chosen peak is as likely a noise maximum as a mode: a window holds several of
    # SNR 2.5–5, and one of them near where nominal drilling puts a mode outscored a fault's
    # real but sparser-prior pair (module doc, step 5).
    weak = np.append(np.maximum(0.0, _WEAK_LOG_SNR - ev[:-1]), 0.0)
    bonus = np.minimum(ev, _EVIDENCE_CAP)
    score = density + _EVIDENCE_WEIGHT * (bonus[i] + bonus[j]) - _WEAK_PENALTY * (weak[i] + weak[j])
    if previous_hz is not None:
        for cand, prev in ((a, previous_hz[0]), (b, previous_hz[1])):
            if math.isfinite(prev):
                sd = 0.02 * prev + 0.5
                g = np.exp(-0.5 * ((cand - prev) / sd) ** 2)
                score = score + np.log(0.3 + 0.7 * np.nan_to_num(g, nan=0.0))
    score = np.where(valid, score, -np.inf)
    bi, bj = np.unravel_index(int(np.argmax(score)), score.shape)
    last = f.size - 1
    return (int(bi) if bi != last else -1, int(bj) if bj != last else -1)


def _select(
    cs: CrossSpectrum,
    band: tuple[float, float],
    harmonics_hz: FloatArray,
    prior: ModePrior,
    previous_hz: tuple[float, float] | None,
    *,
    rules: list[str],
) -> tuple[list[Resonance], tuple[int, int]]:
    """Peaks, then the pair, fitting only what is chosen; a chosen line is dropped and the
    pair chosen again (at most ``_MAX_CANDIDATES`` rounds)."""
    peaks = _peaks(cs, band, rules)
    fitted: set[int] = set()
    for _ in range(_MAX_CANDIDATES):
        pair = _choose(peaks, prior, previous_hz)
        line = -1
        for idx in pair:
            if idx < 0 or idx in fitted:
                continue
            fit = _fit(cs, band, peaks[idx], harmonics_hz)
            if fit is None:
                line = idx
                break
            peaks[idx] = fit
            fitted.add(idx)
        if line < 0:
            return peaks, pair
        if "spectral_line" not in rules:
            rules.append("spectral_line")
        del peaks[line]
        fitted = {k - (k > line) for k in fitted}
    return peaks, (-1, -1)


def _expected_hz(prior: ModePrior, slot: int, other_hz: float) -> float:
    """Where the prior expects the unseen mode ``slot`` given the other one (best row); only
    rows that put it on its own side of the other mode, ``_MIN_SEPARATION_HZ`` away, count (a
    jam row with modes at 82.5 and 84.9 Hz, given f1 = 85.1 Hz, expected f2 *at* f1)."""
    mus = prior.f2_hz if slot == 0 else prior.f1_hz
    target = prior.f1_hz if slot == 0 else prior.f2_hz
    w = prior.weights.copy()
    if math.isfinite(other_hz):
        sd = model_sd_hz(mus)
        w = w * np.exp(-0.5 * ((other_hz - mus) / sd) ** 2)
        gap = (other_hz - target) if slot == 0 else (target - other_hz)
        w = np.where(gap >= _MIN_SEPARATION_HZ, w, 0.0)
    w = np.where(np.isfinite(target), w, 0.0)
    return float(target[int(np.argmax(w))]) if w.max() > 0 else math.nan


def _per_decimated(rpm: FloatArray, n: int, q: int, n_out: int) -> FloatArray:
    """A per-sample speed at the decimated rate (a scalar passes through)."""
    return rpm[::q][:n_out] if rpm.ndim == 1 and rpm.size == n else rpm


def identify_modes(
    samples: ArrayLike,
    sample_rate_hz: float,
    rotation_speed_rpm: float | ArrayLike,
    prior: ModePrior,
    *,
    gear_teeth: int = 90,
    channel_names: Sequence[str] | None = None,
    previous_hz: tuple[float, float] | None = None,
    alternative_rpm: ArrayLike | None = None,
) -> ModalIdentification:
    """The first two observed modes of one window by the default method (module doc).

    ``samples`` ``(n, channels)`` at ``sample_rate_hz`` (NaN: dropout);
    ``rotation_speed_rpm`` a scalar or one value per sample; ``prior`` the ranked condition
    prior at this depth (:func:`~augerviz.signals.prior.mode_prior`); ``previous_hz`` the
    previous window's ``(f1, f2)`` (NaN entries are ignored).
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    band = modal_band_hz(prior, sample_rate_hz)
    chosen = select_channels(channel_names, x.shape[1])
    filled, dropout = fill_dropouts(x)
    if x.shape[0] < 16 or dropout[:, list(chosen)].all():
        return _none("no_data", band)
    xd, rate, q = decimate_for_band(filled, sample_rate_hz, design_grid_hz(band[1]))
    rpm = np.asarray(rotation_speed_rpm, dtype=np.float64)
    rpm_d = _per_decimated(rpm, x.shape[0], q, xd.shape[0])
    alt = None
    if alternative_rpm is not None:
        alt = _per_decimated(
            np.asarray(alternative_rpm, dtype=np.float64), x.shape[0], q, xd.shape[0]
        )
    track = subtract_orders(xd, rate, rpm_d, gear_teeth, band[1] * 1.1, alternative_rpm=alt)
    rules: list[str] = []
    if track.harmonics_hz.size == 0:
        rules.append("no_harmonics")
    cs = cross_spectrum(track.samples, rate, channels=chosen, band_hz=band)
    raw = cross_spectrum(xd, rate, channels=chosen, band_hz=band, decompose=False)  # display
    prev = None
    if previous_hz is not None and any(math.isfinite(v) for v in previous_hz):
        prev = previous_hz
        rules.append("previous_window_prior")
    fits, (i1, i2) = _select(cs, band, track.harmonics_hz, prior, prev, rules=rules)
    modes: list[ModeEstimate] = []
    for slot, idx in enumerate((i1, i2)):
        if idx >= 0:
            r = fits[idx]
            order = nearest_order(track, r.frequency_hz)
            lock = carrier_lock(track, rate, r.frequency_hz, order, chosen) if order else math.nan
            modes.append(
                ModeEstimate(
                    r.frequency_hz, r.damping_ratio, r.frequency_sd_hz, r.snr, "resonance", lock
                )
            )
            rules.append(f"resonance_f{slot + 1}")
        else:
            modes.append(ModeEstimate(math.nan, math.nan, math.nan, math.nan, "none"))
    for slot in (0, 1):
        if modes[slot].chosen_by != "none":
            continue
        other = modes[1 - slot].frequency_hz
        expected = _expected_hz(prior, slot, other)
        h = track.harmonics_hz
        near = h[np.abs(h - expected) <= _NOTCH_EVIDENCE_HZ] if h.size else h
        if near.size and math.isfinite(expected):
            fh = float(near[np.argmin(np.abs(near - expected))])
            modes[slot] = ModeEstimate(fh, math.nan, math.nan, math.nan, "nearest_harmonic")
            rules.append(f"nearest_harmonic_f{slot + 1}")
        else:
            rules.append(f"no_candidate_f{slot + 1}")
    likely = (
        prior.most_likely_condition(modes[0].frequency_hz, modes[1].frequency_hz)
        if all(math.isfinite(m.frequency_hz) for m in modes)
        else ""
    )
    return ModalIdentification(
        modes=(modes[0], modes[1]),
        candidates=tuple(fits),
        rules=tuple(rules),
        cross=cs,
        raw=raw,
        track=track,
        band_hz=band,
        likely_condition=likely,
    )
