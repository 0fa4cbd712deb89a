"""The learnt baseline of the nominal picks: a change of a few per cent inside the model's band
is flagged once the drill's own scatter is known, a drill that scatters widely learns so, and
what was learnt is dropped when the mode seen moves or a change lasts."""

from __future__ import annotations

import numpy as np

from augerviz.diagnostics.anomaly import SignalAssessment, assess_window
from augerviz.diagnostics.persistence import PersistenceFilter
from augerviz.diagnostics.pick_baseline import PickBaseline
from augerviz.models.tube import PAPER_KD_N_PER_M2

#: A 2 m auger 0.59 m deep, the LDV 0.18 m from the surface: nominal (31.9, 83.5) Hz at the
#: calibrated κD; a binding of severity 0.54 near the bit moves f2 to 91.7 Hz, which a soil
#: 40 % stiffer would also explain (its nominal pair: 33.7, 90.4 Hz).
STATE = {"depth_m": 0.59, "length_m": 2.0, "sensor_position_m": 0.18}


def _window(f1_hz: float, f2_hz: float, **state: float) -> SignalAssessment:
    where = STATE | state
    a = assess_window(f1_hz, f2_hz, kd_n_per_m2=PAPER_KD_N_PER_M2, **where)  # type: ignore[arg-type]
    assert a is not None
    return a


def _nominal(rng: np.random.Generator, n: int, scatter: float) -> list[SignalAssessment]:
    return [
        _window(
            31.8 * (1 + scatter * rng.standard_normal()),
            83.0 * (1 + scatter * rng.standard_normal()),
        )
        for _ in range(n)
    ]


def test_a_binding_inside_the_band_is_flagged_against_the_learnt_picks() -> None:
    """Picks that agree to 0.5 % for four windows, then the binding's (31.95, 91.6) Hz: the
    model's band explains them by a stiffer soil (band and κD filters under 0.5), the learnt
    picks do not."""
    f = PersistenceFilter()
    for a in _nominal(np.random.default_rng(3), 4, 0.005):
        assert f.observe(a) < 0.5
    assert f.baseline.established
    flagged = [f.observe(_window(31.95, 91.6)) for _ in range(2)]
    assert max(flagged) >= 0.5
    assert f.band_probability < 0.5 and f.jump_probability < 0.5  # the model alone misses it


def test_a_widely_scattering_drill_learns_a_wide_spread() -> None:
    """Nominal picks that scatter 3.5 % from window to window: the learnt spread is as wide,
    and the baseline adds no false alarm to the model's own."""
    for seed in range(3):
        windows = _nominal(np.random.default_rng(seed), 100, 0.035)
        f = PersistenceFilter()
        g = PersistenceFilter(baseline=PickBaseline(established_windows=10**9))
        alarms = sum(f.observe(a) >= 0.5 for a in windows)
        alone = sum(g.observe(a) >= 0.5 for a in windows)
        assert alarms <= alone
        assert np.all(f.baseline.sigma() > 0.025)


def test_nominal_windows_stay_nominal() -> None:
    rng = np.random.default_rng(11)
    f = PersistenceFilter()
    probabilities = [f.observe(a) for a in _nominal(rng, 40, 0.006)]
    assert max(probabilities) < 0.5


def test_a_jump_of_the_nominal_curve_forgets_the_baseline() -> None:
    """Another auger length (a segment added): the residual of the old modes says nothing."""
    b = PickBaseline()
    f = PersistenceFilter(baseline=b)
    for a in _nominal(np.random.default_rng(2), 4, 0.005):
        f.observe(a)
    assert b.established
    f.observe(_window(20.0, 60.0, length_m=2.5))
    assert not b.established
    assert np.isnan(f.baseline_probability)


def test_a_lasting_change_the_model_calls_nominal_becomes_the_new_baseline() -> None:
    """A binding present from the start is learnt; when it ends, the return to the nominal
    pair disagrees with the baseline, and after ``relearn_windows`` windows it is learnt
    again: the alarm does not last."""
    f = PersistenceFilter()
    for _ in range(4):
        f.observe(_window(31.95, 91.6))
    assert f.baseline.established
    probabilities = [f.observe(_window(31.8, 83.0)) for _ in range(12)]
    assert probabilities[-1] < 0.5
    assert sum(p >= 0.5 for p in probabilities) <= f.baseline.relearn_windows


def test_a_fault_the_model_calls_nominal_is_not_learnt_before_the_baseline_is_established() -> None:
    b = PickBaseline()
    f = PersistenceFilter(baseline=b)
    f.observe(_window(31.8, 83.0))
    f.observe(_window(31.7, 83.3))
    f.observe(_window(31.95, 91.6))  # 10 % off the two windows learnt: not learnt
    assert b.count == 2
