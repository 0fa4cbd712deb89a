"""The camera of the explorer's scene: a view that shows the whole tube, for any auger.

:func:`camera_framing` keeps the direction of the app's initial view (``ExplorerApp.start``)
and scales its distance to the auger length and depth.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["camera_framing"]

#: The app's initial camera (``ExplorerApp.start``), which frames the default 1 m auger 0.3 m
#: deep; :func:`camera_framing` keeps its direction and scales it to other augers.
_VIEW_POSITION = np.array([-1.3, -1.7, 0.75])
_VIEW_LOOK_AT = np.array([0.0, 0.0, 0.05])


def camera_framing(length_m: float, depth_m: float) -> tuple[NDArray[np.float64], ...]:
    """``(position, look_at)`` of a camera that shows the whole tube, from the drill head
    (``L − depth`` above ground) to the bit (``depth`` below): the initial view's direction,
    looking at the tube's middle, its distance growing with the length beyond the 1 m auger
    the initial view was chosen for (the tube then fills about 70 % of the view's height)."""
    shift = np.array([0.0, 0.0, (length_m - 1.0) / 2.0 - (depth_m - 0.3)])
    look_at = _VIEW_LOOK_AT + shift
    scale = max(1.0, (length_m + 0.1) / 1.95)
    return look_at + scale * (_VIEW_POSITION - _VIEW_LOOK_AT), look_at
