"""The animation frame's fast path: poses sent through viser's own scene-message queue.

viser's pose setters validate and compare every value (``np.allclose``, ~25 µs a call);
queueing the same message directly costs ~3 µs. :class:`~augerviz.explorer.scene.SessionScene`
poses its frame and the segments' mode bones through these helpers, which fall back to the
public setters when viser's internals are not there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["pose_mode_bones", "set_pose"]


def _fast_path(impl: Any, message: str) -> tuple[Callable[[Any], None], Any] | None:
    """viser's own scene-message queue and message class, for the frame's hot loop: its pose
    setters validate and compare every value (``np.allclose``, ~25 µs a call); queueing the
    same message directly costs ~3 µs (viser 1.x internals; ``None`` when they are not
    there, and the caller uses the public setter)."""
    from viser import _messages

    queue = getattr(getattr(impl, "api", None), "_queue_scene_message", None)
    cls = getattr(_messages, message, None)
    return None if queue is None or cls is None else (queue, cls)


def pose_mode_bones(handles: list[Any], position: NDArray[np.float64]) -> None:
    """Set the mode bone of every segment to ``position`` (and keep the handles' state)."""
    p = (float(position[0]), float(position[1]), float(position[2]))
    fast = _fast_path(handles[0]._impl, "SetBonePositionMessage") if handles else None
    for handle in handles:  # one client's segments: one queue
        bone = handle.bones[1]
        if fast is None:
            bone.position = p
            continue
        bone._impl.position[:] = p
        fast[0](fast[1](bone._impl.name, bone._impl.bone_index, p))


_POSE_MESSAGES = {"wxyz": "SetOrientationMessage", "position": "SetPositionMessage"}


def set_pose(frame: Any, attribute: str, value: ArrayLike) -> None:
    """Set a frame's ``wxyz`` or ``position`` (and keep the handle's state), through
    viser's queue when it is there (see :func:`_fast_path`)."""
    pose = tuple(float(v) for v in np.asarray(value, float))
    fast = _fast_path(frame._impl, _POSE_MESSAGES[attribute])
    if fast is None:
        setattr(frame, attribute, pose)
        return
    getattr(frame._impl, attribute)[:] = pose
    fast[0](fast[1](frame._impl.name, pose))
