"""Automated signal analysis of one LDV window (Sec. III.D.1–2), pure orchestration.

Per window: the drill state from the telemetry (depth, auger length, rotation speed), the
gear-mesh harmonics of that rotation speed removed (:mod:`augerviz.signals.harmonics`), the averaged
spectrum (:mod:`augerviz.signals.spectrum`), frequency search ranges for the first two modes from
the
models at that depth and auger length — the envelope over all seven conditions, their
severities, locations and a spread of foundation moduli, of the modes the LDV at the sensor
position can see (:func:`augerviz.models.modes.observed_modes`) — and the peak picking with the
paper's 30 % / nearest-harmonic rule (:mod:`augerviz.signals.peaks`). In the search ranges the
*first* pair of peaks above the 30 % threshold is taken (``selection="first"``), matching
the models' definition of the observed modes: on a long, deeply embedded auger the third mode
can be stronger at the sensor than the second. That is ``method="paper"``, its rules kept
as they were (the anti-alias decimation before the notches is the one both methods share).

The default, ``method="oma"`` (:mod:`augerviz.signals.identification`), subtracts the harmonics
instead of notching them, combines the channels through their cross-spectral matrix, fits a
resonance to each peak and ranks candidate pairs by the condition prior at this depth
(:mod:`augerviz.signals.prior`, nominal first), optionally with the previous window's
modes as a prior. Its ``search_ranges_hz`` are the nominal ranges with the κD uncertainty.

Either way a window without a finite LDV sample has no frequencies: f1, f2 NaN, rule
``no_data``, degraded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray, MethodName
from augerviz.errors import InputError
from augerviz.models.tube import PAPER_KD_N_PER_M2
from augerviz.recording.reader import Telemetry
from augerviz.signals.crossspectrum import CrossSpectrum
from augerviz.signals.harmonics import filter_window
from augerviz.signals.identification import (
    DEFAULT_METHOD,
    METHODS,
    ModalIdentification,
    identify_modes,
)
from augerviz.signals.peaks import ModePick, PeakPick, pick_natural_frequencies
from augerviz.signals.prior import mode_prior
from augerviz.signals.reading import DrillReading, drill_reading
from augerviz.signals.rotation import rpm_per_sample
from augerviz.signals.search_ranges import Ranges, search_ranges_hz
from augerviz.signals.spectrum import Spectrum, averaged_spectrum, select_channels

__all__ = [
    "DEFAULT_WINDOW_S",
    "DrillReading",
    "WindowAnalysis",
    "analyse_window",
    "drill_reading",
    "search_ranges_hz",
]

#: The paper's analysis window: the signal is "recorded and averaged" over 20–25 s.
DEFAULT_WINDOW_S = 20.0
#: LDV dropout above this fraction of a window marks its diagnosis degraded.
DEGRADED_DROPOUT = 0.05
#: Two picks closer than this are one resonance (its skirt, split by noise), not "two
#: distinct frequencies" (a ζ = 1.5 % mode at 85 Hz is 2.6 Hz wide at half power).
MIN_SEPARATION_HZ = 5.0


@dataclass(frozen=True, eq=False)
class WindowAnalysis:
    """One analysed window. ``time_s`` is the window centre."""

    time_s: float
    start_time_s: float
    duration_s: float
    reading: DrillReading
    harmonics_hz: FloatArray
    search_ranges_hz: Ranges
    pick: PeakPick
    raw: Spectrum
    filtered: Spectrum
    dropout_fraction: float
    #: ``"oma"`` (default) or ``"paper"``; ``modal``: the default method's detail (damping,
    #: uncertainty, candidates), ``None`` for the paper's.
    method: MethodName = "paper"
    modal: ModalIdentification | None = None

    @property
    def f1_hz(self) -> float:
        return self.pick.f1_hz

    @property
    def f2_hz(self) -> float:
        return self.pick.f2_hz

    @property
    def rules(self) -> tuple[str, ...]:
        return self.pick.rules

    @property
    def damping_ratios(self) -> tuple[float, float]:
        """Fitted damping ratios of f1, f2 (NaN for the paper's method or an unseen mode)."""
        if self.modal is None:
            return (math.nan, math.nan)
        return (self.modal.modes[0].damping_ratio, self.modal.modes[1].damping_ratio)

    @property
    def uncertainty_hz(self) -> tuple[float, float]:
        """Standard errors of f1, f2 from the resonance fits (NaN for the paper's method)."""
        if self.modal is None:
            return (math.nan, math.nan)
        return (self.modal.modes[0].frequency_sd_hz, self.modal.modes[1].frequency_sd_hz)

    @property
    def degraded(self) -> bool:
        """Data gaps or LDV dropout weakened this window."""
        return (
            self.reading.gap
            or self.dropout_fraction > DEGRADED_DROPOUT
            or not (math.isfinite(self.f1_hz) and math.isfinite(self.f2_hz))
        )


def analyse_window(
    samples: ArrayLike,
    sample_rate_hz: float,
    start_time_s: float,
    telemetry: Telemetry,
    *,
    channel_names: Sequence[str] | None,
    sensor_position_m: float,
    gear_teeth: int = 90,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
    track_rpm: bool = True,
    method: MethodName = DEFAULT_METHOD,
    previous: WindowAnalysis | None = None,
) -> WindowAnalysis:
    """Harmonic filter, spectrum and peak picking of one window (Sec. III.D.1–2).

    ``method``: ``"oma"`` (default, module doc) or ``"paper"`` (the paper's filter and 30 %
    rule, unchanged). ``previous``: the previous window's analysis, a prior for ``"oma"``
    (ignored by ``"paper"``).

    ``track_rpm``: notch each run of nearly constant rotation speed inside the window with its
    own harmonics (:mod:`augerviz.signals.rotation`); ``False`` notches the harmonics of the
    window's
    mean rpm only, as the paper describes its filter (kept for comparison:
    ``benchmarks/bench_rpm_ramp.py``).
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    x = np.asarray(samples, dtype=float)
    duration = x.shape[0] / sample_rate_hz
    reading = drill_reading(telemetry, start_time_s, start_time_s + duration)
    length = reading.auger_length_m if math.isfinite(reading.auger_length_m) else 1.0
    depth = reading.depth_m if math.isfinite(reading.depth_m) else 0.0
    if method == "oma":
        return _analyse_oma(
            x,
            sample_rate_hz,
            start_time_s,
            telemetry=telemetry,
            reading=reading,
            where=(length, min(depth, length), sensor_position_m, kd_n_per_m2),
            channel_names=channel_names,
            gear_teeth=gear_teeth,
            track_rpm=track_rpm,
            previous=previous,
        )
    ranges = search_ranges_hz(length, min(depth, length), sensor_position_m, kd_n_per_m2)
    top = min(max(ranges[1][1] * 1.25, 60.0), 0.45 * sample_rate_hz)
    band = (max(0.5 * ranges[0][0], 1.0), top)
    rpm: float | FloatArray = reading.rotation_speed_rpm
    if track_rpm:  # held from row to row, from the last row before the window on
        rpm = _telemetry_rpm(telemetry, reading, start_time_s, x.shape[0], sample_rate_hz)
    filtered = filter_window(x, sample_rate_hz, rpm, gear_teeth, top)
    raw = averaged_spectrum(x, sample_rate_hz, channel_names=channel_names, band_hz=band)
    spec = averaged_spectrum(
        filtered.samples, filtered.sample_rate_hz, channel_names=channel_names, band_hz=band
    )
    pick = pick_natural_frequencies(
        spec.frequency_hz,
        spec.combined,
        ranges,
        filtered.harmonics_hz,
        analysis_band_hz=band,
        min_separation_hz=MIN_SEPARATION_HZ,
        selection="first",
    )
    chosen = select_channels(channel_names, x.shape[1] if x.ndim == 2 else 1)
    if not np.isfinite(x.reshape(x.shape[0], -1)[:, list(chosen)]).any():
        pick = _no_data_pick(ranges)
    return WindowAnalysis(
        time_s=start_time_s + 0.5 * duration,
        start_time_s=start_time_s,
        duration_s=duration,
        reading=reading,
        harmonics_hz=filtered.harmonics_hz,
        search_ranges_hz=ranges,
        pick=pick,
        raw=raw,
        filtered=spec,
        dropout_fraction=filtered.dropout_fraction,
    )


def _telemetry_rpm(
    telemetry: Telemetry,
    reading: DrillReading,
    start_time_s: float,
    n_samples: int,
    sample_rate_hz: float,
    *,
    interpolate: bool = False,
) -> FloatArray:
    """The telemetry's speed at each sample of the window (the reading's where none)."""
    return rpm_per_sample(
        telemetry.time_s,
        telemetry.rotation_speed_rpm,
        start_time_s,
        n_samples,
        sample_rate_hz,
        fallback_rpm=reading.rotation_speed_rpm,
        interpolate=interpolate,
    )


def _no_data_pick(ranges: Ranges) -> PeakPick:
    """No finite sample: no frequencies (not the harmonics a zero spectrum would fall to)."""
    none = ModePick(math.nan, math.nan, "none", "no_data", ranges[0], math.nan, math.nan)
    none2 = ModePick(math.nan, math.nan, "none", "no_data", ranges[1], math.nan, math.nan)
    return PeakPick(math.nan, math.nan, (math.nan, math.nan), ("no_data",), (none, none2), 0, 0)


def _channel_dropout(x: FloatArray) -> tuple[float, ...]:
    """The fraction of NaN/Inf samples per channel, counted once (a 3-channel 10 kHz window
    holds 600,000 samples): a channel whose sum is finite has none."""
    if not x.shape[0]:
        return ()
    with np.errstate(over="ignore", invalid="ignore"):
        # One contiguous sum first: numpy's per-column sum of an (n, 3) array walks it with
        # a stride and cost 4.5 ms on a 10 kHz window against 0.26 ms for the whole sum.
        if math.isfinite(float(x.sum())):
            zeros: tuple[float, ...] = (0.0,) * x.shape[1]
            return zeros
        clean = np.isfinite(x.sum(axis=0))
    return tuple(
        0.0 if ok else float(1.0 - np.count_nonzero(np.isfinite(x[:, c])) / x.shape[0])
        for c, ok in enumerate(clean)
    )


def _spectrum_of(
    cs: CrossSpectrum | None,
    names: tuple[str, ...],
    band: tuple[float, float],
    channel_dropout: tuple[float, ...],
) -> Spectrum:
    """The :class:`Spectrum` view of a cross spectrum (``combined`` = √(s₁ / band max))."""
    if cs is None:
        empty = np.zeros(1)
        return Spectrum(empty, np.zeros((1, len(names))), empty, names, (), 1.0, 0, band, 1.0, ())
    f = cs.frequency_hz
    in_band = (f >= band[0]) & (f <= band[1])
    s1 = cs.first
    top = float(s1[in_band].max()) if in_band.any() else 0.0
    combined = np.sqrt(s1 / top) if top > 0 else np.zeros_like(s1)
    amplitude = np.sqrt(cs.psd * cs.resolution_hz)
    for a in (f, amplitude, combined):
        a.flags.writeable = False
    return Spectrum(
        frequency_hz=f,
        amplitude=amplitude,
        combined=combined,
        channel_names=names,
        combined_channels=cs.channels,
        resolution_hz=cs.resolution_hz,
        n_segments=cs.n_segments,
        band_hz=band,
        dropout_fraction=float(np.mean(channel_dropout)) if channel_dropout else 0.0,
        channel_dropout_fraction=channel_dropout,
    )


def _analyse_oma(
    x: FloatArray,
    sample_rate_hz: float,
    start_time_s: float,
    *,
    telemetry: Telemetry,
    reading: DrillReading,
    where: tuple[float, float, float, float],
    channel_names: Sequence[str] | None,
    gear_teeth: int,
    track_rpm: bool,
    previous: WindowAnalysis | None,
) -> WindowAnalysis:
    """The default method (:mod:`augerviz.signals.identification`) as a :class:`WindowAnalysis`."""
    if x.ndim == 1:
        x = x[:, None]
    prior = mode_prior(*where)
    rpm: float | FloatArray = reading.rotation_speed_rpm
    between: FloatArray | None = None
    if track_rpm:
        n = x.shape[0]
        rpm = _telemetry_rpm(telemetry, reading, start_time_s, n, sample_rate_hz)
        between = _telemetry_rpm(
            telemetry, reading, start_time_s, n, sample_rate_hz, interpolate=True
        )
    prev = (previous.f1_hz, previous.f2_hz) if previous is not None else None
    modal = identify_modes(
        x,
        sample_rate_hz,
        rpm,
        prior,
        gear_teeth=gear_teeth,
        channel_names=channel_names,
        previous_hz=prev,
        alternative_rpm=between,
    )
    ranges = prior.nominal_ranges_hz
    picks = []
    for slot, mode in enumerate(modal.modes):
        amplitude = math.nan
        if modal.cross is not None and math.isfinite(mode.frequency_hz):
            f, s1 = modal.cross.frequency_hz, modal.cross.first
            amplitude = float(np.sqrt(np.interp(mode.frequency_hz, f, s1)))
        picks.append(
            ModePick(
                frequency_hz=mode.frequency_hz,
                amplitude=amplitude,
                chosen_by=mode.chosen_by,
                trigger="",
                search_range_hz=ranges[slot],
                candidate_hz=mode.frequency_hz if mode.chosen_by == "resonance" else math.nan,
                candidate_amplitude=amplitude if mode.chosen_by == "resonance" else math.nan,
            )
        )
    peak = 0.0
    if modal.cross is not None:
        f = modal.cross.frequency_hz
        in_band = (f >= modal.band_hz[0]) & (f <= modal.band_hz[1])
        peak = float(np.sqrt(modal.cross.first[in_band].max())) if in_band.any() else 0.0
    pick = PeakPick(
        f1_hz=picks[0].frequency_hz,
        f2_hz=picks[1].frequency_hz,
        amplitudes=(picks[0].amplitude, picks[1].amplitude),
        rules=modal.rules,
        modes=(picks[0], picks[1]),
        max_amplitude=peak,
        threshold_amplitude=math.nan,
    )
    names = (
        tuple(channel_names)
        if channel_names is not None
        else tuple(f"channel_{i}" for i in range(x.shape[1]))
    )
    channel_dropout = _channel_dropout(x)
    track = modal.track
    harmonics = track.harmonics_hz if track is not None else np.empty(0)
    duration = x.shape[0] / sample_rate_hz
    return WindowAnalysis(
        time_s=start_time_s + 0.5 * duration,
        start_time_s=start_time_s,
        duration_s=duration,
        reading=reading,
        harmonics_hz=harmonics,
        search_ranges_hz=ranges,
        pick=pick,
        raw=_spectrum_of(modal.raw, names, modal.band_hz, channel_dropout),
        filtered=_spectrum_of(modal.cross, names, modal.band_hz, channel_dropout),
        dropout_fraction=float(np.mean(channel_dropout)) if x.size else 0.0,
        method="oma",
        modal=modal,
    )
