"""Drilling progress: a rate of penetration under the drilling before a fault is hindered; the
reference learns nominal drilling only after a delay, and never a held fault's."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.diagnostics.progress import ProgressReference, ProgressSettings
from augerviz.errors import InputError


def learnt(rate_mm_s: float = 1.0, noise: float = 0.02, until_s: float = 60.0) -> ProgressReference:
    """A reference fed nominal drilling every 2 s up to ``until_s``."""
    ref = ProgressReference()
    rng = np.random.default_rng(1)
    for t in np.arange(0.0, until_s, 2.0):
        ref.observe(float(t), rate_mm_s * (1 + noise * rng.standard_normal()), True)
    return ref


def test_a_slower_rate_is_hindered_and_the_noise_of_nominal_drilling_is_not() -> None:
    ref = learnt()
    assert ref.established
    assert ref.hindered(0.8)  # a fifth of the progress lost
    assert not ref.hindered(0.95)  # inside the drill's own noise and the 10 % floor
    assert not ref.hindered(1.3)  # faster is no hindrance
    assert not ref.hindered(float("nan"))


def test_the_bar_scales_with_the_drills_own_noise() -> None:
    quiet, noisy = learnt(noise=0.01), learnt(noise=0.12)
    assert quiet.bar_fraction() == pytest.approx(0.1)  # the floor
    assert noisy.bar_fraction() > 0.15
    assert quiet.hindered(0.85) and not noisy.hindered(0.85)


def test_the_reference_scales_with_the_drill() -> None:
    """Rates, not levels: a 0.3 mm/s drill and a 3 mm/s one read alike."""
    slow, fast = learnt(0.3), learnt(3.0)
    assert slow.hindered(0.3 * 0.8) and fast.hindered(3.0 * 0.8)
    assert not slow.hindered(0.3) and not fast.hindered(3.0)


def test_a_sample_joins_only_after_the_delay_and_a_held_fault_discards_the_waiting() -> None:
    """The slower samples of an onset before the fault is held never become the reference."""
    ref = ProgressReference()
    for t in range(0, 40, 2):
        ref.observe(float(t), 1.0, True)
    assert ref.established
    # An onset: five slow samples read as nominal, then the fault is held.
    for t in range(40, 50, 2):
        ref.observe(float(t), 0.7, True)
    ref.observe(50.0, 0.7, False)
    for t in range(52, 200, 2):
        ref.observe(float(t), 0.7, False)  # held all along: the reference stays
    assert ref.hindered(0.7)
    # Nominal again, at a new rate for good: it joins after the delay.
    for t in range(200, 260, 2):
        ref.observe(float(t), 0.7, True)
    assert not ref.hindered(0.7)


def test_not_established_says_nothing() -> None:
    ref = ProgressReference()
    for t in range(0, 18, 2):
        ref.observe(float(t), 1.0, True)  # all still waiting out the delay
    assert not ref.established and not ref.hindered(0.1)


def test_settings_are_checked() -> None:
    with pytest.raises(InputError):
        ProgressSettings(min_reference_samples=1)
    with pytest.raises(InputError):
        ProgressSettings(min_reference_samples=20, reference_samples=15)
    with pytest.raises(InputError):
        ProgressSettings(min_drop_fraction=0.0)
    with pytest.raises(InputError):
        ProgressSettings(commit_delay_s=-1.0)
    with pytest.raises(InputError):
        ProgressSettings(noise_multiple=float("nan"))


def test_the_drills_own_downward_drift_is_allowed_for() -> None:
    """A drill whose rate falls by 0.001 mm/s each second while the reference is learnt, then
    a held fault freezes it: 100 s after the reference's middle sample, nominal drilling that
    kept drifting (12 % under the frozen median) is not hindered, as it was when the frozen
    median was taken as the drill's rate now; a drop of a third still is. Without the sample's
    time, or on a drill that does not drift, the bar is the noise's (10 %)."""
    ref, flat = ProgressReference(), ProgressReference()
    for t in np.arange(0.0, 60.0, 2.0):
        ref.observe(float(t), 1.0 - 0.001 * float(t), True)
        flat.observe(float(t), 1.0, True)
    ref.observe(60.0, 0.5, False)  # a fault is held: the reference freezes
    mid_s = 24.0  # the samples of 10–38 s joined (20 s late); 24 s is their middle
    now_s = mid_s + 100.0
    median = 1.0 - 0.001 * mid_s
    drifted = median * (1.0 - 0.001 * 100.0 / median) - 0.02
    assert ref.drift_fraction(now_s) == pytest.approx(0.1, rel=0.05)
    assert ref.hindered(drifted)  # against the frozen median alone
    assert not ref.hindered(drifted, now_s)
    assert ref.hindered(0.66 * median, now_s)
    assert flat.drift_fraction(now_s) == 0.0
    assert flat.hindered(0.85, now_s)
