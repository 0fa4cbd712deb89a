"""Welch-averaged window spectrum and channel pooling (input of Sec. III.D.2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.errors import InputError
from augerviz.signals.spectrum import (
    averaged_spectrum,
    decimate_for_band,
    design_grid_hz,
    fill_dropouts,
    select_channels,
)

RATE_HZ = 2000.0


def _tones(
    freqs: list[float], amps: list[float], seconds: float = 20.0, rate: float = RATE_HZ
) -> np.ndarray:
    t = np.arange(int(seconds * rate)) / rate
    return sum(a * np.cos(2 * np.pi * f * t) for f, a in zip(freqs, amps, strict=True))


def test_default_resolution_for_a_20_s_window() -> None:
    x = np.random.default_rng(0).standard_normal((int(20 * RATE_HZ), 3))
    spec = averaged_spectrum(x, RATE_HZ)
    assert spec.resolution_hz == pytest.approx(0.25)
    assert spec.n_segments == 9  # 4 s Hann segments, 50 % overlap
    assert spec.amplitude.shape == (spec.frequency_hz.size, 3)
    assert spec.frequency_hz[-1] == pytest.approx(RATE_HZ / 2)
    assert not spec.amplitude.flags.writeable and not spec.combined.flags.writeable
    assert spec.dropout_fraction == 0.0


def test_amplitude_convention_sinusoid() -> None:
    """A bin-centred sinusoid of amplitude A shows A/√3 (Hann ENBW 1.5 bins)."""
    spec = averaged_spectrum(_tones([40.0], [2.0]), RATE_HZ)
    k = int(np.argmax(spec.amplitude[:, 0]))
    assert spec.frequency_hz[k] == pytest.approx(40.0)
    assert spec.amplitude[k, 0] == pytest.approx(2.0 / np.sqrt(3.0), rel=1e-3)
    np.testing.assert_allclose(spec.psd, spec.amplitude**2 / spec.resolution_hz)


def test_resolution_is_configurable() -> None:
    spec = averaged_spectrum(_tones([40.0], [1.0]), RATE_HZ, resolution_hz=0.5)
    assert spec.resolution_hz == pytest.approx(0.5) and spec.n_segments == 19


def test_channel_gain_does_not_dominate() -> None:
    rng = np.random.default_rng(2)
    a = _tones([23.0], [1.0]) + 0.01 * rng.standard_normal(40_000)
    b = _tones([68.0], [1.0]) + 0.01 * rng.standard_normal(40_000)
    even = averaged_spectrum(np.column_stack([a, b]), RATE_HZ, band_hz=(5.0, 150.0))
    loud = averaged_spectrum(np.column_stack([a, 1000.0 * b]), RATE_HZ, band_hz=(5.0, 150.0))
    np.testing.assert_allclose(loud.combined, even.combined, rtol=1e-6, atol=1e-12)
    k23, k68 = (int(np.argmin(np.abs(even.frequency_hz - f))) for f in (23.0, 68.0))
    assert even.combined[k23] == pytest.approx(even.combined[k68], rel=1e-3)
    assert even.combined.max() <= 1.0 + 1e-12


def test_channel_selection_by_name() -> None:
    names = ("lateral_front", "lateral_side", "axial")
    assert select_channels(names, 3) == (0, 1)
    assert select_channels(names, 3, include_axial=True) == (0, 1, 2)
    assert select_channels(None, 3) == (0, 1, 2)
    assert select_channels(("x", "y"), 2) == (0, 1)  # no lateral names: all channels
    rng = np.random.default_rng(3)
    x = np.column_stack([_tones([23.0], [1.0]), _tones([68.0], [1.0]), _tones([90.0], [1.0])])
    x = x + 0.01 * rng.standard_normal(x.shape)
    spec = averaged_spectrum(x, RATE_HZ, channel_names=names)
    k90 = int(np.argmin(np.abs(spec.frequency_hz - 90.0)))
    assert spec.combined_channels == (0, 1) and spec.combined[k90] < 0.05
    with_axial = averaged_spectrum(x, RATE_HZ, channel_names=names, include_axial=True)
    assert with_axial.combined[k90] > 0.5
    with pytest.raises(InputError):
        averaged_spectrum(x, RATE_HZ, channel_names=("lateral",))


def test_nan_dropout_does_not_crash_and_is_reported() -> None:
    x = np.column_stack([_tones([23.0], [1.0]), _tones([68.0], [1.0]), _tones([90.0], [1.0])])
    x[1000:3000, 0] = np.nan  # a 1 s LDV dropout
    x[::97, 1] = np.nan  # sparse dropouts
    x[:, 2] = np.nan  # a dead channel
    spec = averaged_spectrum(x, RATE_HZ)
    assert np.isfinite(spec.amplitude).all() and np.isfinite(spec.combined).all()
    expected = np.isnan(x).mean()
    assert spec.dropout_fraction == pytest.approx(expected)
    assert spec.channel_dropout_fraction[2] == 1.0
    assert np.all(spec.amplitude[:, 2] == 0.0)  # dead channel: zeros, left out of the pool
    k = int(np.argmax(spec.combined))
    assert spec.frequency_hz[k] in (23.0, 68.0)


def test_fill_dropouts_interpolates() -> None:
    filled, mask = fill_dropouts(np.array([0.0, np.nan, 2.0, np.nan, np.nan]))
    np.testing.assert_allclose(filled, [0.0, 1.0, 2.0, 2.0, 2.0])
    np.testing.assert_array_equal(mask, [False, True, False, True, True])
    all_nan, _ = fill_dropouts(np.full((4, 2), np.nan))
    np.testing.assert_array_equal(all_nan, 0.0)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 3000),
    channels=st.integers(1, 4),
    nan_fraction=st.floats(0.0, 1.0),
    rate=st.sampled_from([1000.0, 2000.0, 5000.0, 10_000.0]),
)
def test_any_window_gives_a_finite_spectrum(
    n: int, channels: int, nan_fraction: float, rate: float
) -> None:
    rng = np.random.default_rng(n)
    x = rng.standard_normal((n, channels))
    x[rng.random(x.shape) < nan_fraction] = np.nan
    spec = averaged_spectrum(x, rate)
    assert np.isfinite(spec.combined).all() and np.isfinite(spec.amplitude).all()
    assert 0.0 <= spec.dropout_fraction <= 1.0


def test_bad_inputs() -> None:
    with pytest.raises(InputError):
        averaged_spectrum(np.ones(1), RATE_HZ)
    with pytest.raises(InputError):
        averaged_spectrum(np.ones((10, 2, 2)), RATE_HZ)
    with pytest.raises(InputError):
        averaged_spectrum(np.ones(100), -1.0)
    with pytest.raises(InputError):
        averaged_spectrum(np.ones(100), RATE_HZ, band_hz=(50.0, 10.0))


def test_decimation_keeps_the_band_and_rejects_aliases() -> None:
    rate = 5000.0
    x = _tones([60.0, 580.0], [1.0, 1.0], rate=rate)  # 580 Hz aliases to 45 Hz at 625 Hz
    y, new_rate, q = decimate_for_band(x, rate, 150.0)
    assert q == 8 and new_rate == pytest.approx(625.0) and y.size == x.size // 8
    spec = averaged_spectrum(y, new_rate)
    k60, k45 = (int(np.argmin(np.abs(spec.frequency_hz - f))) for f in (60.0, 45.0))
    assert spec.amplitude[k60, 0] == pytest.approx(1.0 / np.sqrt(3.0), rel=2e-3)
    assert spec.amplitude[k45, 0] < 1e-3 * spec.amplitude[k60, 0]
    same, same_rate, one = decimate_for_band(x, 1000.0, 300.0)
    assert one == 1 and same_rate == 1000.0 and np.array_equal(same, x)


def test_decimated_sample_i_is_the_input_at_i_q() -> None:
    # The order tracking reads the telemetry's speed at every q-th sample: the FIR's delay
    # must be taken out exactly, with no phase lag in the band.
    rate = 10000.0
    t = np.arange(200_000) / rate
    band = np.stack([np.sin(2 * np.pi * 37.3 * t), np.cos(2 * np.pi * 210.0 * t + 0.4)], axis=1)
    alias = 3.0 * np.sin(2 * np.pi * (10000.0 / 7 - 100.0) * t)  # lands on 100 Hz after q = 7
    y, new_rate, q = decimate_for_band(band + alias[:, None], rate, 336.0)
    assert q == 7 and new_rate == pytest.approx(rate / 7) and y.shape == band[::7].shape
    interior = slice(20, -20)
    assert np.abs(y - band[::7])[interior].max() < 3e-4  # 3e-5 ripple + 3.0 x 90 dB


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(8, 3000), st.integers(2, 30))
def test_decimation_keeps_every_qth_sample_of_any_length(n: int, q: int) -> None:
    rate = 4.0 * 50.0 * q  # q = rate // (4 · 50 Hz)
    x = np.cos(2 * np.pi * 5.0 * np.arange(n) / rate)
    y, _, got = decimate_for_band(x, rate, 50.0)
    if n < 4 * q:
        assert got == 1 and np.array_equal(y, x)
        return
    assert got == q and y.shape == x[::q].shape and np.all(np.isfinite(y))
    inner = slice(min(3, y.size // 3), y.size - min(3, y.size // 3))
    assert np.abs(y - x[::q])[inner].max() < 0.05


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.floats(0.01, 1e5))
def test_design_grid_rounds_up_by_at_most_a_hundredth_decade(f: float) -> None:
    g = design_grid_hz(f)
    assert f <= g <= f * 10**0.01 * (1 + 1e-12)
    assert design_grid_hz(g) == pytest.approx(g)
