"""A second, independent spectral model of the LDV signal (tests and benchmarks).

Our generator (:mod:`augerviz.simulation.synthesis`) writes velocity-like modal peaks of equal
height, synthesised in the frequency domain with random phases per 2 s block, and gear-mesh
harmonics at the telemetry's exact rpm. A method tuned on it can learn its quirks. This model
differs in the physics and in the spectra it produces:

- **Time-domain modal superposition.** Each mode is a single-degree-of-freedom oscillator
  ``q̈ + 2ζω q̇ + ω² q = g F(t)`` integrated exactly (impulse-invariant recursion, its state
  carried from block to block), driven by one drilling force ``F(t)``: white noise through a
  first-order low-pass at 30–150 Hz (drilling excitation that weakens with frequency). The LDV
  reads the velocity ``Σ φ_c,n q̇_n``; the modal gains fall with frequency as ``(f₁/f_n)^α``,
  ``α`` 0.5–1.5 (displacement-like), so the second mode sits at a few to 20 % of the first.
- **Model error.** The true frequencies are the structural model's observed modes (what the laser
  sees, :func:`~augerviz.models.modes.observed_modes`) times a factor drawn per run within ±2 %,
  with κD drawn from 0.6–1.4 × the paper's; damping 1–3 % per mode.
- **Gear mesh with a wandering speed.** The true rotation speed wanders inside a window: a
  sinusoid of 4–12 s period plus a random walk, ±0.2 rpm or more; harmonics are amplitude
  modulated at the shaft rate (sidebands at ``± f_r``) and ~3× the modal peaks. The telemetry
  reports the speed once a second with 0.05 rpm reading noise.
- **Sensors.** 1–3 channels (lateral, then a second lateral, then axial seeing the modes weakly
  and the gearbox strongly), each with its own mode-shape gains, sampled at 1–10 kHz, white
  measurement noise.

:func:`random_window` draws one labelled window (for the benchmark and the tests);
:class:`IndependentSynthesizer` writes blocks of a scenario for ``augerviz simulate``
(scenario field ``spectral_model = "independent"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from augerviz._types import FloatArray
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, Condition, DrillState
from augerviz.models.faults import state_batch as _state_batch
from augerviz.models.modes import mode_set, observed_modes
from augerviz.models.tube import PAPER_KD_N_PER_M2
from augerviz.recording.reader import Telemetry

__all__ = [
    "CHANNELS",
    "SPECTRAL_MODELS",
    "IndependentLDV",
    "IndependentWindow",
    "ModalBank",
    "WanderingMesh",
    "random_window",
]


#: Channel names by channel count.
CHANNELS = {
    1: ("lateral_x",),
    2: ("lateral_x", "lateral_y"),
    3: ("lateral_x", "lateral_y", "axial"),
}
_MODES = 4
#: The scenario field ``spectral_model``: our generator, or this module's.
SPECTRAL_MODELS = ("generator", "independent")
#: In-window wander of the true speed around the telemetry's, for scenarios (rpm).
_SCENARIO_WANDER_RPM = 0.25
_TELEMETRY_PERIOD_S = 1.0


class ModalBank:
    """Modal oscillators driven by one low-passed force, state kept across calls."""

    def __init__(self, rng: np.random.Generator, n_channels: int, rate_hz: float) -> None:
        self.rng = rng
        self.rate_hz = rate_hz
        self.cutoff_hz = float(rng.uniform(30.0, 150.0))
        self.alpha = float(rng.uniform(0.5, 1.5))
        self.shapes = rng.uniform(0.5, 1.5, (n_channels, _MODES))
        if n_channels == 3:
            self.shapes[2] *= 0.15  # the axial beam sees the lateral modes weakly
        self.zeta = rng.uniform(0.01, 0.03, _MODES)
        b, a = scipy.signal.butter(1, min(self.cutoff_hz, 0.45 * rate_hz), fs=rate_hz)
        self._force_ba = (b, a)
        self._force_zi = np.zeros(1)
        self._zi = np.zeros((_MODES, 2))

    def response(self, n: int, frequencies_hz: FloatArray, gains: FloatArray) -> FloatArray:
        """``(n, channels)`` velocity for ``n`` samples of the given modes."""
        force = self.rng.standard_normal(n)
        force, self._force_zi = scipy.signal.lfilter(*self._force_ba, force, zi=self._force_zi)
        out = np.zeros((n, self.shapes.shape[0]))
        dt = 1.0 / self.rate_hz
        for k in range(_MODES):
            fk = float(frequencies_hz[k]) if k < frequencies_hz.size else math.nan
            if not (math.isfinite(fk) and 0.0 < fk < 0.45 * self.rate_hz) or gains[k] == 0.0:
                continue
            w = 2.0 * math.pi * fk
            z = float(self.zeta[k])
            r = math.exp(-z * w * dt)
            theta = w * math.sqrt(1.0 - z * z) * dt
            # Impulse-invariant velocity response of the oscillator (unit peak ~ 1/(2ζω)).
            b = np.array([1.0, -r * (math.cos(theta) + z / math.sqrt(1 - z * z) * math.sin(theta))])
            a = np.array([1.0, -2.0 * r * math.cos(theta), r * r])
            v, self._zi[k] = scipy.signal.lfilter(b * dt, a, force, zi=self._zi[k])
            out += np.outer(v * gains[k] * (2.0 * z * w), self.shapes[:, k])
        return out


class WanderingMesh:
    """Gear-mesh harmonics of a speed that wanders around the commanded one."""

    def __init__(self, rng: np.random.Generator, n_channels: int, gear_teeth: int) -> None:
        self.rng = rng
        self.teeth = gear_teeth
        self.period_s = float(rng.uniform(4.0, 12.0))
        self.phase = float(rng.uniform(0.0, 2 * math.pi))
        self.walk = 0.0
        self.mesh_phase = float(rng.uniform(0.0, 2 * math.pi))
        self.n_harmonics = 40
        decay = np.arange(1, self.n_harmonics + 1) ** -rng.uniform(0.3, 1.0)
        self.levels = rng.uniform(0.5, 1.0, (n_channels, self.n_harmonics)) * decay
        if n_channels == 3:
            self.levels[2] *= 2.5  # the axial channel sees the gearbox strongly
        self.phases = rng.uniform(0.0, 2 * math.pi, (n_channels, self.n_harmonics))
        self.am_depth = float(rng.uniform(0.05, 0.3))

    def rpm(self, t_s: FloatArray, commanded_rpm: float, wander_rpm: float) -> FloatArray:
        """True speed at ``t_s``: sinusoid + random walk (rate-independent steps per 0.1 s)."""
        steps = max(1, round((t_s[-1] - t_s[0]) / 0.1) + 1)
        walk = self.walk + np.cumsum(self.rng.normal(0.0, 0.02 * wander_rpm, steps))
        walk = np.clip(walk, -wander_rpm, wander_rpm)
        self.walk = float(walk[-1])
        drift = np.interp(t_s, np.linspace(t_s[0], t_s[-1], steps), walk)
        wave = wander_rpm * np.sin(2 * math.pi * t_s / self.period_s + self.phase)
        return np.maximum(commanded_rpm + wave + 0.3 * drift, 0.0)

    def signal(self, rpm: FloatArray, rate_hz: float, level: float) -> FloatArray:
        """``(n, channels)``: ``Σ_n L_n (1 + m cos θ_shaft) cos(n θ + Φ_n)``."""
        mesh_hz = rpm * self.teeth / 60.0
        theta = self.mesh_phase + 2 * math.pi * np.cumsum(mesh_hz) / rate_hz
        self.mesh_phase = float(theta[-1] % (2 * math.pi * self.teeth))
        shaft = theta / self.teeth
        am = 1.0 + self.am_depth * np.cos(shaft)
        top = 0.45 * rate_hz
        out = np.zeros((rpm.size, self.levels.shape[0]))
        peak_mesh = float(mesh_hz.max()) if mesh_hz.size else 0.0
        for n in range(1, self.n_harmonics + 1):
            if n * peak_mesh >= top or n * peak_mesh > 600.0:
                break
            wave = np.cos(n * theta[:, None] + self.phases[:, n - 1])
            out += level * self.levels[:, n - 1] * wave
        return out * am[:, None]


class IndependentLDV:
    """LDV blocks of a scenario by this model (``spectral_model = "independent"``): its own
    random stream (from the scenario seed), so the telemetry's stream is not disturbed."""

    def __init__(
        self,
        seed: int,
        n_channels: int,
        rate_hz: float,
        gear_teeth: int,
        *,
        modal_velocity_m_per_s: float,
        noise_velocity_m_per_s: float,
    ) -> None:
        self.rng = np.random.default_rng([seed, 0x1D])
        self.rate_hz = rate_hz
        self.bank = ModalBank(self.rng, n_channels, rate_hz)
        self.mesh = WanderingMesh(self.rng, n_channels, gear_teeth)
        self.modal = modal_velocity_m_per_s
        self.noise = noise_velocity_m_per_s

    def block(
        self, t_s: FloatArray, frequencies_hz: FloatArray, observability: FloatArray, rpm: float
    ) -> FloatArray:
        """``(n, channels)`` velocity for the block's sample times ``t_s``."""
        f = np.asarray(frequencies_hz, dtype=np.float64)
        finite = f[np.isfinite(f) & (f > 0)]
        first = float(finite[0]) if finite.size else 1.0
        gains = (
            np.asarray(observability, dtype=np.float64)[:_MODES]
            * (first / np.where(np.isfinite(f[:_MODES]) & (f[:_MODES] > 0), f[:_MODES], np.inf))
            ** self.bank.alpha
        )
        x = self.modal * 20.0 * self.bank.response(t_s.size, f[:_MODES], gains)
        true_rpm = self.mesh.rpm(t_s, rpm, _SCENARIO_WANDER_RPM) if rpm > 0 else np.zeros_like(t_s)
        x += self.mesh.signal(true_rpm, self.rate_hz, 1.5 * self.modal)
        return x + self.noise * self.rng.standard_normal(x.shape)


@dataclass(frozen=True, eq=False)
class IndependentWindow:
    """One labelled window: LDV ``samples`` ``(n, channels)``, the telemetry around it, the
    truth ``f_true_hz`` (the first two modes the laser sees, with the model error applied) and
    the draw's parameters (``drill_state`` and ``fault``: the structural model's input)."""

    samples: FloatArray
    sample_rate_hz: float
    telemetry: Telemetry
    channel_names: tuple[str, ...]
    sensor_position_m: float
    gear_teeth: int
    f_true_hz: tuple[float, float]
    condition: str
    rotation_speed_rpm: float
    wander_rpm: float
    damping_ratios: tuple[float, float]
    drill_state: DrillState | None = None
    fault: Condition | None = None


def _draw_condition(rng: np.random.Generator, state: DrillState) -> Condition:
    if rng.random() < 0.5:
        return Condition()
    name = str(rng.choice(CONDITIONS[1:]))
    severity = float(rng.uniform(0.3, 0.95))
    location = None
    if name in LOCATED_CONDITIONS:
        location = state.surface_m + float(rng.uniform(0.05, 0.95)) * state.depth_m
    return Condition(name, severity, location)


def random_window(
    rng: np.random.Generator,
    *,
    duration_s: float = 20.0,
    near_harmonic: bool | None = None,
) -> IndependentWindow:
    """Draw one window of the independent model (module doc) with its truth.

    ``near_harmonic``: force (``True``) or forbid (``False``) a mode within 1 Hz of a mesh
    harmonic; default: a 30 % chance.
    """
    while True:
        length = float(rng.choice([1.0, 1.5, 2.0, 2.5, 3.0, 3.75]))
        depth = float(rng.uniform(0.0, min(0.8 * length, 2.8)))
        kd = PAPER_KD_N_PER_M2 * float(rng.uniform(0.6, 1.4))
        state = DrillState(length, depth, kd)
        sensor = float(rng.uniform(0.15, 0.35))
        cond = _draw_condition(rng, state) if depth > 0.05 else Condition()
        seen = observed_modes(_state_batch(state, cond), sensor).observed_hz[0, :2]
        if not (np.all(np.isfinite(seen)) and seen[1] < 400.0):
            continue
        modes = mode_set(state, cond, _MODES)
        freqs = modes.frequencies_hz.copy()
        slots = [int(np.argmin(np.abs(freqs - f))) for f in seen]
        if all(abs(freqs[k] / f - 1.0) < 1e-3 for k, f in zip(slots, seen, strict=True)):
            break
    obs = modes.observability(sensor)
    truth = seen * rng.uniform(0.98, 1.02, 2)  # the observed modes carry the model error
    freqs[slots] = truth
    rate = float(rng.choice([1000.0, 2000.0, 2500.0, 5000.0, 10000.0]))
    n_channels = int(rng.integers(1, 4))
    teeth = 90
    rpm0 = float(np.exp(rng.uniform(math.log(0.5), math.log(60.0))))
    force_near = rng.random() < 0.3 if near_harmonic is None else near_harmonic
    if force_near:  # put a harmonic within 1 Hz of one of the modes
        target = float(truth[int(rng.integers(0, 2))])
        mesh = rpm0 * teeth / 60.0
        order = max(1, round(target / mesh))
        offset = float(rng.uniform(0.3, 1.0)) * (1 if rng.random() < 0.5 else -1)
        rpm0 = (target + offset) / order * 60.0 / teeth
        rpm0 = min(max(rpm0, 0.5), 60.0)
    wander = float(rng.uniform(0.2, 0.5))
    n = round(duration_s * rate)
    t = np.arange(n) / rate
    bank = ModalBank(rng, n_channels, rate)
    gains = obs * (truth[0] / np.maximum(freqs, 1e-9)) ** bank.alpha
    x = bank.response(n, freqs, gains)
    modal_rms = float(np.sqrt(np.mean(x**2)))
    mesh_model = WanderingMesh(rng, n_channels, teeth)
    rpm = mesh_model.rpm(t, rpm0, wander)
    x = x + mesh_model.signal(rpm, rate, 3.0 * modal_rms * float(rng.uniform(0.3, 1.0)))
    x = x + modal_rms * float(rng.uniform(0.02, 0.1)) * rng.standard_normal(x.shape)
    rows = np.arange(-2.0, duration_s + 2.0, _TELEMETRY_PERIOD_S)
    row_rpm = np.interp(rows, t, rpm) + rng.normal(0.0, 0.05, rows.size)
    telemetry = Telemetry(
        time_s=rows,
        depth_m=np.full(rows.size, depth),
        auger_length_m=np.full(rows.size, length),
        rotation_speed_rpm=np.maximum(row_rpm, 0.0),
        auger_torque_Nm=np.full(rows.size, 14.0),
        bit_torque_Nm=np.full(rows.size, 5.0),
        downhole_force_N=np.full(rows.size, 180.0),
        rate_of_penetration_mm_s=np.zeros(rows.size),
    )
    zetas = [float(bank.zeta[k]) for k in slots]
    return IndependentWindow(
        samples=x,
        sample_rate_hz=rate,
        telemetry=telemetry,
        channel_names=CHANNELS[n_channels],
        sensor_position_m=sensor,
        gear_teeth=teeth,
        f_true_hz=(float(truth[0]), float(truth[1])),
        condition=cond.name,
        rotation_speed_rpm=rpm0,
        wander_rpm=wander,
        damping_ratios=(zetas[0], zetas[1]),
        drill_state=state,
        fault=cond,
    )
