"""Mode shapes of any condition, from the exact solver's null vectors.

At a natural frequency the characteristic matrix ``G(α_n)`` of :mod:`augerviz.models.beam` is
singular; its null vector holds the state ``(U, U', U'', U''')`` at the start of every block,
and the segment transfer matrices carry it anywhere along the tube (Eq. 4 and Eq. 8 evaluated
with the boundary constants ``B_i`` of that mode). Shapes are mass-normalised,
``∫ m(z) U_n(z)² dz = 1``, and signed so that their largest excursion is positive.

Observability of a mode at a sensor is its amplitude there relative to its largest amplitude
on the tube. A long auger deep in the ground has buried modes (near ``√(κD/m)/2π``) whose
observability above ground is almost zero: the laser cannot see them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.models.beam import BeamBatch
from augerviz.models.characteristic import CharacteristicSystem
from augerviz.models.faults import Condition, DrillState, frequencies_from_alphas, state_batch
from augerviz.models.roots import natural_alphas
from augerviz.models.transfer import fundamental_matrix, impulse_functions

__all__ = [
    "OBSERVED_THRESHOLD",
    "ModeSet",
    "ObservedModes",
    "mode_set",
    "mode_values",
    "null_vectors",
    "observability",
    "observed_modes",
    "seen_frequencies",
]


#: A mode whose amplitude at the sensor is below this fraction of the best-seen mode's is
#: not counted as measured: its peak would fall under the peak picking's 30 % rule
#: (Sec. III.D.2), every mode being excited alike by the drilling.
OBSERVED_THRESHOLD = 0.3
_QUAD_POINTS = 24


@dataclass(frozen=True)
class ModeSet:
    """The first modes of one beam sampled along the tube.

    ``shapes[n, i]`` is mode ``n`` at ``z_m[i]`` (mass-normalised, 1/√kg); ``peak[n]`` the
    largest ``|U_n|`` on the tube (for animation: ``shapes / peak`` is max-normalised).
    """

    frequencies_hz: FloatArray
    z_m: FloatArray
    shapes: FloatArray
    peak: FloatArray
    length_m: float

    @property
    def normalised(self) -> FloatArray:
        """Shapes scaled to a largest excursion of 1 (for drawing)."""
        return self.shapes / self.peak[:, None]

    def observability(self, sensor_position_m: float) -> FloatArray:
        """``|U_n(z_s)| / max |U_n|`` by interpolation of the sampled shapes."""
        values = np.array([np.interp(sensor_position_m, self.z_m, s) for s in self.shapes])
        observability: FloatArray = np.abs(values) / self.peak
        return observability


def _segment_starts(batch: BeamBatch) -> FloatArray:
    return np.concatenate([[0.0], np.cumsum(batch.segment_fraction[0])])


def _mode_coefficients(system: CharacteristicSystem, alphas: FloatArray) -> list[FloatArray]:
    """Per mode, the state ``(U, U', U'', U''')`` at the start of every segment, ``(S, 4)``."""
    G, transfers = system.matrix(alphas[None, :])
    plain = system.plain[0]
    out = []
    null = null_vectors(G[0])
    for k in range(alphas.size):
        c = null[k]
        starts = np.zeros((system.batch.n_segments, 4))
        for b, segs in enumerate(system.block_segments()):
            y = c[4 * b : 4 * b + 4]
            starts[segs[0]] = y
            for i, s in enumerate(segs[1:]):
                starts[s] = plain[s - 1] @ (transfers[b][i][0, k] @ y)
        out.append(starts)
    return out


def mode_values(
    batch: BeamBatch, alphas: ArrayLike, z_m: ArrayLike, derivatives: int = 0
) -> FloatArray:
    """Raw (unnormalised) mode values of a one-beam batch at ``z_m``.

    Returns ``(n_modes, derivatives + 1, nz)``: ``U`` and its derivatives with respect to
    ``z`` (SI, 1/m per order) up to the third.
    """
    if batch.size != 1:
        raise ValueError("mode_values takes a one-beam batch")
    alphas = np.atleast_1d(np.asarray(alphas, dtype=float))
    z = np.atleast_1d(np.asarray(z_m, dtype=float))
    system = CharacteristicSystem(batch)
    length = float(batch.length_m[0])
    eta = z / length
    starts = _segment_starts(batch)
    seg = np.clip(np.searchsorted(starts, eta, side="right") - 1, 0, batch.n_segments - 1)
    # A point on a joint belongs to the next non-empty segment; the bit to the last one.
    for s in range(batch.n_segments - 1, -1, -1):
        if batch.segment_fraction[0, s] == 0:
            seg = np.where(seg == s, s + 1 if s + 1 < batch.n_segments else s - 1, seg)
    seg = np.clip(seg, 0, batch.n_segments - 1)
    local = np.clip(eta - starts[seg], 0.0, None)
    out = np.empty((alphas.size, derivatives + 1, z.size))
    scale = length ** -np.arange(derivatives + 1)
    for k, starts_k in enumerate(_mode_coefficients(system, alphas)):
        q = system.D[0, seg] - system.mu[0, seg] * alphas[k] ** 4
        phi = fundamental_matrix(system.p[0, seg], q, local)  # (nz, 4, 4)
        state = np.einsum("zij,zj->zi", phi, starts_k[seg])
        out[k] = state[:, : derivatives + 1].T * scale[:, None]
    return out


def _modal_mass(batch: BeamBatch, alphas: FloatArray) -> FloatArray:
    """``∫ m(z) U² dz`` of the raw shapes, Gauss–Legendre on each segment."""
    nodes, weights = np.polynomial.legendre.leggauss(_QUAD_POINTS)
    length = float(batch.length_m[0])
    starts = _segment_starts(batch) * length
    z, w = [], []
    for s in range(batch.n_segments):
        a, b = starts[s], starts[s + 1]
        if b <= a:
            continue
        z.append(0.5 * (b - a) * nodes + 0.5 * (a + b))
        w.append(
            0.5
            * (b - a)
            * weights
            * batch.mass_per_length_kg_per_m[0]
            * batch.segment_mass_ratio[0, s]
        )
    zq, wq = np.concatenate(z), np.concatenate(w)
    values = mode_values(batch, alphas, zq)[:, 0]
    norm: FloatArray = values**2 @ wq
    return norm


def mode_set(
    state: DrillState,
    condition: Condition | None = None,
    n_modes: int = 3,
    n_points: int = 201,
    z_m: ArrayLike | None = None,
) -> ModeSet:
    """Frequencies and mass-normalised shapes of the first ``n_modes`` modes."""
    batch = state_batch(state, condition or Condition())
    alphas = natural_alphas(batch, n_modes)[0]
    freqs = frequencies_from_alphas(batch, alphas[None, :])[0]
    z = np.linspace(0.0, state.length_m, n_points) if z_m is None else np.asarray(z_m, float)
    # The peak is searched on a fine grid whatever the caller samples.
    fine = np.linspace(0.0, state.length_m, 801)
    raw = mode_values(batch, alphas, np.concatenate([z, fine]))[:, 0]
    raw = raw / np.sqrt(_modal_mass(batch, alphas))[:, None]
    fine_vals = raw[:, z.size :]
    idx = np.argmax(np.abs(fine_vals), axis=1)
    sign = np.sign(fine_vals[np.arange(alphas.size), idx])
    raw *= np.where(sign == 0, 1.0, sign)[:, None]
    return ModeSet(
        frequencies_hz=freqs,
        z_m=z,
        shapes=raw[:, : z.size],
        peak=np.max(np.abs(raw[:, z.size :]), axis=1),
        length_m=state.length_m,
    )


def observability(
    state: DrillState,
    sensor_position_m: float,
    condition: Condition | None = None,
    n_modes: int = 3,
) -> tuple[FloatArray, FloatArray]:
    """Frequencies and relative amplitude at the sensor of the first ``n_modes`` modes."""
    modes = mode_set(state, condition, n_modes)
    return modes.frequencies_hz, modes.observability(sensor_position_m)


@dataclass(frozen=True)
class ObservedModes:
    """Batch result of :func:`observed_modes`: all searched modes and what the LDV sees.

    ``frequencies_hz``/``observability``: ``(B, n_search)``; ``observed_hz``: ``(B, n)``, the
    first ``n`` modes whose observability reaches ``threshold`` times the best one's
    (``nan`` if fewer).
    """

    frequencies_hz: FloatArray
    observability: FloatArray
    observed_hz: FloatArray


def observed_modes(
    batch: BeamBatch,
    sensor_position_m: ArrayLike,
    *,
    n_observed: int = 2,
    n_search: int = 6,
    threshold: float = OBSERVED_THRESHOLD,
    n_points: int = 41,
    chunk: int = 1024,
) -> ObservedModes:
    """The natural frequencies an LDV at ``sensor_position_m`` (m from the head) measures.

    The SHM system's "first two natural frequencies" are the first two the laser sees: on a
    long auger deep in the ground, buried modes near ``√(κD/m)/2π`` have almost no amplitude
    above ground and never show as peaks. Vectorised over the batch: the mode shapes come from
    batched null vectors of ``G(α_n)`` and are sampled at ``n_points`` along the tube.
    """
    sensor = np.broadcast_to(np.asarray(sensor_position_m, dtype=float), (batch.size,))
    freqs = np.full((batch.size, n_search), np.nan)
    obs = np.full((batch.size, n_search), np.nan)
    for lo in range(0, batch.size, chunk):
        rows = np.arange(lo, min(lo + chunk, batch.size))
        sub = batch.take(rows)
        alphas = natural_alphas(sub, n_search)
        freqs[rows] = frequencies_from_alphas(sub, alphas)
        obs[rows] = _batch_observability(sub, alphas, sensor[rows], n_points)
    return ObservedModes(freqs, obs, seen_frequencies(freqs, obs, n_observed, threshold))


def seen_frequencies(
    frequencies_hz: FloatArray,
    observability: FloatArray,
    n_observed: int = 2,
    threshold: float = OBSERVED_THRESHOLD,
) -> FloatArray:
    """The first ``n_observed`` of each row's modes ``(B, K)`` whose observability reaches
    ``threshold`` times the row's best (``nan`` if fewer): what :func:`observed_modes` reports,
    for modes and observabilities got another way (interpolated between solved depths)."""
    obs = np.asarray(observability, dtype=np.float64)
    # Relative to the best-seen mode, as the 30 % rule compares a peak with the window's
    # largest (every mode is excited alike by the drilling, so its peak scales with this).
    best = np.nanmax(np.where(np.isfinite(obs), obs, 0.0), axis=1, keepdims=True)
    seen = np.where(obs >= threshold * best, frequencies_hz, np.nan)
    order = np.argsort(np.isnan(seen), axis=1, kind="stable")
    return np.take_along_axis(seen, order, axis=1)[:, :n_observed]


@functools.lru_cache(maxsize=16)
def _probe(size: int) -> FloatArray:
    """A fixed, generic start vector for :func:`null_vectors`: the iteration needs it not to be
    orthogonal to the left null vector ``u_N``, which a seeded draw is not but by chance, and
    a fixed one makes the result repeatable. Drawn once per size (every depth node asks)."""
    probe: FloatArray = np.random.default_rng(size).standard_normal(size)
    probe /= np.linalg.norm(probe)
    probe.flags.writeable = False
    return probe


def null_vectors(matrices: FloatArray) -> FloatArray:
    """Unit null vectors of a stack of nearly singular square matrices ``(..., N, N)``:
    the right singular vector of the smallest singular value, ``(..., N)``, sign arbitrary
    (the SVD's ``vt[..., -1, :]``).

    By inverse iteration: with ``G = U Σ Vᵀ``, ``G⁻¹ b = Σ_i v_i (u_i·b)/σ_i`` weights each
    direction by ``1/σ_i``, so one LU solve from a generic ``b`` leaves the other directions
    at ``σ_N/σ_i`` of the null one. At a natural frequency ``σ_N`` sits at rounding level and
    the vector is the SVD's to rounding, for about a ninth of a batched SVD's work. A stack the
    solve cannot take (a matrix exactly singular, or a non-finite result) falls back to the
    SVD."""
    g = np.asarray(matrices, dtype=np.float64)
    probe = np.broadcast_to(_probe(g.shape[-1]), g.shape[:-1])[..., None]
    try:
        with np.errstate(all="ignore"):
            v = np.asarray(np.linalg.solve(g, probe)[..., 0], dtype=np.float64)
            v /= np.linalg.norm(v, axis=-1, keepdims=True)
    except np.linalg.LinAlgError:
        _, _, vt = np.linalg.svd(g)
        exact: FloatArray = vt[..., -1, :]
        return exact
    bad = ~np.all(np.isfinite(v), axis=-1)
    if np.any(bad):
        v[bad] = np.linalg.svd(g[bad])[2][..., -1, :]
    return v


def _batch_observability(
    batch: BeamBatch, alphas: FloatArray, sensor_m: FloatArray, n_points: int
) -> FloatArray:
    """``|U(z_s)| / max_z |U(z)|`` for every beam and mode, ``(B, K)``."""
    good = np.isfinite(alphas)
    a = np.where(good, alphas, 1.0)
    system = CharacteristicSystem(batch)
    G, transfers = system.matrix(a)
    c = null_vectors(G)  # (B, K, 4k)
    n_b, n_k = a.shape
    starts = np.zeros((n_b, n_k, batch.n_segments, 4))
    for b, segs in enumerate(system.block_segments()):
        y = c[..., 4 * b : 4 * b + 4]
        starts[:, :, segs[0]] = y
        for i, s in enumerate(segs[1:]):
            end = np.einsum("bkij,bkj->bki", transfers[b][i], y)
            starts[:, :, s] = np.einsum("bij,bkj->bki", system.plain[:, s - 1], end)
    eta = np.concatenate(
        [
            np.broadcast_to(np.linspace(0.0, 1.0, n_points), (n_b, n_points)),
            (sensor_m / batch.length_m)[:, None],
        ],
        axis=1,
    )  # (B, P)
    edges = np.concatenate([np.zeros((n_b, 1)), np.cumsum(batch.segment_fraction, axis=1)], 1)
    seg = np.clip((eta[:, :, None] >= edges[:, None, 1:]).sum(axis=2), 0, batch.n_segments - 1)
    local = np.clip(eta - np.take_along_axis(edges, seg, axis=1), 0.0, None)

    def take(arr: FloatArray) -> FloatArray:
        return np.take_along_axis(arr, seg, axis=1)

    p = take(system.p)[:, None, :]
    q = take(system.D)[:, None, :] - take(system.mu)[:, None, :] * (a**4)[:, :, None]
    g0, g1, g2, g3 = impulse_functions(
        np.broadcast_to(p, q.shape), q, np.broadcast_to(local[:, None, :], q.shape)
    )
    y = np.take_along_axis(starts, seg[:, None, :, None], axis=2)  # (B, K, P, 4)
    u = (g3 + p * g1) * y[..., 0] + (g2 + p * g0) * y[..., 1] + g1 * y[..., 2] + g0 * y[..., 3]
    peak = np.max(np.abs(u), axis=2)
    ratio = np.abs(u[:, :, -1]) / np.where(peak > 0, peak, 1.0)
    return np.where(good, ratio, np.nan)
