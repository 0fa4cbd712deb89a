"""Automated natural-frequency picking and the paper's rules (Sec. III.D.2)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.errors import InputError
from augerviz.signals.harmonics import filter_window, gear_mesh_signal
from augerviz.signals.peaks import PeakPick, pick_natural_frequencies
from augerviz.signals.spectrum import averaged_spectrum
from helpers.work import notch_work, peak_allocation_bytes

BAND_HZ = (2.0, 150.0)


def _resonance(noise: np.ndarray, f_hz: float, zeta: float, rate: float) -> np.ndarray:
    """White noise through a lightly damped second-order resonator (impulse invariant)."""
    wn = 2 * np.pi * f_hz
    r = np.exp(-zeta * wn / rate)
    theta = wn * np.sqrt(1 - zeta**2) / rate
    y = scipy.signal.lfilter([1 - r], [1, -2 * r * np.cos(theta), r * r], noise)
    return y / y.std()


def _window(
    modes_hz: tuple[float, float],
    *,
    mode_gains: tuple[float, float] = (1.0, 1.0),
    rate: float = 2000.0,
    rpm: float = 20.0,
    harmonic_ratio: float = 3.0,
    zeta: float = 0.01,
    channels: int = 3,
    seed: int = 0,
) -> np.ndarray:
    """20 s of `channels` LDV channels: two modes (unit RMS, random per-channel shape), gear-mesh
    harmonics `harmonic_ratio` × stronger (Eq. 10), and 5 % Gaussian measurement noise."""
    rng = np.random.default_rng(seed)
    n = int(20 * rate)
    t = np.arange(n) / rate
    shapes = rng.uniform(0.5, 1.5, (2, channels))
    x = sum(
        g * _resonance(rng.standard_normal(n), f, zeta, rate)[:, None] * shape
        for f, g, shape in zip(modes_hz, mode_gains, shapes, strict=True)
    )
    n_harm = 12
    mesh = gear_mesh_signal(
        t, rpm, 90, np.full(n_harm, harmonic_ratio), rng.uniform(0, 2 * np.pi, n_harm)
    )
    return x + mesh[:, None] + 0.05 * rng.standard_normal((n, channels))


def _analyse(
    x: np.ndarray, rate: float, rpm: float, ranges: tuple[tuple[float, float], ...]
) -> PeakPick:
    win = filter_window(x, rate, rpm, 90, BAND_HZ[1])
    spec = averaged_spectrum(win.samples, win.sample_rate_hz, band_hz=BAND_HZ)
    return pick_natural_frequencies(
        spec.frequency_hz, spec.combined, ranges, win.harmonics_hz, analysis_band_hz=BAND_HZ
    )


def _around(f: float) -> tuple[float, float]:
    return (0.7 * f, 1.3 * f)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("modes", [(23.1, 68.0), (66.6, 111.8)])  # 2 m / 1 m tube cases
def test_recovers_modes_within_half_hertz(modes: tuple[float, float], seed: int) -> None:
    x = _window(modes, seed=seed)
    pick = _analyse(x, 2000.0, 20.0, (_around(modes[0]), _around(modes[1])))
    assert abs(pick.f1_hz - modes[0]) < 0.5 and abs(pick.f2_hz - modes[1]) < 0.5
    assert pick.rules == ("peak_f1", "peak_f2") and pick.chosen_by == ("peak", "peak")


@pytest.mark.parametrize("rate", [1000.0, 5000.0, 10_000.0])
def test_any_sample_rate(rate: float) -> None:
    modes = (23.1, 68.0)
    x = _window(modes, rate=rate, channels=2, seed=7)
    pick = _analyse(x, rate, 20.0, (_around(modes[0]), _around(modes[1])))
    assert abs(pick.f1_hz - modes[0]) < 0.5 and abs(pick.f2_hz - modes[1]) < 0.5


def test_without_the_filter_the_harmonics_win() -> None:
    """The motivation of Sec. III.D.1: unfiltered, the 3× stronger harmonics are picked."""
    modes = (23.1, 68.0)
    x = _window(modes, seed=0)
    spec = averaged_spectrum(x, 2000.0, band_hz=BAND_HZ)
    pick = pick_natural_frequencies(
        spec.frequency_hz, spec.combined, (_around(23.1), _around(68.0)), analysis_band_hz=BAND_HZ
    )
    assert pick.f1_hz == pytest.approx(30.0, abs=0.1) and pick.f2_hz == pytest.approx(60.0, abs=0.1)


def test_weak_mode_falls_to_nearest_harmonic() -> None:
    """30 % rule: a mode far weaker than the strongest peak is taken as filtered out."""
    x = _window((23.1, 68.0), mode_gains=(1.0, 0.03), seed=3)
    pick = _analyse(x, 2000.0, 20.0, (_around(23.1), _around(68.0)))
    assert abs(pick.f1_hz - 23.1) < 0.5
    assert pick.f2_hz == pytest.approx(60.0)  # the harmonic nearest (47.6, 88.4)
    assert "below_30_percent" in pick.rules and "nearest_harmonic_f2" in pick.rules
    assert pick.chosen_by == ("peak", "nearest_harmonic")
    assert pick.amplitudes[1] < pick.threshold_amplitude


def test_mode_on_a_harmonic_is_filtered_and_replaced() -> None:
    x = _window((23.1, 60.2), seed=4)  # mode 2 sits in the 60 Hz notch
    pick = _analyse(x, 2000.0, 20.0, (_around(23.1), _around(60.2)))
    assert abs(pick.f1_hz - 23.1) < 0.5
    assert pick.f2_hz == pytest.approx(60.0)
    assert "nearest_harmonic_f2" in pick.rules


def test_rotation_stopped_does_not_hang(monkeypatch: pytest.MonkeyPatch) -> None:
    """Mesh 0.15 Hz: a grid too dense to notch. None of its ~1,000 harmonics is designed or
    run as a notch, and the pick allocates a few copies of the window at most."""
    x = _window((23.1, 68.0), rpm=0.1, seed=5)
    with notch_work(monkeypatch) as work:
        pick, peak_bytes = peak_allocation_bytes(
            lambda: _analyse(x, 2000.0, 0.1, (_around(23.1), _around(68.0)))
        )
    assert work.designed == 0 and work.section_samples == 0
    assert peak_bytes <= 10 * 2.5 * x.nbytes
    assert abs(pick.f1_hz - 23.1) < 0.5 and abs(pick.f2_hz - 68.0) < 0.5
    weak = _window((23.1, 68.0), mode_gains=(1.0, 0.02), rpm=0.1, seed=5)
    pick = _analyse(weak, 2000.0, 0.1, (_around(23.1), _around(68.0)))
    assert "no_harmonic_available" in pick.rules and pick.chosen_by[1] == "best_candidate"
    assert 0.7 * 68.0 <= pick.f2_hz <= 1.3 * 68.0


def test_dropout_window_does_not_crash() -> None:
    x = _window((23.1, 68.0), seed=6)
    x[10_000:12_000, 0] = np.nan
    x[::53, 1] = np.nan
    pick = _analyse(x, 2000.0, 20.0, (_around(23.1), _around(68.0)))
    assert abs(pick.f1_hz - 23.1) < 0.5 and abs(pick.f2_hz - 68.0) < 0.5


# Rule tests on hand-made spectra ----------------------------------------------------------

FREQ = np.arange(0.0, 200.0 + 1e-9, 0.25)


def _lorentz(*peaks: tuple[float, float], width: float = 0.4) -> np.ndarray:
    amp = np.full_like(FREQ, 1e-3)
    for f, a in peaks:
        amp += a / np.sqrt(1 + ((FREQ - f) / width) ** 2)
    return amp


def test_clean_peaks_sub_bin_accuracy() -> None:
    pick = pick_natural_frequencies(
        FREQ, _lorentz((23.1, 1.0), (68.0, 0.8)), ((15, 30), (50, 85)), [30.0, 60.0, 90.0]
    )
    assert pick.f1_hz == pytest.approx(23.1, abs=0.05) and pick.f2_hz == pytest.approx(
        68.0, abs=0.05
    )
    assert pick.rules == ("peak_f1", "peak_f2") and pick.modes[0].trigger == ""


def test_below_threshold_uses_nearest_harmonic() -> None:
    pick = pick_natural_frequencies(
        FREQ, _lorentz((23.1, 1.0), (68.0, 0.2)), ((15, 30), (50, 85)), [30.0, 60.0, 90.0]
    )
    assert pick.f2_hz == 60.0 and pick.modes[1].trigger == "below_30_percent"
    assert pick.modes[1].candidate_hz == pytest.approx(68.0, abs=0.05)
    assert pick.rules == ("below_30_percent", "peak_f1", "nearest_harmonic_f2")
    # The threshold is a parameter: at 10 % the same peak is genuine.
    assert pick_natural_frequencies(
        FREQ,
        _lorentz((23.1, 1.0), (68.0, 0.2)),
        ((15, 30), (50, 85)),
        [60.0],
        threshold_fraction=0.1,
    ).f2_hz == pytest.approx(68.0, abs=0.05)


def test_range_without_a_peak_is_not_distinct() -> None:
    pick = pick_natural_frequencies(
        FREQ, _lorentz((23.1, 1.0)), ((15, 30), (50, 85)), [30.0, 60.0, 90.0]
    )
    assert "no_distinct_peaks" in pick.rules and pick.f2_hz == 60.0
    assert pick.modes[1].trigger == "no_distinct_peaks"


def test_overlapping_ranges_same_peak() -> None:
    pick = pick_natural_frequencies(FREQ, _lorentz((25.0, 1.0)), ((15, 35), (20, 45)), [30.0, 60.0])
    assert pick.f1_hz == pytest.approx(25.0, abs=0.05) and pick.f2_hz == 30.0
    assert "no_distinct_peaks" in pick.rules and pick.chosen_by == ("peak", "nearest_harmonic")


def test_overlapping_ranges_two_peaks_are_ordered() -> None:
    amp = _lorentz((35.0, 1.0), (25.0, 0.8), (50.0, 0.4))
    pick = pick_natural_frequencies(FREQ, amp, ((15, 40), (20, 45)), [])
    assert (pick.f1_hz, pick.f2_hz) == pytest.approx((25.0, 35.0), abs=0.05)
    assert pick.rules == ("peak_f1", "peak_f2")


def test_no_harmonic_keeps_weak_candidate_or_nan() -> None:
    pick = pick_natural_frequencies(
        FREQ, _lorentz((23.1, 1.0), (68.0, 0.1)), ((15, 30), (50, 85)), []
    )
    assert pick.f2_hz == pytest.approx(68.0, abs=0.05)
    assert pick.rules[-2:] == ("no_harmonic_available", "best_candidate_f2")
    empty = pick_natural_frequencies(FREQ, _lorentz((23.1, 1.0)), ((15, 30), (50, 85)), [])
    assert np.isnan(empty.f2_hz) and "no_candidate_f2" in empty.rules
    assert empty.chosen_by == ("peak", "none")


def test_reordering_keeps_f1_below_f2() -> None:
    amp = _lorentz((45.0, 0.1), (55.0, 1.0))  # mode 1 weak → harmonic 66 above mode 2
    pick = pick_natural_frequencies(FREQ, amp, ((40, 70), (50, 100)), [66.0])
    assert pick.f1_hz == pytest.approx(55.0, abs=0.05) and pick.f2_hz == 66.0
    assert pick.rules[-1] == "reordered"


def test_dense_harmonics_are_ignored() -> None:
    pick = pick_natural_frequencies(
        FREQ, _lorentz((23.1, 1.0), (68.0, 0.1)), ((15, 30), (50, 85)), np.arange(1, 2000) * 0.15
    )
    assert "dense_harmonics_ignored" in pick.rules
    assert pick.f2_hz == pytest.approx(68.0, abs=0.05)


def test_notch_shoulder_is_not_a_peak() -> None:
    amp = _lorentz((23.1, 1.0), (59.0, 0.6), (61.0, 0.6))  # a notched mode's two shoulders
    pick = pick_natural_frequencies(FREQ, amp, ((15, 30), (50, 85)), [30.0, 60.0, 90.0])
    assert pick.f2_hz == 60.0 and "notch_shoulder" in pick.rules


def test_two_dimensional_amplitude_is_combined() -> None:
    amp = np.column_stack([_lorentz((23.1, 1.0)), 50 * _lorentz((68.0, 1.0))])
    pick = pick_natural_frequencies(FREQ, amp, ((15, 30), (50, 85)), [])
    assert pick.f1_hz == pytest.approx(23.1, abs=0.05) and pick.f2_hz == pytest.approx(
        68.0, abs=0.05
    )


def test_bad_inputs_are_named() -> None:
    with pytest.raises(InputError):
        pick_natural_frequencies(FREQ, FREQ[:-1], ((15, 30), (50, 85)))
    with pytest.raises(InputError):
        pick_natural_frequencies(FREQ, FREQ, ((30, 15), (50, 85)))
    with pytest.raises(InputError):
        pick_natural_frequencies(FREQ[::-1], FREQ, ((15, 30), (50, 85)))
    with pytest.raises(InputError):
        pick_natural_frequencies(FREQ, FREQ, ((15, 30), (50, 85)), threshold_fraction=2.0)


_RANGE = st.tuples(st.floats(1.0, 150.0), st.floats(0.5, 60.0)).map(lambda r: (r[0], r[0] + r[1]))


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), r1=_RANGE, r2=_RANGE, n_harm=st.integers(0, 400))
def test_never_crashes_and_orders(
    seed: int, r1: tuple[float, float], r2: tuple[float, float], n_harm: int
) -> None:
    rng = np.random.default_rng(seed)
    amp = rng.random(FREQ.size) * rng.choice([0.0, 1.0])  # noise, or an all-zero spectrum
    harmonics = np.sort(rng.uniform(0, 250, n_harm))
    pick = pick_natural_frequencies(FREQ, amp, (r1, r2), harmonics)
    assert len(pick.modes) == 2 and all(isinstance(r, str) for r in pick.rules)
    if np.isfinite(pick.f1_hz) and np.isfinite(pick.f2_hz):
        assert pick.f1_hz <= pick.f2_hz


def test_first_selection_takes_the_lowest_pair_above_the_threshold() -> None:
    """A long, deeply embedded auger: the third mode is stronger at the sensor than the
    second; ``selection="first"`` keeps the second (the models' observed modes)."""
    from augerviz.signals.peaks import pick_natural_frequencies

    f = np.arange(0.0, 300.0, 0.25)
    amp = np.full(f.size, 0.01)
    for centre, height in ((70.0, 1.0), (101.0, 0.35), (136.0, 0.8)):
        amp += height * np.exp(-0.5 * ((f - centre) / 0.4) ** 2)
    ranges = ((50.0, 90.0), (80.0, 200.0))
    strongest = pick_natural_frequencies(f, amp, ranges, min_separation_hz=5.0)
    first = pick_natural_frequencies(f, amp, ranges, min_separation_hz=5.0, selection="first")
    assert strongest.f2_hz == pytest.approx(136.0, abs=0.3)
    assert first.f1_hz == pytest.approx(70.0, abs=0.3)
    assert first.f2_hz == pytest.approx(101.0, abs=0.3)
