"""The two-state filter over windows: an onset needs evidence, no data carries the state."""

from __future__ import annotations

import pytest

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
