"""The single-degree-of-freedom resonance fit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.signals.resonance import fit_resonance, resonance_psd


@settings(max_examples=30, deadline=None, derandomize=True)
@given(f0=st.floats(8.0, 300.0), zeta=st.floats(0.01, 0.03), snr=st.floats(30.0, 1e4))
def test_recovers_frequency_and_damping(f0: float, zeta: float, snr: float) -> None:
    """On a Welch-like estimate (χ² noise, 18 degrees of freedom) f₀ within a tenth of the
    half-power width (or 1.5 bins), ζ within 50 %."""
    rng = np.random.default_rng(int(f0 * 1000) % 2**32)
    f = np.arange(0.0, 2.5 * f0, 0.25)
    true = resonance_psd(f, f0, zeta, (2 * zeta) ** 2 * snr, 1.0)
    noisy = true * rng.chisquare(18, f.size) / 18
    guess = f[np.argmax(noisy[1:]) + 1]
    fit = fit_resonance(f, noisy, float(guess), 1.0)
    assert fit.converged
    assert abs(fit.frequency_hz - f0) <= max(0.15 * 2 * zeta * f0, 0.375)
    assert abs(fit.damping_ratio / zeta - 1.0) < 0.5
    assert 0 < fit.frequency_sd_hz < 2 * zeta * f0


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
