"""The depth nodes the models are solved on, and interpolation between them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from augerviz.models.depth_nodes import (
    DEPTH_NODE_MAX_STEP_M,
    between_nodes,
    depth_bracket,
    depth_nodes_mm,
)
from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import observed_modes


def test_nodes_are_fine_at_the_surface_and_five_cm_apart_deeper() -> None:
    nodes = np.array(depth_nodes_mm())
    steps = np.diff(nodes)
    assert nodes[0] == 0 and np.all(steps > 0)
    assert steps[0] <= 2 and steps.max() == round(DEPTH_NODE_MAX_STEP_M * 1000)
    assert np.all(np.diff(steps) >= 0)  # never finer deeper down
    assert 25 <= np.count_nonzero(nodes <= 1000) <= 40


@given(st.floats(min_value=-1.0, max_value=200.0, allow_nan=False))
def test_bracket_holds_the_depth(depth_m: float) -> None:
    lo, hi, t = depth_bracket(depth_m)
    assert lo < hi and 0.0 <= t <= 1.0
    clipped = min(max(depth_m * 1000.0, 0.0), float(depth_nodes_mm()[-1]))
    assert abs((1 - t) * lo + t * hi - clipped) < 1e-6 * max(1.0, clipped)


def test_the_first_centimetres_move_the_first_mode_most() -> None:
    """Why the nodes are fine at the surface: on a 1 m auger the first mode doubles in the
    first centimetre, and interpolating between nodes stays within 0.5 % of the model."""

    def f1(depth_m: float) -> float:
        batch = state_batch(DrillState(1.0, depth_m), Condition())
        return float(observed_modes(batch, 0.25).observed_hz[0, 0])

    assert f1(0.01) > 1.9 * f1(0.0)
    for depth in (0.003, 0.012, 0.06, 0.16):
        lo, hi, t = depth_bracket(depth)
        between = (1 - t) * f1(lo / 1000) + t * f1(hi / 1000)
        assert abs(between / f1(depth) - 1.0) < 0.005


def test_an_augers_length_is_its_last_node() -> None:
    """A 1 m auger cannot sink below 1 m: the node above 998 mm is 1000 mm, not 1048 mm, and
    a deeper reading is taken at the bottom; a bottom on a node is that node alone."""
    assert depth_bracket(0.999, 1.0) == (998, 1000, 0.5)
    assert depth_bracket(1.2, 1.0) == (998, 1000, 1.0)
    assert depth_bracket(0.05, 0.05) == (50, 50, 0.0)


def test_between_nodes_blends_and_keeps_what_one_node_lacks() -> None:
    lower = np.array([10.0, np.nan, 30.0, np.nan])
    upper = np.array([20.0, 5.0, np.nan, np.nan])
    got = between_nodes(lower, upper, 0.25)
    assert got[0] == pytest.approx(12.5)
    assert got[1] == 5.0 and got[2] == 30.0  # the solver missed the mode at one node
    assert np.isnan(got[3])
    assert np.array_equal(between_nodes(lower, upper, 0.0)[[0, 2]], lower[[0, 2]])
