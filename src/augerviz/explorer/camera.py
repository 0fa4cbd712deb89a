"""The camera of the explorer's scene: a view that shows the whole rig, for any auger.

:func:`camera_framing` keeps one viewing direction (from the front left, a little above) and
places the camera so that everything drawn fits the view's height: the bit at ``depth`` below
the ground, the tube, the head, and the mast top (:func:`rig_extent_m`), with a margin. The
app starts with the framing of its default drill; a session frames again when the auger
length changes or the depth moves the rig by a tenth of its height (:func:`needs_reframing`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from augerviz.explorer.rig import MAST_TOP_ABOVE_LENGTH_M

__all__ = [
    "DEFAULT_FOV_RAD",
    "FILL",
    "camera_framing",
    "needs_reframing",
    "rig_extent_m",
]

#: viser's default vertical field of view (the browser reports its own; this is used before).
DEFAULT_FOV_RAD = math.radians(75.0)
#: Share of the view's height the rig takes.
FILL = 0.8
#: The viewing direction (camera minus target): front left, about 15° above the horizon.
_DIRECTION = np.array([-1.3, -1.7, 0.6]) / np.linalg.norm([-1.3, -1.7, 0.6])


def rig_extent_m(length_m: float, depth_m: float) -> tuple[float, float]:
    """``(bottom, top)`` heights (m, ground at 0) of what the scene draws: the bit at
    ``-depth``, the mast's top bar above the highest head position (``length`` + the head +
    the clearance of :func:`~augerviz.explorer.rig.mast_piece`)."""
    return -float(depth_m), float(length_m) + MAST_TOP_ABOVE_LENGTH_M


def camera_framing(
    length_m: float, depth_m: float, fov_rad: float = DEFAULT_FOV_RAD
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(position, look_at)`` of a camera that shows the whole rig (:func:`rig_extent_m`)
    in :data:`FILL` of a vertical field of view ``fov_rad``, looking at its middle: the
    distance is ``(height / 2) / (FILL · tan(fov / 2))``, lengthened by the view's tilt (the
    rig's top and bottom are nearer and farther than its middle)."""
    bottom, top = rig_extent_m(length_m, depth_m)
    half = 0.5 * (top - bottom)
    look_at = np.array([0.0, 0.0, 0.5 * (top + bottom)])
    tilt = math.asin(float(_DIRECTION[2]))
    distance = half * math.cos(tilt) / (FILL * math.tan(0.5 * fov_rad)) + half * math.sin(tilt)
    return look_at + max(distance, 0.5) * _DIRECTION, look_at


def needs_reframing(
    framed: tuple[float, float] | None, length_m: float, depth_m: float, share: float = 0.1
) -> bool:
    """True if the rig framed for ``framed = (length, depth)`` is not the one drawn now: another
    length, or a depth that has moved the rig by more than ``share`` of its height."""
    if framed is None:
        return True
    length0, depth0 = framed
    height = length_m + MAST_TOP_ABOVE_LENGTH_M + depth_m
    return length0 != length_m or abs(depth_m - depth0) > share * height
