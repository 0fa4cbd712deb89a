"""Synchronous subtraction of the gear-mesh harmonics (order tracking)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.errors import InputError
from augerviz.signals.harmonics import gear_mesh_signal
from augerviz.signals.order_tracking import OrderTrack, mesh_phase_rad, subtract_orders
from augerviz.signals.rotation import rpm_per_sample

RATE = 1200.0


def _wandering_mesh(
    rng: np.random.Generator, rpm: float, n: int, top_hz: float, max_orders: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(true rpm, mesh phase, harmonics)`` of a speed wandering as a sinusoid plus a random
    walk in 0.1 s steps (the independent spectral model's): up to ``max_orders`` harmonics
    falling as ``n^-0.6``, none above ``top_hz`` at the fastest speed."""
    t = np.arange(n) / RATE
    walk = np.interp(t, np.arange(0, 20.1, 0.1), np.cumsum(rng.normal(0.0, 0.008, 201)))
    true_rpm = rpm + 0.4 * np.sin(2 * np.pi * t / 7.0 + 1.0) + 0.3 * np.clip(walk, -0.4, 0.4)
    phase = 2 * np.pi * np.cumsum(true_rpm * 90 / 60) / RATE
    orders = min(max_orders, int(top_hz / (1.5 * true_rpm.max())))
    levels = np.arange(1, orders + 1) ** -0.6
    x = sum(lv * np.cos(k * phase + rng.uniform(0, 6)) for k, lv in enumerate(levels, 1))
    return true_rpm, phase, np.asarray(x)


def _tracked_from_telemetry(x: np.ndarray, true_rpm: np.ndarray, top_hz: float) -> OrderTrack:
    """``subtract_orders`` given the speed as telemetry reads it: once a second, held and
    interpolated."""
    n = x.shape[0]
    rows = np.arange(-2.0, 22.0, 1.0)
    row_rpm = np.interp(rows, np.arange(n) / RATE, true_rpm)
    held = rpm_per_sample(rows, row_rpm, 0.0, n, RATE)
    between = rpm_per_sample(rows, row_rpm, 0.0, n, RATE, interpolate=True)
    return subtract_orders(x, RATE, held, 90, top_hz, alternative_rpm=between)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    rpm=st.floats(5.0, 60.0),
    amplitude=st.floats(1e-6, 1e3),
    phases=st.lists(st.floats(0.0, 2 * np.pi), min_size=6, max_size=6),
)
def test_a_pure_harmonic_series_is_removed(rpm: float, amplitude: float, phases: list) -> None:
    """Any amplitude, any phases, at the telemetry's speed: nothing of the series is left."""
    n = round(10 * RATE)
    t = np.arange(n) / RATE
    x = gear_mesh_signal(t, rpm, 90, amplitude / np.arange(1, 7), np.array(phases))
    top = 0.45 * RATE
    track = subtract_orders(x, RATE, rpm, 90, top)
    kept = track.harmonics_hz.size
    # Harmonics above the band are not subtracted; compare the in-band part only.
    inband = gear_mesh_signal(
        t, rpm, 90, amplitude / np.arange(1, 7) * (np.arange(1, 7) <= kept), np.array(phases)
    )
    assert np.std(track.samples[:, 0] - (x - inband)) <= 1e-3 * np.std(x)


def test_a_wandering_speed_is_tracked() -> None:
    """±0.3 rpm of wander the telemetry does not report (it holds a 0.5 % wrong constant)."""
    rng = np.random.default_rng(3)
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    true_rpm = 20.0 + 0.3 * np.sin(2 * np.pi * t / 8.0)
    phase = 2 * np.pi * np.cumsum(true_rpm * 90 / 60) / RATE
    x = sum(np.cos(k * phase + rng.uniform(0, 6)) for k in range(1, 6))
    noise = 0.01 * rng.standard_normal(n)
    fixed = subtract_orders(x + noise, RATE, 20.1, 90, 400.0, refine=False)
    tracked = subtract_orders(x + noise, RATE, 20.1, 90, 400.0)
    assert np.std(tracked.samples[:, 0] - noise) < 0.2 * np.std(fixed.samples[:, 0] - noise)
    assert tracked.phase_correction_rad > 1.0


@pytest.mark.parametrize(("rpm", "seed"), [(10.0, 4), (25.0, 0)])
def test_a_random_walk_of_the_speed_is_followed(rpm: float, seed: int) -> None:
    """A speed wandering as a sinusoid plus a random walk of 0.1 s steps (the independent
    spectral model's) and read once a second: the residual is within 5x the noise (half-second
    knots alone left 6-14x: the walk bends the phase faster than they follow)."""
    rng = np.random.default_rng(seed)
    n = round(20 * RATE)
    top = 0.45 * RATE
    true_rpm, _, x = _wandering_mesh(rng, rpm, n, top, 40)
    noise = 0.01 * rng.standard_normal(n)
    track = _tracked_from_telemetry(x + noise, true_rpm, top)
    inner = slice(round(RATE), -round(RATE))
    assert np.std(track.samples[inner, 0] - noise[inner]) < 5.0 * np.std(noise)


def test_a_mode_next_to_a_harmonic_survives() -> None:
    """A 66.6 Hz tone 0.9 Hz from the 67.5 Hz harmonic keeps ≥ 95 % of its amplitude."""
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    mode = np.sin(2 * np.pi * 66.6 * t)
    x = mode + gear_mesh_signal(t, 45.0, 90, np.array([3.0, 2.0]), np.array([0.3, 1.0]))
    out = subtract_orders(x, RATE, 45.0, 90, 300.0).samples[:, 0]
    assert abs(np.std(out) / np.std(mode) - 1.0) < 0.05


def test_stopped_drill_and_bad_input() -> None:
    x = np.random.default_rng(0).standard_normal((2000, 2))
    track = subtract_orders(x, RATE, 0.0, 90, 300.0)
    assert track.harmonics_hz.size == 0 and np.array_equal(track.samples, x)
    assert subtract_orders(x, RATE, np.nan, 90, 300.0).harmonics_hz.size == 0
    x[5, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        subtract_orders(x, RATE, 20.0, 90, 300.0)


def test_mesh_phase_integrates_eq_11() -> None:
    phase = mesh_phase_rad(np.full(1201, 20.0), 1201, RATE, 90)
    assert phase[-1] == pytest.approx(2 * np.pi * 30.0 * 1.0)


@pytest.mark.parametrize("rpm", [12.0, 45.0])
def test_amplitude_modulation_at_the_shaft_rate_is_removed(rpm: float) -> None:
    """A gearbox whose mesh amplitude swings ±30 % once per shaft turn (sidebands at
    ``n f_mesh ± f_shaft``): the carriers and their sidebands leave < 0.1 % of it."""
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    shaft = 2 * np.pi * rpm / 60.0 * t
    series = gear_mesh_signal(t, rpm, 90, np.array([2.0, 1.0, 0.5]), np.array([0.1, 2.0, 4.0]))
    x = series * (1.0 + 0.3 * np.cos(shaft + 0.7))
    track = subtract_orders(x, RATE, rpm, 90, 0.45 * RATE)
    assert np.std(track.samples[:, 0]) < 1e-3 * np.std(x)
    fixed = subtract_orders(series, RATE, rpm, 90, 0.45 * RATE)
    assert np.std(fixed.samples[:, 0]) < 1e-4 * np.std(series)


def test_a_slow_amplitude_drift_under_two_shaft_turns_is_removed() -> None:
    """At 3 rpm a 20 s window holds one shaft turn: the sidebands are not resolved, and the
    amplitude drift is fitted as a slow polynomial instead."""
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    series = gear_mesh_signal(t, 3.0, 90, np.ones(8), np.linspace(0.0, 3.0, 8))
    x = series * (1.0 + 0.2 * (t / t[-1]))
    track = subtract_orders(x, RATE, 3.0, 90, 0.45 * RATE)
    assert np.std(track.samples[:, 0]) < 1e-3 * np.std(x)


def test_the_telemetry_reading_the_gearbox_followed_is_chosen() -> None:
    """A speed that ramps continuously, read once a second: the phase of the rows held from
    one to the next bends at every row; interpolated between rows it is right, and the
    signal says so."""
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    true_rpm = 20.0 + 0.05 * t
    phase = 2 * np.pi * np.cumsum(true_rpm * 90 / 60) / RATE
    x = sum(np.cos(k * phase + k) / k for k in range(1, 9))
    rows = np.floor(t)
    held = 20.0 + 0.05 * rows
    between = np.interp(t, rows[:: round(RATE)], held[:: round(RATE)])
    chosen = subtract_orders(x, RATE, held, 90, 0.45 * RATE, refine=True, alternative_rpm=between)
    plain = subtract_orders(x, RATE, held, 90, 0.45 * RATE, refine=False)
    assert np.std(chosen.samples[:, 0]) < 0.1 * np.std(plain.samples[:, 0])


@pytest.mark.xfail(strict=True, reason="known gap: a strong mode beside order 1 pulls the phase")
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_strong_mode_beside_the_first_harmonic_does_not_pull_the_phase(seed: int) -> None:
    """The independent model's seed 5106: a 1 m auger's first mode 0.7 Hz above the first
    mesh harmonic (22.8 rpm, wandering), four times the mesh's amplitude there. Demodulating
    order 1 follows the mode's beat too; passed on to the orders ≤ 3 pass, the phase went
    0.34 → 0.56 rad off, Gauss–Newton could not recover it, and the 2nd, 4th and 5th
    harmonics stayed in the spectrum as its strongest peaks (SNR ≈ 6,000). Here the phase
    ends 0.07 / 0.31 / 9.0 rad off (seeds 0 / 1 / 2); without the mode, ≤ 0.01 rad. Keeping
    each demodulation pass only if it captures more power made it worse (2.7 rad on seed 0:
    locked onto the mode, its power counted as the harmonic's). Weighting each order by the
    inverse of the broadband power beside it (a whitened least squares, in the Gauss–Newton
    sums and the captured-power test) passes this test (≤ 0.004 rad) but lost dev windows
    under 1 rpm: see the README's session-10 paragraph."""
    rng = np.random.default_rng(seed)
    n = round(20 * RATE)
    true_rpm, phase, x = _wandering_mesh(rng, 22.8, n, 0.45 * RATE, 10)
    wn, zeta = 2 * np.pi * (22.8 * 1.5 + 0.7), 0.015
    r = np.exp(-zeta * wn / RATE)
    a1, a2 = -2 * r * np.cos(wn * np.sqrt(1 - zeta**2) / RATE), r * r
    mode = scipy.signal.lfilter([1.0], [1.0, a1, a2], rng.standard_normal(n))
    x = x + 3.0 * mode / np.std(mode) + 0.01 * rng.standard_normal(n)
    track = _tracked_from_telemetry(x, true_rpm, 0.45 * RATE)
    error = track.mesh_phase_rad - phase
    inner = slice(round(RATE), -round(RATE))
    assert np.std(error[inner]) < 0.05


def test_a_stick_slip_speed_is_tracked() -> None:
    """A torque catch once a revolution: the speed droops 2 rpm within 0.1 s and recovers
    over ~1 s, which the once-a-second telemetry does not see. The harmonics must still go."""
    rng = np.random.default_rng(5)
    n = round(20 * RATE)
    t = np.arange(n) / RATE
    true_rpm = np.full(n, 30.0)
    for at in np.arange(0.5, 20.0, 2.0):  # one catch per turn at 30 rpm
        u = np.clip(t - at, 0.0, None)
        true_rpm -= 4.0 * (1.0 - np.exp(-u / 0.08)) * np.exp(-u / 0.4) * (t > at)
    phase = 2 * np.pi * np.cumsum(true_rpm * 90 / 60) / RATE
    x = sum(np.cos(k * phase + rng.uniform(0, 6)) / k for k in range(1, 6))
    noise = 0.01 * rng.standard_normal(n)
    rows = np.arange(0.0, 21.0)
    telemetry_rpm = np.interp(t, rows, np.interp(rows, t, true_rpm))
    tracked = subtract_orders(x + noise, RATE, telemetry_rpm, 90, 400.0)
    assert np.std(tracked.samples[:, 0] - noise) < 0.05 * np.std(x)
