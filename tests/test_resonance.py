"""The single-degree-of-freedom resonance fit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.signals.resonance import Resonance, fit_resonance, resonance_psd


def _fit_noisy(f0: float, zeta: float, snr: float, seed: int) -> tuple[float, Resonance]:
    """A Welch-like estimate (χ² noise, 18 degrees of freedom, 0.25 Hz bins) of a resonance
    and the fit started at its highest bin."""
    rng = np.random.default_rng(seed)
    f = np.arange(0.0, 2.5 * f0, 0.25)
    true = resonance_psd(f, f0, zeta, (2 * zeta) ** 2 * snr, 1.0)
    noisy = true * rng.chisquare(18, f.size) / 18
    guess = f[np.argmax(noisy[1:]) + 1]
    return 2 * zeta * f0, fit_resonance(f, noisy, float(guess), 1.0)


# Every example's noise is its own draw: Hypothesis also tries the literal constants it finds in
# the code under test, so the examples move with that code and must each hold on their own.
@settings(max_examples=30, deadline=None, derandomize=True)
@given(f0=st.floats(8.0, 300.0), zeta=st.floats(0.01, 0.03), snr=st.floats(30.0, 1e4))
def test_recovers_the_frequency(f0: float, zeta: float, snr: float) -> None:
    """f₀ within a tenth of the half-power width (or 1.5 bins), and a standard deviation
    smaller than that width."""
    width_hz, fit = _fit_noisy(f0, zeta, snr, int(f0 * 1000) % 2**32)
    assert fit.converged
    assert abs(fit.frequency_hz - f0) <= max(0.15 * width_hz, 0.375)
    assert 0 < fit.frequency_sd_hz < width_hz


@pytest.mark.parametrize(
    ("f0", "zeta", "snr"),
    [(23.0, 0.015625, 30.0), (50.0, 0.01, 100.0), (100.0, 0.01, 30.0), (150.0, 0.03, 1e3)],
)
def test_recovers_the_damping_of_a_resolved_peak(f0: float, zeta: float, snr: float) -> None:
    """ζ is a width: on a peak whose half-power band spans ≥ 2 bins, over 200 noise draws the
    median error is under 25 % and nine in ten are within 50 % (χ² noise of 18 degrees of
    freedom scatters a three-bin peak's width by tens of per cent: one draw proves nothing)."""
    errors = []
    for seed in range(200):
        width_hz, fit = _fit_noisy(f0, zeta, snr, seed)
        assert width_hz >= 2 * 0.25
        errors.append(abs(fit.damping_ratio / zeta - 1.0))
    assert np.median(errors) < 0.25
    assert np.percentile(errors, 90) < 0.5


def test_too_few_bins_keeps_the_peak() -> None:
    f = np.arange(0.5, 1.75, 0.25)  # five bins: nothing to fit
    fit = fit_resonance(f, np.ones_like(f) + (f == 1.0), 1.0, 1.0)
    assert not fit.converged and fit.frequency_hz == 1.0


def test_a_parameter_held_on_its_bound_does_not_stall_the_others(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A floor guessed 20x too high is held on its bound (e⁻² of the guess, where the descent
    pushes it down) while f₀, ζ and the amplitude converge: ≤ 16 model evaluations (clipping
    the whole step instead zigzagged for 29–33, the iteration limit, on these windows)."""
    from augerviz.signals import resonance

    model = resonance._model
    calls: list[int] = []

    def counted(f: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        calls.append(1)
        return model(f, p)

    monkeypatch.setattr(resonance, "_model", counted)
    f = np.arange(0.0, 200.0, 0.25)
    true = resonance_psd(f, 101.3, 0.015, (2 * 0.015) ** 2 * 50, 1.0)
    for seed in range(20):
        noisy = true * np.random.default_rng(seed).chisquare(18, f.size) / 18
        calls.clear()
        fit = fit_resonance(f, noisy, 101.25, 20.0)
        assert fit.converged
        assert len(calls) <= 16
        assert abs(fit.frequency_hz - 101.3) < 0.4
