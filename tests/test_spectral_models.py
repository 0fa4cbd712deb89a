"""The second, independent spectral model and its library scenario."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.signals.harmonics import mesh_frequency_hz
from augerviz.simulation.scenarios import LIBRARY
from augerviz.simulation.spectral_models import random_window
from augerviz.simulation.synthesis import SignalSynthesizer


@pytest.mark.parametrize("seed", range(6))
def test_windows_meet_the_specification(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w = random_window(rng, near_harmonic=True)
    assert 1000.0 <= w.sample_rate_hz <= 10000.0 and 1 <= len(w.channel_names) <= 3
    assert w.samples.shape == (round(20 * w.sample_rate_hz), len(w.channel_names))
    assert 0.5 <= w.rotation_speed_rpm <= 60.0 and w.wander_rpm >= 0.2
    assert all(0.01 <= z <= 0.03 for z in w.damping_ratios)
    mesh = mesh_frequency_hz(w.rotation_speed_rpm, w.gear_teeth)
    gaps = [abs(f - mesh * max(1, round(f / mesh))) for f in w.f_true_hz]
    assert min(gaps) <= 1.0 + 1e-9 or w.rotation_speed_rpm in (0.5, 60.0)
    assert w.f_true_hz[0] < w.f_true_hz[1]


def test_peaks_fall_with_frequency() -> None:
    """Displacement-like: the second mode's peak is well below the first's on average."""
    ratios = []
    for seed in range(8):
        w = random_window(np.random.default_rng(100 + seed), near_harmonic=False)
        x = w.samples[:, 0] - w.samples[:, 0].mean()
        spec = np.abs(np.fft.rfft(x)) ** 2
        f = np.fft.rfftfreq(x.size, 1 / w.sample_rate_hz)
        peak = [spec[np.abs(f - fk) < 1.0].max() for fk in w.f_true_hz]
        ratios.append(peak[1] / peak[0])
    assert np.median(ratios) < 0.5


def test_scenario_selects_the_model() -> None:
    sc = LIBRARY["independent_tour"]
    assert sc.spectral_model == "independent" and len(sc.episodes) == 6
    short = replace(sc, duration_s=4.0)
    a = [b.samples for b in SignalSynthesizer(short).blocks()]
    b = [b.samples for b in SignalSynthesizer(replace(short, spectral_model="generator")).blocks()]
    assert a[0].shape == b[0].shape and not np.allclose(a[0], b[0])
    again = [b.samples for b in SignalSynthesizer(short).blocks()]
    assert all(np.array_equal(x, y) for x, y in zip(a, again, strict=True))
    with pytest.raises(InputError, match="spectral_model"):
        replace(sc, spectral_model="fem")
