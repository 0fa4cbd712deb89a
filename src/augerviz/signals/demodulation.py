"""The demodulation pass of the mesh-phase refinement (:mod:`augerviz.signals.order_tracking`,
step 2): each harmonic ``n`` of the signal demodulated with the current phase estimate,
``z_n(t) = x(t) e^{−i n φ(t)}``, averaged over a boxcar of whole mesh periods (its nulls fall
on the other harmonics), its unwrapped angle ``n δφ(t)`` pooled over ``orders`` with weights
``n² |z_n|²``, smoothed by a second boxcar, and added to the phase.

Where ``|z_n|`` dips under ``_DIP_LEVEL`` of its median the angle is bridged linearly instead
of unwrapped: a strong mode about a hertz from a harmonic beats with it and cancels it there,
its angle is noise, and unwrapping through the dip can slip the order-1 phase by a fraction of
a turn for the rest of the window (the later passes then lock onto the slipped phase). No I/O:
numpy only.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from augerviz._types import ComplexArray, FloatArray
from augerviz.signals.mesh_harmonics import phasor

__all__ = ["demodulation_pass"]


#: The boxcar is evaluated this many times per its length (unwrapping needs < π a step).
_HOPS_PER_BOXCAR = 16
#: A demodulated harmonic under this fraction of its median amplitude has no phase to read.
_DIP_LEVEL = 0.3


def _moving_means(z: ComplexArray, hops: int, hop: int) -> ComplexArray:
    """Means of ``z`` (samples, channels) over ``hops · hop`` samples, every ``hop`` samples."""
    m = z.shape[0] // hop
    blocks = z[: m * hop].reshape(m, hop, z.shape[1]).sum(axis=1)
    c = np.concatenate([np.zeros((1, z.shape[1]), complex), np.cumsum(blocks, axis=0)])
    means: ComplexArray = (c[hops:] - c[:-hops]) / (hops * hop)
    return means


def _median(values: FloatArray) -> float:
    """``np.median`` of a 1-D array, the same value (a partition and the mean of the middle
    one or two; NaN if any is) without its generic axis machinery: a pass takes several
    medians of a few hundred hops, where that machinery costs more than the partition."""
    half = values.size // 2
    kth = (half,) if values.size % 2 else (half - 1, half)
    part = np.partition(values, (*kth, -1))
    if np.isnan(part[-1]):
        return math.nan
    return float(part[half]) if len(kth) == 1 else float((part[half - 1] + part[half]) / 2.0)


def _bridged_phase(z: ComplexArray) -> FloatArray:
    """The unwrapped angle of ``z`` (hops, channels), bridged linearly across the hops whose
    amplitude dips under ``_DIP_LEVEL`` of the channel's median (module doc): there a
    mode's beat cancels the harmonic, the angle is noise, and unwrapping through it slipped
    the phase by a fraction of a turn for the rest of the window."""
    theta = np.empty(z.shape)
    hops = np.arange(z.shape[0])
    amplitude = np.abs(z)
    for c in range(z.shape[1]):
        kept = amplitude[:, c] >= _DIP_LEVEL * _median(amplitude[:, c])
        if 2 <= int(kept.sum()) < kept.size:
            theta[:, c] = np.interp(hops, hops[kept], np.unwrap(np.angle(z[kept, c])))
        else:
            theta[:, c] = np.unwrap(np.angle(z[:, c]))
    return theta


def demodulation_pass(
    x: FloatArray,
    phase: FloatArray,
    orders: NDArray[np.int64],
    width: int,
    base: ComplexArray | None = None,
) -> FloatArray:
    """One pass: ``phase`` plus the pooled phase drift of ``orders`` (module doc).

    ``base``: ``e^{−iφ}`` of ``phase`` (:func:`~augerviz.signals.mesh_harmonics.phasor` of
    ``−phase``, the first row of its :func:`~augerviz.signals.mesh_harmonics.mesh_carriers`)
    when the caller has it already; computed otherwise."""
    n = x.shape[0]
    hop = max(1, width // _HOPS_PER_BOXCAR)
    width = hop * _HOPS_PER_BOXCAR
    if n < width + 2 * hop or orders.size == 0:
        return phase
    drift_sum: FloatArray | None = None
    total = 0.0
    if base is None:
        base = phasor(-phase)
    power = np.ones(n, np.complex64)
    wanted = set(int(k) for k in orders)
    for k in range(1, int(orders.max()) + 1):
        power *= base  # e^{−i k φ} by recurrence
        if k not in wanted:
            continue
        z = _moving_means(x * power[:, None], _HOPS_PER_BOXCAR, hop)  # (m, channels)
        ref = z.mean(axis=0)
        theta = _bridged_phase(z * np.conj(np.where(ref == 0, 1.0, ref)))
        w = k * k * np.mean(np.abs(z) ** 2, axis=0)  # (channels,)
        part: FloatArray = (theta / k) @ w
        drift_sum = part if drift_sum is None else drift_sum + part
        total += float(w.sum())
    if total <= 0.0 or drift_sum is None:
        return phase
    mean_drift = drift_sum / total
    # A second boxcar (triangular overall): its sidelobes keep a strong mode a few hertz from
    # a harmonic from leaking into the phase as a modulation (sidebands after subtraction).
    h = _HOPS_PER_BOXCAR
    padded = np.pad(mean_drift, (h // 2, h - 1 - h // 2), mode="reflect", reflect_type="odd")
    drift = np.convolve(padded, np.ones(h) / h, mode="valid")
    drift -= drift.mean()
    centres = np.arange(drift.size) * hop + 0.5 * (width - 1)
    out: FloatArray = phase + np.interp(np.arange(n), centres, drift)
    # Beyond the first and last boxcar centre the drift continues at its end slopes.
    edge = min(drift.size - 1, _HOPS_PER_BOXCAR)
    first, last = int(centres[0]) + 1, int(centres[-1]) + 1
    head = np.arange(0, first)
    tail = np.arange(last, n)
    out[:first] += (head - centres[0]) * (drift[edge] - drift[0]) / (centres[edge] - centres[0])
    out[last:] += (
        (tail - centres[-1]) * (drift[-1] - drift[-1 - edge]) / (centres[-1] - centres[-1 - edge])
    )
    return out
