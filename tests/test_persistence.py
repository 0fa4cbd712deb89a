"""The filter over windows: an onset needs evidence, no data carries the state, the soil's κD
is tracked (a jump inside the band is an onset, a lasting one a new soil)."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.diagnostics.model_cloud import NOMINAL_KD_POINTS
from augerviz.diagnostics.persistence import PersistenceFilter


def test_weak_evidence_needs_two_windows_strong_evidence_one() -> None:
    f = PersistenceFilter()
    assert f.update(3.0) < 0.5
    assert f.update(3.0) >= 0.5
    g = PersistenceFilter()
    assert g.update(1e4) > 0.99


def test_an_isolated_odd_window_does_not_flag() -> None:
    f = PersistenceFilter()
    for _ in range(10):
        f.update(0.3)
    assert f.update(4.0) < 0.5
    assert f.update(0.3) < 0.2


def test_a_fault_clears_when_the_evidence_turns_nominal() -> None:
    f = PersistenceFilter()
    for _ in range(5):
        f.update(1e3)
    f.update(0.2)
    assert f.update(0.2) < 0.5


def test_no_data_only_predicts() -> None:
    f = PersistenceFilter(probability=0.9)
    expected = f.predict()
    assert f.update(None) == pytest.approx(expected)
    assert f.update(float("nan")) == pytest.approx(f.probability)


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="onset_probability"):
        PersistenceFilter(onset_probability=1.5)


def _peaked(k: int, height: float = 20.0) -> np.ndarray:
    """``e_k`` of picks that single out κD point ``k`` (mean 1: no band evidence)."""
    i = np.arange(NOMINAL_KD_POINTS)
    e = np.exp(-0.5 * ((i - k) / 1.5) ** 2) * height + 1e-3
    return e / e.mean()


def test_equal_kd_likelihoods_reduce_to_the_two_state_filter() -> None:
    f, g = PersistenceFilter(), PersistenceFilter()
    for ratio in (0.3, 4.0, 0.5, 20.0, 0.1):
        q = g.predict()
        expected = q * ratio / (q * ratio + 1 - q)
        assert f.update_window(np.full(NOMINAL_KD_POINTS, 2.0), 2.0 * ratio) == pytest.approx(
            g.update(ratio)
        )
        assert g.probability == pytest.approx(expected)


def test_a_jump_inside_the_band_is_flagged_then_a_lasting_one_let_go() -> None:
    """Eight windows at one κD, then picks at a κD 10 points (≈ 24 %) away: as likely as
    nominal somewhere in the band (``Λ`` averaged = 1), so only the κD track sees the jump —
    flagged in its first window; a shift that lasts is a new soil, let go within three."""
    f = PersistenceFilter()
    for _ in range(8):
        assert f.update_window(_peaked(12), 0.2) < 0.5
    assert int(np.argmax(f.kd_belief)) == 12
    flagged = f.update_window(_peaked(22), 1.0)
    assert f.band_probability < 0.5 <= flagged
    for _ in range(3):
        f.update_window(_peaked(22), 1.0)
    assert f.probability < 0.5
    assert int(np.argmax(f.kd_belief)) == 22


def test_a_slow_walk_of_the_soil_is_followed() -> None:
    f = PersistenceFilter()
    for k in range(5, 36):
        assert f.update_window(_peaked(k), 0.2) < 0.5


def test_the_kd_likelihoods_must_match_the_grid() -> None:
    with pytest.raises(ValueError, match="nominal_likelihoods"):
        PersistenceFilter().update_window(np.ones(3), 1.0)
