"""Exact transfer matrices of one tube segment (the impulse-function construction described in
:mod:`augerviz.models.beam`): ``U'''' + pU'' + qU = 0`` with ``q = D − μα⁴`` covers Eq. (1), Eq. (7)
on both ``γ`` branches of Eq. (8), the ``α⁴ = D`` boundary and the axially loaded segments of
the fault models with one divided-difference formula."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray

__all__ = ["fundamental_matrix", "impulse_functions"]

#: Roots closer than this (relative) are treated as coincident: the divided differences are
#: then summed as power series, exact to rounding, at the ``α⁴ = D`` boundary.
_COINCIDENT = 1e-4
_SERIES_TERMS = 18
#: Index of g^(k) in Φ[i, j] (column j is the solution with y(0) = e_j).
_HANKEL = np.array([[i + 3 - j for j in range(4)] for i in range(4)])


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


def impulse_functions(p: FloatArray, q: FloatArray, x: FloatArray) -> FloatArray:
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
    g0, g1, g2, g3 = impulse_functions(p, q, x)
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
