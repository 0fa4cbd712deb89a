"""Gear-mesh harmonics (Eqs. 10–11) and the Chebyshev notch bank (Eq. 12), Sec. III.D.1."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.errors import InputError
from augerviz.signals.harmonics import (
    HarmonicFilter,
    filter_window,
    gear_mesh_signal,
    mesh_frequency_hz,
    mesh_harmonics_hz,
    notch_sos,
    remove_harmonics,
)
from helpers.work import notch_work, peak_allocation_bytes

RATES_HZ = (1000.0, 2000.0, 5000.0, 10_000.0)


def _tone_amplitudes(x: np.ndarray, t: np.ndarray, freqs: np.ndarray) -> np.ndarray:
    """Least-squares amplitude of each sinusoid of ``freqs`` in ``x`` (steady state)."""
    design = np.column_stack([g(2 * np.pi * f * t) for f in freqs for g in (np.cos, np.sin)])
    coef, *_ = np.linalg.lstsq(design, x, rcond=None)
    return np.hypot(coef[0::2], coef[1::2])


def test_eq11_paper_example() -> None:
    # Sec. III.D.1: 45 rpm, Q = 90 → 67.5, 135, 202.5 Hz, …
    np.testing.assert_allclose(mesh_harmonics_hz(45.0, 90, 202.5), [67.5, 135.0, 202.5])
    np.testing.assert_allclose(mesh_harmonics_hz(45.0, 90, 250.0), [67.5, 135.0, 202.5])
    assert mesh_frequency_hz(45.0, 90) == pytest.approx(67.5)
    assert mesh_frequency_hz(-45.0, 90) == pytest.approx(67.5)  # direction does not matter


@pytest.mark.parametrize("rpm", [0.0, -0.0, 1e-15, float("nan"), float("inf")])
def test_stopped_or_unknown_rotation_gives_no_harmonics(rpm: float) -> None:
    assert mesh_harmonics_hz(rpm, 90, 1000.0).size == 0


def test_crawling_drill_is_capped() -> None:
    """1e-6 rpm up to 1 MHz is ~7e11 harmonics: the cap bounds what is built (1,000 float64
    and an index, ~16 kB measured; the ceiling is 10x that)."""
    h, peak_bytes = peak_allocation_bytes(lambda: mesh_harmonics_hz(1e-6, 90, 1e6, max_count=1000))
    assert h.size == 1000
    assert peak_bytes <= 10 * 2 * 1000 * 8
    assert mesh_harmonics_hz(1e-6, 90, 1e6).size == 100_000  # default cap


@pytest.mark.parametrize("teeth", [0, -3, 2.5, True, "90"])
def test_bad_gear_teeth(teeth: object) -> None:
    with pytest.raises(InputError):
        mesh_harmonics_hz(20.0, teeth, 100.0)  # type: ignore[arg-type]


@settings(max_examples=60, deadline=None)
@given(
    rpm=st.floats(0.05, 200.0),
    teeth=st.integers(1, 200),
    top=st.floats(0.0, 2000.0),
)
def test_harmonics_are_the_multiples_below_the_top(rpm: float, teeth: int, top: float) -> None:
    h = mesh_harmonics_hz(rpm, teeth, top)
    mesh = rpm / 60.0 * teeth
    assert np.all(h <= top * (1 + 1e-9))
    np.testing.assert_allclose(h, mesh * np.arange(1, h.size + 1))
    assert h.size == min(100_000, int(np.floor(top / mesh * (1 + 1e-12))))
    assert not h.flags.writeable


def test_eq10_constant_speed_matches_closed_form() -> None:
    t = np.arange(2000) / 2000.0
    x = gear_mesh_signal(t, 20.0, 90, [1.0, 0.5], [0.3, -1.0])
    expected = np.cos(2 * np.pi * 30.0 * t + 0.3) + 0.5 * np.cos(2 * np.pi * 60.0 * t - 1.0)
    np.testing.assert_allclose(x, expected, atol=1e-12)
    # A constant per-sample rpm array is the same signal.
    np.testing.assert_allclose(
        gear_mesh_signal(t, np.full_like(t, 20.0), 90, [1.0, 0.5], [0.3, -1.0]), expected, atol=1e-9
    )


def test_eq10_changing_speed_is_continuous() -> None:
    rate = 5000.0
    t = np.arange(int(4 * rate)) / rate
    rpm = np.where(t < 2.0, 20.0, 30.0)  # a step in speed
    x = gear_mesh_signal(t, rpm, 90, [1.0])
    # No phase jump: consecutive samples differ by at most ω·dt (a jump would be up to 2).
    assert np.abs(np.diff(x)).max() < 2 * np.pi * 45.0 / rate * 1.01
    # Instantaneous frequency before/after the step: 30 Hz then 45 Hz.
    for lo, hi, f in ((0.5, 1.5, 30.0), (2.5, 3.5, 45.0)):
        sel = (t >= lo) & (t < hi)
        amp = _tone_amplitudes(x[sel], t[sel], np.array([f]))
        assert amp[0] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("rate", RATES_HZ)
@pytest.mark.parametrize("rpm", [20.0, 45.0])
def test_notches_attenuate_harmonics_and_keep_modes(rate: float, rpm: float) -> None:
    """≥ 30 dB at each predicted harmonic, ≥ 90 % for sinusoids 3 Hz beside them."""
    t = np.arange(int(20 * rate)) / rate
    harmonics = mesh_harmonics_hz(rpm, 90, min(400.0, 0.45 * rate))
    modes = np.concatenate([harmonics - 3.0, harmonics + 3.0])
    rng = np.random.default_rng(int(rate + rpm))
    tones = gear_mesh_signal(
        t, rpm, 90, np.ones(harmonics.size), rng.uniform(0, 2 * np.pi, harmonics.size)
    )
    beside = sum(np.cos(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi)) for f in modes)
    steady = (t >= 5.0) & (t < 15.0)  # away from the window-edge transients
    out_h = remove_harmonics(tones, rate, harmonics)
    out_m = remove_harmonics(beside, rate, harmonics)
    ratio_h = _tone_amplitudes(out_h[steady], t[steady], harmonics)  # input amplitudes are 1
    ratio_m = _tone_amplitudes(out_m[steady], t[steady], modes)
    assert 20 * np.log10(ratio_h.max()) <= -30.0
    assert ratio_m.min() >= 0.90
    assert ratio_m.max() <= 1.0 + 1e-3  # Chebyshev I pass band never gains


@pytest.mark.parametrize("rate", [1000.0, 10_000.0])
@pytest.mark.parametrize("f0", [2.0, 4.0, 9.0])
def test_low_normalised_frequency_notch_is_well_conditioned(rate: float, f0: float) -> None:
    """A 1.5 Hz-wide notch at 2 Hz and 10 kHz is 3e-4 of the band: SOS must still hold."""
    t = np.arange(int(20 * rate)) / rate
    steady = (t >= 5.0) & (t < 15.0)
    out = remove_harmonics(np.cos(2 * np.pi * f0 * t + 0.3), rate, [f0])
    assert _tone_amplitudes(out[steady], t[steady], np.array([f0]))[0] < 10 ** (-60 / 20)
    beside = np.array([f for f in (f0 - 3.0, f0 + 3.0) if f > 0.5])
    kept = remove_harmonics(sum(np.cos(2 * np.pi * f * t) for f in beside), rate, [f0])
    assert _tone_amplitudes(kept[steady], t[steady], beside).min() >= 0.90


def test_changing_rpm_across_windows() -> None:
    """Each window is filtered with the harmonics of its own rpm."""
    rate = 2000.0
    t = np.arange(int(20 * rate)) / rate
    steady = (t >= 5.0) & (t < 15.0)
    h_a, h_b = mesh_harmonics_hz(20.0, 90, 200.0), mesh_harmonics_hz(28.0, 90, 200.0)
    window_a = gear_mesh_signal(t, 20.0, 90, np.ones(h_a.size))
    window_b = gear_mesh_signal(t, 28.0, 90, np.ones(h_b.size))
    out_a = filter_window(window_a, rate, 20.0, 90, 200.0, decimate=False)
    out_b = filter_window(window_b, rate, 28.0, 90, 200.0, decimate=False)
    np.testing.assert_allclose(out_a.harmonics_hz, mesh_harmonics_hz(20.0, 90, 203.0))
    np.testing.assert_allclose(out_b.harmonics_hz, mesh_harmonics_hz(28.0, 90, 203.0))
    assert _tone_amplitudes(out_a.samples[steady], t[steady], h_a).max() < 0.0316
    assert _tone_amplitudes(out_b.samples[steady], t[steady], h_b).max() < 0.0316
    # Window b's tones survive window a's notches: the tracking matters.
    stale = remove_harmonics(window_b, rate, out_a.harmonics_hz)
    assert _tone_amplitudes(stale[steady], t[steady], h_b).min() > 0.9


def test_filter_window_decimates_and_still_removes() -> None:
    rate = 5000.0
    t = np.arange(int(20 * rate)) / rate
    h = mesh_harmonics_hz(20.0, 90, 150.0)
    x = gear_mesh_signal(t, 20.0, 90, np.ones(h.size)) + np.cos(2 * np.pi * 23.1 * t)
    out = filter_window(np.column_stack([x, 2 * x]), rate, 20.0, 90, 150.0)
    assert out.decimation_factor == 8 and out.sample_rate_hz == pytest.approx(625.0)
    assert out.samples.shape == (x.size // 8, 2) and not out.samples.flags.writeable
    td = np.arange(out.samples.shape[0]) / out.sample_rate_hz
    steady = (td >= 5.0) & (td < 15.0)
    amps = _tone_amplitudes(out.samples[steady, 0], td[steady], np.append(h, 23.1))
    assert amps[:-1].max() < 0.0316
    assert amps[-1] == pytest.approx(1.0, abs=0.01)


def test_dense_grid_is_skipped_and_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    """Rotation almost stopped: mesh 0.15 Hz, a grid far denser than the 1.5 Hz stop band.
    Its ~1,000 harmonics are neither designed nor run as notches (20 rpm designs 5 and runs 15
    sections), and the window allocates a few copies of itself at most (2.4 x measured)."""
    rate = 2000.0
    x = np.random.default_rng(0).standard_normal((int(20 * rate), 3))
    with notch_work(monkeypatch) as work:
        out, peak_bytes = peak_allocation_bytes(lambda: filter_window(x, rate, 0.1, 90, 150.0))
    assert work.designed == 0 and work.section_samples == 0
    assert peak_bytes <= 10 * 2.5 * x.nbytes
    assert out.dense_grid and out.harmonics_hz.size == 0 and out.skipped_harmonics_hz.size > 900
    same = remove_harmonics(x, rate, mesh_harmonics_hz(0.1, 90, 150.0))
    np.testing.assert_array_equal(same, x)


def test_stopped_drill_is_identity() -> None:
    x = np.random.default_rng(1).standard_normal(4000)
    out = filter_window(x, 2000.0, 0.0, 90, 150.0, decimate=False)
    np.testing.assert_array_equal(out.samples, x)
    assert out.harmonics_hz.size == 0 and not out.dense_grid
    assert np.isnan(filter_window(x, 2000.0, float("nan"), decimate=False).rotation_speed_rpm)


def test_plan_skips_harmonics_near_dc_and_nyquist() -> None:
    plan = HarmonicFilter().plan([1.0, 30.0, 60.0, 499.0, np.nan, -5.0], 1000.0)
    np.testing.assert_array_equal(plan.notched_hz, [30.0, 60.0])
    assert 1.0 in plan.skipped_hz and 499.0 in plan.skipped_hz and not plan.dense_grid


def test_nan_dropout_is_kept_and_does_not_poison() -> None:
    rate = 2000.0
    t = np.arange(int(10 * rate)) / rate
    x = np.column_stack([np.cos(2 * np.pi * 30 * t), np.sin(2 * np.pi * 23.1 * t)])
    x[5000:5400, 0] = np.nan
    x[100, 1] = np.inf
    out = remove_harmonics(x, rate, [30.0])
    assert np.array_equal(np.isnan(out), ~np.isfinite(x))
    assert np.isfinite(out[~np.isnan(out)]).all()
    win = filter_window(x, rate, 20.0, 90, 150.0)
    assert win.dropout_fraction == pytest.approx(401 / x.size)
    assert np.isnan(win.samples).any() and np.isfinite(win.samples).mean() > 0.95


def test_notch_design_is_cached_and_read_only() -> None:
    a = notch_sos(30.0, 2000.0)
    assert a is notch_sos(30.0 + 1e-5, 2000.0)  # same 1 mHz cache cell
    assert a.shape == (3, 6) and not a.flags.writeable


def test_short_and_one_dimensional_windows() -> None:
    assert remove_harmonics(np.ones(5), 2000.0, [30.0]).shape == (5,)
    assert remove_harmonics(np.empty((0, 3)), 2000.0, [30.0]).shape == (0, 3)
    assert filter_window(np.ones((7, 2)), 2000.0, 20.0).samples.shape[1] == 2


def test_filter_parameters_are_validated() -> None:
    with pytest.raises(InputError):
        HarmonicFilter(half_width_hz=0.0)
    with pytest.raises(InputError):
        HarmonicFilter(ripple_db=-1.0)
    with pytest.raises(InputError):
        remove_harmonics(np.ones(10), 0.0, [30.0])


def test_rpm_step_inside_one_window_notches_each_run_with_its_own_harmonics() -> None:
    """20 rpm for the first 10 s, 25 rpm after: the window's mean rpm (22.5) notches neither
    set of harmonics; the per-sample rpm notches both, and a mode between them survives."""
    rate = 2000.0
    t = np.arange(int(20 * rate)) / rate
    first = t < 10.0
    rpm = np.where(first, 20.0, 25.0)
    h_a, h_b = mesh_harmonics_hz(20.0, 90, 200.0), mesh_harmonics_hz(25.0, 90, 200.0)
    gear = np.where(
        first,
        gear_mesh_signal(t, 20.0, 90, np.ones(h_a.size)),
        gear_mesh_signal(t, 25.0, 90, np.ones(h_b.size)),
    )
    mode = 0.5 * np.cos(2 * np.pi * 41.3 * t)
    tracked = filter_window(gear + mode, rate, rpm, 90, 200.0, decimate=False)
    mean = filter_window(gear + mode, rate, float(rpm.mean()), 90, 200.0, decimate=False)
    a, b = (t >= 2.0) & (t < 8.0), (t >= 12.0) & (t < 18.0)
    assert tracked.rotation_speed_rpm == pytest.approx(22.5)
    assert set(np.round(h_a, 6)) | set(np.round(h_b, 6)) <= set(np.round(tracked.harmonics_hz, 6))
    assert _tone_amplitudes(tracked.samples[a], t[a], h_a).max() < 0.0316
    assert _tone_amplitudes(tracked.samples[b], t[b], h_b).max() < 0.0316
    assert _tone_amplitudes(mean.samples[a], t[a], h_a).min() > 0.5
    assert _tone_amplitudes(tracked.samples[a], t[a], np.array([41.3]))[0] > 0.45
