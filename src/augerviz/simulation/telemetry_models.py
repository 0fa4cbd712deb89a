"""A second, independent telemetry model: other drills, other fault shapes.

Written apart from :mod:`augerviz.simulation.synthesis` (whose telemetry the thresholds of
:mod:`augerviz.diagnostics.telemetry_monitor` were first written against) from the paper's
fault descriptions (Sec. III.A), so that tests and benchmarks do not all come from the model
the thresholds were tuned on. It ships beside :mod:`augerviz.simulation.spectral_models` for
the same reason: a user can draw drills unlike ours and see what the diagnosis does on them.

The drive is simulated at :data:`PHYSICS_RATE_HZ` and the telemetry samples it every
``period_s`` (1–5 s), instantaneously, as a drill executive reads its sensors: a catch that
lasts part of a revolution is seen only by the samples that fall inside it.

- A drill (:class:`DrillModel`, :func:`random_drill`): rotation 5–60 rpm, auger torque
  3–40 N·m, bit torque 1–15 N·m, down-hole force 50–600 N, rate of penetration 0.2–3 mm/s;
  slow drift (a sinusoid of 200–800 s plus a random walk) and measurement noise.
- Faults (:class:`~augerviz.simulation.scenarios.FaultEpisode`; ``ramp_s`` 0 is an abrupt
  onset, else gradual), each from its description:

  - binding — a rock on the wall: the auger catches once per revolution; the torque rises
    during the catch and the rotation sticks, then slips back (stick-slip);
  - choking — cuttings pack the flutes: the torque builds up and the rate of penetration
    fluctuates (a correlated random process);
  - bit inclusion — a pebble under the bit: bit-torque catches once per revolution;
  - jamming — the auger stops: the rotation falls to (nearly) zero within a second or two
    while the torque climbs to the drive's stall torque;
  - hard material — a hard layer: the rate of penetration falls, the driller pushes harder
    (force up) and the bit works harder;
  - corkscrewing — the flutes screw into the wall: tension on the auger, and the rate of
    penetration jumps.

:func:`drill_telemetry` returns the telemetry table, the truth and the per-sample rotation
(:class:`TelemetryRun`); :func:`write_drill_recording` writes a v1 recording with LDV by the
independent spectral model (:class:`~augerviz.simulation.spectral_models.IndependentLDV`),
fed the structural model of each 2 s block.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from augerviz.models.faults import CONDITIONS, Condition, DrillState
from augerviz.models.modes import ModeSet, mode_set
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.telemetry import Telemetry
from augerviz.recording.truth import Truth
from augerviz.recording.writer import RecordingWriter
from augerviz.simulation.scenarios import FaultEpisode
from augerviz.simulation.spectral_models import IndependentLDV
from augerviz.simulation.synthesis import quantise_float32

__all__ = [
    "PHYSICS_RATE_HZ",
    "DrillModel",
    "TelemetryRun",
    "drill_telemetry",
    "random_drill",
    "write_drill_recording",
]

FloatArray = NDArray[np.float64]
#: The drive's simulation rate (Hz): fine enough for a catch of a tenth of a revolution at
#: 60 rpm.
PHYSICS_RATE_HZ = 50.0
_LDV_BLOCK_S = 2.0
_N_MODES = 6


@dataclass(frozen=True)
class DrillModel:
    """A drill's nominal drilling and its sensors (SI units but rpm, mm/s as the format)."""

    name: str
    rotation_speed_rpm: float
    auger_torque_nm: float
    bit_torque_nm: float
    downhole_force_n: float
    rate_of_penetration_mm_s: float
    #: Telemetry period (s).
    period_s: float
    #: Measurement noise, a fraction of each level.
    noise_fraction: float
    #: Slow drift, a fraction of each level, and its period (s).
    drift_fraction: float
    drift_period_s: float
    auger_length_m: float = 2.0
    depth_start_m: float = 0.5

    def profile(self) -> DrillProfile:
        """The drill's ratings, as its maker would state them: torques and force with a
        margin over nominal drilling (×1.6, ×1.8, ×1.5), the power of the rated torque at
        the top speed (×1.3 nominal), a sixth of nominal as the slowest loaded speed."""
        top = 1.3 * self.rotation_speed_rpm
        rated = 1.6 * self.auger_torque_nm
        return DrillProfile(
            name=self.name,
            rated_auger_torque_nm=rated,
            rated_bit_torque_nm=1.8 * self.bit_torque_nm,
            max_downhole_force_n=1.5 * self.downhole_force_n,
            power_budget_w=1.2 * rated * top * math.pi / 30.0,
            top_speed_rpm=top,
            min_speed_rpm=self.rotation_speed_rpm / 6.0,
            bit_diameter_m=0.04,
        )


def random_drill(rng: np.random.Generator, name: str) -> DrillModel:
    """A drill drawn from the ranges of the module doc (torques and force log-uniform: light
    drills are as likely as heavy ones)."""

    def log_uniform(lo: float, hi: float) -> float:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))

    auger = log_uniform(3.0, 40.0)
    return DrillModel(
        name=name,
        rotation_speed_rpm=float(rng.uniform(5.0, 60.0)),
        auger_torque_nm=auger,
        bit_torque_nm=min(15.0, max(1.0, auger * float(rng.uniform(0.2, 0.6)))),
        downhole_force_n=log_uniform(50.0, 600.0),
        rate_of_penetration_mm_s=log_uniform(0.2, 3.0),
        period_s=float(rng.uniform(1.0, 5.0)),
        noise_fraction=float(rng.uniform(0.01, 0.05)),
        drift_fraction=float(rng.uniform(0.0, 0.1)),
        drift_period_s=float(rng.uniform(200.0, 800.0)),
        auger_length_m=(length := float(rng.uniform(1.0, 3.75))),
        # Up to 30 % embedded, as in Table 1 (the structural model's calibrated range).
        depth_start_m=float(rng.uniform(0.1, 0.3)) * length,
    )


@dataclass(frozen=True, eq=False)
class TelemetryRun:
    """A run's telemetry table, its truth, and the drive at :data:`PHYSICS_RATE_HZ`
    (``time_s``, ``rotation_speed_rpm``: what an LDV model may turn its gear mesh with)."""

    telemetry: Telemetry
    truth: Truth
    time_s: FloatArray
    rotation_speed_rpm: FloatArray

    def rpm_at(self, t_s: FloatArray) -> FloatArray:
        """The drive's rotation (rpm) at times ``t_s`` (linear interpolation)."""
        return np.interp(t_s, self.time_s, self.rotation_speed_rpm)


def _severity(episodes: tuple[FaultEpisode, ...], t: FloatArray) -> dict[str, FloatArray]:
    out = {c: np.zeros_like(t) for c in CONDITIONS[1:]}
    for e in episodes:
        inside = (t >= e.onset_s) & (t < e.onset_s + e.duration_s)
        ramp = np.ones_like(t) if e.ramp_s <= 0 else np.clip((t - e.onset_s) / e.ramp_s, 0, 1)
        out[e.condition] = np.maximum(out[e.condition], np.where(inside, e.severity * ramp, 0.0))
    return out


def _smooth_noise(rng: np.random.Generator, n: int, correlation_s: float) -> FloatArray:
    """A unit-variance AR(1) process at the physics rate."""
    a = math.exp(-1.0 / (correlation_s * PHYSICS_RATE_HZ))
    w = rng.standard_normal(n) * math.sqrt(1 - a * a)
    out = np.empty(n)
    acc = rng.standard_normal()
    for i in range(n):
        acc = a * acc + w[i]
        out[i] = acc
    return out


def _catches(phase_rev: FloatArray, width: float, offset: float) -> FloatArray:
    """A catch once per revolution: a raised-cosine pulse over ``width`` of a revolution."""
    x = np.mod(phase_rev - offset, 1.0) / width
    return np.where(x < 1.0, 0.5 - 0.5 * np.cos(2 * np.pi * x), 0.0)


def drill_telemetry(
    drill: DrillModel,
    episodes: tuple[FaultEpisode, ...],
    duration_s: float,
    seed: int,
) -> TelemetryRun:
    """Simulate the drive and sample its telemetry (see the module doc)."""
    rng = np.random.default_rng([seed, 0x7E1])
    n = max(2, round(duration_s * PHYSICS_RATE_HZ))
    t = np.arange(n) / PHYSICS_RATE_HZ
    sev = _severity(episodes, t)
    drift = drill.drift_fraction * np.sin(
        2 * np.pi * t / drill.drift_period_s + rng.uniform(0, 2 * np.pi)
    )
    walk = np.cumsum(rng.standard_normal(n)) * 0.002 / math.sqrt(PHYSICS_RATE_HZ)
    level = 1.0 + drift + 0.5 * drill.drift_fraction * np.tanh(walk)
    # The commanded speed holds; the drive sticks and slips under the catches.
    bind, choke, bit_inc = sev["binding"], sev["choking"], sev["bit_inclusion"]
    jam, hard, cork = sev["jamming"], sev["hard_material"], sev["corkscrewing"]
    nominal_rpm = drill.rotation_speed_rpm * (1.0 + 0.3 * drift)
    phase = np.cumsum(nominal_rpm / 60.0) / PHYSICS_RATE_HZ
    catch_width = float(rng.uniform(0.25, 0.5))
    wall = _catches(phase, catch_width, float(rng.uniform(0, 1)))
    pebble = _catches(phase, float(rng.uniform(0.15, 0.35)), float(rng.uniform(0, 1)))
    catch_gain = float(rng.uniform(0.8, 1.6))
    packing = _smooth_noise(rng, n, float(rng.uniform(2.0, 6.0)))
    rpm = nominal_rpm * (1.0 - 0.4 * bind * wall - 0.15 * choke * np.abs(packing))
    # A jam stops the auger within ~1 s (first-order lag of the drive).
    stop = np.clip(1.2 * jam, 0.0, 1.0)
    lag = math.exp(-1.0 / (0.5 * PHYSICS_RATE_HZ))
    held = np.empty(n)
    acc = 0.0
    for i in range(n):
        acc = lag * acc + (1 - lag) * stop[i]
        held[i] = acc
    rpm = rpm * (1.0 - held)
    torque = drill.auger_torque_nm * (
        level
        + catch_gain * bind * wall
        + float(rng.uniform(0.6, 1.2)) * choke
        + float(rng.uniform(1.0, 2.0)) * held
        + 0.3 * hard
        + 0.3 * cork
    )
    bit = drill.bit_torque_nm * (
        level + float(rng.uniform(1.0, 2.5)) * bit_inc * pebble + 0.6 * hard
    )
    # Corkscrewing pulls: at half severity the auger is already in tension (30–150 % of the
    # drill's push).
    force = drill.downhole_force_n * (level + 0.8 * hard - float(rng.uniform(2.6, 5.0)) * cork)
    rop_fluct = np.clip(1.0 + 0.7 * choke * packing, 0.05, None)
    rop = (
        drill.rate_of_penetration_mm_s
        * level
        * rop_fluct
        * (1.0 - 0.3 * bind - 0.3 * bit_inc)
        * np.clip(1.0 - 0.85 * hard, 0.02, None)
        * (1.0 + 0.5 * cork)
        * (1.0 - held)
    )
    # Sample every period, instantaneously, with measurement noise.
    times = np.arange(0.0, duration_s, drill.period_s)
    idx = np.minimum((times * PHYSICS_RATE_HZ).astype(int), n - 1)

    def read(x: FloatArray, scale: float) -> FloatArray:
        noise = scale * drill.noise_fraction * rng.standard_normal(idx.size)
        return np.asarray(x[idx] + noise, dtype=np.float64)

    depth = np.minimum(
        drill.depth_start_m + np.cumsum(rop)[idx] * 1e-3 / PHYSICS_RATE_HZ,
        drill.depth_start_m + 0.1 * drill.auger_length_m,
    )
    columns = {
        "time_s": times,
        "depth_m": depth,
        "auger_length_m": np.full(idx.size, drill.auger_length_m),
        "rotation_speed_rpm": np.maximum(read(rpm, drill.rotation_speed_rpm), 0.0),
        "auger_torque_Nm": read(torque, drill.auger_torque_nm),
        "bit_torque_Nm": read(bit, drill.bit_torque_nm),
        "downhole_force_N": read(force, drill.downhole_force_n),
        "rate_of_penetration_mm_s": np.maximum(read(rop, drill.rate_of_penetration_mm_s), 0.0),
    }
    rows: list[tuple[float, str, float, float]] = [(0.0, "nominal", 0.0, math.nan)]
    for e in sorted(episodes, key=lambda e: e.onset_s):
        if rows[-1][0] == e.onset_s:
            rows.pop()
        rows.append((e.onset_s, e.condition, e.severity, math.nan))
        if e.onset_s + e.duration_s < duration_s:
            rows.append((e.onset_s + e.duration_s, "nominal", 0.0, math.nan))
    return TelemetryRun(Telemetry.from_columns(columns), Truth.from_rows(rows), t, rpm)


def write_drill_recording(
    path: str | os.PathLike[str],
    drill: DrillModel,
    episodes: tuple[FaultEpisode, ...],
    duration_s: float,
    seed: int,
    *,
    with_profile: bool = True,
    sample_rate_hz: float = 1000.0,
    sensor_position_m: float = 0.25,
) -> Path:
    """A v1 recording of ``drill``: this model's telemetry and truth, LDV by the independent
    spectral model from the structural model of each 2 s block, and the drill's profile
    unless ``with_profile`` is False."""
    run = drill_telemetry(drill, episodes, duration_s, seed)
    tel = run.telemetry
    ldv = IndependentLDV(
        seed, 3, sample_rate_hz, 90, modal_velocity_m_per_s=2e-4, noise_velocity_m_per_s=2e-5
    )
    n_total = round(duration_s * sample_rate_hz)
    block = round(_LDV_BLOCK_S * sample_rate_hz)
    modes_of: dict[tuple[float, str, float], ModeSet] = {}
    with RecordingWriter(
        path,
        sample_rate_hz=sample_rate_hz,
        channel_names=("lateral_x", "lateral_y", "axial"),
        sensor_position_m=sensor_position_m,
        title=f"{drill.name} (independent telemetry model)",
        site="synthetic",
        drill_profile=drill.profile() if with_profile else None,
    ) as writer:
        for lo in range(0, n_total, block):
            hi = min(lo + block, n_total)
            t = np.arange(lo, hi) / sample_rate_hz
            t_mid = float(t[0] + 0.5 * (t[-1] - t[0]))
            # Depth to the centimetre: the modes move by far less than a bin in between.
            depth = round(float(np.interp(t_mid, tel.time_s, tel.depth_m)), 2)
            state = DrillState(drill.auger_length_m, depth)
            truth = run.truth.at(t_mid)
            assert truth is not None  # the truth starts at 0 s
            location = None
            if truth.condition in ("binding", "jamming"):
                location = state.surface_m + 0.5 * (state.length_m - state.surface_m)
            condition = Condition(truth.condition, float(truth.severity), location)
            key = (depth, truth.condition, float(truth.severity))
            if key not in modes_of:
                modes_of[key] = mode_set(state, condition, _N_MODES)
            modes = modes_of[key]
            rpm = float(np.mean(run.rpm_at(t)))
            samples = ldv.block(
                t, modes.frequencies_hz, modes.observability(sensor_position_m), rpm
            )
            writer.append_ldv(quantise_float32(samples))
        writer.append_telemetry(tel)
        writer.append_truth(run.truth)
    return Path(path)
