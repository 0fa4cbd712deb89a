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

The pieces: this module holds the tube as a batch of segmented beams and its nondimensional
groups; :mod:`augerviz.models.transfer` the segment transfer matrices;
:mod:`augerviz.models.characteristic`
the characteristic matrix ``G(α)``; :mod:`augerviz.models.roots` the root scan (compiled,
``_roots.c``, which also searches the minima of ``|det G|`` for roots closer than its grid).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray

__all__ = ["BeamBatch", "omega_scale_rad_per_s"]


#: Row k of the scale factors of :meth:`BeamBatch.nondimensional` is (L/EI)·L^(k−1).
_POWERS = np.array([-1.0, 0.0, 1.0, 2.0, 3.0])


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
