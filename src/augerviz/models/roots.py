"""Natural frequencies as the roots of ``det G(α)`` (:mod:`augerviz.models.characteristic`), found
by
a per-beam scan compiled in ``_roots.c``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.models import _roots
from augerviz.models.beam import BeamBatch

__all__ = [
    "DEFAULT_SCAN",
    "Scan",
    "ScanResult",
    "compiled_determinant",
    "mode_count",
    "natural_alphas",
    "scan_roots",
    "unstable_modes",
]


@dataclass(frozen=True)
class Scan:
    """Settings of the root scan of ``det G(α)`` (nondimensional ``α``).

    The uniform grid starts at ``step`` and stretches to at most ``max_step`` where the
    secant through the last two values meets zero far ahead; each foundation resonance gets a
    band uniform in the signed embedded wavenumber ``t = (μα⁴ − D)^¼`` in steps of
    ``band_step``; roots are refined to ``xtol`` (relative above ``α = 1``); roots beyond
    ``alpha_max`` are ``nan``. The scan alone is not a proof (a pair of roots closer than the
    grid with no dip of ``|det G|`` at the grid points would be missed); the mode count that
    follows it is (:func:`scan_roots`). With these defaults about 0.15 % of random beams are
    sent back for a finer scan, and none of 150,000 loses a mode (``benchmarks/bench_models.py``).
    """

    step: float = 0.32
    max_step: float = 0.64
    band_step: float = 0.8
    alpha_max: float = 40.0
    xtol: float = 1e-10


DEFAULT_SCAN = Scan()


class ScanResult(NamedTuple):
    """The roots ``(B, n_modes)``, the determinant evaluations it took, and how many beams
    the mode count sent back for a finer scan."""

    alphas: FloatArray
    evaluations: int
    rescans: int


def scan_roots(batch: BeamBatch, n_modes: int = 3, scan: Scan = DEFAULT_SCAN) -> ScanResult:
    """The first ``n_modes`` roots ``α_n`` of ``det G(α) = 0`` of every beam, ``(B, n_modes)``.

    Per beam, ``det G`` (the matrix of :class:`CharacteristicSystem`, blocks opened only at
    that beam's own springed joints) is scanned upwards in ``α`` (:class:`Scan`). A sign
    change brackets a root, refined by Brent's method. A local minimum of ``|det G|`` without
    a sign change may hide two roots closer than the grid (a jam splitting the auger into two
    nearly independent parts, or buried modes): it is searched (Brent's minimiser) until the
    determinant changes sign, which brackets both, or the minimum is found to be positive
    (none) or zero to rounding (a double root, reported twice). The scan is sequential per
    beam, so it runs compiled (``_roots.c``; its determinant, ``_roots_det.c``, is that of
    :mod:`augerviz.models.characteristic`).

    The scan is then certified by :func:`mode_count` just above the last root: if the beam has
    more natural frequencies there than the scan found, the scan is repeated 4, 16 and 64
    times finer (``ScanResult.rescans`` counts the beams that needed it).
    """
    if n_modes < 1:
        raise ValueError(f"n_modes = {n_modes}: must be ≥ 1")
    out = np.empty((batch.size, n_modes))
    evaluations, rescans = _roots.natural_alphas(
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
    return ScanResult(out, int(evaluations), int(rescans))


def natural_alphas(batch: BeamBatch, n_modes: int = 3, **settings: float) -> FloatArray:
    """The first ``n_modes`` roots ``α_n`` of every beam, ``(B, n_modes)``; ``settings`` are
    fields of :class:`Scan`."""
    return scan_roots(batch, n_modes, Scan(**settings) if settings else DEFAULT_SCAN).alphas


def compiled_determinant(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """``det G(α)`` of a one-beam batch as the compiled root finder sees it (for tests)."""
    return _at_each_alpha(_roots.determinant, batch, alpha)


def mode_count(batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    """How many natural frequencies of a one-beam batch lie below each ``α`` (``nan`` where the
    count cannot tell: exactly at a root, or with a segment shorter than 1e-3 L).

    The Wittrick–Williams count (``_roots_count.c``): the negative eigenvalues of the nodal
    dynamic stiffness matrix of the tube cut into pieces too short to have a clamped–clamped
    natural frequency below ``α``. It needs no scan, so it certifies one.
    """
    return _at_each_alpha(_roots.mode_count, batch, alpha)


def _at_each_alpha(kernel: Callable[..., None], batch: BeamBatch, alpha: ArrayLike) -> FloatArray:
    if batch.size != 1:
        raise ValueError(f"batch of {batch.size} beams: one beam expected")
    a = np.ascontiguousarray(alpha, dtype=float)
    out = np.empty_like(a)
    kernel(batch.nondimensional(), batch.n_segments, a, out)
    return out


def unstable_modes(batch: BeamBatch) -> NDArray[np.int64]:
    """How many modes of each beam have ω² ≤ 0 (the compressive load buckles it): the mode
    count just above ``α = 0``. Only beams under compression can have any."""
    out = np.zeros(batch.size, dtype=np.int64)
    loaded = np.flatnonzero(np.any(batch.segment_compression_n > 0.0, axis=1))
    if loaded.size:
        counts = np.empty(loaded.size)
        alphas = np.full(loaded.size, _UNSTABLE_ALPHA)
        _roots.mode_counts(batch.take(loaded).nondimensional(), batch.n_segments, alphas, counts)
        out[loaded] = np.where(np.isfinite(counts), counts, 0.0)
    return out


#: α at which the count tells stable from buckled (ω² = α⁴ EI/(mL⁴): far below any mode).
_UNSTABLE_ALPHA = 1e-3
