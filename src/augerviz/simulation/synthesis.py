"""Synthetic LDV and telemetry signals of a drilling scenario (pure: arrays in, arrays out).

LDV: every 2 s block (the telemetry period) the models give the current natural frequencies
and the mode shapes' amplitude at the laser spot (observability). The block's velocity is
broadband drilling excitation shaped by lightly damped modal resonances,
``V(f) ∝ Σ_n a_n (i f/f_n) / (1 − (f/f_n)² + 2iζ f/f_n)`` with ``a_n`` the mode's
observability, synthesised in the frequency domain with random phases over 4 s segments and
overlap-added with a sine window (constant power across the seams). Each lateral channel sees
the same modes with its own gains; the axial channel sees them weakly. Added to that is the
gearbox tooth-meshing vibration of Eq. (10) with ``f_n = Q f_r n`` (Eq. 11) at the actual
rotation speed, with its own amplitudes and phases per channel, and Gaussian noise ``w(t)``.

Telemetry (every 2 s) carries the paper's signature of each fault (Sec. III.A): binding —
spiking auger torque; choking — gradual torque rise, fluctuating rate of penetration; bit
inclusion — bit-torque spikes; jamming — sudden drop of rotation speed; hard material —
falling rate of penetration with high torque and down-hole force; corkscrewing — large
tensile force. The rotary power is limited to the drill's ~100 W (Sec. II): when the torque
demand exceeds it, the speed drops.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.models.faults import Condition, DrillState
from augerviz.models.modes import mode_set
from augerviz.signals.harmonics import gear_mesh_signal
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.spectral_models import IndependentLDV

__all__ = [
    "BLOCK_S",
    "DRILL_POWER_W",
    "Block",
    "SignalSynthesizer",
    "Steering",
    "TelemetryRow",
    "quantise_float32",
]


#: Telemetry period and LDV synthesis block (Sec. IV.C: BC system every 2 s).
BLOCK_S = 2.0
#: Power available to the drill (Sec. II).
DRILL_POWER_W = 100.0
#: Modes synthesised per block (the first ones; buried modes are weighted out by
#: their observability).
N_MODES = 5
_HARMONICS = 24
# Channel gains of the modal response (lateral x, lateral y, axial): the paper found
# distinct lateral responses from orthogonal directions (Fig. 6).
_MODAL_GAIN = np.array(
    [[1.0, 0.8, 1.1, 0.9, 1.0], [0.85, 1.0, 0.9, 1.1, 0.95], [0.15, 0.12, 0.18, 0.15, 0.15]]
)
_NOMINAL = {
    "auger_torque_Nm": 14.0,
    "bit_torque_Nm": 5.0,
    "downhole_force_N": 180.0,
}


@dataclass(frozen=True)
class TelemetryRow:
    """One telemetry sample (same names as the recording's columns)."""

    time_s: float
    depth_m: float
    auger_length_m: float
    rotation_speed_rpm: float
    auger_torque_Nm: float  # noqa: N815 (the file's column names)
    bit_torque_Nm: float  # noqa: N815
    downhole_force_N: float  # noqa: N815
    rate_of_penetration_mm_s: float


@dataclass(frozen=True)
class Steering:
    """What a live session imposes on a block instead of the scenario (the explorer's
    sliders): the drill (length, depth, κD), the condition, the commanded rotation speed and
    the LDV spot. The block's telemetry then carries the condition's signature (the rotation
    drop of a jam, the torque spikes of binding, …) and reports this depth and length."""

    state: DrillState
    condition: Condition
    rotation_speed_rpm: float
    sensor_position_m: float


@dataclass(frozen=True)
class Block:
    """One 2 s block: LDV samples ``(n, channels)`` and the telemetry row at its start,
    with the truth and the model frequencies used for it."""

    start_time_s: float
    #: float64 from the generator; float32 once quantised for saving (the explorer's recorder).
    samples: NDArray[np.floating]
    telemetry: TelemetryRow
    condition: str
    severity: float
    location_m: float
    frequencies_hz: FloatArray
    observability: FloatArray


def quantise_float32(x: NDArray[np.floating], mantissa_bits: int = 16) -> NDArray[np.float32]:
    """Round float32 values to ``mantissa_bits`` of mantissa (relative step 2⁻¹⁶ ≈ 1.5e-5,
    far below the noise) so that gzip compresses the zeroed low bytes."""
    f = np.asarray(x, dtype=np.float32)
    drop = 23 - mantissa_bits
    bits = f.view(np.uint32)
    rounded = (bits + np.uint32(1 << (drop - 1))) & np.uint32(~((1 << drop) - 1) & 0xFFFFFFFF)
    return np.where(np.isfinite(f), rounded.view(np.float32), f)


class SignalSynthesizer:
    """Block-by-block generator of a scenario (deterministic for a seed).

    ``blocks()`` yields :class:`Block` in time order; the explorer's live stream and
    ``augerviz simulate`` both use it. A :class:`Steering` lets a live session impose its
    own drill, condition, rotation speed and LDV spot on a block instead of the scenario's.
    """

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        self.scenario = scenario
        self.rng = np.random.default_rng(scenario.seed if seed is None else seed)
        self.rate_hz = scenario.sample_rate_hz
        self.block_samples = round(BLOCK_S * self.rate_hz)
        n = self.block_samples
        # Sine window over two blocks: w² + (shifted w)² = 1 across each overlap.
        self._window = np.sin(np.pi * (np.arange(2 * n) + 0.5) / (2 * n))
        self._tail = np.zeros((n, len(scenario.channel_names)))
        n_ch = len(scenario.channel_names)
        self._gear_amplitudes = scenario.gear_velocity_m_per_s * (
            self.rng.uniform(0.4, 1.0, (n_ch, _HARMONICS)) / np.sqrt(np.arange(1, _HARMONICS + 1))
        )
        self._gear_amplitudes[2:] *= 2.0  # the axial beam sees the gearbox strongly
        self._gear_phases = self.rng.uniform(0.0, 2.0 * np.pi, (n_ch, _HARMONICS))
        self._mesh_phase = 0.0
        self._depth_m = scenario.depth_start_m
        self._choke_torque = 0.0
        self._independent: IndependentLDV | None = None
        if scenario.spectral_model == "independent":
            self._independent = IndependentLDV(
                scenario.seed if seed is None else seed,
                n_ch,
                self.rate_hz,
                scenario.gear_teeth,
                modal_velocity_m_per_s=scenario.modal_velocity_m_per_s,
                noise_velocity_m_per_s=scenario.noise_velocity_m_per_s,
            )

    # -- telemetry ----------------------------------------------------------------
    def _telemetry(
        self, time_s: float, condition: str, severity: float, steering: Steering | None = None
    ) -> TelemetryRow:
        sc, rng = self.scenario, self.rng
        if steering is None:
            length, rpm = sc.length_at(time_s), sc.commanded_rpm_at(time_s)
        else:
            length, rpm = steering.state.length_m, steering.rotation_speed_rpm
            self._depth_m = steering.state.depth_m  # reported as set, not integrated
        torque = _NOMINAL["auger_torque_Nm"] * (1 + 0.04 * rng.standard_normal())
        bit = _NOMINAL["bit_torque_Nm"] * (1 + 0.06 * rng.standard_normal())
        force = _NOMINAL["downhole_force_N"] * (1 + 0.05 * rng.standard_normal())
        rop = sc.rate_of_penetration_mm_s * (1 + 0.08 * rng.standard_normal())
        s = severity
        if condition == "binding":
            # The auger catches on the rock once per revolution: spikes in auger torque.
            torque += s * 22.0 * (rng.random() < 0.7) * rng.uniform(0.6, 1.0)
            rop *= 1 - 0.3 * s
        elif condition == "choking":
            torque += s * 20.0
            rop *= max(0.05, 1 - 0.5 * s + 0.5 * s * rng.standard_normal())
        elif condition == "bit_inclusion":
            bit += s * 18.0 * (rng.random() < 0.7) * rng.uniform(0.6, 1.0)
            rop *= 1 - 0.4 * s
        elif condition == "jamming":
            rpm *= max(0.0, 1.0 - 1.1 * s)
            torque += 30.0 * s
            rop *= max(0.0, 1 - s)
        elif condition == "hard_material":
            rop *= max(0.02, 1 - 0.9 * s)
            torque += 14.0 * s
            bit += 10.0 * s
            force += 320.0 * s
        elif condition == "corkscrewing":
            force -= s * 900.0 + 30.0 * rng.standard_normal()
            torque += 6.0 * s
            rop *= 1 + 0.6 * s
        omega = rpm * 2.0 * math.pi / 60.0
        if torque * omega > DRILL_POWER_W:  # the ~100 W drill slows down under load
            rpm = DRILL_POWER_W / torque * 60.0 / (2.0 * math.pi)
        rop = max(rop, 0.0)
        depth = min(self._depth_m, length)
        self._depth_m = min(self._depth_m + rop * 1e-3 * BLOCK_S, length)
        return TelemetryRow(time_s, depth, length, rpm, torque, bit, force, rop)

    # -- LDV ----------------------------------------------------------------------
    def _modal_segment(self, freqs: FloatArray, amps: FloatArray) -> FloatArray:
        """Two blocks of random-phase modal response, ``(2n, channels)``."""
        sc, rng = self.scenario, self.rng
        m = 2 * self.block_samples
        f = np.fft.rfftfreq(m, 1.0 / self.rate_hz)
        n_ch = len(sc.channel_names)
        spectrum = np.zeros((n_ch, f.size), complex)
        zeta = sc.damping_ratio
        for k, (fn, a) in enumerate(zip(freqs, amps, strict=True)):
            if not (np.isfinite(fn) and 0 < fn < 0.45 * self.rate_hz):
                continue
            r = f / fn
            h = 1j * r / (1.0 - r * r + 2j * zeta * r)
            spectrum += a * _MODAL_GAIN[:n_ch, min(k, _MODAL_GAIN.shape[1] - 1), None] * h[None]
        noise = rng.standard_normal((n_ch, f.size)) + 1j * rng.standard_normal((n_ch, f.size))
        # Scaled so a mode's resonant velocity amplitude is about modal_velocity · a · 2ζ/2ζ.
        x = np.fft.irfft(spectrum * noise, n=m, axis=1) * math.sqrt(m) * sc.modal_velocity_m_per_s
        return x.T * (2.0 * zeta)

    def _gear(self, t: FloatArray, rpm: FloatArray) -> FloatArray:
        sc = self.scenario
        out = np.empty((t.size, len(sc.channel_names)))
        mesh_now = float(np.max(np.abs(rpm))) / 60.0 * sc.gear_teeth
        # The DAQ's anti-alias filter: nothing above 0.45 fs reaches the samples.
        audible = mesh_now * np.arange(1, _HARMONICS + 1) < 0.45 * self.rate_hz
        for c in range(out.shape[1]):
            out[:, c] = gear_mesh_signal(
                t - t[0],
                rpm,
                sc.gear_teeth,
                self._gear_amplitudes[c] * audible,
                self._gear_phases[c] + self._mesh_phase * np.arange(1, _HARMONICS + 1),
            )
        mesh_hz = np.abs(rpm) / 60.0 * sc.gear_teeth
        self._mesh_phase += (
            2.0 * math.pi * float(np.trapezoid(mesh_hz, t) + mesh_hz[-1] / self.rate_hz)
        )
        return out

    def block(self, index: int, steering: Steering | None = None) -> Block:
        """Block ``index`` (call in order: the generator keeps continuous state)."""
        sc = self.scenario
        t0 = index * BLOCK_S
        sensor_m = sc.sensor_position_m
        if steering is not None:
            state, cond = steering.state, steering.condition
            row = self._telemetry(t0, cond.name, cond.severity, steering)
            sensor_m = steering.sensor_position_m
        else:
            episode = sc.episode_at(t0)
            condition = episode.condition if episode else "nominal"
            severity = episode.severity_at(t0) if episode else 0.0
            row = self._telemetry(t0, condition, severity)
            state = DrillState(row.auger_length_m, row.depth_m, sc.kd_n_per_m2)
            location = episode.location_m if episode else None
            if condition in ("binding", "jamming"):
                surface = state.surface_m
                location = surface + 0.1 * state.depth_m if location is None else location
                location = min(max(location, surface), state.length_m)
            cond = Condition(condition, severity, location)
        modes = mode_set(state, cond, N_MODES)
        obs = modes.observability(sensor_m)
        n = self.block_samples
        t = t0 + np.arange(n) / self.rate_hz
        if self._independent is not None:
            samples = self._independent.block(
                t, modes.frequencies_hz, obs, float(row.rotation_speed_rpm)
            )
        else:
            seg = self._modal_segment(modes.frequencies_hz, obs)
            windowed = seg * self._window[:, None]
            lateral = self._tail + windowed[:n]
            self._tail = windowed[n:]
            samples = lateral + self._gear(t, np.full(n, row.rotation_speed_rpm))
            samples += sc.noise_velocity_m_per_s * self.rng.standard_normal(samples.shape)
        for start, stop in sc.ldv_dropouts_s:
            samples[(t >= start) & (t < stop)] = np.nan
        if any(start <= t0 < stop for start, stop in sc.telemetry_gaps_s):
            row = TelemetryRow(t0, *([math.nan] * 7))
        return Block(
            start_time_s=t0,
            samples=samples,
            telemetry=row,
            condition=cond.name,
            severity=cond.severity,
            location_m=cond.location_m if cond.location_m is not None else math.nan,
            frequencies_hz=modes.frequencies_hz,
            observability=obs,
        )

    def n_blocks(self) -> int:
        return math.ceil(self.scenario.duration_s / BLOCK_S)

    def blocks(self) -> Iterator[Block]:
        for i in range(self.n_blocks()):
            yield self.block(i)
