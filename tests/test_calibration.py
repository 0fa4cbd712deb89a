"""Calibration reproduces the paper's constants from its data, and the converse."""

from __future__ import annotations

import pytest

from augerviz.models.calibration import calibrate, calibrate_supports
from augerviz.models.closedform import base_frequencies_hz
from augerviz.models.tube import PAPER_BS_NM_PER_RAD, PAPER_KD_N_PER_M2, PAPER_KS_N_PER_M


def test_forward_paper_springs_give_9_and_94_7_hz() -> None:
    f = base_frequencies_hz(PAPER_KS_N_PER_M, PAPER_BS_NM_PER_RAD, 1.0, 2)
    assert f[0] == pytest.approx(9.0, abs=0.05)
    assert f[1] == pytest.approx(94.7, abs=0.05)


def test_inverse_of_the_forward_frequencies_gives_the_paper_springs() -> None:
    f = base_frequencies_hz(PAPER_KS_N_PER_M, PAPER_BS_NM_PER_RAD, 1.0, 2)
    ks, bs = calibrate_supports(float(f[0]), float(f[1]))
    assert ks == pytest.approx(PAPER_KS_N_PER_M, rel=1e-6)
    assert bs == pytest.approx(PAPER_BS_NM_PER_RAD, rel=1e-6)


def test_calibration_from_9_and_95_hz() -> None:
    """The rounded 9 / 95 Hz land 1.3 % above the paper's κs (whose own forward model gives
    94.7 Hz, so the paper's 95 Hz is a rounding): κs within 1.5 %, βs within 1 %."""
    ks, bs = calibrate_supports(9.0, 95.0)
    assert ks == pytest.approx(PAPER_KS_N_PER_M, rel=0.015)
    assert bs == pytest.approx(PAPER_BS_NM_PER_RAD, rel=0.01)
    assert base_frequencies_hz(ks, bs, 1.0, 2) == pytest.approx([9.0, 95.0], rel=1e-8)


def test_foundation_modulus_from_table1() -> None:
    cal = calibrate()
    assert cal.kd_n_per_m2 == pytest.approx(PAPER_KD_N_PER_M2, rel=0.02)
    fitted = [t for t in cal.table1 if t.row.depth_m > 0]
    assert len(fitted) == 8
    for t in fitted:  # each fit reproduces its own row's first mode by construction
        assert t.kd_fit_n_per_m2 > 0
