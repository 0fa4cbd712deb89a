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
refinement finds the roots in order.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BeamBatch",
    "CharacteristicSystem",
    "characteristic_determinant",
    "characteristic_matrix",
    "fundamental_matrix",
    "natural_alphas",
    "omega_scale_rad_per_s",
]

FloatArray = NDArray[np.float64]

#: Roots closer than this (relative) are treated as coincident: the divided differences are
#: then summed as power series, exact to rounding, at the ``α⁴ = D`` boundary.
_COINCIDENT = 1e-4
_SERIES_TERMS = 18
#: Scan chunk (grid points per determinant call) and points in each buried-mode band.
_CHUNK = 144
#: Index of g^(k) in Φ[i, j] (column j is the solution with y(0) = e_j).
_HANKEL = np.array([[i + 3 - j for j in range(4)] for i in range(4)])
#: Chebyshev nodes per bracket in the root refinement.
_CHEB_NODES = 12
_ZOOM_POINTS = 96
#: Relative size of the last Chebyshev coefficients below which the interpolant is trusted,
#: and the sub-scan that narrows a bracket where it is not.
_CHEB_TAIL = 1e-9
_SUBSCAN = 16
_BAND_POINTS = 48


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

    # Nondimensional groups (Eq. 5 and Eq. 8 notation).
    def _nondim(self) -> dict[str, FloatArray]:
        ei = self.flexural_rigidity_nm2
        length = self.length_m
        l2 = (length**2 / ei)[:, None]
        return {
            "x": self.segment_fraction,
            "D": self.segment_foundation_n_per_m2 * (length**4 / ei)[:, None],
            "mu": self.segment_mass_ratio,
            "p": self.segment_compression_n * l2,
            "Kh": self.head_translational_n_per_m * length**3 / ei,
            "Bh": self.head_rotational_nm_per_rad * length / ei,
            "Kt": self.tip_translational_n_per_m * length**3 / ei,
            "Bt": self.tip_rotational_nm_per_rad * length / ei,
            "Kj": self.joint_translational_n_per_m * (length**3 / ei)[:, None],
            "Bj": self.joint_rotational_nm_per_rad * (length / ei)[:, None],
        }

    def breaks(self) -> tuple[int, ...]:
        """Joints that carry a spring anywhere in the batch: each opens a block of unknowns."""
        has = (self.joint_translational_n_per_m != 0) | (self.joint_rotational_nm_per_rad != 0)
        return tuple(int(j) for j in np.flatnonzero(has.any(axis=0)))


_FIELDS = tuple(f.name for f in fields(BeamBatch))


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
        # Column 2-norms: positive and smooth in α, so the zeros and the analyticity that the
        # Chebyshev refinement relies on survive (a max-abs scaling would be only piecewise).
        scale = np.sqrt(np.einsum("...ij,...ij->...j", G, G))[..., None, :]
        return np.linalg.det(G / np.where(scale > 0, scale, 1.0))


def characteristic_matrix(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """The characteristic matrix ``G(α)``, shape ``(B, N, 4k, 4k)``."""
    return CharacteristicSystem(batch).matrix(alpha)[0]


def characteristic_determinant(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """``det G(α)``, shape ``(B, N)``; zero exactly at the natural frequencies."""
    return CharacteristicSystem(batch).determinant(alpha)


def _alpha_grid(system: CharacteristicSystem, alpha_max: float, step: float) -> FloatArray:
    """Per-beam scan grid ``(B, N)``: uniform in ``α`` plus a dense band around each segment's
    foundation resonance ``μα⁴ = D``, where buried modes cluster (issue: ≈ 93.6 Hz)."""
    base = np.arange(0.5 * step, alpha_max + step, step)
    with np.errstate(divide="ignore", invalid="ignore"):
        a0 = (system.D / system.mu) ** 0.25  # (B, S)
    used = (system.x > 0) & (system.D > 0) & (a0 < alpha_max)
    # Neighbouring segments on the same soil share one band.
    used[:, 1:] &= a0[:, 1:] != a0[:, :-1]
    band = np.concatenate(
        [np.linspace(0.99, 1.0, 12, endpoint=False), np.geomspace(1.0005, 1.08, _BAND_POINTS)]
    )
    # Unused bands are parked on the scan's last point: they sort to the end, where repeated
    # points bracket nothing, instead of crowding the start of the scan.
    extra = np.where(used[:, :, None], a0[:, :, None] * band, base[-1]).reshape(a0.shape[0], -1)
    extra = extra[:, np.any(extra != base[-1], axis=0)]
    grid = np.concatenate([np.broadcast_to(base, (a0.shape[0], base.size)), extra], axis=1)
    return np.sort(grid, axis=1)


def natural_alphas(
    batch: BeamBatch,
    n_modes: int = 3,
    *,
    step: float = 0.08,
    alpha_max: float = 40.0,
    xtol: float = 1e-10,
) -> FloatArray:
    """The first ``n_modes`` roots ``α_n`` of ``det G(α) = 0`` for every beam, ``(B, n_modes)``.

    The determinant is scanned on a per-beam grid, chunk by chunk until every beam has its
    roots, and each bracketed sign change is refined by a vectorised Illinois (regula falsi)
    iteration. Roots beyond ``alpha_max`` are ``nan``.
    """
    # Rows without springed joints need no extra blocks: solve each topology on its own.
    springed = (batch.joint_translational_n_per_m != 0) | (batch.joint_rotational_nm_per_rad != 0)
    mixed = bool(np.any(springed.any(axis=0) & ~springed.all(axis=0)))
    if mixed:
        patterns, group = np.unique(springed, axis=0, return_inverse=True)
        out = np.full((batch.size, n_modes), np.nan)
        for g in range(patterns.shape[0]):
            rows = np.flatnonzero(group.reshape(-1) == g)
            out[rows] = natural_alphas(
                batch.take(rows), n_modes, step=step, alpha_max=alpha_max, xtol=xtol
            )
        return out
    system = CharacteristicSystem(batch)
    grid = _alpha_grid(system, alpha_max, step)
    lo = np.full((batch.size, n_modes), np.nan)
    hi = np.full((batch.size, n_modes), np.nan)
    found = np.zeros(batch.size, dtype=int)
    pending = np.arange(batch.size)
    start = 0
    # Small chunks for big batches (rows leave as soon as they have their roots), one large
    # chunk for a single beam (each call has a fixed overhead).
    chunk = _CHUNK if batch.size <= 8 else _CHUNK // 6
    while pending.size and start < grid.shape[1] - 1:
        stop = min(start + chunk, grid.shape[1])
        a = grid[pending, start:stop]
        vals = system.determinant(a, pending)
        hits = (np.signbit(vals[:, :-1]) != np.signbit(vals[:, 1:])) | (vals[:, 1:] == 0.0)
        rank = found[pending][:, None] + np.cumsum(hits, axis=1) - 1
        take = hits & (rank < n_modes)
        r_local, k = np.nonzero(take)
        rows = pending[r_local]
        lo[rows, rank[r_local, k]] = a[r_local, k]
        hi[rows, rank[r_local, k]] = a[r_local, k + 1]
        found[pending] = np.minimum(found[pending] + hits.sum(axis=1), n_modes)
        pending = pending[found[pending] < n_modes]
        start = stop - 1  # the chunks share an end point
    out = np.full((batch.size, n_modes), np.nan)
    valid = ~np.isnan(lo)
    if valid.any():
        out[valid] = _refine(system, lo, hi, valid, xtol)
    return out


def _chebyshev_values(coef: FloatArray, t: FloatArray) -> FloatArray:
    """``Σ_j c_j T_j(t)`` for coefficients ``(n, k)`` at points ``(n, m)``."""
    t_prev = np.ones_like(t)
    total = coef[:, :1] * t_prev + coef[:, 1:2] * t
    t_cur = t
    for j in range(2, coef.shape[1]):
        t_prev, t_cur = t_cur, 2.0 * t * t_cur - t_prev
        total += coef[:, j : j + 1] * t_cur
    return total


def _zoom_root(coef: FloatArray, mid: FloatArray, half: FloatArray, xtol: float) -> FloatArray:
    """Root of each Chebyshev interpolant on ``[−1, 1]`` by repeated ``_ZOOM_POINTS`` scans
    (each one matrix-vector pass), then linear interpolation."""
    lo_t = -np.ones_like(mid)
    hi_t = np.ones_like(mid)
    frac = np.linspace(0.0, 1.0, _ZOOM_POINTS)
    idx = np.arange(mid.size)
    while True:
        t = lo_t[:, None] + (hi_t - lo_t)[:, None] * frac
        v = _chebyshev_values(coef, t)
        change = np.signbit(v[:, :-1]) != np.signbit(v[:, 1:])
        first = np.where(
            change.any(axis=1),
            np.argmax(change, axis=1),
            np.minimum(np.argmin(np.abs(v), axis=1), _ZOOM_POINTS - 2),
        )
        lo_t, hi_t = t[idx, first], t[idx, first + 1]
        v_lo, v_hi = v[idx, first], v[idx, first + 1]
        if np.all((hi_t - lo_t) * half <= 1e5 * xtol * np.maximum(1.0, np.abs(mid))):
            break
    denom = v_hi - v_lo
    w = np.where(denom != 0, -v_lo / np.where(denom != 0, denom, 1.0), 0.5)
    return mid + half * (lo_t + np.clip(w, 0.0, 1.0) * (hi_t - lo_t))


def _refine(
    system: CharacteristicSystem,
    lo: FloatArray,
    hi: FloatArray,
    valid: NDArray[np.bool_],
    xtol: float,
) -> FloatArray:
    """Roots inside the brackets.

    One determinant call at Chebyshev nodes of every bracket gives an interpolant whose root
    is found by zooming. The determinant is analytic in α and a bracket is one scan step
    wide, so the interpolant has converged wherever its last coefficients are negligible;
    brackets where they are not (buried-mode clusters next to ``μα⁴ = D``, where the
    determinant turns quickly) are first narrowed by a direct sub-scan, and interpolated again.
    """
    rows, cols = np.nonzero(valid)
    a = lo[rows, cols].copy()
    b = hi[rows, cols].copy()
    k = _CHEB_NODES
    theta = np.pi * (np.arange(k) + 0.5) / k
    cosines = np.cos(np.outer(np.arange(k), theta)).T * (2.0 / k)
    roots = 0.5 * (a + b)
    todo = np.arange(a.size)
    for _pass in range(6):
        mid, half = 0.5 * (a[todo] + b[todo]), 0.5 * (b[todo] - a[todo])
        values = system.determinant(mid[:, None] + half[:, None] * np.cos(theta), rows[todo])
        coef = values @ cosines
        coef[:, 0] *= 0.5
        roots[todo] = _zoom_root(coef, mid, half, xtol)
        tail = np.max(np.abs(coef[:, -2:]), axis=1) / np.max(np.abs(coef), axis=1)
        todo = todo[~(tail < _CHEB_TAIL)]
        if not todo.size:
            break
        # Narrow the unconverged brackets: the determinant on a uniform sub-grid.
        grid = a[todo, None] + (b - a)[todo, None] * np.linspace(0.0, 1.0, _SUBSCAN + 1)
        vals = system.determinant(grid, rows[todo])
        change = np.signbit(vals[:, :-1]) != np.signbit(vals[:, 1:])
        first = np.argmax(change, axis=1)
        sel = np.arange(todo.size)
        a[todo], b[todo] = grid[sel, first], grid[sel, first + 1]
    return roots
