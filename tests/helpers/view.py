"""Where points fall in a camera's view (pinhole, world z up)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def vertical_angles_rad(
    position: NDArray[np.float64], look_at: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Each point's angle above (+) or below (−) the view axis, in the camera's vertical plane:
    a point is in view when its magnitude is under half the vertical field of view."""
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - position
    return np.asarray(np.arctan2(rel @ up, rel @ forward))
