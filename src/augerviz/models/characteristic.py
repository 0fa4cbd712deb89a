"""The characteristic matrix ``G(α)`` of a batch of segmented beams: Eq. (2) at the head and
the bit and Eq. (9) at the joints, generalised with springs (see :mod:`augerviz.models.beam`). Its
determinant vanishes at the natural frequencies; its null vectors give the mode shapes."""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.models.beam import BeamBatch
from augerviz.models.transfer import fundamental_matrix

__all__ = ["CharacteristicSystem", "characteristic_determinant", "characteristic_matrix"]


def _weights(k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(K/(1+K), 1/(1+K))``, exact for ``K = ∞``."""
    k = np.asarray(k, dtype=float)
    inf = np.isinf(k)
    kf = np.where(inf, 0.0, k)
    w = np.where(inf, 1.0, kf / (1.0 + kf))
    v = np.where(inf, 0.0, 1.0 / (1.0 + kf))
    return w, v


class CharacteristicSystem:
    """The frequency-independent part of the characteristic matrix ``G(α)`` of a batch.

    Rows of ``G``: two head conditions (Eq. 2 at ``z = 0`` with springs), four per springed
    joint (continuity of ``U`` and ``U'``, spring jumps of ``U''`` and of ``U''' + pU'``;
    Eq. 9 generalised), two tip conditions (Eq. 2 at ``z = L``). Unknowns: the state
    ``(U, U', U'', U''')`` at the start of each block.
    """

    def __init__(self, batch: BeamBatch) -> None:
        nd = batch._nondim()
        self.batch = batch
        self.p, self.D, self.mu, self.x = nd["p"], nd["D"], nd["mu"], nd["x"]
        self.breaks = batch.breaks()
        n_seg = batch.n_segments
        bsz = batch.size
        self.n_blocks = len(self.breaks) + 1

        w, v = _weights(nd["Kh"])
        wb, vb = _weights(nd["Bh"])
        head = np.zeros((bsz, 2, 4))
        head[:, 0, 0] = w
        head[:, 0, 1] = v * self.p[:, 0]
        head[:, 0, 3] = v
        head[:, 1, 1] = -wb
        head[:, 1, 2] = vb
        self.head = head

        w, v = _weights(nd["Kt"])
        wb, vb = _weights(nd["Bt"])
        tip = np.zeros((bsz, 2, 4))
        tip[:, 0, 0] = w
        tip[:, 0, 1] = -v * self.p[:, -1]
        tip[:, 0, 3] = -v
        tip[:, 1, 1] = -wb
        tip[:, 1, 2] = -vb
        self.tip = tip

        # Plain joint, Eq. (9): U, U', U'' continuous and U''' + pU' continuous.
        plain = np.zeros((bsz, max(n_seg - 1, 0), 4, 4)) + np.eye(4)
        if n_seg > 1:
            plain[:, :, 3, 1] = self.p[:, :-1] - self.p[:, 1:]
        self.plain = plain
        self.plain_is_identity = np.all(plain[:, :, 3, 1] == 0, axis=0)

        self.left: list[FloatArray] = []
        self.right: list[FloatArray] = []
        for j in self.breaks:
            w, v = _weights(nd["Kj"][:, j])
            wb, vb = _weights(nd["Bj"][:, j])
            rl = np.zeros((bsz, 4, 4))
            rl[:, 0, 0] = -1.0
            rl[:, 1, 1] = -1.0
            rl[:, 2, 1] = -wb
            rl[:, 2, 2] = -vb
            rl[:, 3, 0] = w
            rl[:, 3, 1] = -v * self.p[:, j]
            rl[:, 3, 3] = -v
            rr = np.zeros((bsz, 4, 4))
            rr[:, 0, 0] = 1.0
            rr[:, 1, 1] = 1.0
            rr[:, 2, 2] = vb
            rr[:, 3, 1] = v * self.p[:, j + 1]
            rr[:, 3, 3] = v
            self.left.append(rl)
            self.right.append(rr)

    def block_segments(self) -> list[range]:
        """Segment indices of each block."""
        edges = [-1, *self.breaks, self.batch.n_segments - 1]
        return [range(a + 1, b + 1) for a, b in itertools.pairwise(edges)]

    def matrix(
        self, alpha: ArrayLike, rows: NDArray[np.intp] | None = None
    ) -> tuple[FloatArray, list[list[FloatArray]]]:
        """``G(α)`` of shape ``(b, N, 4k, 4k)`` for batch rows ``rows`` (all by default) and
        ``α`` of shape ``(N,)`` or ``(b, N)``; plus each block's cumulative transfer matrices
        (state at the end of each of its segments from the block's start state)."""
        sel = slice(None) if rows is None else rows
        p, D, mu, x = self.p[sel], self.D[sel], self.mu[sel], self.x[sel]
        alpha = np.asarray(alpha, dtype=float)
        if alpha.ndim == 1:
            alpha = np.broadcast_to(alpha, (p.shape[0], alpha.shape[0]))
        lam = alpha**4
        bsz, npts = lam.shape
        # Empty segments (Φ = I) are skipped: the nominal model has one in every batch.
        active = np.flatnonzero(np.any(x > 0, axis=0))
        q = D[:, None, active] - mu[:, None, active] * lam[:, :, None]
        phi_active = fundamental_matrix(p[:, None, active], q, x[:, None, active])
        phi: dict[int, FloatArray] = {int(s): phi_active[:, :, i] for i, s in enumerate(active)}
        size = 4 * self.n_blocks
        G = np.zeros((bsz, npts, size, size))
        G[:, :, 0:2, 0:4] = self.head[sel][:, None]
        plain = self.plain[sel]
        transfers: list[list[FloatArray]] = []
        row = 2
        eye = np.broadcast_to(np.eye(4), (bsz, npts, 4, 4))
        for b, segs in enumerate(self.block_segments()):
            T = phi.get(segs[0], eye)
            cumulative = [T]
            for s in segs[1:]:
                J_T = T if self.plain_is_identity[s - 1] else plain[:, None, s - 1] @ T
                T = phi[s] @ J_T if s in phi else J_T
                cumulative.append(T)
            transfers.append(cumulative)
            col = 4 * b
            if b < len(self.breaks):
                G[:, :, row : row + 4, col : col + 4] = self.left[b][sel][:, None] @ T
                G[:, :, row : row + 4, col + 4 : col + 8] = self.right[b][sel][:, None]
                row += 4
            else:
                G[:, :, row : row + 2, col : col + 4] = self.tip[sel][:, None] @ T
        return G, transfers

    def determinant(self, alpha: ArrayLike, rows: NDArray[np.intp] | None = None) -> FloatArray:
        """``det G(α)``, columns scaled to keep it in range (the zeros do not move)."""
        G, _ = self.matrix(alpha, rows)
        # Column 2-norms: positive and smooth in α, so the zeros survive and the minima of
        # |det| that the root scan searches for hidden pairs are not made by the scaling
        # (a max-abs scaling would be only piecewise smooth).
        scale = np.sqrt(np.einsum("...ij,...ij->...j", G, G))[..., None, :]
        det: FloatArray = np.linalg.det(G / np.where(scale > 0, scale, 1.0))
        return det


def characteristic_matrix(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """The characteristic matrix ``G(α)``, shape ``(B, N, 4k, 4k)``."""
    return CharacteristicSystem(batch).matrix(alpha)[0]


def characteristic_determinant(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """``det G(α)``, shape ``(B, N)``; zero exactly at the natural frequencies."""
    return CharacteristicSystem(batch).determinant(alpha)
