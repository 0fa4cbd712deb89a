"""Exact Euler–Bernoulli solver for a segmented, spring-supported auger tube.

One code path serves all seven drilling conditions. A tube of length ``L`` is a chain of
segments, each with its own Winkler foundation modulus, mass per length and axial compression;
springs (translational + rotational, ``0`` to ``∞``) act at the drill head, at the bit and at
any joint between segments. Within a segment of nondimensional length ``x`` (``η = z/L``)

    U'''' + p U'' + (D − μ α⁴) U = 0,            p = P L²/EI,  D = κ L⁴/EI,  α⁴ = ω² m L⁴/EI

which is Eq. (1) in the free part and Eq. (7) in the embedded part (``p = 0``, ``μ = 1``), and
with ``p ≠ 0`` the axially loaded beam ``EI u'''' + P u'' + …`` of the fault models. Its exact
transfer matrix comes from the impulse solution

    g(x) = [sinh(√s₁ x)/√s₁ − sinh(√s₂ x)/√s₂] / (s₁ − s₂),   s² + p s + (D − μ α⁴) = 0,

a divided difference that is an entire function of ``p`` and ``q = D − μα⁴``. It therefore
covers both ``γ`` branches of Eq. (8) (``α⁴ > D`` and ``α⁴ < D``) with one formula, and the
``α⁴ = D`` boundary (``s₁ = s₂ = 0``) is evaluated by its Taylor series instead of blowing up.

Boundary conditions are those of Eq. (2) generalised to springs ``κ``, ``β``; continuity at a
joint is Eq. (9) plus the spring jumps. Springs enter as weights ``w = K/(1+K)``,
``v = 1/(1+K)`` so that ``K = ∞`` (a fixed connection, jam strength 1) is exact, not a large
number. Segments between springed joints are chained by transfer matrices; each springed joint
opens a new block of four unknowns, so the characteristic matrix is 4 × 4 for the nominal
model and 8 × 8 for a jam. Its determinant is an entire function of ``α⁴``: it changes sign at
every simple natural frequency and has no poles, so a grid scan followed by bracketed
refinement finds the roots in order (:func:`scan_roots`; the scan is compiled, ``_roots.c``,
and also searches the minima of ``|det G|`` for pairs of roots closer than the grid).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz import _roots

__all__ = [
    "DEFAULT_SCAN",
    "BeamBatch",
    "CharacteristicSystem",
    "Scan",
    "characteristic_determinant",
    "characteristic_matrix",
    "compiled_determinant",
    "fundamental_matrix",
    "natural_alphas",
    "omega_scale_rad_per_s",
    "scan_roots",
]

FloatArray = NDArray[np.float64]

#: Roots closer than this (relative) are treated as coincident: the divided differences are
#: then summed as power series, exact to rounding, at the ``α⁴ = D`` boundary.
_COINCIDENT = 1e-4
_SERIES_TERMS = 18
#: Row k of the scale factors of :meth:`BeamBatch.nondimensional` is (L/EI)·L^(k−1).
_POWERS = np.array([-1.0, 0.0, 1.0, 2.0, 3.0])
#: Index of g^(k) in Φ[i, j] (column j is the solution with y(0) = e_j).
_HANKEL = np.array([[i + 3 - j for j in range(4)] for i in range(4)])


@dataclass(frozen=True)
class BeamBatch:
    """``B`` beams sharing one topology of ``S`` segments (joints between them: ``S − 1``).

    Arrays have a leading batch axis. Segment lengths are fractions of ``length_m`` and may be
    zero (a joint then coincides with its neighbour). Spring constants may be ``inf``.
    ``segment_compression_n`` is the axial force, positive in compression (tension negative).
    """

    length_m: FloatArray
    flexural_rigidity_nm2: FloatArray
    mass_per_length_kg_per_m: FloatArray
    segment_fraction: FloatArray
    segment_foundation_n_per_m2: FloatArray
    segment_mass_ratio: FloatArray
    segment_compression_n: FloatArray
    head_translational_n_per_m: FloatArray
    head_rotational_nm_per_rad: FloatArray
    tip_translational_n_per_m: FloatArray
    tip_rotational_nm_per_rad: FloatArray
    joint_translational_n_per_m: FloatArray
    joint_rotational_nm_per_rad: FloatArray

    @classmethod
    def from_arrays(cls, **values: ArrayLike) -> BeamBatch:
        """Broadcast all inputs to a common batch size ``B`` (segments/joints keep their axis)."""
        n_seg = np.shape(values["segment_fraction"])[-1]
        arrays: dict[str, np.ndarray] = {}
        for name in _FIELDS:
            a = np.asarray(values[name], dtype=float)
            if name.startswith("segment_"):
                a = a.reshape(-1, n_seg) if a.ndim else np.full((1, n_seg), a)
            elif name.startswith("joint_"):
                a = a.reshape(-1, n_seg - 1) if a.ndim else np.full((1, n_seg - 1), a)
            else:
                a = a.reshape(-1)
            arrays[name] = a
        size = max(a.shape[0] for a in arrays.values())
        out = {
            name: a if a.shape[0] == size else np.repeat(a, size, axis=0)
            for name, a in arrays.items()
        }
        return cls(**out)

    @property
    def size(self) -> int:
        return int(self.length_m.shape[0])

    @property
    def n_segments(self) -> int:
        return int(self.segment_fraction.shape[1])

    def take(self, index: ArrayLike) -> BeamBatch:
        """A sub-batch (rows ``index``)."""
        idx = np.asarray(index)
        return BeamBatch(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    def nondimensional(self) -> FloatArray:
        """One row per beam of the nondimensional groups (Eq. 5 and Eq. 8 notation)
        ``x[S] D[S] μ[S] p[S] Kh Bh Kt Bt Kj[S−1] Bj[S−1]``, C-contiguous: ``x`` the segment
        fractions, ``D = κL⁴/EI``, ``μ`` the mass ratios, ``p = PL²/EI``, ``K = κL³/EI`` and
        ``B = βL/EI`` for the springs at the head, the tip and each joint. This is what the
        compiled root finder reads."""
        l1 = self.length_m / self.flexural_rigidity_nm2
        powers = l1 * self.length_m ** _POWERS[:, None]  # row k: L^k / EI …
        powers[0] = 1.0  # … but row 0: 1
        physical = np.concatenate(
            [
                self.segment_fraction,
                self.segment_foundation_n_per_m2,
                self.segment_mass_ratio,
                self.segment_compression_n,
                self.head_translational_n_per_m[:, None],
                self.head_rotational_nm_per_rad[:, None],
                self.tip_translational_n_per_m[:, None],
                self.tip_rotational_nm_per_rad[:, None],
                self.joint_translational_n_per_m,
                self.joint_rotational_nm_per_rad,
            ],
            axis=1,
        )
        physical *= powers.T[:, _column_powers(self.n_segments)]
        return physical

    def _nondim(self) -> dict[str, FloatArray]:
        """:meth:`nondimensional`, split by name."""
        s = self.n_segments
        rows = self.nondimensional()
        names = ("x", "D", "mu", "p", "Kh", "Bh", "Kt", "Bt", "Kj", "Bj")
        widths = (s, s, s, s, 1, 1, 1, 1, s - 1, s - 1)
        out: dict[str, FloatArray] = {}
        start = 0
        for name, width in zip(names, widths, strict=True):
            block = rows[:, start : start + width]
            out[name] = block[:, 0] if name in ("Kh", "Bh", "Kt", "Bt") else block
            start += width
        return out

    def breaks(self) -> tuple[int, ...]:
        """Joints that carry a spring anywhere in the batch: each opens a block of unknowns."""
        has = (self.joint_translational_n_per_m != 0) | (self.joint_rotational_nm_per_rad != 0)
        return tuple(int(j) for j in np.flatnonzero(has.any(axis=0)))


_FIELDS = tuple(f.name for f in fields(BeamBatch))


@functools.cache
def _column_powers(n_segments: int) -> NDArray[np.intp]:
    """Row of :data:`_POWERS` for each column of :meth:`BeamBatch.nondimensional`:
    ``x, μ`` none, ``D`` L⁴/EI, ``p`` L²/EI, ``K`` L³/EI, ``B`` L/EI."""
    s, j = n_segments, n_segments - 1
    return np.repeat([0, 4, 0, 2, 3, 1, 3, 1, 3, 1], [s, s, s, s, 1, 1, 1, 1, j, j])


def omega_scale_rad_per_s(batch: BeamBatch) -> FloatArray:
    """``ω = α² · sqrt(EI / (m L⁴))`` (Eq. 4's definition of ``α``)."""
    return np.sqrt(
        batch.flexural_rigidity_nm2 / (batch.mass_per_length_kg_per_m * batch.length_m**4)
    )


def _sinhc(z: FloatArray) -> FloatArray:
    """``sinh(z)/z`` for real ``z``, exact near 0."""
    small = np.abs(z) < 1e-4
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 + z * z / 6.0, np.sinh(zs) / zs)


def _sinc(z: FloatArray) -> FloatArray:
    """``sin(z)/z`` for real ``z``, exact near 0."""
    small = np.abs(z) < 1e-4
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 - z * z / 6.0, np.sin(zs) / zs)


def _real_root_terms(s: FloatArray, x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``sinh(√s x)/√s`` and ``cosh(√s x)`` for a real ``s`` of either sign."""
    r = np.sqrt(np.abs(s))
    pos = s >= 0.0
    rx = r * x
    big = np.where(pos, _sinhc(rx), _sinc(rx)) * x
    return big, np.where(pos, np.cosh(rx), np.cos(rx))


def _impulse_functions(p: FloatArray, q: FloatArray, x: FloatArray) -> FloatArray:
    """``g, g', g'', g'''`` (stacked, shape ``(4, ...)``) of ``U'''' + pU'' + qU = 0`` with
    ``g(0) = g'(0) = g''(0) = 0``, ``g'''(0) = 1``.

    Each is the divided difference ``f[s₁, s₂]`` of ``f(s) = sinh(√s x)/√s``, ``cosh(√s x)``,
    ``s·sinh(√s x)/√s``, ``s·cosh(√s x)`` over the roots of ``s² + ps + q = 0``. Real roots
    give the ``α⁴ > D`` branch of Eq. (8) (``cosh, sinh, cos, sin``); complex-conjugate roots
    the ``α⁴ < D`` branch (products ``cosh·cos`` …); coincident roots (``α⁴ = D``) the series.
    """
    p, q, x = np.broadcast_arrays(p, q, x)
    disc2 = p * p - 4.0 * q
    half = 0.5 * np.sqrt(np.abs(disc2))
    mod = np.sqrt(0.25 * p * p + np.abs(0.25 * disc2))  # max |s_i| (either branch)
    series = 2.0 * half < _COINCIDENT * (1.0 + mod)
    real = (disc2 >= 0.0) & ~series
    cplx = (disc2 < 0.0) & ~series
    out = np.empty((4, *p.shape))
    n_real = int(np.count_nonzero(real))
    if n_real == real.size and not p.any():
        # No axial load, above the foundation resonance: s = ±√(−q), the classical
        # cosh/sinh/cos/sin beam functions of Eq. (4), with r = (−q)^¼ > 0.
        h = half
        r = np.sqrt(h)
        rx = r * x
        sh, ch, sn, cs = np.sinh(rx), np.cosh(rx), np.sin(rx), np.cos(rx)
        out[0] = (sh - sn) / (2.0 * h * r)
        out[1] = (ch - cs) / (2.0 * h)
        out[2] = (sh + sn) / (2.0 * r)
        out[3] = 0.5 * (ch + cs)
        return out
    if n_real:
        # Whole arrays when every element is on this branch (the common case): no gathers.
        sel = slice(None) if n_real == real.size else real
        pr, xr, hr = p[sel], x[sel], half[sel]
        s1, s2 = -0.5 * pr + hr, -0.5 * pr - hr
        S1, C1 = _real_root_terms(s1, xr)
        S2, C2 = _real_root_terms(s2, xr)
        inv = 0.5 / hr
        out[0][sel] = (S1 - S2) * inv
        out[1][sel] = (C1 - C2) * inv
        out[2][sel] = (s1 * S1 - s2 * S2) * inv
        out[3][sel] = (s1 * C1 - s2 * C2) * inv
    n_cplx = int(np.count_nonzero(cplx))
    if n_cplx:
        # s₁ = a + ib, √s₁ = u + iv; f[s₁, s̄₁] = Im f(s₁) / b.
        sel = slice(None) if n_cplx == cplx.size else cplx
        a, b, xc, m = -0.5 * p[sel], half[sel], x[sel], mod[sel]
        u = np.sqrt(0.5 * (m + a))
        v = np.sqrt(np.maximum(0.5 * (m - a), 0.0))
        shu, chu = np.sinh(u * xc), np.cosh(u * xc)
        sv, cv = np.sin(v * xc), np.cos(v * xc)
        out[0][sel] = (u * chu * sv - v * shu * cv) / (m * b)
        out[1][sel] = shu * sv / b
        out[2][sel] = (u * chu * sv + v * shu * cv) / b
        out[3][sel] = (a / b) * shu * sv + chu * cv
    if series.any():
        out[:, series] = _impulse_series(p[series], q[series], x[series])
    return out


def _impulse_series(p: FloatArray, q: FloatArray, x: FloatArray) -> FloatArray:
    """Divided differences by power series: ``f[s₁,s₂] = Σ a_k h_{k−1}`` with the complete
    homogeneous polynomials ``h_k = −p h_{k−1} − q h_{k−2}`` (real recurrence)."""
    radius = float(np.max(np.sqrt(p * p + 4.0 * np.abs(q)) * x * x, initial=0.0))
    n = _SERIES_TERMS + int(3.0 * np.sqrt(radius))
    h_prev = np.zeros_like(p)  # h_{-1}
    h = np.ones_like(p)  # h_0
    # Terms in x^(2k+1)/(2k+1)!, x^(2k)/(2k)!, ... built incrementally.
    g = np.zeros((4, *p.shape))
    t_odd = x.copy()  # x^(2k-1)/(2k-1)! at k=1 → x
    t_even = np.ones_like(x)  # x^(2k-2)/(2k-2)! at k=1 → 1
    for k in range(1, n + 1):
        # a_k of S, C, sS, sC: x^(2k+1)/(2k+1)!, x^(2k)/(2k)!, x^(2k-1)/(2k-1)!, x^(2k-2)/(2k-2)!
        t_even_next = t_odd * x / (2 * k)  # x^(2k)/(2k)!
        t_odd_next = t_even_next * x / (2 * k + 1)  # x^(2k+1)/(2k+1)!
        g[0] += t_odd_next * h
        g[1] += t_even_next * h
        g[2] += t_odd * h
        g[3] += t_even * h
        h_prev, h = h, -p * h - q * h_prev
        t_odd, t_even = t_odd_next, t_even_next
    return g


def fundamental_matrix(p: ArrayLike, q: ArrayLike, x: ArrayLike) -> FloatArray:
    """Transfer matrix ``Φ(x)`` of ``U'''' + pU'' + qU = 0`` for the state ``(U, U', U'', U''')``.

    ``y(x) = Φ(x) y(0)``; shape ``(..., 4, 4)``. Column ``j`` is the solution with
    ``y(0) = e_j``, built from the impulse solution as ``g''' + p g', g'' + p g, g', g``.
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    x = np.asarray(x, dtype=float)
    g0, g1, g2, g3 = _impulse_functions(p, q, x)
    p = np.broadcast_to(p, g0.shape)
    q = np.broadcast_to(q, g0.shape)
    g4 = -p * g2 - q * g0
    g5 = -p * g3 - q * g1
    g6 = -p * g4 - q * g2
    # Φ[i, j] = g^(i+3−j) (+ p g^(i) in column 1, + p g^(i+1) in column 0): a Hankel gather.
    gs = np.stack([g0, g1, g2, g3, g4, g5, g6], axis=-1)
    phi = gs[..., _HANKEL]
    if np.any(p != 0):
        pg = p[..., None] * gs
        phi[..., 1] += pg[..., 0:4]
        phi[..., 0] += pg[..., 1:5]
    return phi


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
        return np.linalg.det(G / np.where(scale > 0, scale, 1.0))


def characteristic_matrix(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """The characteristic matrix ``G(α)``, shape ``(B, N, 4k, 4k)``."""
    return CharacteristicSystem(batch).matrix(alpha)[0]


def characteristic_determinant(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """``det G(α)``, shape ``(B, N)``; zero exactly at the natural frequencies."""
    return CharacteristicSystem(batch).determinant(alpha)


@dataclass(frozen=True)
class Scan:
    """Settings of the root scan of ``det G(α)`` (nondimensional ``α``).

    The uniform grid starts at ``step`` and stretches to at most ``max_step`` where the
    secant through the last two values meets zero far ahead; each foundation resonance gets a
    band uniform in the signed embedded wavenumber ``t = (μα⁴ − D)^¼`` in steps of
    ``band_step``; roots are refined to ``xtol`` (relative above ``α = 1``); roots beyond
    ``alpha_max`` are ``nan``. The defaults lose no mode in 50,000 random sets of all seven
    conditions against a 16× finer scan (``benchmarks/bench_models.py``).
    """

    step: float = 0.16
    max_step: float = 0.32
    band_step: float = 0.4
    alpha_max: float = 40.0
    xtol: float = 1e-10


DEFAULT_SCAN = Scan()


def scan_roots(
    batch: BeamBatch, n_modes: int = 3, scan: Scan = DEFAULT_SCAN
) -> tuple[FloatArray, int]:
    """The first ``n_modes`` roots ``α_n`` of ``det G(α) = 0`` of every beam, ``(B, n_modes)``,
    and the number of determinant evaluations it took.

    Per beam, ``det G`` (the matrix of :class:`CharacteristicSystem`, blocks opened only at
    that beam's own springed joints) is scanned upwards in ``α`` (:class:`Scan`). A sign
    change brackets a root, refined by Brent's method. A local minimum of ``|det G|`` without
    a sign change may hide two roots closer than the grid (a jam splitting the auger into two
    nearly independent parts, or buried modes): it is searched (Brent's minimiser) until the
    determinant changes sign, which brackets both, or the minimum is found to be positive
    (none) or zero to rounding (a double root, reported twice). The scan is sequential per
    beam, so it runs compiled (``_roots.c``, the same equations as this module).
    """
    if n_modes < 1:
        raise ValueError(f"n_modes = {n_modes}: must be ≥ 1")
    out = np.empty((batch.size, n_modes))
    evaluations = _roots.natural_alphas(
        batch.nondimensional(),
        batch.n_segments,
        n_modes,
        scan.step,
        scan.max_step,
        scan.band_step,
        scan.alpha_max,
        scan.xtol,
        out,
    )
    return out, int(evaluations)


def natural_alphas(batch: BeamBatch, n_modes: int = 3, **settings: float) -> FloatArray:
    """The first ``n_modes`` roots ``α_n`` of every beam, ``(B, n_modes)``; ``settings`` are
    fields of :class:`Scan`."""
    return scan_roots(batch, n_modes, Scan(**settings) if settings else DEFAULT_SCAN)[0]


def compiled_determinant(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """``det G(α)`` of a one-beam batch as the compiled root finder sees it (for tests)."""
    if batch.size != 1:
        raise ValueError(f"batch of {batch.size} beams: one beam expected")
    a = np.ascontiguousarray(alpha, dtype=float)
    out = np.empty_like(a)
    _roots.determinant(batch.nondimensional(), batch.n_segments, a, out)
    return out
