"""Depths at which the models are solved for a drilling run, and interpolation between them.

The first centimetres of soil change the modes most: at the surface the tip is free, and a
few millimetres of embedment already add a lateral spring ``κD · depth`` at the bit. On a 1 m
auger the first mode goes 9.0 → 18.4 → 34.6 Hz at 0 / 1 / 5 cm deep, and 44.8 → 57.3 Hz from
10 to 20 cm; deeper it moves by a few per cent per 5 cm. A uniform 5 cm grid rounds a window
1 cm deep to the free tip, a factor of two in frequency. The nodes here are spaced in
proportion to the depth (20 % of ``depth + 1 cm``, at least 2 mm, at most 5 cm), so that
interpolating linearly between two neighbours stays well inside the models' uncertainty (2 %
of the frequency in the condition prior); about 33 nodes serve the first metre (20 on the
5 cm grid), 5 cm steps beyond 35 cm.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEPTH_NODE_MAX_STEP_M", "between_nodes", "depth_bracket", "depth_nodes_mm"]

#: Above ~35 cm the nodes are this far apart (the former uniform grid).
DEPTH_NODE_MAX_STEP_M = 0.05
_REL_STEP = 0.2
_OFFSET_MM = 10
_MIN_STEP_MM = 2
_LIMIT_MM = 100_000


@functools.cache
def depth_nodes_mm() -> tuple[int, ...]:
    """Every node depth, in whole millimetres, from the surface to 100 m."""
    nodes = [0]
    cap = round(DEPTH_NODE_MAX_STEP_M * 1000)
    while nodes[-1] < _LIMIT_MM:
        d = nodes[-1]
        nodes.append(d + min(cap, max(_MIN_STEP_MM, round(_REL_STEP * (d + _OFFSET_MM)))))
    return tuple(nodes)


def depth_bracket(depth_m: float, bottom_m: float = math.inf) -> tuple[int, int, float]:
    """The nodes around ``depth_m`` (mm, the depth clipped to ``[0, bottom_m]`` and to 100 m)
    and the weight of the upper one, ``t`` in ``[0, 1]``: a quantity at ``depth_m`` is
    ``(1 − t)·q(lo) + t·q(hi)``. ``bottom_m`` (an auger's length: it cannot sink further)
    stands in for the node above it; at the bottom itself ``lo == hi`` and ``t = 0``."""
    nodes = depth_nodes_mm()
    bottom_mm = nodes[-1] if not math.isfinite(bottom_m) else min(nodes[-1], round(bottom_m * 1000))
    depth_mm = min(max(depth_m * 1000.0, 0.0), float(bottom_mm))
    i = min(bisect.bisect_right(nodes, depth_mm), len(nodes) - 1)
    lo, hi = nodes[i - 1], min(nodes[i], bottom_mm)
    if hi <= lo:
        return lo, lo, 0.0
    return lo, hi, (depth_mm - lo) / (hi - lo)


def between_nodes(
    lower: NDArray[np.float64], upper: NDArray[np.float64], t: float
) -> NDArray[np.float64]:
    """``(1 − t)·lower + t·upper`` elementwise (``t`` from :func:`depth_bracket`); where one
    node lacks a value (NaN: a mode the solver missed there) the other node's stands."""
    mixed = (1.0 - t) * lower + t * upper
    return np.where(np.isnan(mixed), np.fmax(lower, upper), mixed)
