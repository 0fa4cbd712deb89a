"""The streamed spectrogram against scipy.signal.spectrogram, and its physics invariants."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.errors import InputError
from augerviz.signals.spectrogram import (
    SpectrogramBuilder,
    campbell_map,
    harmonic_tracks_hz,
    segment_length,
    spectrogram_of_blocks,
)

FS = 1000.0


def _blocks(x: np.ndarray, size: int):
    return (x[i : i + size] for i in range(0, x.shape[0], size))


def _scipy_db(x: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    f, t, s = ss.spectrogram(
        x.T, FS, window="hann", nperseg=n, noverlap=n // 2, detrend="constant", mode="psd"
    )
    return f, t, 10.0 * np.log10(s.mean(axis=0))


def test_segment_length_is_the_power_of_two_at_the_resolution() -> None:
    assert segment_length(1000.0, 0.5) == 2048
    assert segment_length(2000.0, 1.0) == 2048
    assert segment_length(1000.0, 1000.0) == 16
    with pytest.raises(InputError, match="resolution_hz"):
        segment_length(1000.0, 0.0)


@settings(max_examples=25, deadline=None)
@given(
    block=st.integers(1, 3000),
    n_samples=st.integers(300, 6000),
    channels=st.integers(1, 3),
    seed=st.integers(0, 2**16),
)
def test_equals_scipy_whatever_the_blocks(
    block: int, n_samples: int, channels: int, seed: int
) -> None:
    """One column per segment: the channel mean of scipy's Hann/50 % PSD, to float32."""
    x = np.random.default_rng(seed).normal(size=(n_samples, channels)) + 0.3
    f, t, ref = _scipy_db(x, 256)
    spec = spectrogram_of_blocks(
        _blocks(x, block), FS, n_samples, resolution_hz=FS / 256, max_columns=10**6
    )
    assert spec.segments_per_column == 1
    np.testing.assert_allclose(spec.frequency_hz, f)
    np.testing.assert_allclose(spec.time_s, t)
    np.testing.assert_allclose(spec.level_db, ref, atol=1e-4)


def test_columns_average_consecutive_segments_and_bins() -> None:
    x = np.random.default_rng(3).normal(size=(30_000, 2))
    _f, t, ref_db = _scipy_db(x, 256)
    ref = 10.0 ** (ref_db / 10.0)
    spec = spectrogram_of_blocks(
        _blocks(x, 4096), FS, x.shape[0], resolution_hz=FS / 256, max_columns=40, max_bins=43
    )
    g = spec.segments_per_column
    assert g == -(-t.size // 40) and spec.level_db.shape == (43, -(-t.size // g))
    for j in (0, 7, spec.time_s.size - 1):
        column = ref[:, j * g : (j + 1) * g].mean(axis=1)
        pooled = [column[i * 3 : (i + 1) * 3].mean() for i in range(43)]
        np.testing.assert_allclose(10 ** (spec.level_db[:, j] / 10), pooled, rtol=1e-4)
        assert spec.time_s[j] == pytest.approx(t[j * g : (j + 1) * g].mean())


def test_a_pure_tone_lands_in_its_bin_at_its_power() -> None:
    """A ``A sin(2π f t)`` at 123.4 Hz: the peak bin is the one holding 123.4 Hz and the
    band power around it is ``A²/2`` (Parseval)."""
    t = np.arange(60_000) / FS
    a = 0.02
    x = a * np.sin(2 * np.pi * 123.4 * t)
    spec = spectrogram_of_blocks(_blocks(x, 5000), FS, t.size, max_columns=20)
    df = spec.frequency_hz[1] - spec.frequency_hz[0]
    power = 10.0 ** (spec.level_db / 10.0)
    peak = spec.frequency_hz[np.argmax(power, axis=0)]
    assert np.all(np.abs(peak - 123.4) <= df / 2 + 1e-9)
    near = np.abs(spec.frequency_hz - 123.4) < 5 * df
    np.testing.assert_allclose(power[near].sum(axis=0) * df, a**2 / 2, rtol=0.01)


def test_white_noise_level_is_its_variance_over_the_band() -> None:
    sigma = 3e-4
    x = np.random.default_rng(5).normal(scale=sigma, size=(200_000, 3))
    spec = spectrogram_of_blocks(_blocks(x, 10_000), FS, x.shape[0], max_columns=10)
    power = 10.0 ** (spec.level_db / 10.0)
    df = spec.frequency_hz[1] - spec.frequency_hz[0]
    np.testing.assert_allclose(power.sum(axis=0) * df, sigma**2, rtol=0.03)
    # a flat density: 2σ²/fs everywhere but at DC and Nyquist
    inner = power[5:-5]
    assert np.median(inner) == pytest.approx(2 * sigma**2 / FS, rel=0.05)


def test_dropouts_leave_their_segments_out() -> None:
    x = np.random.default_rng(7).normal(size=(20_000, 1))
    x[5000:5010] = np.nan
    spec = spectrogram_of_blocks(
        _blocks(x, 999), FS, x.shape[0], resolution_hz=FS / 256, max_columns=10**6
    )
    assert spec.skipped_segments == 2  # the hop is half a segment: two segments hold it
    assert np.isnan(spec.level_db).all(axis=0).sum() == 2
    grouped = spectrogram_of_blocks(
        _blocks(np.nan_to_num(x), 999), FS, x.shape[0], resolution_hz=FS / 256, max_columns=5
    )
    assert np.isfinite(grouped.level_db).all()


def test_samples_past_the_declared_count_are_ignored() -> None:
    x = np.random.default_rng(9).normal(size=(8000, 2))
    declared = spectrogram_of_blocks(_blocks(x, 1000), FS, 4000, resolution_hz=FS / 256)
    alone = spectrogram_of_blocks(_blocks(x[:4000], 1000), FS, 4000, resolution_hz=FS / 256)
    np.testing.assert_array_equal(declared.level_db, alone.level_db)
    assert declared.end_time_s <= 4.0


def test_a_short_recording_gets_a_shorter_segment_and_crops_to_max_frequency() -> None:
    x = np.random.default_rng(11).normal(size=300)
    spec = spectrogram_of_blocks([x], FS, 300, max_frequency_hz=200.0)
    assert spec.segment_samples == 256
    assert spec.frequency_hz.max() <= 200.0 and spec.time_s.size == 1
    with pytest.raises(InputError, match="samples"):
        spectrogram_of_blocks([x[:8]], FS, 8)
    with pytest.raises(InputError, match="infinite"):
        spectrogram_of_blocks([np.full(400, np.inf)], FS, 400)


def test_memory_stays_bounded_by_the_output() -> None:
    """A long stream: the result has at most ``max_columns × max_bins`` levels and the
    blocks are consumed lazily (a generator, never a list)."""
    seen = []

    def blocks():
        rng = np.random.default_rng(0)
        for _ in range(200):
            seen.append(1)
            yield rng.normal(size=(5000, 3))

    spec = spectrogram_of_blocks(blocks(), FS, 1_000_000, max_columns=100, max_bins=64)
    assert len(seen) == 200
    assert spec.level_db.shape[1] <= 100 and spec.level_db.shape[0] <= 64


def test_harmonic_tracks_follow_the_rpm_by_eq_11() -> None:
    times = np.array([0.0, 5.0, 10.0, 20.0])
    tracks = harmonic_tracks_hz(
        times, [0.0, 10.0, 20.0], [20.0, 40.0, np.nan], 90, max_frequency_hz=100.0
    )
    # 20 rpm × 90 / 60 = 30 Hz at t = 0; 40 rpm → 60 Hz at 10 s; after: the last finite rpm
    assert tracks.shape[0] == 3  # ⌊100 / 30⌋ orders reach 100 Hz at the slowest speed
    np.testing.assert_allclose(tracks[0], [30.0, 45.0, 60.0, 60.0])
    np.testing.assert_allclose(tracks[2], [90.0, np.nan, np.nan, np.nan])
    still = harmonic_tracks_hz(times, [0.0], [0.0], 90, max_frequency_hz=100.0)
    assert still.shape == (0, 4)
    with pytest.raises(InputError, match="gear_teeth"):
        harmonic_tracks_hz(times, [0.0], [10.0], 0, max_frequency_hz=100.0)


def test_campbell_map_puts_a_harmonic_on_its_ray_and_a_mode_on_a_line() -> None:
    """A drill sped from 10 to 40 rpm: the first mesh harmonic (Q f_r) climbs with rpm and a
    55 Hz resonance stays put; each rpm bin's peaks are where the Campbell diagram says."""
    t = np.arange(240_000) / FS
    rpm = 10.0 + 30.0 * t / t[-1]
    mesh_phase = 2 * np.pi * np.cumsum(rpm / 60.0 * 90) / FS
    x = np.sin(mesh_phase) + 0.5 * np.sin(2 * np.pi * 55.0 * t)
    x += np.random.default_rng(1).normal(scale=0.01, size=t.size)
    spec = spectrogram_of_blocks(_blocks(x, 10_000), FS, t.size, max_columns=120)
    cmap = campbell_map(spec, t[::1000], rpm[::1000], bins=10)
    assert cmap.columns.sum() == spec.time_s.size
    for j, r in enumerate(cmap.rpm):
        level = cmap.level_db[:, j]
        top2 = cmap.frequency_hz[np.argsort(level)[-40:]]
        assert np.any(np.abs(top2 - 55.0) < 1.0)
        assert np.any(np.abs(top2 - r * 90 / 60) < 3.0)


def test_a_live_builder_keeps_its_newest_columns_equal_to_the_whole_map() -> None:
    """Fed in chunks with ``keep_columns``: the last columns of the full map, no more."""
    x = np.random.default_rng(13).normal(size=(40_000, 3))
    whole = spectrogram_of_blocks(
        _blocks(x, 2000), FS, x.shape[0], resolution_hz=FS / 256, max_columns=10**6
    )
    live = SpectrogramBuilder(FS, segment_samples=256, keep_columns=50)
    for block in _blocks(x, 2000):
        live.feed(block)
    tail = live.spectrogram()
    assert tail.level_db.shape[1] == 50
    np.testing.assert_allclose(tail.level_db, whole.level_db[:, -50:], atol=1e-4)
    np.testing.assert_allclose(tail.time_s, whole.time_s[-50:])
    assert tail.end_time_s == whole.end_time_s
