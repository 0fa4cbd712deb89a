"""The telemetry-based (boundary-condition, "BC") system of Sec. IV.C.

Running in parallel with the signal-based system, it diagnoses from the drill telemetry alone
every 2 s and triggers at once when a parameter breaches a limit — a jam's sudden stop of
rotation is flagged on the first telemetry sample that shows it. Each fault has the telemetry
signature of Sec. III.A, measured against rolling baselines of the recent nominal drilling
(the drill's own normal, which varies with formation and auger length):

- binding: auger-torque spikes above the baseline (intermittent);
- choking: a sustained rise of the auger torque with a fluctuating rate of penetration;
- bit inclusion: bit-torque spikes;
- jamming: the rotation speed drops below a fraction of its baseline;
- hard material: a falling rate of penetration with high torque and down-hole force;
- corkscrewing: a large tensile (negative) down-hole force.

All thresholds live in :class:`TelemetryLimits` (documented, overridable from JSON).
"""

from __future__ import annotations

import json
import math
from collections import deque
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS
from augerviz.recording.reader import TelemetrySample

__all__ = ["TelemetryDiagnosis", "TelemetryLimits", "TelemetryMonitor", "load_limits"]


@dataclass(frozen=True)
class TelemetryLimits:
    """Thresholds of the telemetry system. Excesses are over the rolling nominal baseline;
    a signature's probability is 0.5 the moment it breaches its threshold (so it decides at
    once) and ramps linearly to 1 at twice the threshold."""

    #: Auger-torque excess (N·m) of a single sample: a binding spike.
    auger_torque_spike_nm: float = 7.0
    #: Sustained auger-torque excess (N·m, median of the last samples): choking.
    auger_torque_rise_nm: float = 6.0
    #: Bit-torque excess (N·m): a bit-inclusion spike.
    bit_torque_spike_nm: float = 5.0
    #: Rotation speed below this fraction of its baseline: jamming (immediate trigger).
    rpm_drop_fraction: float = 0.6
    #: Rate of penetration below this fraction of its baseline …
    rop_low_fraction: float = 0.45
    #: … with the down-hole force this far above its baseline (N): hard material.
    downhole_force_rise_n: float = 120.0
    #: Down-hole force below this (N, negative = tension): corkscrewing.
    tension_n: float = -250.0
    #: Samples in the rolling baselines (2 s each) and in the "sustained" median.
    baseline_samples: int = 30
    sustained_samples: int = 4
    #: A probability above this decides the condition.
    decision_probability: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"telemetry limit {f.name} = {value!r}: must be a finite number")
        if not 0 < self.rpm_drop_fraction < 1 or not 0 < self.rop_low_fraction < 1:
            raise InputError("telemetry limits: rpm_drop_fraction, rop_low_fraction in (0, 1)")
        if self.baseline_samples < 2 or self.sustained_samples < 1:
            raise InputError("telemetry limits: baseline_samples ≥ 2, sustained_samples ≥ 1")

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)


def load_limits(path: str | Path | None) -> TelemetryLimits:
    """Default limits, overridden by the keys of a JSON file (unknown keys are an error)."""
    if path is None:
        return TelemetryLimits()
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read telemetry limits ({exc})") from None
    known = {f.name for f in fields(TelemetryLimits)}
    if not isinstance(data, dict) or set(data) - known:
        raise InputError(
            f"{path}: unknown limit(s) {sorted(set(data) - known)}; known: {sorted(known)}"
        )
    return replace(TelemetryLimits(), **data)


@dataclass(frozen=True)
class TelemetryDiagnosis:
    """One telemetry-system diagnosis (every telemetry sample)."""

    time_s: float
    depth_m: float
    probabilities: dict[str, float]
    condition: str
    rules: tuple[str, ...]
    degraded: bool
    #: Excesses over the baselines, for the heuristic filter of the signal system.
    auger_torque_excess_nm: float
    bit_torque_excess_nm: float
    rpm_ratio: float


def _ramp(excess: float, threshold: float) -> float:
    """0 below ``threshold``; 0.5 at the breach (it decides at once), 1 at twice it."""
    if not (math.isfinite(excess) and threshold > 0):
        return 0.0
    ratio = excess / threshold
    return 0.0 if ratio < 1.0 else min(1.0, 0.5 + 0.5 * (ratio - 1.0))


class TelemetryMonitor:
    """Stateful BC system: feed telemetry samples in time order, get a diagnosis each."""

    def __init__(self, limits: TelemetryLimits | None = None) -> None:
        self.limits = limits or TelemetryLimits()
        n = self.limits.baseline_samples
        self._base: dict[str, deque[float]] = {
            k: deque(maxlen=n)
            for k in (
                "auger_torque_Nm",
                "bit_torque_Nm",
                "rotation_speed_rpm",
                "rate_of_penetration_mm_s",
                "downhole_force_N",
            )
        }
        self._recent_torque: deque[float] = deque(maxlen=self.limits.sustained_samples)
        self._recent_rop: deque[float] = deque(maxlen=self.limits.sustained_samples)

    def _baseline(self, key: str) -> float:
        values = self._base[key]
        return float(np.median(values)) if values else math.nan

    def update(self, sample: TelemetrySample) -> TelemetryDiagnosis:
        lim = self.limits
        rules: list[str] = []
        probs = dict.fromkeys(CONDITIONS, 0.0)
        degraded = sample.has_gap
        torque_base = self._baseline("auger_torque_Nm")
        bit_base = self._baseline("bit_torque_Nm")
        rpm_base = self._baseline("rotation_speed_rpm")
        rop_base = self._baseline("rate_of_penetration_mm_s")
        force_base = self._baseline("downhole_force_N")
        warming = len(self._base["auger_torque_Nm"]) < 3
        torque_excess = sample.auger_torque_Nm - torque_base
        bit_excess = sample.bit_torque_Nm - bit_base
        rpm_ratio = sample.rotation_speed_rpm / rpm_base if rpm_base > 0 else math.nan
        stopped = math.isfinite(rpm_ratio) and rpm_ratio < lim.rpm_drop_fraction
        if stopped:
            # A jam's torque says nothing about choking: forget it once rotation resumes.
            self._recent_torque.clear()
        elif math.isfinite(sample.auger_torque_Nm):
            self._recent_torque.append(sample.auger_torque_Nm)
        if math.isfinite(sample.rate_of_penetration_mm_s):
            self._recent_rop.append(sample.rate_of_penetration_mm_s)
        if not warming:
            sustained = (
                float(np.median(self._recent_torque)) - torque_base
                if self._recent_torque
                else math.nan
            )
            rop_var = (
                float(np.std(self._recent_rop) / rop_base)
                if len(self._recent_rop) >= 2 and rop_base > 0
                else 0.0
            )
            if stopped:
                probs["jamming"] = min(
                    1.0, 0.6 + (lim.rpm_drop_fraction - rpm_ratio) / lim.rpm_drop_fraction
                )
                rules.append("rpm_drop")
            choke = _ramp(sustained, lim.auger_torque_rise_nm)
            if choke > 0 and rop_var > 0.15:
                probs["choking"] = choke
                rules.append("torque_rise_rop_fluctuating")
            spike = _ramp(torque_excess, lim.auger_torque_spike_nm)
            if spike > 0 and probs["choking"] == 0:
                probs["binding"] = spike
                rules.append("auger_torque_spike")
            bit = _ramp(bit_excess, lim.bit_torque_spike_nm)
            rop_ratio = sample.rate_of_penetration_mm_s / rop_base if rop_base > 0 else math.nan
            force_excess = sample.downhole_force_N - force_base
            hard = 0.0
            if math.isfinite(rop_ratio) and rop_ratio < lim.rop_low_fraction:
                hard = _ramp(force_excess, lim.downhole_force_rise_n)
            if hard > 0:
                probs["hard_material"] = hard
                rules.append("rop_low_force_high")
            elif bit > 0:
                probs["bit_inclusion"] = bit
                rules.append("bit_torque_spike")
            if stopped:
                # Jamming is the extreme of binding, choking and bit inclusion (Sec. III.A):
                # once rotation stops it is the diagnosis, its causes are secondary.
                for cause in ("binding", "choking", "bit_inclusion"):
                    probs[cause] *= 0.5
            if math.isfinite(sample.downhole_force_N) and sample.downhole_force_N < lim.tension_n:
                probs["corkscrewing"] = min(
                    1.0, 0.5 + 0.5 * sample.downhole_force_N / (4 * lim.tension_n)
                )
                rules.append("tension")
        else:
            rules.append("warming_up")
        worst = max(probs[c] for c in CONDITIONS[1:])
        probs["nominal"] = 1.0 - worst
        fault = max(CONDITIONS[1:], key=lambda c: probs[c])
        condition = fault if probs[fault] >= lim.decision_probability else "nominal"
        if condition == "nominal" and not degraded:
            # Only nominal drilling teaches the baselines.
            for key, values in self._base.items():
                value = getattr(sample, key)
                if math.isfinite(value):
                    values.append(value)
        if degraded:
            rules.append("telemetry_gap")
        return TelemetryDiagnosis(
            time_s=sample.time_s,
            depth_m=sample.depth_m,
            probabilities=probs,
            condition=condition,
            rules=tuple(rules),
            degraded=degraded,
            auger_torque_excess_nm=torque_excess,
            bit_torque_excess_nm=bit_excess,
            rpm_ratio=rpm_ratio,
        )
