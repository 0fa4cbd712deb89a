"""Segment transfer matrices: they solve the ODE, on every branch and across μα⁴ = D."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.models.transfer import fundamental_matrix


@pytest.mark.parametrize("p", [0.0, 1.3, -2.0])
@pytest.mark.parametrize("q", [-400.0, -1.0, 0.0, 1e-9, 0.4225, 50.0])
def test_fundamental_matrix_solves_the_ode(p: float, q: float) -> None:
    """Φ(0) = I and Φ' = AΦ with the companion matrix of U'''' + pU'' + qU = 0,
    including the coincident-root case q = p²/4 (0.4225 for p = 1.3)."""
    x = np.linspace(0.0, 1.0, 41)
    phi = fundamental_matrix(p, q, x)
    np.testing.assert_allclose(phi[0], np.eye(4), atol=1e-14)
    A = np.zeros((4, 4))
    A[0, 1] = A[1, 2] = A[2, 3] = 1.0
    A[3, 0], A[3, 2] = -q, -p
    h = 1e-6
    dphi = (fundamental_matrix(p, q, x[1:-1] + h) - fundamental_matrix(p, q, x[1:-1] - h)) / (2 * h)
    scale = np.max(np.abs(phi)) + 1.0
    np.testing.assert_allclose(dphi, A @ phi[1:-1], atol=2e-6 * scale)


def test_alpha4_equal_d_boundary_is_continuous() -> None:
    """Across μα⁴ = D the impulse solution switches branch; Φ must not jump or blow up."""
    qs = np.array([-1e-7, -1e-12, 0.0, 1e-12, 1e-7])
    phi = fundamental_matrix(0.0, qs, 0.7)
    assert np.all(np.isfinite(phi))
    np.testing.assert_allclose(phi, np.broadcast_to(phi[2], phi.shape), rtol=0, atol=1e-6)
