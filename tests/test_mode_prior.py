"""The ranked condition prior of the first two observed modes."""

from __future__ import annotations

import numpy as np

from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import observed_modes
from augerviz.signals.analysis import search_ranges_hz
from augerviz.signals.mode_prior import mode_prior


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
