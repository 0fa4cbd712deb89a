"""The gear-mesh harmonics of Eq. (10) with slow modulations, by least squares.

``ξ(t) = Re Σ_n Σ_j a_{n,j} m_j(t) e^{i n φ(t)}``: the carriers ``e^{i n φ}`` of the mesh
phase ``φ`` and, per carrier, three slow modulations ``m_j`` (:func:`modulators`) — the
shaft-rate sidebands of a gear whose mesh amplitude swings once per turn, or a slow amplitude
drift when the window is shorter than two turns. :func:`fit_harmonics` estimates the ``a``
of a window on a Tukey-tapered projection (the taper keeps the orders orthogonal over a
partial mesh period; an order's three regressors share one 3 × 3 Gram matrix);
:meth:`HarmonicFit.synthesize` gives ``ξ(t)`` and its derivative in ``φ`` (the Gauss–Newton
refinement of :mod:`augerviz.signals.order_tracking`); :func:`captured_power` scores a phase.

No I/O: numpy and scipy only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from augerviz._types import ComplexArray, FloatArray

__all__ = [
    "HarmonicFit",
    "captured_by_order",
    "captured_power",
    "fit_harmonics",
    "mesh_carriers",
    "modulators",
    "phasor",
    "taper",
]


#: Tukey taper of the amplitude projection (orders stay orthogonal over a partial period).
_TAPER = 0.3
#: Ridge on the per-order Gram matrix (relative; the modulators are well conditioned).
_RIDGE = 1e-9
#: Shaft turns a window needs before the sidebands are resolved from their carrier.
_MIN_TURNS = 2.0


def phasor(angle_rad: FloatArray) -> ComplexArray:
    """``e^{iθ}`` in complex64, the carriers' precision (|error| ≲ 3·10⁻⁷). The angle is
    reduced to one turn in float64 first, so a window's thousands of radians keep it; float32
    cos and sin then cost a fifth of a complex128 ``exp``, and every carrier, modulation and
    demodulation of a window starts here."""
    turns = np.asarray(angle_rad, dtype=np.float64) * (0.5 / math.pi)
    reduced = ((turns - np.floor(turns)) * (2.0 * math.pi)).astype(np.float32)
    out = np.empty(reduced.shape, np.complex64)
    out.real = np.cos(reduced)
    out.imag = np.sin(reduced)
    return out


def mesh_carriers(phase: FloatArray, count: int) -> ComplexArray:
    """``e^{−i k φ(t)}`` for ``k = 1 … count``, ``(count, n)``, by doubling products
    (``E_{j+k} = E_j E_k``: log₂ sequential steps, so rounding does not pile up over the
    orders; complex64: the subtraction needs ~10⁻⁶, and the matrix is the memory traffic)."""
    out = np.empty((count, phase.size), np.complex64)
    out[0] = phasor(-phase)
    k = 1
    while k < count:
        m = min(k, count - k)
        np.multiply(out[:m], out[k - 1], out=out[k : k + m])
        k += m
    return out


def modulators(phase: FloatArray, gear_teeth: int) -> ComplexArray:
    """``(n, 3)`` slow modulations of every carrier: the shaft sidebands ``e^{∓iθ}``
    (``θ = φ/Q``, a gear's amplitude modulation once per turn) when the window holds
    ``_MIN_TURNS`` shaft turns; else, the sidebands being unresolved, a linear and a
    quadratic drift of the amplitude (Legendre polynomials over the window)."""
    n = phase.size
    turns = abs(float(phase[-1] - phase[0])) / (2.0 * math.pi * gear_teeth)
    if turns >= _MIN_TURNS:
        shaft = phasor(phase / gear_teeth)
        return np.stack([np.conj(shaft), np.ones(n, np.complex64), shaft], axis=1)
    u = np.linspace(-1.0, 1.0, n)
    return np.stack([u, np.ones(n), 1.5 * u * u - 0.5], axis=1).astype(np.complex64)


@functools.lru_cache(maxsize=16)
def taper(n: int) -> FloatArray:
    """The Tukey taper of an ``n``-sample projection (cached, read-only)."""
    w = scipy.signal.windows.tukey(n, _TAPER)
    w.flags.writeable = False
    window: FloatArray = w
    return window


@dataclass(frozen=True, eq=False)
class HarmonicFit:
    """The fitted model (module doc): ``coef[k, j, c]`` for ``m_j(t) e^{ikφ}``
    (:func:`modulators`)."""

    coef: ComplexArray
    carriers: ComplexArray
    modulators: ComplexArray

    def synthesize(self, derivative: bool = False) -> tuple[FloatArray, FloatArray | None]:
        """The fitted harmonics ``(n, c)`` and, optionally, their derivative in ``φ``."""
        k, _, c = self.coef.shape
        blocks = [self.coef]
        if derivative:
            blocks.append(1j * np.arange(1, k + 1)[:, None, None] * self.coef)
        stacked = np.concatenate(blocks, axis=2).reshape(k, -1).astype(np.complex64)
        # Sᴴ E is the conjugate of the synthesis conj(E)ᵀ S, laid out along time: a third
        # cheaper than the (n, ·) product, and Re(conj(z) m) = Re(z conj(m)) needs no conj
        # of it.
        m = self.modulators
        zt = (np.conj(stacked).T @ self.carriers).reshape(m.shape[1], len(blocks) * c, -1)
        if m.shape[1] == 1:  # the carriers alone (``fit_harmonics(modulated=False)``)
            total = zt[0].real
        else:  # the middle modulator is 1 (:func:`modulators`)
            total = zt[1].real + (zt[0] * np.conj(m[:, 0]) + zt[2] * np.conj(m[:, 2])).real
        fitted = np.ascontiguousarray(total[:c].T, dtype=np.float64)
        slope = np.ascontiguousarray(total[c:].T, dtype=np.float64) if derivative else None
        return fitted, slope


def fit_harmonics(
    x: FloatArray,
    phase: FloatArray,
    carriers: ComplexArray,
    gear_teeth: int,
    *,
    modulated: bool = True,
) -> HarmonicFit:
    """Least-squares amplitudes of the ``carriers`` of ``φ`` and of their slow modulations
    (module doc); ``modulated=False``: of the carriers alone, one constant amplitude an order
    (the model a phase is refined on: a slow phase error ``δ(t)`` is, to first order, the
    amplitude drift ``i n δ(t)`` of every order, which the modulations would absorb)."""
    count = carriers.shape[0]
    weight = taper(x.shape[0])
    wx = (weight[:, None] * x).astype(np.complex64)
    total = float(weight.sum())
    if not modulated:
        proj = (carriers @ wx).astype(np.complex128)
        ones = np.ones((x.shape[0], 1), np.complex64)
        return HarmonicFit(proj[:, None, :] * (2.0 / total), carriers, ones)
    mods = modulators(phase, gear_teeth)
    low = np.conj(mods[:, [0]]).astype(np.complex64)
    high = np.conj(mods[:, [2]]).astype(np.complex64)
    # Demodulate by each modulator first: one product with the carriers serves all three.
    proj = carriers @ np.concatenate([wx * low, wx, wx * high], axis=1)  # (K, 3c)
    proj = proj.reshape(count, 3, x.shape[1]).astype(np.complex128)
    # Gram of one order's three regressors, the same for every order (the orders are
    # orthogonal under the taper): G_{jj'} = Σ w m̄_j m_j' / Σ w.
    # complex64, as the projection: a 3 × 3 product over the window, 10⁻⁷ relative.
    weighted = mods * weight.astype(np.float32)[:, None]
    gram = (np.conj(weighted).T @ mods).astype(np.complex128) / total
    gram += _RIDGE * np.eye(3)
    coef = np.einsum("ij,kjc->kic", np.linalg.inv(gram), proj) * (2.0 / total)
    return HarmonicFit(coef, carriers, mods)


def captured_power(x: FloatArray, carriers: ComplexArray) -> float:
    """Power the carriers of a phase capture: the better the phase, the more. Under
    the taper, as the fit: untapered, a slightly wrong phase can capture more through the
    leakage between orders over a partial mesh period."""
    return float(np.sum(captured_by_order(x, carriers)))


def captured_by_order(x: FloatArray, carriers: ComplexArray) -> FloatArray:
    """:func:`captured_power` order by order, ``(count,)``."""
    proj = carriers @ (taper(x.shape[0])[:, None] * x).astype(np.complex64)
    return np.asarray(np.sum(np.abs(proj) ** 2, axis=1), dtype=np.float64)
