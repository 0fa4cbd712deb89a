"""The root scan of :mod:`augerviz.models.roots` in vectorised NumPy, for an install without
the compiled ``_roots`` extension (no C compiler).

It finds the same roots as ``_roots.c`` (to the scan's ``xtol``) by the same method, run
over all beams of a batch at once instead of one beam at a time:

- ``det G(α)`` (:class:`~augerviz.models.characteristic.CharacteristicSystem`, the matrix the
  compiled determinant is checked against) on the scan grid: the uniform grid in ``α`` from
  ``step / 2`` to ``alpha_max``, merged with a band at each foundation resonance
  ``μα⁴ = D`` uniform in the embedded wavenumber ``t = (μα⁴ − D)^¼`` (the compiled grid; its
  adaptive coarsening, a saving of evaluations, is left out, so this grid is never coarser);
- each sign change refined to ``xtol`` (relative above ``α = 1``) by false position
  (Illinois), safeguarded by bisection;
- each dip of ``|det G|`` without a sign change searched by golden sections for a pair of
  roots closer than the grid, until the determinant changes sign (two roots), the minimum is
  zero to rounding (a double root) or positive (none);
- the Wittrick–Williams count (``_roots_count.c``: the negative pivots of the block
  ``LDLᵀ`` of the nodal dynamic stiffness of the tube cut into pieces with no
  clamped–clamped frequency below ``α``) certifies the scan; a beam with more modes below its
  last root than found is scanned again 4, 16 and 64 times finer.

Each step is a few array operations over every (beam, point) pair, so a batch pays Python's
overhead once per step, not per beam: 17–43× the compiled scan's time on batches of 200–5,000
sets, but ~2,000× on a single set (tens of ms); ``augerviz diagnose`` takes 1.9× its CPU
time (``benchmarks/bench_models.py``, ``docs/benchmarks/bench_models.md``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.models.beam import BeamBatch
from augerviz.models.characteristic import CharacteristicSystem
from augerviz.models.transfer import fundamental_matrix

__all__ = ["determinant", "mode_counts", "natural_alphas"]

#: Relative width to which a dip is searched for a hidden pair (``DIP_XTOL`` of ``_roots.c``).
DIP_XTOL = 1e-7
#: Roots within this relative margin of the last one are counted with it.
COUNT_MARGIN = 1e-7
REFINEMENTS = 3
#: Beams evaluated together (bounds the memory: beams × points × (4k)² doubles).
BEAMS_PER_PASS = 256
_BETA1 = 4.730040744862704
_MAX_PIECES = 256
_MIN_PIECE = 1e-3
_GOLDEN = 0.3819660112501051
#: Grid columns evaluated at a time.
_GRID_BLOCK = 16


def _valid(batch: BeamBatch) -> NDArray[np.bool_]:
    """Beams the compiled scan accepts: finite segment values, no NaN spring."""
    rows = batch.nondimensional()
    s = batch.n_segments
    valid: NDArray[np.bool_] = np.all(np.isfinite(rows[:, : 4 * s]), axis=1) & ~np.any(
        np.isnan(rows[:, 4 * s :]), axis=1
    )
    return valid


class _Counter:
    """``det G`` of a batch, counting the (beam, point) evaluations."""

    def __init__(self, batch: BeamBatch) -> None:
        self.system = CharacteristicSystem(batch)
        self.evaluations = 0

    def __call__(self, rows: NDArray[np.intp], alpha: FloatArray) -> FloatArray:
        """``det G`` of beams ``rows`` at ``alpha`` of shape ``(len(rows), N)``."""
        if rows.size == 0:
            return np.empty(alpha.shape)
        self.evaluations += alpha.size
        return self.system.determinant(alpha, rows)


def determinant(batch: BeamBatch, alpha: FloatArray) -> FloatArray:
    """``det G(α)`` of a one-beam batch at each ``α`` (NaN for a beam the scan refuses)."""
    a = np.asarray(alpha, dtype=float)
    if not _valid(batch)[0]:
        return np.full(a.shape, math.nan)
    out: FloatArray = CharacteristicSystem(batch).determinant(a.ravel())[0].reshape(a.shape)
    return out


# --- the grid -------------------------------------------------------------------------------


def _grid(
    nd: dict[str, FloatArray], b: int, step: float, band_step: float, alpha_max: float
) -> FloatArray:
    """Beam ``b``'s scan points, increasing, distinct."""
    points = [np.arange(0.5 * step, alpha_max + 0.5 * step + 1e-12, step)]
    seen: set[tuple[float, float]] = set()
    for s in range(nd["x"].shape[1]):
        x, D, mu = nd["x"][b, s], nd["D"][b, s], nd["mu"][b, s]
        if not (x > 0.0 and D > 0.0 and mu > 0.0) or (D, mu) in seen:
            continue
        a0 = (D / mu) ** 0.25
        if not a0 < alpha_max:
            continue
        seen.add((D, mu))
        t_max = a0 * np.cbrt(mu * step / band_step)
        n_above = math.ceil(t_max / band_step)
        n_below = int(min(math.ceil(t_max / band_step), math.ceil(D**0.25 / band_step) - 1))
        k = np.arange(-n_below, n_above + 1, dtype=float)
        t4 = (k * band_step) ** 4
        points.append(((D + np.where(k < 0, -t4, t4)) / mu) ** 0.25)
    return np.unique(np.concatenate(points))


# --- refinement -----------------------------------------------------------------------------


def _refine(
    det: _Counter,
    rows: NDArray[np.intp],
    bracket: tuple[FloatArray, FloatArray],
    values: tuple[FloatArray, FloatArray],
    *,
    xtol: float,
) -> FloatArray:
    """Roots in the brackets ``[lo, hi]`` (one per row, their values of opposite signs) to
    ``xtol`` (relative above 1): the Illinois false position, a point never closer than half a
    tolerance to an end (so that a side converging alone closes the bracket, as Brent's method
    steps), and a bisection every fourth step (never slower than bisection's quarter)."""
    lo, hi = (v.copy() for v in bracket)
    f_lo, f_hi = (v.copy() for v in values)
    side = np.zeros(lo.size, dtype=np.int8)  # which end moved last: -1 lo, +1 hi
    active = np.arange(lo.size)
    step = 0
    while active.size:
        step += 1
        a, b, fa, fb = lo[active], hi[active], f_lo[active], f_hi[active]
        half_tol = 0.5 * xtol * np.maximum(1.0, np.abs(b))
        if step % 4 == 0:
            x = 0.5 * (a + b)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                x = b - fb * (b - a) / (fb - fa)
            x = np.where(np.isfinite(x), x, 0.5 * (a + b))
            x = np.clip(x, a + 0.9 * half_tol, b - 0.9 * half_tol)
        fx = det(rows[active], x[:, None])[:, 0]
        exact = fx == 0.0
        on_hi = ((fx > 0.0) == (fb > 0.0)) & ~exact
        on_lo = ~on_hi & ~exact
        # Illinois: an end that stays put twice running has its value halved.
        stuck_lo = on_hi & (side[active] == 1)
        stuck_hi = on_lo & (side[active] == -1)
        hi[active] = np.where(on_hi | exact, x, b)
        f_hi[active] = np.where(on_hi, fx, np.where(stuck_hi, 0.5 * fb, fb))
        lo[active] = np.where(on_lo | exact, x, a)
        f_lo[active] = np.where(on_lo, fx, np.where(stuck_lo, 0.5 * fa, fa))
        side[active] = np.where(on_hi, 1, np.where(on_lo, -1, 0))
        width = hi[active] - lo[active]
        active = active[width > 2.0 * half_tol]
    return 0.5 * (lo + hi)


def _dips(
    det: _Counter,
    rows: NDArray[np.intp],
    bracket: tuple[FloatArray, FloatArray, FloatArray],
    fx: FloatArray,
    scale: FloatArray,
) -> tuple[NDArray[np.int8], FloatArray]:
    """Search each dip ``a < x < b`` of ``sign(fx)·det`` (a local minimum of ``|det G|``
    without a sign change): ``(kind, point)``, kind 1 a sign change at ``point`` (two roots
    bracketed), 2 a double root at ``point`` (minimum zero to rounding), 0 none."""
    sign = np.where(fx > 0.0, 1.0, -1.0)
    a, x, b = (v.copy() for v in bracket)
    gx = sign * fx
    kind = np.zeros(a.size, dtype=np.int8)
    cross = x.copy()
    active = np.arange(a.size)
    while active.size:
        xa, aa, ba = x[active], a[active], b[active]
        tol = DIP_XTOL * np.maximum(1.0, np.abs(xa))
        done = ba - aa <= 2.0 * tol
        active, xa, aa, ba = active[~done], xa[~done], aa[~done], ba[~done]
        if not active.size:
            break
        mid = 0.5 * (aa + ba)
        u = np.where(xa >= mid, xa + _GOLDEN * (aa - xa), xa + _GOLDEN * (ba - xa))
        gu = sign[active] * det(rows[active], u[:, None])[:, 0]
        crossed = gu <= 0.0
        kind[active[crossed]] = 1
        cross[active[crossed]] = u[crossed]
        better = gu <= gx[active]
        right = u >= xa
        a[active] = np.where(better, np.where(right, xa, aa), np.where(right, aa, u))
        b[active] = np.where(better, np.where(right, ba, xa), np.where(right, u, ba))
        x[active] = np.where(better, u, xa)
        gx[active] = np.where(better, gu, gx[active])
        active = active[~crossed]
    double = (kind == 0) & (gx <= 1e-10 * scale)
    kind[double] = 2
    cross[double] = x[double]
    return kind, cross


# --- the scan -------------------------------------------------------------------------------


def _scan(
    batch: BeamBatch,
    n_modes: int,
    det: _Counter,
    *,
    step: float,
    band_step: float,
    alpha_max: float,
    xtol: float,
) -> FloatArray:
    """The first ``n_modes`` roots below ``alpha_max`` of every beam (NaN past it)."""
    nd = batch._nondim()
    n = batch.size
    grids = [_grid(nd, b, step, band_step, alpha_max) for b in range(n)]
    width = max(g.size for g in grids)
    # Pad by repeating the last point: a repeated point is skipped, as the compiled scan
    # skips a point not above the last.
    alpha = np.stack([np.pad(g, (0, width - g.size), mode="edge") for g in grids])
    f = np.empty(alpha.shape)
    columns = np.arange(width)
    rising = np.concatenate([np.ones((n, 1), bool), alpha[:, 1:] > alpha[:, :-1]], axis=1)
    # The grid is evaluated a block of columns at a time, each beam until it has n_modes
    # sign changes (a dip past its last sign change cannot hold an earlier root).
    upto = np.full(n, width)
    active = np.arange(n)
    for c0 in range(0, width, _GRID_BLOCK):
        c1 = min(width, c0 + _GRID_BLOCK)
        f[active, c0:c1] = det(active, alpha[active, c0:c1])
        g = f[active, :c1]
        signs = (g[:, 1:] > 0.0) != (g[:, :-1] > 0.0)
        signs &= (g[:, 1:] != 0.0) & (g[:, :-1] != 0.0) & rising[active, 1:c1]
        found = signs.sum(axis=1) + ((g == 0.0) & rising[active, :c1]).sum(axis=1)
        enough = found >= n_modes
        upto[active[enough]] = c1
        active = active[~enough]
        if not active.size:
            break
    # Past a beam's last evaluated column: its last point repeated (skipped, as above).
    last = upto - 1
    beyond = columns[None, :] > last[:, None]
    alpha = np.where(beyond, alpha[np.arange(n), last][:, None], alpha)
    f = np.where(beyond, f[np.arange(n), last][:, None], f)
    a0, a1, a2 = alpha[:, :-2], alpha[:, 1:-1], alpha[:, 2:]
    f0, f1, f2 = f[:, :-2], f[:, 1:-1], f[:, 2:]
    # Sign changes between neighbours (exact zeros are roots themselves).
    pos = f > 0.0
    change = (pos[:, 1:] != pos[:, :-1]) & (f[:, 1:] != 0.0) & (f[:, :-1] != 0.0)
    change &= alpha[:, 1:] > alpha[:, :-1]
    beam_c, col_c = np.nonzero(change)
    roots_c = _refine(
        det,
        beam_c,
        (alpha[beam_c, col_c], alpha[beam_c, col_c + 1]),
        (f[beam_c, col_c], f[beam_c, col_c + 1]),
        xtol=xtol,
    )
    zero_b, zero_c = np.nonzero(
        (f == 0.0) & np.concatenate([np.ones((n, 1), bool), alpha[:, 1:] > alpha[:, :-1]], axis=1)
    )
    # Dips: |f1| below both neighbours, all three of one sign, none zero.
    same = (f0 > 0.0) == (f1 > 0.0)
    same &= (f1 > 0.0) == (f2 > 0.0)
    dip = same & (np.abs(f1) < np.abs(f0)) & (np.abs(f1) <= np.abs(f2))
    dip &= (f0 != 0.0) & (f1 != 0.0) & (f2 != 0.0) & (a2 > a1) & (a1 > a0)
    beam_d, col_d = np.nonzero(dip)
    kind, point = _dips(
        det,
        beam_d,
        (a0[beam_d, col_d], a1[beam_d, col_d], a2[beam_d, col_d]),
        f1[beam_d, col_d],
        np.maximum(np.abs(f0[beam_d, col_d]), np.abs(f2[beam_d, col_d])),
    )
    # A crossing inside a dip brackets two roots: [a0 or a1, c] and [c, a1 or a2].
    crossed = kind == 1
    bd, cd, c = beam_d[crossed], col_d[crossed], point[crossed]
    fc = det(bd, c[:, None])[:, 0]
    left = c < a1[bd, cd]
    lo1 = np.where(left, a0[bd, cd], a1[bd, cd])
    f_lo1 = np.where(left, f0[bd, cd], f1[bd, cd])
    hi2 = np.where(left, a1[bd, cd], a2[bd, cd])
    f_hi2 = np.where(left, f1[bd, cd], f2[bd, cd])
    pair = np.concatenate(
        [
            _refine(det, bd, (lo1, c), (f_lo1, fc), xtol=xtol),
            _refine(det, bd, (c, hi2), (fc, f_hi2), xtol=xtol),
        ]
    )
    doubled = kind == 2
    beams = np.concatenate([beam_c, zero_b, bd, bd, beam_d[doubled], beam_d[doubled]])
    values = np.concatenate([roots_c, alpha[zero_b, zero_c], pair, point[doubled], point[doubled]])
    out = np.full((n, n_modes), math.nan)
    order = np.lexsort((values, beams))
    beams, values = beams[order], values[order]
    starts = np.searchsorted(beams, np.arange(n))
    rank = np.arange(beams.size) - starts[beams]
    keep = rank < n_modes
    out[beams[keep], rank[keep]] = values[keep]
    return out


def natural_alphas(
    batch: BeamBatch,
    n_modes: int,
    *,
    step: float,
    max_step: float,
    band_step: float,
    alpha_max: float,
    xtol: float,
) -> tuple[FloatArray, int, int]:
    """The first ``n_modes`` roots of every beam, ``(B, n_modes)``, the determinant
    evaluations it took and the beams the count sent back (as ``_roots.natural_alphas``)."""
    if n_modes < 1:
        raise ValueError("out: must hold rows x n_modes doubles")
    if not (step > 0.0 and max_step >= step and band_step > 0.0 and alpha_max > 0.0 and xtol > 0.0):
        raise ValueError("step, band_step, alpha_max, xtol must be positive, max_step >= step")
    out = np.full((batch.size, n_modes), math.nan)
    evaluations = rescans = 0
    valid = np.flatnonzero(_valid(batch))
    for lo in range(0, valid.size, BEAMS_PER_PASS):
        index = valid[lo : lo + BEAMS_PER_PASS]
        pending = np.arange(index.size)
        part = batch.take(index)
        s, b = step, band_step
        for level in range(REFINEMENTS + 1):
            sub = part.take(pending)
            det = _Counter(sub)
            found_alphas = _scan(
                sub, n_modes, det, step=s, band_step=b, alpha_max=alpha_max, xtol=xtol
            )
            evaluations += det.evaluations
            out[index[pending]] = found_alphas
            found = np.sum(np.isfinite(found_alphas), axis=1)
            full = found == n_modes
            top = np.where(full, found_alphas[:, -1] * (1.0 + COUNT_MARGIN), alpha_max)
            count = mode_counts(sub, np.where(np.isfinite(top), top, alpha_max))
            again = np.isfinite(count) & (count > found)
            rescans += int(again.sum())
            if level == REFINEMENTS or not again.any():
                break
            pending = pending[again]
            s, b = 0.25 * s, 0.25 * b
    return out, evaluations, rescans


# --- the Wittrick–Williams count ------------------------------------------------------------


def _pieces(nd: dict[str, FloatArray], s: int, lam: FloatArray) -> NDArray[np.int64]:
    """Pieces of segment ``s`` of each beam with no clamped–clamped frequency below ``lam``
    (−1 where 256 are not enough)."""
    x, pp = nd["x"][:, s], np.maximum(nd["p"][:, s], 0.0)
    m = np.arange(1, _MAX_PIECES + 1)[None, :]
    h = x[:, None] / m
    soft = 1.0 - pp[:, None] * h * h / (4.0 * math.pi**2)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        bound = (soft * (_BETA1 / h) ** 4 + nd["D"][:, s, None]) / nd["mu"][:, s, None]
    ok = (soft > 0.0) & (bound > lam[:, None] * (1.0 + 1e-9))
    first = np.argmax(ok, axis=1)
    return np.where(ok.any(axis=1), first + 1, -1)


def _stiffness(phi: FloatArray, p: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """4 × 4 dynamic stiffness of pieces, freedoms ``(U0, U0', U1, U1')``, from their transfer
    matrices ``phi`` ``(n, 4, 4)``; and where it exists (``Φ₁₂`` nonsingular)."""
    a, bb, c, d = phi[:, 0, 2], phi[:, 0, 3], phi[:, 1, 2], phi[:, 1, 3]
    det = a * d - bb * c
    ok = (det != 0.0) & np.isfinite(det)
    det = np.where(ok, det, 1.0)
    eye = np.eye(4)
    r0 = eye[2][None, :] - phi[:, 0, 0, None] * eye[0] - phi[:, 0, 1, None] * eye[1]
    r1 = eye[3][None, :] - phi[:, 1, 0, None] * eye[0] - phi[:, 1, 1, None] * eye[1]
    y = np.empty((phi.shape[0], 4, 4))  # y[:, i, col]: state at the start for dof ``col``
    y[:, 0] = eye[0]
    y[:, 1] = eye[1]
    y[:, 2] = (d[:, None] * r0 - bb[:, None] * r1) / det[:, None]
    y[:, 3] = (a[:, None] * r1 - c[:, None] * r0) / det[:, None]
    yh = phi @ y
    k = np.stack(
        [y[:, 3] + p[:, None] * y[:, 1], -y[:, 2], -(yh[:, 3] + p[:, None] * yh[:, 1]), yh[:, 2]],
        axis=1,
    )
    return k, ok


def _negatives(s: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Negative eigenvalues of symmetric 2 × 2 blocks ``(n, 2, 2)``, and which are singular."""
    det = s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0]
    count = np.where(det < 0.0, 1, np.where(s[:, 0, 0] + s[:, 1, 1] < 0.0, 2, 0))
    return count, det == 0.0


def _fixed(k_translational: FloatArray, k_rotational: FloatArray) -> NDArray[np.bool_]:
    """``(n, 2)``: which freedoms (U, U') an infinite spring removes."""
    return np.stack([np.isinf(k_translational), np.isinf(k_rotational)], axis=1)


def _remove(m: FloatArray, rows: NDArray[np.bool_], cols: NDArray[np.bool_]) -> FloatArray:
    """``m`` ``(n, 2, 2)`` with the removed rows and columns zeroed."""
    return m * (~rows)[:, :, None] * (~cols)[:, None, :]


def _identity_on(m: FloatArray, removed: NDArray[np.bool_]) -> FloatArray:
    """A removed freedom as a unit pivot without coupling: it counts nothing."""
    m = _remove(m, removed, removed)
    m[:, 0, 0] += removed[:, 0]
    m[:, 1, 1] += removed[:, 1]
    return m


def _inverse(s: FloatArray) -> FloatArray:
    det = s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0]
    det = np.where(det == 0.0, math.nan, det)
    inv = np.empty_like(s)
    inv[:, 0, 0] = s[:, 1, 1] / det
    inv[:, 1, 1] = s[:, 0, 0] / det
    inv[:, 0, 1] = -s[:, 0, 1] / det
    inv[:, 1, 0] = -s[:, 1, 0] / det
    return inv


def _count_group(nd: dict[str, FloatArray], alpha: FloatArray) -> FloatArray:
    """The count for beams of one layout (the same segments empty), NaN where it cannot tell."""
    n, n_seg = nd["x"].shape
    lam = alpha**4
    bad = np.any((nd["x"] > 0.0) & (nd["x"] < _MIN_PIECE), axis=1)
    prev_fixed = _fixed(nd["Kh"], nd["Bh"])
    diag = np.zeros((n, 2, 2))
    diag[:, 0, 0] = np.where(prev_fixed[:, 0], 0.0, nd["Kh"])
    diag[:, 1, 1] = np.where(prev_fixed[:, 1], 0.0, nd["Bh"])
    prev_inv = np.zeros((n, 2, 2))
    coupling = np.zeros((n, 2, 2))
    count = np.zeros(n, dtype=np.int64)
    singular = np.zeros(n, dtype=bool)
    have_prev = False
    no_fix = np.zeros((n, 2), dtype=bool)
    with np.errstate(all="ignore"):
        for s in range(n_seg):
            empty = not np.any(nd["x"][:, s] > 0.0)
            if not empty:
                m_each = _pieces(nd, s, lam)
                bad |= m_each < 0
                m = int(m_each.max())
                if m < 1:
                    return np.full(n, math.nan)
                h = nd["x"][:, s] / m
                q = nd["D"][:, s] - nd["mu"][:, s] * lam
                phi = fundamental_matrix(nd["p"][:, s], q, h)
                k, ok = _stiffness(phi, nd["p"][:, s])
                bad |= ~ok
                for piece in range(m):
                    next_fixed = no_fix
                    springs = np.zeros((n, 2))
                    if piece == m - 1 and s < n_seg - 1:
                        next_fixed = _fixed(nd["Kj"][:, s], nd["Bj"][:, s])
                        springs = np.where(
                            next_fixed, 0.0, np.stack([nd["Kj"][:, s], nd["Bj"][:, s]], axis=1)
                        )
                    diag = diag + _remove(k[:, 0:2, 0:2], prev_fixed, prev_fixed)
                    S = diag.copy()
                    if have_prev:
                        S -= np.swapaxes(coupling, 1, 2) @ prev_inv @ coupling
                    S = _identity_on(S, prev_fixed)
                    c, z = _negatives(S)
                    count += c
                    singular |= z
                    prev_inv = _identity_on(_inverse(S), prev_fixed)
                    coupling = _remove(k[:, 0:2, 2:4], prev_fixed, next_fixed)
                    diag = _remove(k[:, 2:4, 2:4], next_fixed, next_fixed)
                    diag[:, 0, 0] += springs[:, 0]
                    diag[:, 1, 1] += springs[:, 1]
                    prev_fixed = next_fixed
                    have_prev = True
            elif s < n_seg - 1:
                joint_fixed = _fixed(nd["Kj"][:, s], nd["Bj"][:, s])
                bad |= joint_fixed.any(axis=1)
                diag[:, 0, 0] += np.where(prev_fixed[:, 0] | joint_fixed[:, 0], 0.0, nd["Kj"][:, s])
                diag[:, 1, 1] += np.where(prev_fixed[:, 1] | joint_fixed[:, 1], 0.0, nd["Bj"][:, s])
        if not have_prev:
            return np.full(n, math.nan)
        tip_fixed = _fixed(nd["Kt"], nd["Bt"]) | prev_fixed
        S = diag - np.swapaxes(coupling, 1, 2) @ prev_inv @ coupling
        S[:, 0, 0] += np.where(tip_fixed[:, 0], 0.0, nd["Kt"])
        S[:, 1, 1] += np.where(tip_fixed[:, 1], 0.0, nd["Bt"])
        S = _identity_on(S, tip_fixed)
        c, z = _negatives(S)
        count += c
        singular |= z
    return np.where(bad | singular | ~np.isfinite(alpha), math.nan, count.astype(float))


def mode_counts(batch: BeamBatch, alpha: FloatArray) -> FloatArray:
    """How many natural frequencies of each beam lie below its own ``α`` (NaN where the count
    cannot tell: exactly at a root, a segment shorter than 1e-3 L, a beam the scan refuses)."""
    alpha = np.asarray(alpha, dtype=float)
    out = np.full(batch.size, math.nan)
    valid = _valid(batch)
    layouts = batch.segment_fraction > 0.0
    for layout in np.unique(layouts[valid], axis=0):
        index = np.flatnonzero(valid & np.all(layouts == layout, axis=1))
        out[index] = _count_group(batch.take(index)._nondim(), alpha[index])
    return out
