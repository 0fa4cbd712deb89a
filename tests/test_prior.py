"""The ranked condition prior of the first two observed modes."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import observed_modes
from augerviz.signals.analysis import search_ranges_hz
from augerviz.signals.prior import ModePrior, mode_prior


def test_nominal_ranges_are_informative_and_contain_nominal() -> None:
    """1 m auger at the surface: the envelope's f2 range is 89–518 Hz and overlaps f1's; the
    nominal ranges are disjoint, narrow and hold the nominal modes."""
    prior = mode_prior(1.0, 0.0, 0.25)
    (a1, b1), (a2, b2) = prior.nominal_ranges_hz
    (_lo1, hi1), (lo2, hi2) = search_ranges_hz(1.0, 0.0, 0.25)
    assert lo2 < hi1 and b1 < a2
    assert (b2 - a2) < 0.1 * (hi2 - lo2)
    seen = observed_modes(state_batch(DrillState(1.0, 0.0), Condition()), 0.25).observed_hz[0]
    assert a1 <= seen[0] <= b1 and a2 <= seen[1] <= b2
    ranked = list(prior.condition_ranges_hz())
    assert ranked[0] == "nominal" and len(ranked) == 7


def test_density_ranks_nominal_over_implausible() -> None:
    prior = mode_prior(2.0, 0.45, 0.3)
    seen = observed_modes(state_batch(DrillState(2.0, 0.45), Condition()), 0.3).observed_hz[0]
    good = prior.log_density(np.array([seen[0]]), np.array([seen[1]]))[0]
    odd = prior.log_density(np.array([seen[0]]), np.array([3.0 * seen[1]]))[0]
    unseen = prior.log_density(np.array([seen[0]]), np.array([np.nan]))[0]
    assert good > odd and good > unseen
    assert prior.most_likely_condition(seen[0], seen[1]) in ("nominal", "corkscrewing")


def _two_rows(modes_hz: np.ndarray) -> ModePrior:
    """Row A sees (10, 30) and has a third mode at 80 Hz; row B sees (30, 60) above a buried
    10 Hz mode. Equal weights."""
    return ModePrior(
        conditions=("a", "b"),
        weights=np.array([0.475, 0.475]),
        f1_hz=np.array([10.0, 30.0]),
        f2_hz=np.array([30.0, 60.0]),
        envelope_hz=((5.0, 40.0), (20.0, 90.0)),
        modes_hz=modes_hz,
    )


def test_pair_density_without_explaining_is_the_pair_density() -> None:
    prior = mode_prior(2.0, 0.45, 0.3)
    peaks = np.array([20.0, 27.0, 80.0, 140.0])
    grid = prior.log_pair_density(peaks, np.array([2.0, 1.0, 3.0, 0.5]), 0.0)
    cand = np.append(peaks, np.nan)
    a, b = np.meshgrid(cand, cand, indexing="ij")
    assert np.allclose(grid, prior.log_density(a, b))


def test_the_condition_that_explains_every_peak_wins() -> None:
    """Peaks at 10, 30 and 60 Hz, all strong: only row B accounts for all three (its 10 Hz
    mode is buried: a small peak, not a seen mode), so the explaining term lifts (30, 60)
    over (10, 30) by the strong 60 Hz peak that row A leaves unexplained."""
    prior = _two_rows(np.array([[10.0, 30.0, 80.0], [10.0, 30.0, 60.0]]))
    peaks = np.array([10.0, 30.0, 60.0])
    strong = np.full(3, np.log(100.0))
    grid = prior.log_pair_density(peaks, strong, 0.5)
    flat = prior.log_pair_density(peaks, strong, 0.0)
    lift_b, lift_a = grid[1, 2] - flat[1, 2], grid[0, 1] - flat[0, 1]
    assert lift_b > lift_a + 0.5 * np.log(100.0) - 0.1
    assert grid[1, 2] > grid[0, 1]
    # A pair is never worse for explaining more: B's score does not depend on A's modes.
    other = _two_rows(np.array([[10.0, 30.0, 60.0], [10.0, 30.0, 60.0]]))
    assert other.log_pair_density(peaks, strong, 0.5)[0, 1] > grid[0, 1]


def _nominal_pair_and_model(
    length_m: float, depth_m: float, sensor_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The prior's nominal κD × 1 pair at this depth, and the pair the model sees there."""
    prior = mode_prior(length_m, depth_m, sensor_m)
    nominal = np.flatnonzero(np.array(prior.conditions) == "nominal")
    middle = nominal[nominal.size // 2]  # κD × 1.0
    state = DrillState(length_m, depth_m)
    exact = observed_modes(state_batch(state, Condition()), sensor_m).observed_hz[0]
    return np.array([prior.f1_hz[middle], prior.f2_hz[middle]]), exact


def test_prior_follows_the_model_between_depth_nodes() -> None:
    """A window 1 cm deep on a 1 m auger: nominal f1 is 18.4 Hz, not the free tip's 9 Hz that a
    5 cm depth grid gave; at any depth the nominal rows sit within 0.5 % of the model solved
    there, and what they see is what the model sees."""
    rng = np.random.default_rng(4)
    for length, depth in [(1.0, 0.01), (1.5, 0.013)] + [
        (float(rng.choice([1.0, 2.0, 3.75])), float(rng.uniform(0.0, 0.6))) for _ in range(4)
    ]:
        got, exact = _nominal_pair_and_model(length, depth, 0.25)
        assert np.allclose(got, exact, rtol=0.005), (length, depth)
    shallow = mode_prior(1.0, 0.01, 0.25)
    assert abs(shallow.f1_hz[np.array(shallow.conditions) == "nominal"][8] - 18.4) < 0.3


@pytest.mark.parametrize(
    ("length_m", "depth_m", "sensor_m"),
    [(3.0, 2.0862, 0.2), (3.0, 2.1136, 0.3), (3.75, 0.8806, 0.2), (3.75, 2.7164, 0.3)],
)
def test_what_the_laser_sees_between_nodes_is_read_at_the_depth(
    length_m: float, depth_m: float, sensor_m: float
) -> None:
    """Depths where a mode crosses the 0.3 threshold between two nodes 5 cm apart: the
    nominal κD × 1 row sees the pair the model sees at the exact depth (the nearer node's
    choice, used before, gave another second mode on the 3 m auger, and the 11.5 Hz buried
    mode as f1 on the 3.75 m one at 0.88 m)."""
    got, exact = _nominal_pair_and_model(length_m, depth_m, sensor_m)
    assert np.allclose(got, exact, rtol=0.005)


def test_prior_at_a_node_is_the_node_and_is_cached() -> None:
    assert mode_prior(1.0, 0.05, 0.25) is mode_prior(1.0, 0.0502, 0.25)  # to the millimetre
    between = mode_prior(1.0, 0.056, 0.25)
    assert between is mode_prior(1.0, 0.056, 0.25)
    assert between.observability.shape == between.modes_hz.shape
