"""The camera frames the whole rig — bit, tube, head and mast top — for every auger length and
depth the explorer takes (pinhole projection of the rig's extremes into the view)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.explorer.camera import (
    DEFAULT_FOV_RAD,
    FILL,
    camera_framing,
    needs_reframing,
    rig_extent_m,
)
from helpers.view import vertical_angles_rad


@settings(max_examples=200, deadline=None)
@given(
    length=st.floats(1.0, 4.0),
    depth_share=st.floats(0.0, 1.0),
    fov_deg=st.floats(40.0, 90.0),
)
def test_the_whole_rig_is_in_view(length: float, depth_share: float, fov_deg: float) -> None:
    depth = length * depth_share
    fov = math.radians(fov_deg)
    position, look_at = camera_framing(length, depth, fov)
    bottom, top = rig_extent_m(length, depth)
    # The rig's extremes: the bit, the mast's top bar (its rails stand 0.1 m behind the bore).
    points = np.array([[0.0, 0.0, bottom], [0.0, 0.1, top], [-0.15, 0.1, top], [0.15, 0.1, top]])
    angles = vertical_angles_rad(position, look_at, points)
    assert np.all(np.abs(angles) <= 0.5 * fov), (angles, fov)
    # ... and it fills the view, not a speck in it.
    assert angles.max() - angles.min() >= 0.6 * FILL * fov


def test_the_start_up_view_shows_the_mast_top() -> None:
    """The default 1 m auger 0.3 m deep: the mast top was cut off by the old fixed view."""
    position, look_at = camera_framing(1.0, 0.3)
    _, top = rig_extent_m(1.0, 0.3)
    (angle,) = vertical_angles_rad(position, look_at, np.array([[0.0, 0.1, top]]))
    assert angle < 0.5 * DEFAULT_FOV_RAD


@pytest.mark.parametrize(
    ("framed", "now", "again"),
    [
        (None, (1.0, 0.3), True),
        ((1.0, 0.3), (1.0, 0.31), False),
        ((1.0, 0.3), (2.0, 0.3), True),
        ((3.75, 2.72), (3.75, 0.1), True),  # the 3.75 m auger pulled up: its tube rose
    ],
)
def test_the_camera_frames_again_when_the_rig_moves(
    framed: tuple[float, float] | None, now: tuple[float, float], again: bool
) -> None:
    assert needs_reframing(framed, *now) is again
