"""The telemetry-based (boundary-condition, "BC") system of Sec. IV.C.

Running in parallel with the signal-based system, it diagnoses from the drill telemetry alone
every 2 s and triggers at once when a parameter breaches a limit — a jam's sudden stop of
rotation is flagged on the first telemetry sample that shows it. Each fault has the telemetry
signature of Sec. III.A, measured two ways:

- against rolling baselines of the recent nominal drilling (the drill's own normal, which
  varies with formation and auger length): a *change* from normal;
- against ABSOLUTE limits from the drill's specification (power, torque, force, rotation): a
  drill that starts in trouble (a recording that begins mid-fault) has no normal to compare
  with, and a sample that breaches an absolute limit is never learnt into a baseline.

The signatures:

- binding: auger-torque spikes above the baseline, or above the rated torque (intermittent);
- choking: a sustained rise of the auger torque (over the baseline or the rated torque) with
  a fluctuating rate of penetration;
- bit inclusion: bit-torque spikes;
- jamming: the rotation speed drops below a fraction of its baseline, or the drill turns
  slower than its minimum speed while loaded above the rated torque (a stall);
- hard material: a falling rate of penetration with a high down-hole force, or a down-hole
  force above the rated one;
- corkscrewing: a large tensile (negative) down-hole force.

All thresholds live in :class:`TelemetryLimits` (documented there with their source;
overridable from a JSON file, :func:`load_limits`, ``augerviz diagnose --limits``).
"""

from __future__ import annotations

import json
import math
import statistics
from collections import deque
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS
from augerviz.recording.reader import TelemetrySample

__all__ = ["TelemetryDiagnosis", "TelemetryLimits", "TelemetryMonitor", "load_limits"]

#: The drill's power budget (Sec. II: "estimated to be 100 W for the DAME drill").
DRILL_POWER_W = 100.0
#: The fastest rotation of the paper's tests (Sec. III.B, Fig. 4: 45 rpm).
TOP_SPEED_RPM = 45.0


@dataclass(frozen=True)
class _Bound:
    """The allowed values of one limit (``integer``: a JSON integer, not 1.5 or 1e12)."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def check(self, name: str, value: Any) -> None:
        kind = "an integer" if self.integer else "a number"
        lo = f"> {self.low:g}" if self.low_open else f"≥ {self.low:g}"
        hi = f"< {self.high:g}" if self.high_open else f"≤ {self.high:g}"
        if self.integer:
            ok = isinstance(value, int) and not isinstance(value, bool)
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            ok = ok and math.isfinite(value)
        if ok:
            ok = (value > self.low if self.low_open else value >= self.low) and (
                value < self.high if self.high_open else value <= self.high
            )
        if not ok:
            raise InputError(f"telemetry limit {name} = {value!r}: must be {kind} {lo} and {hi}")


_NM = _Bound(0.0, 1e4, low_open=True)
#: A rate of penetration whose recent spread exceeds this fraction of its baseline fluctuates
#: (choking); once choking is the diagnosis it stays so down to the second, lower bar.
_ROP_FLUCTUATING = 0.15
_ROP_STILL_FLUCTUATING = 0.08
_CHOKING_ESTABLISHED_ROWS = 2
#: What each limit may be (checked on construction and for every key of a limits file).
_BOUNDS: dict[str, _Bound] = {
    "auger_torque_spike_nm": _NM,
    "auger_torque_rise_nm": _NM,
    "bit_torque_spike_nm": _NM,
    "rpm_drop_fraction": _Bound(0.0, 1.0, low_open=True, high_open=True),
    "rop_low_fraction": _Bound(0.0, 1.0, low_open=True, high_open=True),
    "downhole_force_rise_n": _Bound(0.0, 1e6, low_open=True),
    "tension_n": _Bound(-1e6, 0.0, high_open=True),
    # 3600 samples of 2 s: a two-hour baseline, longer than any drilling stretch of Sec. IV.
    "baseline_samples": _Bound(2, 3600, integer=True),
    "sustained_samples": _Bound(1, 3600, integer=True),
    "decision_probability": _Bound(0.0, 1.0, low_open=True),
    "max_power_w": _Bound(0.0, 1e5, low_open=True),
    "max_auger_torque_nm": _NM,
    "max_bit_torque_nm": _NM,
    "max_downhole_force_n": _Bound(0.0, 1e6, low_open=True),
    "min_rotation_rpm": _Bound(0.0, 1e3),
}


@dataclass(frozen=True)
class TelemetryLimits:
    """Thresholds of the telemetry system.

    Changes from the baseline: excesses over the rolling nominal baseline; a signature's
    probability is 0.5 the moment it breaches its threshold (so it decides at once) and ramps
    linearly to 1 at twice the threshold.

    Absolute limits (the drill's specification): a signature's probability is 0.5 at the
    limit and 1 at the limit plus the signature's baseline threshold (e.g. the rated torque
    + ``auger_torque_spike_nm``). A sample beyond any absolute limit is never learnt into the
    baselines. Defaults and their source:

    ======================  =========  ==================================================
    key                     default    source
    ======================  =========  ==================================================
    max_power_w             100 W      the DAME drill's power budget (paper, Sec. II)
    max_auger_torque_nm     21 N·m     that power at the top test speed, 100 W / 45 rpm
                                       = 21.2 N·m (Sec. II, III.B; Fig. 4)
    max_bit_torque_nm       10 N·m     augerviz's drill model: nominal bit torque 5 N·m
                                       (``simulation.synthesis``) + bit_torque_spike_nm
    max_downhole_force_n    300 N      augerviz's drill model: nominal force 180 N
                                       + downhole_force_rise_n
    min_rotation_rpm        5 rpm      a quarter of the slowest field-test speed, 20 rpm
                                       (Sec. IV); only with the torque above
                                       max_auger_torque_nm (a stall, not a slow command)
    tension_n               −250 N     corkscrewing: tension on the auger (Sec. III.A)
    ======================  =========  ==================================================

    The paper gives the power budget only; the torque follows from it, the bit torque and
    down-hole force come from this project's drill model, not from a DAME datasheet.
    """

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
    #: Down-hole force below this (N, negative = tension): corkscrewing (absolute).
    tension_n: float = -250.0
    #: Samples in the rolling baselines (2 s each) and in the "sustained" median.
    baseline_samples: int = 30
    sustained_samples: int = 4
    #: A probability above this decides the condition.
    decision_probability: float = 0.5
    #: Absolute: rotary power (auger torque × angular speed, W).
    max_power_w: float = DRILL_POWER_W
    #: Absolute: auger torque (N·m), the power budget at the top speed.
    max_auger_torque_nm: float = float(round(DRILL_POWER_W / (TOP_SPEED_RPM * math.pi / 30.0)))
    #: Absolute: bit torque (N·m).
    max_bit_torque_nm: float = 10.0
    #: Absolute: compressive down-hole force (N).
    max_downhole_force_n: float = 300.0
    #: Absolute: slowest rotation (rpm) of a loaded drill; below it with the torque above
    #: ``max_auger_torque_nm`` the drill stalls (jamming).
    min_rotation_rpm: float = 5.0

    def __post_init__(self) -> None:
        for f in fields(self):
            _BOUNDS[f.name].check(f.name, getattr(self, f.name))
        if self.sustained_samples > self.baseline_samples:
            raise InputError(
                f"telemetry limit sustained_samples = {self.sustained_samples}: must be ≤ "
                f"baseline_samples ({self.baseline_samples})"
            )

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)


def load_limits(path: str | Path | None) -> TelemetryLimits:
    """Default limits, overridden by the keys of a JSON object in ``path``. Every key is
    checked (known name, type, range); an error is one line naming the file and the key."""
    if path is None:
        return TelemetryLimits()
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise InputError(f"{path}: cannot read telemetry limits ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: must be a JSON object of limit names to numbers")
    known = [f.name for f in fields(TelemetryLimits)]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise InputError(f"{path}: unknown limit(s) {unknown}; known: {sorted(known)}")
    try:
        for name, value in data.items():
            _BOUNDS[name].check(name, value)
        defaults = asdict(TelemetryLimits())
        return TelemetryLimits(**{**defaults, **data})
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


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


def _over(value: float, limit: float, span: float) -> float:
    """An absolute limit: 0 below ``limit``, 0.5 at it, 1 at ``limit + span``."""
    return _ramp(value - limit + span, span)


def power_w(sample: TelemetrySample) -> float:
    """Rotary power, auger torque × angular speed (W)."""
    return sample.auger_torque_Nm * sample.rotation_speed_rpm * 2.0 * math.pi / 60.0


def limit_breaches(sample: TelemetrySample, limits: TelemetryLimits) -> tuple[str, ...]:
    """The absolute limits ``sample`` breaches (rule names; NaN breaches nothing)."""
    lim, torque = limits, sample.auger_torque_Nm
    checks = {
        "power_limit": power_w(sample) > lim.max_power_w,
        "auger_torque_limit": torque > lim.max_auger_torque_nm,
        "bit_torque_limit": sample.bit_torque_Nm > lim.max_bit_torque_nm,
        "downhole_force_limit": sample.downhole_force_N > lim.max_downhole_force_n,
        "stall": sample.rotation_speed_rpm < lim.min_rotation_rpm
        and torque > lim.max_auger_torque_nm,
        "tension": sample.downhole_force_N < lim.tension_n,
    }
    return tuple(name for name, hit in checks.items() if hit)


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
        self._choking_rows = 0

    def _baseline(self, key: str) -> float:
        # statistics.median on the ≤ 30 learnt values: np.median's array round trip cost
        # 6 % of `diagnose` (five baselines per telemetry row), for the same value.
        values = self._base[key]
        return float(statistics.median(values)) if values else math.nan

    @property
    def baseline_size(self) -> int:
        """Samples learnt into the baselines so far (nominal, within the absolute limits)."""
        return len(self._base["auger_torque_Nm"])

    def _rop_fluctuation(self, rop_base: float) -> float:
        """Spread of the recent rate of penetration over its baseline (or, before one is
        learnt, over its own recent mean)."""
        recent = self._recent_rop
        if len(recent) < 2:
            return 0.0
        ref = rop_base if rop_base > 0 else float(np.mean(recent))
        return float(np.std(recent) / ref) if ref > 0 else 0.0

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
        # Too short a baseline says nothing yet: only the absolute limits apply.
        relative = self.baseline_size >= 3
        torque_excess = sample.auger_torque_Nm - torque_base
        bit_excess = sample.bit_torque_Nm - bit_base
        rpm_ratio = sample.rotation_speed_rpm / rpm_base if rpm_base > 0 else math.nan
        breaches = limit_breaches(sample, lim)
        dropped = relative and math.isfinite(rpm_ratio) and rpm_ratio < lim.rpm_drop_fraction
        stopped = dropped or "stall" in breaches
        if stopped:
            # A jam's torque says nothing about choking: forget it once rotation resumes.
            self._recent_torque.clear()
        elif math.isfinite(sample.auger_torque_Nm):
            self._recent_torque.append(sample.auger_torque_Nm)
        if math.isfinite(sample.rate_of_penetration_mm_s):
            self._recent_rop.append(sample.rate_of_penetration_mm_s)
        if not relative:
            rules.append("warming_up")
        recent_torque = float(np.median(self._recent_torque)) if self._recent_torque else math.nan

        def signature(rel: float, absolute: float, rel_rule: str, abs_rule: str) -> float:
            p = max(rel if relative else 0.0, absolute)
            if p > 0:
                rules.append(rel_rule if relative and rel >= absolute else abs_rule)
            return p

        if dropped:
            probs["jamming"] = min(
                1.0, 0.6 + (lim.rpm_drop_fraction - rpm_ratio) / lim.rpm_drop_fraction
            )
            rules.append("rpm_drop")
        if "stall" in breaches:
            stall = min(
                1.0,
                0.6
                + (lim.min_rotation_rpm - sample.rotation_speed_rpm)
                / max(lim.min_rotation_rpm, 1.0),
            )
            probs["jamming"] = max(probs["jamming"], stall)
            rules.append("stall")
        # An established choking (decided on consecutive rows) persists down to about half the
        # fluctuation that starts one: the spread of four rop samples is itself noisy, and at
        # severity 0.5 (0.8) 15 % (3 %) of choking rows fell under 0.15 and read as binding;
        # under the lower bar 3 % (0.4 %). One choking row is not enough: a binding's step
        # down in rop reads as a fluctuation for a row or two.
        established = self._choking_rows >= _CHOKING_ESTABLISHED_ROWS
        bar = _ROP_STILL_FLUCTUATING if established else _ROP_FLUCTUATING
        if self._rop_fluctuation(rop_base) > bar:
            probs["choking"] = signature(
                _ramp(recent_torque - torque_base, lim.auger_torque_rise_nm),
                _over(recent_torque, lim.max_auger_torque_nm, lim.auger_torque_rise_nm),
                "torque_rise_rop_fluctuating",
                "torque_limit_rop_fluctuating",
            )
        if probs["choking"] == 0:
            probs["binding"] = signature(
                _ramp(torque_excess, lim.auger_torque_spike_nm),
                _over(sample.auger_torque_Nm, lim.max_auger_torque_nm, lim.auger_torque_spike_nm),
                "auger_torque_spike",
                "auger_torque_limit",
            )
        rop_ratio = sample.rate_of_penetration_mm_s / rop_base if rop_base > 0 else math.nan
        rop_low = math.isfinite(rop_ratio) and rop_ratio < lim.rop_low_fraction
        hard = signature(
            _ramp(sample.downhole_force_N - force_base, lim.downhole_force_rise_n)
            if rop_low
            else 0.0,
            _over(sample.downhole_force_N, lim.max_downhole_force_n, lim.downhole_force_rise_n),
            "rop_low_force_high",
            "downhole_force_limit",
        )
        if hard > 0:
            probs["hard_material"] = hard
        else:
            probs["bit_inclusion"] = signature(
                _ramp(bit_excess, lim.bit_torque_spike_nm),
                _over(sample.bit_torque_Nm, lim.max_bit_torque_nm, lim.bit_torque_spike_nm),
                "bit_torque_spike",
                "bit_torque_limit",
            )
        if stopped:
            # Jamming is the extreme of binding, choking and bit inclusion (Sec. III.A):
            # once rotation stops it is the diagnosis, its causes are secondary.
            for cause in ("binding", "choking", "bit_inclusion"):
                probs[cause] *= 0.5
        if "tension" in breaches:
            probs["corkscrewing"] = min(
                1.0, 0.5 + 0.5 * sample.downhole_force_N / (4 * lim.tension_n)
            )
            rules.append("tension")
        if "power_limit" in breaches:
            rules.append("power_limit")  # the drive is saturated: it will slow down
        worst = max(probs[c] for c in CONDITIONS[1:])
        probs["nominal"] = 1.0 - worst
        fault = max(CONDITIONS[1:], key=lambda c: probs[c])
        condition = fault if probs[fault] >= lim.decision_probability else "nominal"
        self._choking_rows = self._choking_rows + 1 if condition == "choking" else 0
        if condition == "nominal" and not degraded and not breaches:
            # Only nominal drilling within the specification teaches the baselines.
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
