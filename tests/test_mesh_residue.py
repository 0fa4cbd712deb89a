"""The carrier lock: a mesh order's residue keeps the carrier's phase, a mode does not."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from augerviz.signals.mesh_residue import (
    RESIDUE_LOCK,
    carrier_lock,
    nearest_order,
    swept_band_hz,
)
from augerviz.signals.order_tracking import OrderTrack

RATE_HZ = 1000.0
MESH_HZ = 30.0


def _track(residual: np.ndarray, phase: np.ndarray) -> OrderTrack:
    count = 10
    return OrderTrack(
        samples=residual,
        mesh_phase_rad=phase,
        mesh_frequency_hz=MESH_HZ,
        harmonics_hz=MESH_HZ * np.arange(1, count + 1),
        amplitudes=np.ones((count, residual.shape[1])),
        phase_correction_rad=0.0,
    )


def _stick_slip_phase(rng: np.random.Generator, n: int) -> np.ndarray:
    """A mesh phase whose rate droops 3 % once a second and recovers (a stick-slip)."""
    t = np.arange(n) / RATE_HZ
    u = (t + rng.uniform(0, 1)) % 1.0
    rate = MESH_HZ * (1.0 - 0.03 * (1 - np.exp(-u / 0.08)) * np.exp(-u / 0.4))
    return 2 * math.pi * np.cumsum(rate) / RATE_HZ


def _mode(rng: np.random.Generator, n: int, f_hz: float, zeta: float) -> np.ndarray:
    """A lightly damped mode driven by white noise (narrow-band, no phase of any carrier)."""
    w = 2 * math.pi * f_hz / RATE_HZ
    r = math.exp(-zeta * w)
    b, a = [1.0], [1.0, -2 * r * math.cos(w), r * r]
    return np.asarray(scipy.signal.lfilter(b, a, rng.standard_normal(n)))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_residue_is_locked_and_a_mode_is_not(seed: int) -> None:
    """The residue of order 3 under a phase error that the tracking missed, ``−n δ(t) sin(nφ)``
    with ``δ`` slow and real, against a ζ = 2 % mode at 91 Hz, the same order's band (both on
    two channels, with noise)."""
    rng = np.random.default_rng(seed)
    n = round(20 * RATE_HZ)
    phase = _stick_slip_phase(rng, n)
    delta = scipy.signal.lfilter([0.05], [1, -0.95], rng.standard_normal(n))
    gains = np.array([1.0, -0.6])
    residue = (-3 * delta * np.sin(3 * phase + 0.7))[:, None] * gains
    mode = _mode(rng, n, 91.0, 0.02)[:, None] * np.array([0.8, 1.1])
    noise = 0.05 * rng.standard_normal((n, 2))
    scale = float(np.std(mode)) / float(np.std(residue))
    f_peak = 91.0
    order = nearest_order(_track(mode, phase), f_peak)
    assert order == 3
    locked = carrier_lock(_track(scale * residue + noise * scale, phase), RATE_HZ, 90.5, order)
    free = carrier_lock(_track(mode + noise, phase), RATE_HZ, f_peak, order)
    assert locked > 0.8 > RESIDUE_LOCK > 0.3 > free, (locked, free)
    # A mode with a weaker residue on it is still a mode.
    both = carrier_lock(_track(mode + 0.3 * scale * residue + noise, phase), RATE_HZ, 91.0, 3)
    assert both < RESIDUE_LOCK


def test_no_lock_without_an_order_or_beyond_half_the_comb() -> None:
    rng = np.random.default_rng(0)
    n = 4000
    x = rng.standard_normal((n, 1))
    phase = 2 * math.pi * MESH_HZ * np.arange(n) / RATE_HZ
    track = _track(x, phase)
    assert math.isnan(carrier_lock(track, RATE_HZ, 91.0, 0))
    assert math.isnan(carrier_lock(track, RATE_HZ, math.nan, 3))
    # A comb of 1 Hz: a mode 2 % wide covers the neighbouring orders, nothing to tell.
    dense = OrderTrack(x, phase / 30.0, 1.0, np.arange(1.0, 11.0), np.ones((10, 1)), 0.0)
    assert math.isnan(carrier_lock(dense, RATE_HZ, 5.0, 5))
    assert nearest_order(track, 400.0) == 10  # the highest subtracted order


def test_the_swept_band_follows_the_tracked_speed() -> None:
    rng = np.random.default_rng(4)
    n = round(20 * RATE_HZ)
    phase = _stick_slip_phase(rng, n)
    lo, hi = swept_band_hz(_track(np.zeros((n, 1)), phase), 3, RATE_HZ)
    assert 3 * MESH_HZ * 0.975 < lo < 3 * MESH_HZ * 0.99
    assert hi == pytest.approx(3 * MESH_HZ, rel=5e-3)
