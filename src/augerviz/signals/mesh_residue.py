"""Is a peak beside a gear-mesh order the order's residue, or a mode? Its carrier lock.

When the rotation sticks and slips, the mesh phase ``φ(t)`` bends faster than the tracking of
:mod:`augerviz.signals.order_tracking` follows, and harmonic ``n`` leaves a residue: with a
phase error ``δ(t)`` (or an amplitude error ``ε(t)``) it is, to first order,
``L_n [ε(t) cos(nφ + Φ_n) − n δ(t) sin(nφ + Φ_n)]`` (Eq. 10, linearised) — the harmonic's own
carrier, modulated by *real* slow signals. Smeared over the band the order sweeps, it makes a
peak of a few hertz, as wide as a damped mode's, anywhere inside that band, so by its frequency
alone it cannot be told from a mode sitting on the order.

What differs is the phase. Demodulated by the order's tracked carrier,
``z(t) = r(t) e^{−i n φ(t)}`` and low-passed to the peak's band, the residue becomes
``e^{iΦ_n} · (real slow signal)``: a line in the complex plane, whatever ``δ`` and ``ε`` do. A
mode is narrow-band noise driven by the drilling force; it has no phase relation with the
carrier, and its demodulate is circular. The *carrier lock*

    ρ = Σ_c |Σ_t z_c(t)²| / Σ_c Σ_t |z_c(t)|²

(the non-circularity of the demodulate, summed over the channels) is 1 for a pure residue and
≈ ``1/√(2 B T)`` for a mode or for noise (``B`` the band, ``T`` the window: 0.1 at 2 Hz over
20 s); for a peak holding both, it is about the residue's share of the band's power. The low
pass keeps ``|ν| ≤ |f − n f_mesh| + 2 % f``: the peak and its mirror about the carrier (a
modulation puts its sidebands on both sides), with the peak's own half-power width at the
damping of a lightly damped mode, but never past half the comb's spacing (the neighbouring
orders' lines at ``ν = ±f_mesh`` are a symmetric pair too); where the peak's band does not fit
there the lock is not measured. It is an ideal (FFT) low pass, so the sums are over the kept
bins (Parseval).

No I/O: numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from augerviz._types import FloatArray
from augerviz.signals.order_tracking import OrderTrack

__all__ = ["RESIDUE_LOCK", "carrier_lock", "nearest_order", "swept_band_hz"]

#: A carrier lock at or above this says most of the peak's band keeps the carrier's phase:
#: the peak is the order's residue, not a mode.
RESIDUE_LOCK = 0.5
#: The kept band's margin beyond the peak's offset from the carrier (relative to ``f``).
_HALF_WIDTH_REL = 0.02
#: The instantaneous mesh frequency is read over this span (s): a stick-slip catch is
#: 0.05–0.15 s long.
_RATE_SPAN_S = 0.05


def nearest_order(track: OrderTrack, frequency_hz: float) -> int:
    """The subtracted order nearest ``frequency_hz`` at the track's mean mesh frequency
    (0: no harmonics, or not finite)."""
    mesh = track.mesh_frequency_hz
    count = track.harmonics_hz.size
    if not (count and math.isfinite(frequency_hz) and mesh > 0):
        return 0
    return int(min(max(round(frequency_hz / mesh), 1), count))


def swept_band_hz(track: OrderTrack, order: int, sample_rate_hz: float) -> tuple[float, float]:
    """The band order ``order`` sweeps in the window: ``order ×`` the range of the tracked
    instantaneous mesh frequency (the phase's slope over ``_RATE_SPAN_S``)."""
    phase = track.mesh_phase_rad
    step = max(1, round(_RATE_SPAN_S * sample_rate_hz))
    if phase.size <= step:
        mesh = track.mesh_frequency_hz
        return (order * mesh, order * mesh)
    rate = (phase[step:] - phase[:-step]) * (sample_rate_hz / (2.0 * math.pi * step))
    return (order * float(rate.min()), order * float(rate.max()))


def carrier_lock(
    track: OrderTrack,
    sample_rate_hz: float,
    frequency_hz: float,
    order: int,
    channels: Sequence[int] | None = None,
) -> float:
    """``ρ`` (module doc) of the peak at ``frequency_hz`` beside order ``order`` in the
    track's residual (``track.samples`` at ``sample_rate_hz``); NaN without that order."""
    r = track.samples if channels is None else track.samples[:, list(channels)]
    n = r.shape[0]
    mesh = track.mesh_frequency_hz
    if not (order >= 1 and n >= 16 and math.isfinite(frequency_hz) and mesh > 0):
        return math.nan
    z = r * np.exp(-1j * order * track.mesh_phase_rad)[:, None]
    spectrum = np.fft.fft(z, axis=0)
    nu = np.fft.fftfreq(n, 1.0 / sample_rate_hz)
    offset = abs(frequency_hz - order * mesh)
    # The next orders' lines sit at ν = ±f_mesh, a symmetric pair that is "locked" too: the
    # band stays inside half the comb's spacing, and a peak whose band does not fit there (a
    # comb denser than a mode is wide) cannot be told apart.
    band = min(offset + _HALF_WIDTH_REL * frequency_hz, 0.5 * mesh - sample_rate_hz / n)
    kept = np.flatnonzero(np.abs(nu) <= band)
    if band <= offset or kept.size < 2:
        return math.nan
    # Σ_t z² = (1/N) Σ_ν Z(ν) Z(−ν) and Σ_t |z|² = (1/N) Σ_ν |Z(ν)|² on the kept bins.
    mirror = (-kept) % n
    pseudo = np.abs(np.sum(spectrum[kept] * spectrum[mirror], axis=0))
    power = np.sum(np.abs(spectrum[kept]) ** 2, axis=0)
    total = float(power.sum())
    if not total > 0:
        return math.nan
    lock: FloatArray = pseudo
    return float(lock.sum() / total)
