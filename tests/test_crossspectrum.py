"""Cross-spectral matrix and its first singular value (FDD)."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.signals.crossspectrum import cross_spectrum


def test_first_singular_value_sees_a_shared_mode_above_noise() -> None:
    rng = np.random.default_rng(0)
    rate, n = 1000.0, 20000
    t = np.arange(n) / rate
    tone = np.sin(2 * np.pi * 40.0 * t)
    x = np.column_stack([tone * 1.0, tone * 0.3]) + 0.5 * rng.standard_normal((n, 2))
    x[:, 1] *= 100.0  # a channel with a far higher gain does not dominate
    cs = cross_spectrum(x, rate, band_hz=(1.0, 400.0))
    assert cs.singular_values.shape == (cs.frequency_hz.size, 2)
    assert np.all(cs.singular_values[:, 0] >= cs.singular_values[:, 1])
    assert cs.frequency_hz[np.argmax(cs.first)] == pytest.approx(40.0, abs=0.25)
    assert cs.resolution_hz == pytest.approx(0.25)


def test_one_channel_and_bad_input() -> None:
    x = np.random.default_rng(1).standard_normal(4000)
    cs = cross_spectrum(x, 1000.0)
    assert cs.singular_values.shape[1] == 1 and np.all(cs.first >= 0)
    with pytest.raises(InputError, match="NaN"):
        cross_spectrum(np.full((100, 2), np.nan), 1000.0)
