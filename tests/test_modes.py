"""Mode shapes: boundary conditions, mass-orthogonality, observability."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.models.characteristic import CharacteristicSystem
from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import mode_set, mode_values, null_vectors
from augerviz.models.roots import natural_alphas
from augerviz.models.tube import DEFAULT_TUBE

EI = DEFAULT_TUBE.flexural_rigidity_nm2


def test_base_model_shapes_satisfy_eq2() -> None:
    state = DrillState(1.0, 0.0)
    batch = state_batch(state, Condition())
    alphas = natural_alphas(batch, 3)[0]
    v = mode_values(batch, alphas, [0.0, 1.0], derivatives=3)  # (mode, order, z)
    for k in range(3):
        u, du, d2u, d3u = v[k, :, 0]
        scale = np.max(np.abs(v[k])) * EI
        assert abs(EI * d3u + state.ks_n_per_m * u) < 1e-8 * scale
        assert abs(EI * d2u - state.bs_nm_per_rad * du) < 1e-8 * scale
        assert abs(v[k, 2, 1]) < 1e-8 * np.max(np.abs(v[k, 2]))
        assert abs(v[k, 3, 1]) < 1e-8 * np.max(np.abs(v[k, 3]))


def test_fixed_jam_has_zero_deflection_and_slope() -> None:
    state = DrillState(1.0, 0.5)
    cond = Condition("jamming", 1.0, 0.8)
    batch = state_batch(state, cond)
    alphas = natural_alphas(batch, 3)[0]
    v = mode_values(batch, alphas, [0.8 - 1e-12, 0.8 + 1e-12], derivatives=1)
    for k in range(3):
        assert np.max(np.abs(v[k])) < 1e-8 * np.max(
            np.abs(mode_values(batch, alphas[k : k + 1], np.linspace(0, 1, 101), 1))
        )


@pytest.mark.parametrize(
    "condition",
    [
        Condition(),
        Condition("choking", 0.8),
        Condition("jamming", 0.6, 1.6),
        Condition("hard_material", 0.7),
        Condition("corkscrewing", 1.0),
    ],
)
def test_shapes_are_mass_orthogonal(condition: Condition) -> None:
    state = DrillState(2.0, 0.7)
    modes = mode_set(state, condition, 3, n_points=4001)
    batch = state_batch(state, condition)
    z = modes.z_m
    mu = np.where(z >= state.surface_m, batch.segment_mass_ratio[0, 1], 1.0)
    m = DEFAULT_TUBE.mass_per_length_kg_per_m * mu
    gram = np.trapezoid(modes.shapes[:, None] * modes.shapes[None] * m, z, axis=-1)
    np.testing.assert_allclose(gram, np.eye(3), atol=2e-3)


def test_buried_modes_are_invisible_above_ground() -> None:
    """3.75 m auger at 2.77 m: a cluster near √(κD/m)/2π ≈ 93.6 Hz, barely seen by the LDV."""
    state = DrillState(3.75, 2.77)
    modes = mode_set(state, Condition(), 5)
    cluster = np.abs(modes.frequencies_hz - 93.6) < 3.0
    assert cluster.sum() >= 2
    obs = modes.observability(0.3)
    assert np.min(obs[cluster]) < 0.1
    assert obs[0] > 0.3


def test_normalised_shapes_peak_at_one() -> None:
    modes = mode_set(DrillState(1.0, 0.2), Condition(), 3)
    np.testing.assert_allclose(np.max(np.abs(modes.normalised), axis=1), 1.0, atol=1e-3)


@pytest.mark.parametrize(
    "condition",
    [Condition(), Condition("binding", 0.8, 1.6), Condition("jamming", 1.0, 1.8)],
)
def test_null_vectors_are_the_svd_null_vectors(condition: Condition) -> None:
    # At the natural frequencies G(α) is singular: the inverse-iteration vector is the SVD's
    # smallest right singular vector (up to sign) and G maps it to rounding level.
    batch = state_batch(DrillState(2.0, 0.8), condition)
    alphas = natural_alphas(batch, 4)
    G, _ = CharacteristicSystem(batch).matrix(alphas)
    v = null_vectors(G)
    reference = np.linalg.svd(G)[2][..., -1, :]
    assert np.allclose(np.linalg.norm(v, axis=-1), 1.0)
    assert np.all(np.abs(np.sum(v * reference, axis=-1)) > 1.0 - 1e-9)
    residual = np.linalg.norm(G @ v[..., None], axis=(-2, -1))
    assert np.all(residual < 1e-8 * np.linalg.norm(G, axis=(-2, -1)))


def test_null_vectors_fall_back_to_the_svd_on_an_exactly_singular_matrix() -> None:
    # A zero row makes LU stop on a zero pivot: the SVD answers instead.
    g = np.diag([3.0, 2.0, 1.0, 0.0])[None]
    v = null_vectors(g)
    assert np.allclose(np.abs(v), [[0.0, 0.0, 0.0, 1.0]])
