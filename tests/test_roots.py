"""The compiled root scan: the NumPy determinant value for value, and no lost modes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.models import _roots
from augerviz.models.characteristic import characteristic_determinant
from augerviz.models.faults import (
    CONDITIONS,
    Condition,
    DrillState,
    batch_frequencies_hz,
    beam_batch,
    natural_frequencies_hz,
    state_batch,
)
from augerviz.models.roots import Scan, compiled_determinant, mode_count, natural_alphas, scan_roots
from helpers.beam_fixtures import HARD_CASES, random_beams
from helpers.fe_reference import fe_from_batch


@settings(max_examples=80, deadline=None)
@given(
    condition=st.sampled_from(CONDITIONS),
    length=st.floats(0.5, 4.0),
    depth_fraction=st.floats(0.0, 1.0),
    severity=st.floats(0.0, 1.0),
    location_fraction=st.floats(0.0, 1.0),
    alpha=st.floats(0.05, 30.0),
)
def test_compiled_determinant_is_the_numpy_one(
    *,
    condition: str,
    length: float,
    depth_fraction: float,
    severity: float,
    location_fraction: float,
    alpha: float,
) -> None:
    depth = depth_fraction * length
    location = length - location_fraction * depth
    batch = beam_batch(length, depth, condition, severity, location)
    compiled = compiled_determinant(batch, [alpha])
    numpy = characteristic_determinant(batch, [alpha])[0]
    # Columns are scaled to unit norm, so |det| ≤ 1 (Hadamard) and 1e-9 is rounding.
    np.testing.assert_allclose(compiled, numpy, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("case", HARD_CASES, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_close_pairs_of_modes_are_all_found(case: tuple) -> None:
    fault, length, depth, severity, location, kd = case
    state = DrillState(length, depth, kd_n_per_m2=kd)
    condition = Condition(fault, severity, location)
    exact = natural_frequencies_hz(state, condition)
    fe = fe_from_batch(state_batch(state, condition)).frequencies_hz(300, 3)
    np.testing.assert_allclose(exact, fe, rtol=1e-5)


def test_a_pair_inside_one_scan_step_is_found_by_the_dip_search() -> None:
    """Roots 0.035 apart in α, scanned in fixed steps of 0.16 from the foundation resonance
    α₀ (a band of one point): det G has the same sign at the grid points either side of the
    pair, so only the search of the dip in |det G| between them can find both."""
    batch = state_batch(DrillState(1.51, 0.87), Condition("jamming", 0.99, 0.89))
    fine = natural_alphas(batch, 3, step=0.01, max_step=0.01, band_step=0.02)
    assert fine[0, 1] - fine[0, 0] < 0.04
    a0 = float(batch.nondimensional()[0, 4]) ** 0.25  # D of the embedded segment
    grid = a0 + 0.16 * np.arange(6)
    left = grid[grid < fine[0, 0]].max()
    right = grid[grid > fine[0, 1]].min()
    assert right - left < 0.17  # no grid point between the two roots
    values = compiled_determinant(batch, [left, right])
    assert np.sign(values[0]) == np.sign(values[1])
    coarse = scan_roots(batch, 3, Scan(step=0.16, max_step=0.16, band_step=100.0))
    assert coarse.rescans == 0  # found by the scan itself, not by the count's rescan
    np.testing.assert_allclose(coarse.alphas, fine, rtol=1e-9)


def test_random_sets_of_every_condition_match_finite_elements() -> None:
    rng = np.random.default_rng(2026)
    n = 4 * len(CONDITIONS)
    length = rng.uniform(0.5, 4.0, n)
    depth = rng.uniform(0.0, 1.0, n) * length
    location = length - rng.uniform(0.0, 1.0, n) * depth
    condition = np.repeat(CONDITIONS, 4)
    batch = beam_batch(length, depth, condition, rng.uniform(0.0, 1.0, n), location)
    exact = batch_frequencies_hz(batch, 3)
    for i in range(n):
        fe = fe_from_batch(batch, i).frequencies_hz(300, 3)
        np.testing.assert_allclose(exact[i], fe, rtol=2e-4, err_msg=f"{condition[i]} row {i}")


def test_root_finder_rejects_malformed_input() -> None:
    batch = state_batch(DrillState(1.0, 0.3), Condition())
    rows = batch.nondimensional()
    with pytest.raises(ValueError, match="n_modes"):
        natural_alphas(batch, 0)
    with pytest.raises(ValueError, match="out"):
        _roots.natural_alphas(rows, 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, np.empty((1, 2)))
    with pytest.raises(ValueError, match="whole number of rows"):
        _roots.natural_alphas(rows[:, :-1], 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, np.empty(3))
    with pytest.raises(ValueError, match="positive"):
        _roots.natural_alphas(rows, 3, 3, -0.16, 0.32, 0.4, 40.0, 1e-10, np.empty((1, 3)))
    bad = rows.copy()
    bad[0, 1] = np.nan
    out = np.zeros((1, 3))
    _roots.natural_alphas(bad, 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, out)
    assert np.isnan(out).all()


def test_roots_past_alpha_max_are_nan() -> None:
    batch = state_batch(DrillState(1.0, 0.3), Condition())
    alphas = natural_alphas(batch, 3, alpha_max=3.5)
    assert np.isfinite(alphas[0, 0]) and np.isnan(alphas[0, 1:]).all()


def test_mode_count_is_the_number_of_roots_below() -> None:
    """The Wittrick–Williams count (no scan) against a fine scan, all seven conditions."""
    n = 300
    batch = random_beams(n, seed=4)
    rng = np.random.default_rng(5)
    fine = natural_alphas(batch, 8, step=0.01, max_step=0.01, band_step=0.02)
    checked = 0
    for i in range(n):
        probes = rng.uniform(0.05, fine[i, -1], 6)
        probes = probes[np.min(np.abs(probes[:, None] / fine[i] - 1.0), axis=1) > 1e-6]
        count = mode_count(batch.take([i]), probes)
        known = np.isfinite(count)
        np.testing.assert_array_equal(count[known], np.searchsorted(fine[i], probes[known]))
        checked += int(known.sum())
    assert checked > 0.95 * 6 * n


def test_the_count_sends_a_coarse_scan_back_until_it_has_every_root() -> None:
    """Steps of 2 and a band of 5 miss the jam's close pair; the count notices and the scan
    is repeated finer."""
    batch = state_batch(DrillState(1.51, 0.87), Condition("jamming", 0.99, 0.89))
    fine = natural_alphas(batch, 3, step=0.01, max_step=0.01, band_step=0.02)
    coarse = scan_roots(batch, 3, Scan(step=2.0, max_step=2.0, band_step=5.0))
    assert coarse.rescans >= 1
    np.testing.assert_allclose(coarse.alphas, fine, rtol=1e-9)
    assert scan_roots(batch, 3).rescans == 0


def test_the_count_does_not_guess_on_a_sliver_of_a_segment() -> None:
    """A segment of 1e-5 L makes the stiffness matrix too ill-conditioned: nan, not a number."""
    batch = beam_batch(0.9212, 0.9211834, "hard_material", 0.75, kd_n_per_m2=0.95e6)
    assert np.isnan(mode_count(batch, [5.0])).all()
    assert np.isfinite(natural_alphas(batch, 3)).all()


def test_a_load_beyond_buckling_is_seen_as_unstable_modes() -> None:
    """A free-standing 4 m auger under 20 kN of compression has buckled (one mode with
    ω² < 0, two at 50 kN); 5 kN and the fault model's own loads are stable."""
    from augerviz.models.roots import unstable_modes

    loads = [500.0, 5_000.0, 20_000.0, 50_000.0]
    batch = beam_batch(4.0, 0.0, "hard_material", 1.0, axial_load_n=np.array(loads))
    np.testing.assert_array_equal(unstable_modes(batch), [0, 0, 1, 2])
    assert not unstable_modes(beam_batch(2.0, 0.5, "corkscrewing", 1.0)).any()  # tension
