"""Drill-agnostic signatures: dimensionless, so a drill's level does not matter."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from augerviz.diagnostics.signatures import (
    catch_ratio,
    dip_ratio,
    fluctuation,
    mse_ratio,
    opening_catch,
    rotation_collapsed,
    specific_energy_pa,
)


@given(st.floats(0.1, 1e3))
def test_signatures_do_not_depend_on_the_drills_level(scale: float) -> None:
    """The same drilling at any torque scale reads alike."""
    recent = [10.0, 10.4, 9.8, 10.1, 9.9]
    assert catch_ratio(16.0 * scale, [v * scale for v in recent]) == pytest.approx(
        catch_ratio(16.0, recent)
    )
    assert fluctuation([v * scale for v in recent]) == pytest.approx(fluctuation(recent))
    assert dip_ratio(8.0 * scale, [v * scale for v in recent]) == pytest.approx(
        dip_ratio(8.0, recent)
    )


def test_a_catch_is_measured_from_the_floor_between_catches() -> None:
    # Between catches the torque returns to 10: a 16 N·m sample is a 60 % catch even when
    # most recent samples were catches too.
    assert catch_ratio(16.0, [10.0, 17.0, 10.0, 18.0, 16.0]) == pytest.approx(0.6)
    assert catch_ratio(16.0, [10.0, 17.0]) == pytest.approx(0.6)
    # One low noise sample is not the level between catches: the next ordinary sample
    # over it is no catch.
    assert catch_ratio(10.2, [10.0, 9.9, 8.5, 10.1]) == pytest.approx(0.3 / 9.9)
    assert catch_ratio(math.nan, [10.0, 11.0]) == 0.0
    assert catch_ratio(16.0, [10.0]) == 0.0  # no history


def test_a_step_is_not_a_fluctuation() -> None:
    """The rate of penetration recovering after a fault moves one difference, not the
    median of them; a choking's jumps move them all."""
    step = fluctuation([0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
    jumping = fluctuation([0.2, 0.5, 0.2, 0.5, 0.2, 0.5])
    assert step == 0.0 and jumping > 0.5


def test_rotation_collapse_needs_the_torque_up() -> None:
    assert rotation_collapsed(3.0, 12.0, [20.0, 20.5, 19.8], [10.0, 10.2, 9.9], 0.6)
    assert not rotation_collapsed(3.0, 5.0, [20.0, 20.5, 19.8], [10.0, 10.2, 9.9], 0.6)
    assert not rotation_collapsed(15.0, 12.0, [20.0, 20.5, 19.8], [10.0, 10.2, 9.9], 0.6)


def test_specific_energy_is_teales() -> None:
    """Teale (1965): MSE = F/A + 2π N T / (A · ROP). 500 N, 10 N·m, 30 rpm, 1 mm/s, 40 mm."""
    area = math.pi * 0.04**2 / 4
    expected = 500 / area + 2 * math.pi * 0.5 * 10 / (area * 1e-3)
    assert specific_energy_pa(500.0, 10.0, 30.0, 1.0, 0.04) == pytest.approx(expected)
    assert math.isnan(specific_energy_pa(500.0, 10.0, 30.0, 0.0, 0.04))
    # Its ratio to the baseline's needs no bit area: the rock took 4× the energy per volume.
    assert mse_ratio(20.0, 30.0, 0.5, (10.0, 30.0, 1.0)) == pytest.approx(4.0)


def test_an_opening_catch_is_read_against_the_samples_after_it() -> None:
    """The first samples stand over the floor the later ones give: a catch; level ones do
    not."""
    assert opening_catch([10.0, 5.1], [5.0, 5.2]) == pytest.approx(1.0)
    assert opening_catch([5.1, 4.9], [5.0, 5.2]) == pytest.approx(0.02)
    assert opening_catch([], [5.0, 5.0]) == 0.0
