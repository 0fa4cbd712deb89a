"""The mode animation as a skinned mesh (pure numpy, no viser): the geometry and the mode
shape go to the browser once, each frame only a bone pose.

A frame of the animation is the tube turned by the spin angle ``θ`` about its axis, then
moved laterally along ``x`` by ``a · u(z)`` (:func:`augerviz.explorer.mesh.deform`): ``u`` is
the max-normalised mode shape, ``a = amplitude · sin(phase)``. Every frame is the *same*
shape times a number, so the shape can live in the skin weights and the number in a bone.

Each tube segment is a skinned mesh with two bones, both bound at the identity:

- bone 0, the *rest* bone, never moves, weight ``1 − u(z)``;
- bone 1, the *mode* bone, translated by ``a · R_z(−θ) x̂``, weight ``u(z)``.

The segments hang under one frame turned by ``R_z(θ)`` (the spin: one small message). Linear
blend skinning (three.js ``skinning_vertex``: ``v' = Σ_k w_k M_k v`` with
``M_k = bone_k · boneInverse_k``, here the bind poses are the identity) gives, in the tube
frame::

    R_z(θ) · ((1 − u) v + u (v + a R_z(−θ) x̂)) = R_z(θ) v + a u(z) x̂

which is the deformed vertex exactly: the weights sum to 1, so nothing but the lateral
displacement changes, and the displacement at every vertex is ``a`` times its weight.
Normals see ``Σ_k w_k R_k = I`` (the bones only translate): the shading does not change.

``u`` runs from −1 to 1, and weights outside [0, 1] make software WebGL (SwiftShader, as in
headless Chromium) lose its context: what is sent is convex (:func:`convex_weights`),
``w = (u − lo) / (hi − lo)`` with ``lo = min(u, 0)``, ``hi = max(u, 0)``; the mode bone moves
by ``(hi − lo) · a R_z(−θ) x̂`` and the spin frame by ``lo · a x̂``, so the drawn displacement
is ``a (lo + w (hi − lo)) = a u`` still, with one bone pose per segment and one frame pose.

The error of the drawing is therefore the error of the weights against the exact mode:
``|w − u_exact| ≤`` (interpolation of the sampled shape) + (the shape's drift since the
weights were sent: below :data:`REWEIGHT_TOLERANCE`, or below :data:`REWEIGHT_HOLD` for at
most :data:`REWEIGHT_INTERVAL_S`) + (float32 rounding), times ``|a|``: see
:func:`interpolation_error_bound`. Weights only matter in a displaced frame: the scene sends
them with the first one that needs them (Animate off, nothing is sent).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray

__all__ = [
    "REWEIGHT_HOLD",
    "REWEIGHT_INTERVAL_S",
    "REWEIGHT_TOLERANCE",
    "bone_translation",
    "convex_weights",
    "interpolation_error_bound",
    "linear_blend_skinning",
    "mode_weights",
    "needs_reweight",
    "spin_wxyz",
    "weight_drift",
]


#: New skin weights are sent only when the drawn shape moved by more than this fraction of
#: the amplitude (a depth creeping with the telemetry does not re-send the tube each sample).
REWEIGHT_TOLERANCE = 0.0025
#: ... and at most every :data:`REWEIGHT_INTERVAL_S` while the shape stays within this
#: fraction of the drawn one (a drag, a fast replay): the drawing's error stays below it.
REWEIGHT_HOLD = 0.007
REWEIGHT_INTERVAL_S = 0.5

#: Bones of a segment: the rest bone and the mode bone.
N_BONES = 2


def mode_weights(z_of_vertex: ArrayLike, z_m: ArrayLike, shape: ArrayLike) -> FloatArray:
    """Skin weights ``(V, 2)``: ``(1 − u, u)`` with ``u`` the max-normalised mode ``shape``
    sampled at ``z_m`` (m from the head), linearly interpolated at each vertex's model
    coordinate (held at the end values beyond them: the bit moves with the tube end)."""
    u = np.interp(np.asarray(z_of_vertex, float), np.asarray(z_m, float), np.asarray(shape, float))
    return np.stack([1.0 - u, u], axis=1)


def convex_weights(u: ArrayLike) -> tuple[FloatArray, float, float]:
    """Skin weights ``(V, 2)`` in [0, 1] for the mode values ``u`` at the vertices, and the
    range ``(lo, hi)`` they map: ``w = (u − lo) / (hi − lo)``, ``lo = min(u, 0)``,
    ``hi = max(u, 0)`` (see the module doc for the bone and frame poses that undo it)."""
    values = np.asarray(u, float)
    lo, hi = min(float(values.min(initial=0.0)), 0.0), max(float(values.max(initial=0.0)), 0.0)
    span = hi - lo if hi > lo else 1.0
    w = np.clip((values - lo) / span, 0.0, 1.0)
    return np.stack([1.0 - w, w], axis=1), lo, hi


def needs_reweight(
    sent: NDArray[np.floating] | None,
    new: NDArray[np.floating],
    tolerance: float = REWEIGHT_TOLERANCE,
) -> bool:
    """Whether weights ``new`` differ from the ``sent`` ones by more than ``tolerance`` (of the
    amplitude) anywhere, or there are none yet."""
    if sent is None or sent.shape != new.shape:
        return True
    return bool(np.max(np.abs(np.asarray(new, float) - np.asarray(sent, float))) > tolerance)


def weight_drift(sent: NDArray[np.floating], new: NDArray[np.floating]) -> float:
    """Largest change of a vertex's mode weight (fraction of the amplitude)."""
    return float(np.max(np.abs(np.asarray(new, float)[:, 1] - np.asarray(sent, float)[:, 1])))


def bone_translation(displacement_m: float, angle_rad: float) -> FloatArray:
    """The mode bone's translation in the turned segment frame: ``a · R_z(−θ) x̂``, so that
    after the frame's turn ``R_z(θ)`` the displacement is along the tube frame's ``x``."""
    return np.array(
        [displacement_m * math.cos(angle_rad), -displacement_m * math.sin(angle_rad), 0.0]
    )


def spin_wxyz(angle_rad: float) -> FloatArray:
    """Quaternion (w, x, y, z) of the turn ``R_z(θ)`` of the tube about its axis."""
    return np.array([math.cos(0.5 * angle_rad), 0.0, 0.0, math.sin(0.5 * angle_rad)])


def _rotation(wxyz: ArrayLike) -> FloatArray:
    w, x, y, z = np.asarray(wxyz, float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _pose(wxyz: ArrayLike, position: ArrayLike) -> FloatArray:
    m = np.eye(4)
    m[:3, :3] = _rotation(wxyz)
    m[:3, 3] = np.asarray(position, float)
    return m


def linear_blend_skinning(
    vertices: ArrayLike,
    skin_indices: ArrayLike,
    skin_weights: ArrayLike,
    *,
    bind_wxyzs: ArrayLike,
    bind_positions: ArrayLike,
    bone_wxyzs: ArrayLike,
    bone_positions: ArrayLike,
    frame_wxyz: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    frame_position: ArrayLike = (0.0, 0.0, 0.0),
) -> FloatArray:
    """Vertices as three.js skins them, in the parent of the mesh's frame: each bone's matrix
    is ``pose_k · bind_k⁻¹`` (viser binds the bones at their initial poses, in the mesh
    node's frame), a vertex is ``Σ_j w_j M_{i_j} v`` over its four influences
    ``skin_indices`` / ``skin_weights`` ``(V, 4)``, and the node frame turns it by
    ``frame_wxyz`` and moves it by ``frame_position``. A reference for tests: what the
    browser draws from what was sent."""
    v = np.asarray(vertices, float)
    idx = np.asarray(skin_indices, np.int64)
    w = np.asarray(skin_weights, float)
    bones = np.stack(
        [
            _pose(q, p) @ np.linalg.inv(_pose(q0, p0))
            for q, p, q0, p0 in zip(
                np.asarray(bone_wxyzs, float),
                np.asarray(bone_positions, float),
                np.asarray(bind_wxyzs, float),
                np.asarray(bind_positions, float),
                strict=True,
            )
        ]
    )
    homogeneous = np.concatenate([v, np.ones((v.shape[0], 1))], axis=1)
    moved = np.einsum("vkij,vj->vki", bones[idx], homogeneous)  # (V, 4 influences, 4)
    skinned = np.einsum("vk,vki->vi", w, moved)[:, :3]
    positions: FloatArray = skinned @ _rotation(frame_wxyz).T + np.asarray(frame_position, float)
    return positions


def interpolation_error_bound(z_m: ArrayLike, second_derivative: ArrayLike) -> float:
    """Largest error of linear interpolation between the samples ``z_m`` of a shape whose
    second derivative (same normalisation) is sampled densely as ``second_derivative`` at
    ``z_m`` ∪ finer points: ``h² / 8 · max |u''|`` over the widest gap (a uniform bound)."""
    h = float(np.max(np.diff(np.asarray(z_m, float))))
    return h * h / 8.0 * float(np.max(np.abs(np.asarray(second_derivative, float))))
