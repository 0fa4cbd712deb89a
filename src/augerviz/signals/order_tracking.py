"""Synchronous least-squares subtraction of the gear-mesh harmonics (order tracking).

The paper notches the harmonics of Eq. (11) ``f_n = Q f_r n`` with Eq. (12) band-stops
(:mod:`augerviz.signals.harmonics`). A notch also removes a mode sitting within a few hertz of a
harmonic, leaves shoulders at its stop-band edges, and misses a harmonic whose rpm wanders
inside the window. Here the tooth-meshing vibration of Eq. (10),
``ξ(t) = Σ_n Ξ_n cos(n φ(t) + Φ_n)`` with the mesh phase ``φ(t) = 2π Q ∫ f_r dt``, is instead
*estimated and subtracted*:

1. ``φ₀(t)`` from the telemetry's rotation speed, per sample, read two ways — held from row
   to row, and interpolated between rows (a continuous speed) — the one whose harmonics
   capture more of the signal kept.
2. Refinement on the signal itself (the telemetry is read once a second and is noisy, the
   real speed wanders), on the channel with the most power (the mesh phase is common),
   decimated to 3× its 32nd order: first demodulation — each harmonic ``n`` demodulated,
   ``z_n(t) = x(t) e^{−i n φ(t)}``, averaged over ``k/f_mesh`` ≥ 1 s (a boxcar whose nulls
   fall on the other harmonics), its unwrapped phase ``n δφ(t)`` pooled with weights
   ``n² |z_n|²`` over orders ≤ 1, 3, 8 (coarse: it tolerates a large speed error), bridged
   across the hops where ``|z_n|`` dips under 0.3 of its median (a strong mode about a hertz
   from the harmonic beats with it and cancels it there: unwrapping the angle through those
   dips can slip the order-1 phase by a fraction of a turn for the rest of the window, and
   the later passes lock onto the slipped phase; :mod:`augerviz.signals.demodulation`); then
   Gauss–Newton on the carriers ``h(φ) = Re Σ a_n e^{i n φ}`` (constant amplitudes: the
   slow modulations of step 3 would absorb a slow phase error, ``n δ(t)`` being an amplitude
   drift of every order, and the step then leaves it: 0.015 rad after four steps on a
   wandering 10 rpm window, 0.0005 rad on the carriers alone),
   ``x − h(φ + δ) ≈ r − h′(φ) δ`` with ``δ(t)`` a cubic spline on 0.5 s knots and a
   curvature penalty, over orders ≤ 8 and ≤ 32 (fine: a held telemetry row bends the phase
   at every row). A refined phase is kept only if its carriers capture more of the (tapered)
   signal than the best so far, so a strong mode next to a harmonic does not turn into phase
   noise; knots of 0.5 s cannot follow the beat of a mode more than a hertz from a harmonic.
   Last, one pass on 0.25 s knots (a random walk of the speed bends the phase faster),
   kept only if *most* orders capture more: knots this fine can follow a mode's beat, which
   raises the captured power of its own order and puts phase noise on the others.
3. Amplitudes by least squares on the carriers ``e^{i n φ(t)}`` and their slow modulations,
   per channel: the shaft-rate sidebands ``e^{i(nφ ± φ/Q)}`` (a gear's amplitude modulation
   once per turn) when the window holds two shaft turns, else a linear and a quadratic
   amplitude drift. The projection is tapered (Tukey), which keeps the orders orthogonal over
   a partial mesh period; the three regressors of an order share one 3 × 3 Gram matrix.
   ``Re(Σ a e^{i n φ(t)} m(t))`` is subtracted. Over a 20 s window this removes only ≈ 0.1 Hz
   around each harmonic and sideband: a mode 1 Hz away keeps its peak, and a mode *on* a
   harmonic keeps its skirts (its half-power width ``2ζf`` is 1–10 Hz).

Stick-slip (a torque catch once a revolution, the speed drooping within 0.1 s and recovering in
1–2 s) bends the phase faster than a 1 s boxcar or 0.25 s knots follow: from the start, a
second chain demodulates order 1 alone over five mesh periods (≈ 0.1 s at 50 Hz; its nulls
still fall on the other harmonics), which follows a phase error of a mesh cycle or more, then
single orders 3 and 8 in turn on the same boxcar, each kept only if it captures more (one order
at a time: a mode beside one harmonic beats with it within the short boxcar and would pull a
pooled estimate). If the order-1 phase captures no more than the phase it started from, the
window has no bend of that size and the chain stops there (the single orders would sharpen the
short boxcar's noise). The chain competes with the slow one on captured power, and the
Gauss–Newton passes start from the winner.

No I/O: numpy only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from augerviz._types import ComplexArray, FloatArray
from augerviz.errors import InputError
from augerviz.signals.demodulation import demodulation_pass
from augerviz.signals.mesh_harmonics import (
    captured_by_order,
    captured_power,
    fit_harmonics,
    mesh_carriers,
)
from augerviz.signals.spectrum import decimate_for_band, design_grid_hz

__all__ = [
    "MAX_ORDERS",
    "MIN_MESH_HZ",
    "OrderTrack",
    "mesh_phase_rad",
    "subtract_orders",
]


#: At most this many mesh harmonics are estimated (a gearbox's spectrum fades; Eq. 10).
MAX_ORDERS = 64
#: Below this mesh frequency the drill is taken as stopped: nothing to subtract.
MIN_MESH_HZ = 0.5
#: The demodulation boxcar lasts at least this long (s).
_MIN_BOXCAR_S = 1.0
#: Highest order used by each successive demodulation pass.
_REFINE_ORDERS = (1, 3, 8)
#: The fast chain (stick-slip): mesh periods per boxcar, and the orders demodulated in turn.
_FAST_PERIODS = 5
_FAST_ORDERS = (1, 3, 8)
#: The fast chain replaces the slow one only if it captures this much more (relative).
_FAST_MARGIN = 0.01
#: Highest order used by each Gauss–Newton pass.
_NEWTON_ORDERS = (8, 32)
#: The reference channel's rate over its highest refined order's frequency.
_REF_OVERSAMPLE = 3.0
#: Orders whose captured power judges a phase (the low orders carry most of it).
_CHECK_ORDERS = 12
#: Knot spacing of the Gauss–Newton phase correction (s), and of its last, finer pass.
_KNOT_S = 0.5
_FINE_KNOT_S = 0.25
#: Orders under this fraction of the strongest order's captured power do not vote on a step.
_VOTER_LEVEL = 1e-3
#: Curvature penalty of the correction, relative to the mean normal-matrix diagonal.
_SMOOTHNESS = 0.05


@dataclass(frozen=True, eq=False)
class OrderTrack:
    """A window with the mesh harmonics subtracted.

    ``samples``: the residual, ``(n, channels)``; ``mesh_phase_rad``: the refined ``φ(t)``;
    ``mesh_frequency_hz``: its mean rate; ``harmonics_hz``: the subtracted orders at the
    telemetry's mean mesh frequency, Eq. (11) (empty when the drill is stopped);
    ``amplitudes``: ``|a_n|`` per harmonic and channel;
    ``phase_correction_rad``: RMS of the refinement ``φ − φ₀``.
    """

    samples: FloatArray
    mesh_phase_rad: FloatArray
    mesh_frequency_hz: float
    harmonics_hz: FloatArray
    amplitudes: FloatArray
    phase_correction_rad: float


def mesh_phase_rad(
    rotation_speed_rpm: float | ArrayLike,
    n_samples: int,
    sample_rate_hz: float,
    gear_teeth: int,
) -> FloatArray:
    """``φ(t) = 2π Q ∫ f_r dt`` (Eqs. 10–11) at each sample, from a scalar or per-sample rpm."""
    rpm = np.broadcast_to(np.asarray(rotation_speed_rpm, dtype=np.float64), (n_samples,))
    mesh_hz = np.abs(np.nan_to_num(rpm, nan=0.0)) * gear_teeth / 60.0
    phase = np.empty(n_samples)
    if n_samples:
        phase[0] = 0.0
        phase[1:] = np.cumsum(mesh_hz[:-1]) * (2.0 * math.pi / sample_rate_hz)
    return phase


@functools.lru_cache(maxsize=8)
def _cubic_bspline(knot: int) -> FloatArray:
    """The four uniform cubic B-spline pieces over one knot interval sampled at ``knot``
    points, ``(knot, 4)``: sample ``s`` of interval ``i`` weighs coefficients ``i … i+3``."""
    u = np.arange(knot) / knot
    u2, u3 = u * u, u * u * u
    pieces = np.stack([(1 - u) ** 3, 3 * u3 - 6 * u2 + 4, -3 * u3 + 3 * u2 + 3 * u + 1, u3], axis=1)
    pieces /= 6.0
    pieces.flags.writeable = False
    return pieces


def _gauss_newton(
    x: FloatArray,
    phase: FloatArray,
    carriers: ComplexArray,
    gear_teeth: int,
    rate: float,
    *,
    knot_s: float = _KNOT_S,
) -> FloatArray:
    """One Gauss–Newton step on the phase: ``x − h(φ + δ) ≈ r − h′(φ) δ`` with ``δ(t)`` a
    cubic spline on knots every ``knot_s`` and a curvature penalty (step 2): smooth enough
    not to follow the beat of a mode a hertz from a harmonic, fine enough for a wander of a
    few seconds' period."""
    fit = fit_harmonics(x, phase, carriers, gear_teeth, modulated=False)
    fitted, slope = fit.synthesize(derivative=True)
    assert slope is not None
    n = x.shape[0]
    knot = max(2, round(knot_s * rate))
    intervals = math.ceil(n / knot)
    m = intervals + 3
    pieces = _cubic_bspline(knot)
    # Per interval, the same four pieces: the normal equations are products of the
    # interval-folded weights with the pieces' pairwise products (no per-sample scatter).
    w = np.zeros(intervals * knot)
    b = np.zeros(intervals * knot)
    w[:n] = np.sum(slope * slope, axis=1)
    b[:n] = np.sum(slope * (x - fitted), axis=1)
    w, b = w.reshape(intervals, knot), b.reshape(intervals, knot)
    pairs = (pieces[:, :, None] * pieces[:, None, :]).reshape(knot, 16)
    gram = (w @ pairs).reshape(intervals, 4, 4)
    proj = b @ pieces  # (intervals, 4)
    rhs = np.zeros(m)
    bands = np.zeros((4, m))  # upper form for solveh_banded: row 3 − d holds diagonal d
    for p in range(4):
        rhs[p : p + intervals] += proj[:, p]
        for q in range(p, 4):
            bands[3 - (q - p), q : q + intervals] += gram[:, p, q]
    diag = bands[3].copy()
    if not np.any(diag > 0):
        return phase
    # Penalty μ Σ (c_{i−1} − 2c_i + c_{i+1})² on the spline coefficients.
    mu = _SMOOTHNESS * float(np.mean(diag))
    bands[3] += mu * np.r_[1, 5, np.full(m - 4, 6), 5, 1]
    bands[2, 1:] -= mu * np.r_[2, np.full(m - 3, 4), 2]
    bands[1, 2:] += mu
    bands[3] += 1e-9 * float(np.max(diag))
    try:
        coef = scipy.linalg.solveh_banded(bands, rhs)
    except (np.linalg.LinAlgError, ValueError):
        return phase
    windows = np.stack([coef[p : p + intervals] for p in range(4)], axis=1)  # (intervals, 4)
    step = (windows @ pieces.T).ravel()[:n]
    tracked: FloatArray = phase + step
    return tracked


def _refined_phase(
    ref: FloatArray,
    starts: list[FloatArray],
    *,
    count: int,
    mesh_hz: float,
    rate: float,
    gear_teeth: int,
) -> tuple[int, FloatArray]:
    """Step 2 on the reference channel: the better of the ``starts`` (the telemetry read two
    ways), demodulation passes, then Gauss–Newton passes; a phase is kept only if its carriers
    capture more of the signal than the best so far (a strong mode next to a harmonic must not
    turn into phase noise). Returns the index of the start used and the refined phase."""
    orders = np.arange(1, count + 1)
    check = min(count, _CHECK_ORDERS)
    built: list[tuple[FloatArray, ComplexArray]] = []

    def carriers_of(p: FloatArray, k: int) -> ComplexArray:
        # A phase is judged, refined from and fitted with: build its carriers once.
        for q, e in built:
            if q is p and e.shape[0] >= k:
                return e[:k]
        e = mesh_carriers(p, max(k, check))
        built.append((p, e))
        return e[:k]

    def captured(p: FloatArray) -> float:
        return captured_power(ref, carriers_of(p, check))

    def demodulated(p: FloatArray, use: NDArray[np.int64], boxcar: int) -> FloatArray:
        # A phase judged already has e^{−iφ} as its first carrier: the pass need not rebuild it.
        base = next((e[0] for q, e in built if q is p), None)
        return demodulation_pass(ref, p, use, boxcar, base)

    powers = [captured(p) for p in starts]
    start = int(np.argmax(powers))
    best, best_power = starts[start], powers[start]
    # A boxcar of k mesh periods has its nulls on every other harmonic.
    periods = max(1, math.ceil(_MIN_BOXCAR_S * mesh_hz))
    width = max(1, round(periods / mesh_hz * rate))
    phase = best
    for limit in _REFINE_ORDERS:
        phase = demodulated(phase, orders[orders <= limit], width)
    if (power := captured(phase)) > best_power:
        best, best_power = phase, power
    # Stick-slip bends the phase within a tenth of a second (module doc): order 1 over a few
    # mesh periods, then single orders, each kept only if it captures more.
    fast_width = max(1, round(_FAST_PERIODS / mesh_hz * rate))
    fast = demodulated(starts[start], orders[:1], fast_width)
    fast_power = captured(fast)
    # A catch bends order 1 by a mesh cycle or more; if its short-boxcar phase captures no
    # more than the phase it started from, there is no such bend for the single orders to
    # sharpen (they would refine the boxcar's noise): the chain ends there.
    for k in _FAST_ORDERS[1:] if fast_power > powers[start] else ():
        if k > count:
            break
        trial = demodulated(fast, orders[k - 1 : k], fast_width)
        if (power := captured(trial)) > fast_power:
            fast, fast_power = trial, power
    # By a margin: on a phase already right, the short boxcar's noise must not win by rounding.
    if fast_power > (1.0 + _FAST_MARGIN) * best_power:
        best, best_power = fast, fast_power
    for limit in sorted({min(limit, count) for limit in _NEWTON_ORDERS}):
        phase = _gauss_newton(ref, best, carriers_of(best, limit), gear_teeth, rate)
        if (power := captured(phase)) > best_power:
            best, best_power = phase, power
    # Last, the same on knots a quarter of a second apart, orders ≤ 32: a random walk of
    # the speed bends the phase faster than half-second knots follow.
    # Knots this fine can also follow the beat of a mode a hertz from a harmonic, which
    # captures *more* power at that order: the step is kept only if most orders capture more.
    limit = min(count, max(_NEWTON_ORDERS))
    fine = _gauss_newton(ref, best, carriers_of(best, limit), gear_teeth, rate, knot_s=_FINE_KNOT_S)
    if _most_orders_gain(ref, carriers_of(best, limit), carriers_of(fine, limit)):
        best = fine
    return start, best


def _most_orders_gain(x: FloatArray, before: ComplexArray, after: ComplexArray) -> bool:
    """Whether more than half of the orders capture more of ``x`` with the carriers ``after``
    than ``before`` (:func:`~augerviz.signals.mesh_harmonics.captured_by_order`):
    a better speed raises most orders; a phase bent by one mode's beat raises that order and
    puts phase noise on the others. Orders ``_VOTER_LEVEL`` under the strongest do not vote."""
    was = captured_by_order(x, before)
    gain = captured_by_order(x, after) - was
    # An order 30 dB under the strongest is noise at the laser: its vote is a coin.
    voters = was >= _VOTER_LEVEL * float(was.max())
    return bool(np.mean(gain[voters] > 0) > 0.5)


def subtract_orders(
    samples: ArrayLike,
    sample_rate_hz: float,
    rotation_speed_rpm: float | ArrayLike,
    gear_teeth: int,
    max_frequency_hz: float,
    *,
    refine: bool = True,
    max_orders: int = MAX_ORDERS,
    alternative_rpm: ArrayLike | None = None,
) -> OrderTrack:
    """Estimate and subtract the mesh harmonics up to ``max_frequency_hz`` (module doc).

    ``samples``: ``(n,)`` or ``(n, channels)``, free of NaN (fill dropout first);
    ``rotation_speed_rpm``: scalar or one value per sample (NaN: unknown, taken as stopped).
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise InputError(f"samples must be (n,) or (n, channels), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("samples must be free of NaN/Inf (fill the dropout first)")
    n = x.shape[0]
    phase0 = mesh_phase_rad(rotation_speed_rpm, n, sample_rate_hz, gear_teeth)
    duration = n / sample_rate_hz
    mesh_hz = float(phase0[-1] / (2.0 * math.pi) / max(duration - 1.0 / sample_rate_hz, 1e-12))
    top = min(float(max_frequency_hz), 0.45 * sample_rate_hz)
    count = min(int(top // mesh_hz) if mesh_hz > 0 else 0, max_orders)
    if not (n >= 16 and mesh_hz >= MIN_MESH_HZ and count >= 1):
        return OrderTrack(x.copy(), phase0, mesh_hz, np.empty(0), np.empty((0, x.shape[1])), 0.0)
    orders = np.arange(1, count + 1)
    phase = phase0
    if refine:
        alternative = None
        if alternative_rpm is not None and not np.array_equal(
            np.broadcast_to(alternative_rpm, (n,)),
            np.broadcast_to(rotation_speed_rpm, (n,)),
        ):
            alternative = mesh_phase_rad(alternative_rpm, n, sample_rate_hz, gear_teeth)
        # The channel with the most power carries the refinement (the phase is common), at
        # a rate just above its highest order (the phase is slow; every sample costs).
        # Column by column: numpy's axis-0 variance of an (n, 3) window walks it with a
        # stride, at 6x the cost.
        ref = x[:, [int(np.argmax([np.var(x[:, c]) for c in range(x.shape[1])]))]]
        high = design_grid_hz(min(count, max(_NEWTON_ORDERS)) * mesh_hz)
        ref_d, rate_d, q = decimate_for_band(ref, sample_rate_hz, high, oversample=_REF_OVERSAMPLE)
        starts = [phase0] if alternative is None else [phase0, alternative]
        start, refined = _refined_phase(
            ref_d,
            [p[::q][: ref_d.shape[0]] for p in starts],
            count=min(count, int(0.45 * rate_d // mesh_hz)),
            mesh_hz=mesh_hz,
            rate=rate_d,
            gear_teeth=gear_teeth,
        )
        phase0 = starts[start]
        if q == 1:
            phase = refined
        else:
            at = np.arange(ref_d.shape[0]) * q
            phase = phase0 + np.interp(np.arange(n), at, refined - phase0[at])
    carriers = mesh_carriers(phase, count)
    fit = fit_harmonics(x, phase, carriers, gear_teeth)
    fitted, _ = fit.synthesize()
    residual = x - fitted
    amplitudes = np.abs(fit.coef[:, 1, :])
    refined_hz = float((phase[-1] - phase[0]) / (2.0 * math.pi) * sample_rate_hz / max(n - 1, 1))
    return OrderTrack(
        samples=residual,
        mesh_phase_rad=phase,
        mesh_frequency_hz=refined_hz,
        harmonics_hz=(orders * mesh_hz).astype(np.float64, copy=False),
        amplitudes=amplitudes,
        phase_correction_rad=float(np.sqrt(np.mean((phase - phase0) ** 2))),
    )
