"""Synchronous least-squares subtraction of the gear-mesh harmonics (order tracking).

The paper notches the harmonics of Eq. (11) ``f_n = Q f_r n`` with Eq. (12) band-stops
(:mod:`augerviz.signals.harmonics`). A notch also removes a mode sitting within a few hertz of a
harmonic, leaves shoulders at its stop-band edges, and misses a harmonic whose rpm wanders
inside the window. Here the tooth-meshing vibration of Eq. (10),
``ξ(t) = Σ_n Ξ_n cos(n φ(t) + Φ_n)`` with the mesh phase ``φ(t) = 2π Q ∫ f_r dt``, is instead
*estimated and subtracted*:

1. ``φ₀(t)`` from the telemetry's rotation speed (per sample, held from row to row).
2. Refinement on the signal itself (the telemetry is read every 2 s and is noisy, the real
   speed wanders): each harmonic ``n`` is demodulated, ``z_n(t) = x(t) e^{−i n φ(t)}``, and
   averaged over ``k/f_mesh`` ≥ 1 s (a boxcar whose nulls fall on the other harmonics and
   which suppresses a mode ≥ 1 Hz away); its unwrapped phase is ``n δφ(t)``. The phase
   corrections of the harmonics are pooled with weights ``n² |z_n|²`` and ``φ ← φ + δφ``;
   first from the lowest harmonics (they tolerate the largest speed error), then from up to
   the first 8 and 24, twice each (the boxcar attenuates a fast wander by a few per cent, and
   each pass removes most of what is left), on the channel with the most power (the mesh
   phase is common to all). After every second pass the refined phase is kept only if its
   harmonics leave less residual power than the best phase so far (a strong mode next to a
   harmonic must not turn into phase noise).
3. Amplitudes by projection on ``e^{i n φ(t)}`` per channel (constant ``Ξ_n, Φ_n`` as in
   Eq. 10) plus two Jacobi sweeps (least squares over a partial mesh period), and
   ``Re(a_n e^{i n φ(t)})`` subtracted. Over a 20 s window the projection removes only
   ≈ 0.1 Hz around each harmonic: a mode 1 Hz away keeps its peak, and a mode *on* a
   harmonic keeps its skirts (its half-power width ``2ζf`` is 1–10 Hz).

No I/O: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.errors import InputError

__all__ = ["MAX_ORDERS", "MIN_MESH_HZ", "OrderTrack", "mesh_phase_rad", "subtract_orders"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: At most this many mesh harmonics are estimated (a gearbox's spectrum fades; Eq. 10).
MAX_ORDERS = 64
#: Below this mesh frequency the drill is taken as stopped: nothing to subtract.
MIN_MESH_HZ = 0.5
#: The demodulation boxcar lasts at least this long (s).
_MIN_BOXCAR_S = 1.0
#: Jacobi sweeps after the projection (least squares over a partial mesh period).
_LS_SWEEPS = 2
#: Highest order used by each successive refinement pass.
_REFINE_ORDERS = (1, 3, 8, 8, 24, 24)
#: The boxcar is evaluated this many times per its length (unwrapping needs < π a step).
_HOPS_PER_BOXCAR = 16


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
    rotation_speed_rpm: float | ArrayLike, n_samples: int, sample_rate_hz: float, gear_teeth: int
) -> FloatArray:
    """``φ(t) = 2π Q ∫ f_r dt`` (Eqs. 10–11) at each sample, from a scalar or per-sample rpm."""
    rpm = np.broadcast_to(np.asarray(rotation_speed_rpm, dtype=np.float64), (n_samples,))
    mesh_hz = np.abs(np.nan_to_num(rpm, nan=0.0)) * gear_teeth / 60.0
    phase = np.empty(n_samples)
    if n_samples:
        phase[0] = 0.0
        phase[1:] = np.cumsum(mesh_hz[:-1]) * (2.0 * math.pi / sample_rate_hz)
    return phase


def _moving_means(z: ComplexArray, hops: int, hop: int) -> ComplexArray:
    """Means of ``z`` (samples, channels) over ``hops · hop`` samples, every ``hop`` samples."""
    m = z.shape[0] // hop
    blocks = z[: m * hop].reshape(m, hop, z.shape[1]).sum(axis=1)
    c = np.concatenate([np.zeros((1, z.shape[1]), complex), np.cumsum(blocks, axis=0)])
    return (c[hops:] - c[:-hops]) / (hops * hop)


def _refine_phase(
    x: FloatArray, phase: FloatArray, orders: NDArray[np.int64], width: int
) -> FloatArray:
    """One refinement pass: the pooled phase drift of ``orders`` (module doc, step 2)."""
    n = x.shape[0]
    hop = max(1, width // _HOPS_PER_BOXCAR)
    width = hop * _HOPS_PER_BOXCAR
    if n < width + 2 * hop or orders.size == 0:
        return phase
    drift = 0.0
    total = 0.0
    base = np.exp(-1j * phase)
    power = np.ones(n, complex)
    wanted = set(int(k) for k in orders)
    for k in range(1, int(orders.max()) + 1):
        power *= base  # e^{−i k φ} by recurrence
        if k not in wanted:
            continue
        z = _moving_means(x * power[:, None], _HOPS_PER_BOXCAR, hop)  # (m, channels)
        ref = z.mean(axis=0)
        theta = np.unwrap(np.angle(z * np.conj(np.where(ref == 0, 1.0, ref))), axis=0)
        w = k * k * np.mean(np.abs(z) ** 2, axis=0)  # (channels,)
        drift = drift + (theta / k) @ w
        total += float(w.sum())
    if total <= 0.0:
        return phase
    drift = drift / total
    # A second boxcar (triangular overall): its sidelobes keep a strong mode a few hertz from
    # a harmonic from leaking into the phase as a modulation (sidebands after subtraction).
    h = _HOPS_PER_BOXCAR
    padded = np.pad(drift, (h // 2, h - 1 - h // 2), mode="reflect", reflect_type="odd")
    drift = np.convolve(padded, np.ones(h) / h, mode="valid")
    drift -= drift.mean()
    centres = np.arange(drift.size) * hop + 0.5 * (width - 1)
    out = phase + np.interp(np.arange(n), centres, drift)
    # Beyond the first and last boxcar centre the drift continues at its end slopes.
    edge = min(drift.size - 1, _HOPS_PER_BOXCAR)
    head = np.arange(0, int(centres[0]) + 1)
    tail = np.arange(int(centres[-1]) + 1, n)
    out[head] += (head - centres[0]) * (drift[edge] - drift[0]) / (centres[edge] - centres[0])
    out[tail] += (
        (tail - centres[-1]) * (drift[-1] - drift[-1 - edge]) / (centres[-1] - centres[-1 - edge])
    )
    return out


def _residual_power(x: FloatArray, phase: FloatArray, orders: NDArray[np.int64]) -> float:
    """``‖x − fit‖²`` with the harmonics of ``φ``: how much of ``x`` they leave unexplained."""
    if orders.size == 0:
        return float(np.sum(x**2))
    _, fitted = _amplitudes(x, phase, orders)
    return float(np.sum((x - fitted) ** 2))


def _amplitudes(
    x: FloatArray, phase: FloatArray, orders: NDArray[np.int64], *, fit: bool = True
) -> tuple[ComplexArray, FloatArray]:
    """Projections ``a0`` ``(orders, channels)`` and the fitted harmonic sum (step 3)."""
    n = x.shape[0]
    base = np.exp(-1j * phase)
    power = np.ones(n, complex)
    cos = np.empty((orders.size, n))  # rows: contiguous writes and products
    sin = np.empty((orders.size, n))
    wanted = {int(k): i for i, k in enumerate(orders)}
    for k in range(1, int(orders.max()) + 1):
        power *= base  # e^{−i k φ} by recurrence
        i = wanted.get(k)
        if i is not None:
            cos[i], sin[i] = power.real, power.imag
    a0 = 2.0 / n * (cos @ x + 1j * (sin @ x))
    if not fit:
        return a0, x
    # Re(a0 e^{+i k φ}) with e^{+i k φ} = cos − i sin.
    fitted = cos.T @ a0.real + sin.T @ a0.imag
    # The orders are orthogonal only over whole mesh periods: Jacobi sweeps on the residual
    # approach the least-squares amplitudes (the cross-talk is ≈ 1 / (π · cycles)).
    for _ in range(_LS_SWEEPS):
        r = x - fitted
        step = 2.0 / n * (cos @ r + 1j * (sin @ r))
        a0 = a0 + step
        fitted = fitted + cos.T @ step.real + sin.T @ step.imag
    return a0, fitted


def subtract_orders(
    samples: ArrayLike,
    sample_rate_hz: float,
    rotation_speed_rpm: float | ArrayLike,
    gear_teeth: int,
    max_frequency_hz: float,
    *,
    refine: bool = True,
    max_orders: int = MAX_ORDERS,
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
        # A boxcar of k mesh periods has its nulls on every other harmonic.
        periods = max(1, math.ceil(_MIN_BOXCAR_S * mesh_hz))
        width = max(1, round(periods / mesh_hz * sample_rate_hz))
        # The channel with the most power carries the refinement (the phase is common).
        ref = x[:, [int(np.argmax(np.var(x, axis=0)))]]
        # Keep the refinement at a checkpoint only if the harmonics of the refined phase leave
        # less residual power (on every other sample when the top order stays below the
        # halved rate's Nyquist frequency, with margin).
        step = 2 if count * mesh_hz < 0.2 * sample_rate_hz else 1
        best, best_power = phase, _residual_power(ref[::step], phase[::step], orders)
        for i, limit in enumerate(_REFINE_ORDERS):
            phase = _refine_phase(ref, phase, orders[orders <= limit], width)
            if i % 2 == 1:
                power = _residual_power(ref[::step], phase[::step], orders)
                if power < best_power:
                    best, best_power = phase, power
        phase = best
    a0, fitted = _amplitudes(x, phase, orders)
    refined_hz = float((phase[-1] - phase[0]) / (2.0 * math.pi) * sample_rate_hz / max(n - 1, 1))
    return OrderTrack(
        samples=x - fitted,
        mesh_phase_rad=phase,
        mesh_frequency_hz=refined_hz,
        harmonics_hz=orders * mesh_hz,
        amplitudes=np.abs(a0),
        phase_correction_rad=float(np.sqrt(np.mean((phase - phase0) ** 2))),
    )
