"""Gear-mesh harmonics of the drill gearbox and their removal (paper Sec. III.D.1, Eqs. 10–12).

The gearbox puts tooth-mesh harmonics into the auger response that "often dominate the
signal" (Sec. III.D.1). Their frequencies follow from the rotation speed alone, Eq. (11)
``f_n = Q f_r n``, so each window is filtered with the harmonics predicted from *its own*
rotation speed: a changing rpm is tracked window by window by the caller passing that window's
harmonics (or rpm, :func:`filter_window`).

Filter interpretation. The paper removes the harmonics with "a Chebyshev type I digital
bandpass filter of order three" (Eq. 12 is its transfer function ``B(z)/A(z)``). A bandpass
around a harmonic would *keep* the harmonic, so we read it as the complement of a bandpass: one
third-order Chebyshev type I **band-stop** per predicted harmonic (``cheby1(3, ripple_db,
[f_n − w, f_n + w], 'bandstop')``, each a 6th-order ``B(z)/A(z)`` of Eq. 12, stored as
second-order sections), so the signal passes everywhere except narrow bands at the ``f_n``.
They are applied forward and backward (``sosfiltfilt``): zero phase, so peak frequencies are not
shifted, and squared magnitude (ripple and attenuation double in dB).

Width. The default stop band is ``f_n ± 0.75 Hz`` with 0.5 dB ripple. A band-stop maps the
prototype's Chebyshev ripple onto ``x ≈ w/|f − f_n|``; a modal peak 3 Hz away sits at
``x = 0.25`` where one pass loses 0.24 dB, so ≈ 94.5 % of its amplitude survives the
forward-backward pass (≥ 90 % required; the worst spot is the ripple trough at ``2w`` = 1.5 Hz,
89 %), while the centre is a zero of ``B(z)`` (computed response below −70 dB for every centre
≥ 1.5 Hz at 1–10 kHz; ≥ 30 dB required). A wider band would push a mode 3 Hz away towards 90 %
(±1 Hz: 92 %, ±1.2 Hz: 90 %); a narrower one rings longer (the slowest pole's time constant is
≈ 0.59 s / w[Hz], 0.78 s here) and tolerates less rpm error. Edge transients of a removed
harmonic decay with that time constant; in a 20 s Welch estimate they leave ≈ −46 dB of the
original harmonic peak (a known limitation of filtering finite windows).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.ndimage
import scipy.signal
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.signals.rotation import RotationRun, rotation_runs
from augerviz.signals.spectrum import decimate_for_band, fill_dropouts, zero_phase_filter

__all__ = [
    "DEFAULT_GEAR_TEETH",
    "DEFAULT_HALF_WIDTH_HZ",
    "DEFAULT_MAX_FREQUENCY_HZ",
    "DEFAULT_RIPPLE_DB",
    "FILTER_ORDER",
    "MAX_HARMONICS",
    "FilteredWindow",
    "HarmonicFilter",
    "NotchPlan",
    "filter_window",
    "gear_mesh_signal",
    "mesh_frequency_hz",
    "mesh_harmonics_hz",
    "notch_sos",
    "remove_harmonics",
]


#: Teeth of the drill's motor gear, ``Q`` of Eq. (11) (Sec. III.D.1).
DEFAULT_GEAR_TEETH = 90
#: Default top of the harmonic list: covers the paper's modes (≤ 131 Hz, Table 1) with room.
DEFAULT_MAX_FREQUENCY_HZ = 500.0
DEFAULT_HALF_WIDTH_HZ = 0.75
DEFAULT_RIPPLE_DB = 0.5
#: Prototype order of each Chebyshev type I notch (paper: "of order three").
FILTER_ORDER = 3
#: Hard cap on the length of a harmonic list: an almost-stopped drill must not allocate forever.
MAX_HARMONICS = 100_000
#: Below this mesh frequency the drill counts as stopped: no harmonics at all.
_MIN_MESH_HZ = 1e-9
#: Notch centres are rounded to this (Hz) for the design cache; 1 mHz ≪ the 0.75 Hz half-width.
_CACHE_STEP_HZ = 1e-3


def _frozen(array: FloatArray) -> FloatArray:
    array.flags.writeable = False
    return array


def _check_teeth(gear_teeth: int) -> int:
    try:
        whole = not isinstance(gear_teeth, bool) and int(gear_teeth) == gear_teeth
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole or gear_teeth < 1:
        raise InputError(f"gear_teeth must be a positive integer, got {gear_teeth!r}")
    return int(gear_teeth)


def _check_rate(sample_rate_hz: float) -> float:
    rate = float(sample_rate_hz)
    if not np.isfinite(rate) or rate <= 0.0:
        raise InputError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz}")
    return rate


def mesh_frequency_hz(rotation_speed_rpm: float, gear_teeth: int = DEFAULT_GEAR_TEETH) -> float:
    """Tooth-mesh frequency ``Q f_r`` in Hz, ``f_r = |rpm|/60`` (Eqs. 10–11; ω = 2π f_r Q).

    The sign of the rpm (direction of rotation) does not change the frequency; NaN stays NaN.
    """
    return abs(float(rotation_speed_rpm)) / 60.0 * _check_teeth(gear_teeth)


def mesh_harmonics_hz(
    rotation_speed_rpm: float,
    gear_teeth: int = DEFAULT_GEAR_TEETH,
    max_frequency_hz: float = DEFAULT_MAX_FREQUENCY_HZ,
    *,
    max_count: int = MAX_HARMONICS,
) -> FloatArray:
    """Eq. (11): ``f_n = Q f_r n``, ``n = 1, 2, …`` while ``f_n ≤ max_frequency_hz``.

    45 rpm and Q = 90 give 67.5, 135, 202.5 Hz, … (Sec. III.D.1). A stopped (mesh below
    1e-9 Hz) or unknown (NaN) speed gives an empty array; at most ``max_count`` (lowest)
    harmonics are returned, so a crawling drill cannot exhaust memory.
    """
    top = float(max_frequency_hz)
    if np.isnan(top) or top < 0.0:
        raise InputError(f"max_frequency_hz must be ≥ 0, got {max_frequency_hz}")
    mesh = mesh_frequency_hz(rotation_speed_rpm, gear_teeth)
    if not np.isfinite(mesh) or mesh < _MIN_MESH_HZ:
        return _frozen(np.empty(0))
    # Relative slack so that 3 × 67.5 = 202.5 is kept when max_frequency_hz = 202.5.
    count = min(float(max_count), np.floor(top / mesh * (1.0 + 1e-12)))
    return _frozen(mesh * np.arange(1, int(count) + 1, dtype=np.float64))


def gear_mesh_signal(
    t_s: ArrayLike,
    rotation_speed_rpm: float | ArrayLike,
    gear_teeth: int,
    amplitudes: ArrayLike,
    phases_rad: ArrayLike | None = None,
) -> FloatArray:
    """Eq. (10) without the noise term: ``Σ_n Ξ_n cos(n θ(t) + Φ_n)``, ``n = 1 … N``.

    ``amplitudes[k]`` and ``phases_rad[k]`` (default 0) are ``Ξ_n, Φ_n`` of harmonic
    ``n = k + 1``; the paper prints ``cos(ωt + Φ_n)`` summed from ``n = 0``, we follow McFadden's
    model it cites, with ``n ω t`` and no DC term. The mesh phase is ``θ = ω t``, ``ω = 2π f_r Q``,
    for a constant speed; for a per-sample rpm array it is ``2π ∫ Q f_r dt`` (trapezoidal), so a
    changing speed keeps the waveform continuous. Add ``w(t)`` (Gaussian noise) yourself.
    """
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1:
        raise InputError(f"t_s must be 1-D, got shape {t.shape}")
    xi = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    phi = np.zeros_like(xi) if phases_rad is None else np.atleast_1d(np.asarray(phases_rad, float))
    if xi.ndim != 1 or phi.shape != xi.shape:
        raise InputError(f"amplitudes {xi.shape} and phases_rad {phi.shape} must be equal 1-D")
    q = _check_teeth(gear_teeth)
    rpm = np.asarray(rotation_speed_rpm, dtype=np.float64)
    if rpm.ndim == 0:
        theta = 2.0 * np.pi * (abs(float(rpm)) / 60.0 * q) * t
    elif rpm.shape == t.shape:
        mesh = np.abs(rpm) / 60.0 * q
        start = mesh[0] * t[0] if t.size else 0.0
        theta = 2.0 * np.pi * (start + scipy.integrate.cumulative_trapezoid(mesh, t, initial=0.0))
    else:
        raise InputError(f"rotation_speed_rpm must be scalar or shaped like t_s {t.shape}")
    out = np.zeros_like(t)
    for n, (amp, phase) in enumerate(zip(xi, phi, strict=True), start=1):
        out += amp * np.cos(n * theta + phase)
    return out


@functools.lru_cache(maxsize=4096)
def _notch_sos_cached(
    sample_rate_hz: float, centre_mhz: int, half_width_hz: float, ripple_db: float
) -> FloatArray:
    centre = centre_mhz * _CACHE_STEP_HZ
    sos = scipy.signal.cheby1(
        FILTER_ORDER,
        ripple_db,
        [centre - half_width_hz, centre + half_width_hz],
        btype="bandstop",
        fs=sample_rate_hz,
        output="sos",
    )
    return _frozen(np.asarray(sos, dtype=np.float64))


def notch_sos(
    frequency_hz: float,
    sample_rate_hz: float,
    half_width_hz: float = DEFAULT_HALF_WIDTH_HZ,
    ripple_db: float = DEFAULT_RIPPLE_DB,
) -> FloatArray:
    """Second-order sections of one Eq. (12) notch: 3rd-order Chebyshev I band-stop at
    ``frequency_hz ± half_width_hz`` (designed via zeros/poles, cached per rate, centre rounded
    to 1 mHz, width and ripple). Read-only ``(3, 6)`` array."""
    return _notch_sos_cached(
        float(sample_rate_hz),
        round(float(frequency_hz) / _CACHE_STEP_HZ),
        float(half_width_hz),
        float(ripple_db),
    )


@dataclass(frozen=True, eq=False)
class NotchPlan:
    """Which predicted harmonics get a notch at a given rate.

    ``skipped_hz``: predicted but not notched — outside ``(margin, Nyquist − margin)`` or, when
    ``dense_grid``, all of them (spacing below the filter's ``min_spacing_hz``: notches would
    tile the whole spectrum and remove the modes together with the harmonics).
    """

    notched_hz: FloatArray
    skipped_hz: FloatArray
    dense_grid: bool


@dataclass(frozen=True)
class HarmonicFilter:
    """Bank of Eq. (12) Chebyshev I notches, one per predicted harmonic (see module docstring).

    ``half_width_hz``: half of each stop band; ``ripple_db``: pass-band ripple of one pass;
    ``min_spacing_hz``: harmonic spacing below which the grid is not filtered (default
    ``4 · half_width_hz``: stop band plus the ripple trough at ``2 w`` from each centre would
    cover everything).
    """

    half_width_hz: float = DEFAULT_HALF_WIDTH_HZ
    ripple_db: float = DEFAULT_RIPPLE_DB
    min_spacing_hz: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.half_width_hz) and self.half_width_hz > 0.0):
            raise InputError(f"half_width_hz must be finite and > 0, got {self.half_width_hz}")
        if not (np.isfinite(self.ripple_db) and self.ripple_db > 0.0):
            raise InputError(f"ripple_db must be finite and > 0, got {self.ripple_db}")
        if self.min_spacing_hz is not None and not self.min_spacing_hz >= 0.0:
            raise InputError(f"min_spacing_hz must be ≥ 0, got {self.min_spacing_hz}")

    @property
    def spacing_limit_hz(self) -> float:
        """Effective ``min_spacing_hz``."""
        if self.min_spacing_hz is None:
            return 4.0 * self.half_width_hz
        return self.min_spacing_hz

    def plan(self, harmonics_hz: ArrayLike, sample_rate_hz: float) -> NotchPlan:
        """Split ``harmonics_hz`` into notched and skipped for ``sample_rate_hz``.

        A notch needs its whole stop band plus one half-width of margin inside (0, Nyquist):
        nearer to DC or Nyquist the bilinear design degenerates.
        """
        rate = _check_rate(sample_rate_hz)
        f = np.unique(np.asarray(harmonics_hz, dtype=np.float64).ravel())  # sorted
        f = f[np.isfinite(f)]
        w = self.half_width_hz
        fits = (f > 2.0 * w) & (f < rate / 2.0 - 2.0 * w)
        dense = fits.sum() >= 2 and float(np.median(np.diff(f[fits]))) < self.spacing_limit_hz
        if dense:
            return NotchPlan(_frozen(np.empty(0)), _frozen(f), True)
        return NotchPlan(_frozen(f[fits]), _frozen(f[~fits]), False)

    def sos(self, notched_hz: ArrayLike, sample_rate_hz: float) -> FloatArray:
        """All notches of ``notched_hz`` cascaded into one SOS array (one filter pass)."""
        sections = [
            notch_sos(f, sample_rate_hz, self.half_width_hz, self.ripple_db)
            for f in np.asarray(notched_hz, dtype=np.float64).ravel()
        ]
        return np.vstack(sections) if sections else np.empty((0, 6))

    def remove(
        self, samples: ArrayLike, sample_rate_hz: float, harmonics_hz: ArrayLike
    ) -> FloatArray:
        """Notch ``harmonics_hz`` out of ``samples`` (axis 0); see :func:`remove_harmonics`."""
        x = np.asarray(samples, dtype=np.float64)
        if x.ndim not in (1, 2):
            raise InputError(f"samples must be (n,) or (n, channels), got shape {x.shape}")
        plan = self.plan(harmonics_hz, sample_rate_hz)
        filled, mask = fill_dropouts(x)
        out = zero_phase_filter(self.sos(plan.notched_hz, sample_rate_hz), filled)
        out[mask] = np.nan  # dropout stays dropout: the spectrum interpolates and counts it
        return out


def remove_harmonics(
    samples: ArrayLike,
    sample_rate_hz: float,
    harmonics_hz: ArrayLike,
    half_width_hz: float = DEFAULT_HALF_WIDTH_HZ,
    ripple_db: float = DEFAULT_RIPPLE_DB,
) -> FloatArray:
    """Notch every harmonic of ``harmonics_hz`` out of ``samples`` (Eqs. 11–12, zero phase).

    ``samples`` is ``(n,)`` or ``(n, channels)``, time along axis 0; the result has the same
    shape. Harmonics whose stop band does not fit inside (0, Nyquist) with a half-width margin
    are skipped, as is a grid denser than ``4 · half_width_hz`` (see :class:`HarmonicFilter`;
    use :meth:`HarmonicFilter.plan` to see what was skipped). NaN samples are interpolated for
    filtering and returned as NaN. Pass each window the harmonics of *its* rpm.
    """
    bank = HarmonicFilter(half_width_hz=half_width_hz, ripple_db=ripple_db)
    return bank.remove(samples, sample_rate_hz, harmonics_hz)


@dataclass(frozen=True, eq=False)
class FilteredWindow:
    """One window after harmonic removal (:func:`filter_window`); arrays read-only.

    ``samples`` at ``sample_rate_hz`` (the input rate divided by ``decimation_factor``), NaN
    where the input had dropout. ``harmonics_hz``: the notched harmonics (Eq. 11 of each rpm
    run's speed), the ones the peak picking's nearest-harmonic rule may fall back to;
    ``skipped_harmonics_hz``/``dense_grid`` as in :class:`NotchPlan`; ``rotation_speed_rpm``:
    the runs' duration-weighted mean.
    """

    samples: FloatArray
    sample_rate_hz: float
    decimation_factor: int
    rotation_speed_rpm: float
    mesh_frequency_hz: float
    harmonics_hz: FloatArray
    skipped_harmonics_hz: FloatArray
    dense_grid: bool
    dropout_fraction: float


def filter_window(
    samples: ArrayLike,
    sample_rate_hz: float,
    rotation_speed_rpm: float | ArrayLike,
    gear_teeth: int = DEFAULT_GEAR_TEETH,
    max_frequency_hz: float = DEFAULT_MAX_FREQUENCY_HZ,
    *,
    harmonic_filter: HarmonicFilter | None = None,
    decimate: bool = True,
) -> FilteredWindow:
    """Harmonic frequency filter of one window (Sec. III.D.1): interpolate dropout, decimate
    (optional, :func:`~augerviz.signals.spectrum.decimate_for_band`), notch the Eq. (11) harmonics
    of
    the window's rpm up to ``max_frequency_hz`` (plus two notch widths, so a harmonic just above
    the band does not leak into its top bins) with Eq. (12) notches, restore NaN where the input
    had dropout.

    ``rotation_speed_rpm``: a scalar, or one value per sample (the telemetry held from row to
    row, :func:`~augerviz.signals.rotation.rpm_per_sample`), whose runs of nearly constant rpm are
    notched each with their own harmonics (:func:`~augerviz.signals.rotation.rotation_runs`); any
    other array is reduced to its NaN-mean.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim not in (1, 2):
        raise InputError(f"samples must be (n,) or (n, channels), got shape {x.shape}")
    rate = _check_rate(sample_rate_hz)
    bank = HarmonicFilter() if harmonic_filter is None else harmonic_filter
    top = float(max_frequency_hz) + 4.0 * bank.half_width_hz
    rpm_values = np.asarray(rotation_speed_rpm, dtype=np.float64)
    if rpm_values.ndim == 1 and rpm_values.size == x.shape[0] > 0:
        runs = rotation_runs(rpm_values, rate, top, bank.half_width_hz)
    else:
        finite = rpm_values[np.isfinite(rpm_values)]
        runs = (RotationRun(0, x.shape[0], float(finite.mean()) if finite.size else math.nan),)
    filled, mask = fill_dropouts(x)
    q = 1
    if decimate:
        filled, rate, q = decimate_for_band(filled, rate, max_frequency_hz)
        if q > 1:
            # A decimated sample is dropout if any input sample it summarises was.
            mask = scipy.ndimage.maximum_filter1d(mask.astype(np.uint8), size=q, axis=0)[::q]
            mask = mask.astype(bool)
    out = np.empty_like(filled)
    plans = []
    edges = [min(-(-r.start // q), filled.shape[0]) for r in runs] + [filled.shape[0]]
    for run, a, b in zip(runs, edges[:-1], edges[1:], strict=True):
        plan = bank.plan(mesh_harmonics_hz(run.rotation_speed_rpm, gear_teeth, top), rate)
        out[a:b] = zero_phase_filter(bank.sos(plan.notched_hz, rate), filled[a:b])
        plans.append(plan)
    out[mask] = np.nan
    weights = np.array([r.stop - r.start for r in runs], dtype=float)
    speeds = np.array([r.rotation_speed_rpm for r in runs])
    ok = np.isfinite(speeds) & (weights > 0)
    rpm = float(np.average(speeds[ok], weights=weights[ok])) if ok.any() else math.nan
    return FilteredWindow(
        samples=_frozen(out),
        sample_rate_hz=rate,
        decimation_factor=q,
        rotation_speed_rpm=rpm,
        mesh_frequency_hz=mesh_frequency_hz(rpm, gear_teeth),
        harmonics_hz=_frozen(np.unique(np.concatenate([p.notched_hz for p in plans]))),
        skipped_harmonics_hz=_frozen(np.unique(np.concatenate([p.skipped_hz for p in plans]))),
        dense_grid=any(p.dense_grid for p in plans),
        dropout_fraction=float(np.mean(~np.isfinite(x))) if x.size else 0.0,
    )
