"""The skinned-mesh animation (augerviz.explorer.skinning): linear blend skinning of the
mode weights and the per-frame bone poses gives the exact mode shape, at every vertex."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from augerviz.explorer.mesh import auger_mesh, deform
from augerviz.explorer.skinning import (
    REWEIGHT_HOLD,
    REWEIGHT_TOLERANCE,
    bone_translation,
    convex_weights,
    interpolation_error_bound,
    linear_blend_skinning,
    mode_weights,
    needs_reweight,
    spin_wxyz,
    weight_drift,
)
from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import mode_set, mode_values
from augerviz.models.roots import natural_alphas

IDENTITY = np.array([[1.0, 0.0, 0.0, 0.0]] * 2)
ORIGIN = np.zeros((2, 3))


def _top4(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Influences as viser sends them for two bones: both, largest last, two zero pads."""
    idx = np.argsort(weights, axis=1)
    top = np.take_along_axis(weights, idx, axis=1)
    pad = np.zeros((weights.shape[0], 2))
    return np.concatenate([idx, pad.astype(np.int64)], 1), np.concatenate([top, pad], 1)


def _exact_shape(state: DrillState, condition: Condition | None, mode: int, z: np.ndarray):
    """The mode shape at ``z`` from the exact solver, max-normalised as the explorer draws
    it (the bit, below the tube end, moves with the end)."""
    modes = mode_set(state, condition, 3, z_m=np.clip(z, 0.0, state.length_m))
    return modes.normalised[mode - 1]


def _skinned(rest, weights, displacement_m: float, angle_rad: float, bind=ORIGIN):
    idx, w = _top4(weights.astype(np.float32).astype(float))
    pose = bind.copy()
    pose[1] = bind[1] + bone_translation(displacement_m, angle_rad)
    return linear_blend_skinning(
        rest,
        idx,
        w,
        bind_wxyzs=IDENTITY,
        bind_positions=bind,
        bone_wxyzs=IDENTITY,
        bone_positions=pose,
        frame_wxyz=spin_wxyz(angle_rad),
    )


CASES = [
    (DrillState(1.0, 0.3), None, 1),
    (DrillState(1.0, 0.3), Condition("jamming", 0.9, 0.9), 2),
    (DrillState(2.5, 1.5, 4.0e6), None, 3),
    (DrillState(4.0, 4.0, 4.0e6), Condition("binding", 0.8, 3.0), 3),
]


@pytest.mark.parametrize(("state", "condition", "mode"), CASES)
def test_skinned_frames_match_the_exact_mode_within_1_percent(state, condition, mode) -> None:
    mesh = auger_mesh(state.length_m)
    rest, z = mesh.rest_vertices, mesh.z_of_vertex
    exact = _exact_shape(state, condition, mode, z)
    sampled = mode_set(state, condition, 3)  # what the session draws from: 201 samples
    weights = mode_weights(z, sampled.z_m, sampled.normalised[mode - 1])
    amplitude = 0.1
    for phase, angle in itertools.product(np.linspace(0, 2 * math.pi, 7), (0.0, 1.0, 4.0)):
        a = amplitude * math.sin(phase)
        drawn = _skinned(rest, weights, a, angle)
        truth = deform(rest, z, a * exact, angle_rad=angle)
        lateral = np.abs(drawn[:, :2] - truth[:, :2]).max()
        assert lateral <= 0.01 * amplitude, (phase, angle, lateral / amplitude)
        assert np.abs(drawn[:, 2] - truth[:, 2]).max() < 1e-6  # only float32 rounding


def test_skinning_reproduces_deform_at_every_vertex() -> None:
    """Same weights as deform's displacement: equal up to float32 weights."""
    mesh = auger_mesh(1.0)
    rest, z = mesh.rest_vertices, mesh.z_of_vertex
    grid = np.linspace(0.0, 1.0, 301)
    weights = mode_weights(z, grid, np.sin(3.0 * grid) * np.exp(-grid))
    shape = weights[:, 1]
    for a, angle in ((0.05, 0.0), (-0.03, 2.0), (0.0, 5.5)):
        drawn = _skinned(rest, weights, a, angle)
        assert np.allclose(drawn, deform(rest, z, a * shape, angle_rad=angle), atol=1e-8)


def test_bones_bound_elsewhere_skin_the_same() -> None:
    """Only pose × bind⁻¹ matters: a bind pose away from the origin changes nothing."""
    mesh = auger_mesh(1.0)
    rest, z = mesh.rest_vertices, mesh.z_of_vertex
    weights = mode_weights(z, [0.0, 1.0], [0.0, 1.0])
    bind = np.array([[0.0, 0.0, -0.5], [0.1, 0.2, -0.3]])
    a = _skinned(rest, weights, 0.04, 1.2)
    b = _skinned(rest, weights, 0.04, 1.2, bind=bind)
    assert np.allclose(a, b, atol=1e-9)


def test_weights_sum_to_one_and_hold_the_shape() -> None:
    z = np.linspace(-0.01, 1.03, 50)
    w = mode_weights(z, [0.0, 0.5, 1.0], [0.0, 1.0, -0.5])
    assert np.allclose(w.sum(axis=1), 1.0)
    assert w[0, 1] == 0.0 and w[-1, 1] == -0.5  # held at the ends (the bit)
    assert w[np.argmin(np.abs(z - 0.5)), 1] == pytest.approx(1.0, abs=0.05)


def test_bone_translation_and_spin_put_the_displacement_along_x() -> None:
    for angle in (0.0, 0.7, 3.0, -2.0):
        q = spin_wxyz(angle)
        assert np.linalg.norm(q) == pytest.approx(1.0)
        # Rotating the bone's translation by the spin gives a · x̂.
        w, z = q[0], q[3]
        rot = np.array([[1 - 2 * z * z, -2 * w * z], [2 * w * z, 1 - 2 * z * z]])
        moved = rot @ bone_translation(0.02, angle)[:2]
        assert np.allclose(moved, [0.02, 0.0], atol=1e-15)


def test_needs_reweight_only_beyond_the_tolerance() -> None:
    w = np.zeros((10, 2))
    assert needs_reweight(None, w)
    assert not needs_reweight(w, w + 0.5 * REWEIGHT_TOLERANCE)
    assert needs_reweight(w, w + 2.0 * REWEIGHT_TOLERANCE)
    assert needs_reweight(w, np.zeros((11, 2)))
    moved = w.copy()
    moved[3, 1] = 0.004
    assert weight_drift(w, moved) == pytest.approx(0.004)


@pytest.mark.parametrize(("state", "condition", "mode"), CASES)
def test_the_error_bound_holds_and_leaves_room_for_the_tolerance(state, condition, mode) -> None:
    """Interpolating 201 samples: error ≤ h²/8 · max|U''| (computed from the exact solver's
    second derivative), and bound + the re-send hold + float32 ≤ 1 % of the amplitude."""
    sampled = mode_set(state, condition, 3)
    fine = np.linspace(0.0, state.length_m, 4001)
    batch = state_batch(state, condition or Condition())
    alphas = natural_alphas(batch, 3)[0]
    raw = mode_values(batch, alphas, fine, derivatives=2)[mode - 1]
    peak = np.abs(raw[0]).max()
    bound = interpolation_error_bound(sampled.z_m, raw[2] / peak)
    exact = raw[0] / peak * np.sign(raw[0][np.argmax(np.abs(raw[0]))])
    interp = np.interp(fine, sampled.z_m, sampled.normalised[mode - 1])
    error = np.abs(interp - exact).max()
    assert error <= bound + 2e-3  # + the peak found on an 801-point grid
    assert bound + REWEIGHT_HOLD + 1e-6 < 0.01


def test_convex_weights_stay_in_zero_one_and_draw_the_same_displacement() -> None:
    """Weights outside [0, 1] lose software WebGL's context: what is sent is convex, and the
    mode bone scaled by (hi − lo) with the frame moved by lo · a gives a · u back."""
    u = np.sin(np.linspace(0.0, 7.0, 400)) * np.linspace(1.0, 0.2, 400)
    weights, lo, hi = convex_weights(u)
    assert weights.min() >= 0.0 and weights.max() <= 1.0
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    a, angle = 0.03, 0.7
    rest = np.column_stack([np.cos(u), np.sin(u), -np.linspace(0, 1, u.size)])
    idx = np.tile([0, 1, 0, 0], (u.size, 1))
    w = np.column_stack([weights, np.zeros((u.size, 2))])
    pose = np.zeros((2, 3))
    pose[1] = (hi - lo) * bone_translation(a, angle)
    drawn = linear_blend_skinning(
        rest,
        idx,
        w,
        bind_wxyzs=np.tile([1.0, 0, 0, 0], (2, 1)),
        bind_positions=np.zeros((2, 3)),
        bone_wxyzs=np.tile([1.0, 0, 0, 0], (2, 1)),
        bone_positions=pose,
        frame_wxyz=spin_wxyz(angle),
        frame_position=(lo * a, 0.0, 0.0),
    )
    np.testing.assert_allclose(drawn, deform(rest, rest[:, 2], a * u, angle_rad=angle), atol=1e-12)
    positive, lo2, hi2 = convex_weights(np.linspace(0.0, 1.0, 5))
    assert (lo2, hi2) == (0.0, 1.0)
    np.testing.assert_allclose(positive[:, 1], np.linspace(0.0, 1.0, 5))
