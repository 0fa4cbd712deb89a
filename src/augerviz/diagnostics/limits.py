"""The thresholds of the telemetry-based (boundary-condition, "BC") system of Sec. IV.C.

The system itself (:class:`~augerviz.diagnostics.telemetry_monitor.TelemetryMonitor`) reads
each fault's telemetry signature of Sec. III.A three ways:

- as variability and ratios that hold on any drill (:mod:`augerviz.diagnostics.signatures`):
  torque catches, stick-slip, a fluctuating rate of penetration, the rotation collapsing under
  load — they need no baseline, so a recording that starts inside a fault is not normal;
- against a baseline of the recent nominal drilling, learnt only while nothing looks wrong,
  as fractions of it (the drill's own normal, which varies with formation and auger length);
- against ABSOLUTE limits, a drill's ratings (power, torque, force, rotation), which only a
  drill profile (:class:`~augerviz.recording.drill_profile.DrillProfile`, :func:`limits_for`)
  or a limits file gives. Without either, no level of any particular drill is assumed; only
  tension on the auger is absolute for every drill.

All thresholds live in :class:`TelemetryLimits` (documented there; overridable from a JSON
file, :func:`load_limits`, ``augerviz diagnose --limits``, which wins over the profile).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from augerviz.errors import InputError
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.reader import TelemetrySample

__all__ = [
    "BASELINE_STATES",
    "NO_PROFILE",
    "TelemetryDiagnosis",
    "TelemetryLimits",
    "limit_breaches",
    "limits_for",
    "load_limits",
    "over",
    "power_w",
    "ramp",
]

#: What the telemetry source says of its baseline: still learning it, or established.
BASELINE_STATES = ("learning", "established")
#: The profile name a telemetry source without a drill profile reports.
NO_PROFILE = "none"


@dataclass(frozen=True)
class _Bound:
    """The allowed values of one limit (``integer``: a JSON integer, not 1.5 or 1e12;
    ``optional``: null, the limit not known, is allowed)."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    optional: bool = False

    def check(self, name: str, value: Any) -> None:
        if value is None and self.optional:
            return
        kind = "an integer" if self.integer else "a number"
        if self.optional:
            kind += " or null"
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


_NM = _Bound(0.0, 1e4, low_open=True, optional=True)
_FRACTION = _Bound(0.0, 10.0, low_open=True)
#: What each limit may be (checked on construction and for every key of a limits file).
_BOUNDS: dict[str, _Bound] = {
    "auger_torque_spike_nm": _NM,
    "auger_torque_spike_fraction": _FRACTION,
    "auger_torque_rise_nm": _NM,
    "auger_torque_rise_fraction": _FRACTION,
    "bit_torque_spike_nm": _NM,
    "bit_torque_spike_fraction": _FRACTION,
    "rpm_drop_fraction": _Bound(0.0, 1.0, low_open=True, high_open=True),
    "rop_low_fraction": _Bound(0.0, 1.0, low_open=True, high_open=True),
    "downhole_force_rise_n": _Bound(0.0, 1e6, low_open=True, optional=True),
    "downhole_force_rise_fraction": _FRACTION,
    "catch_fraction": _FRACTION,
    "stick_slip_fraction": _Bound(0.0, 1.0, low_open=True, high_open=True),
    "mse_rise_factor": _Bound(1.0, 1e3, low_open=True),
    "tension_n": _Bound(-1e6, 0.0, high_open=True),
    # 3600 samples of 2 s: a two-hour baseline, longer than any drilling stretch of Sec. IV.
    "baseline_samples": _Bound(2, 3600, integer=True),
    "established_samples": _Bound(1, 3600, integer=True),
    "sustained_samples": _Bound(1, 3600, integer=True),
    "recent_samples": _Bound(3, 3600, integer=True),
    "decision_probability": _Bound(0.0, 1.0, low_open=True),
    "max_power_w": _Bound(0.0, 1e5, low_open=True, optional=True),
    "max_auger_torque_nm": _NM,
    "max_bit_torque_nm": _NM,
    "max_downhole_force_n": _Bound(0.0, 1e6, low_open=True, optional=True),
    "min_rotation_rpm": _Bound(0.0, 1e3, optional=True),
}


@dataclass(frozen=True)
class TelemetryLimits:
    """Thresholds of the telemetry system; none describes a particular drill.

    Changes from the learnt baseline (once it is established) are fractions of the baseline
    (``*_fraction``), so a 5 N·m drill and a 30 N·m one read alike; a user who knows the
    drill may give an excess in units instead (``*_nm``, ``*_n``: it then replaces the
    fraction). A signature's probability is 0.5 the moment it breaches its threshold (it
    decides at once) and ramps linearly to 1 at twice it.

    Variability signatures need no baseline (:mod:`augerviz.diagnostics.signatures`):
    a torque catch over the floor of the last ``recent_samples`` by ``catch_fraction``, the
    rotation dipping by ``stick_slip_fraction`` under its recent median, the rotation
    collapsing under ``rpm_drop_fraction`` of its recent median with the torque up, the rate
    of penetration fluctuating. Hard material is also a rise of Teale's specific energy by
    ``mse_rise_factor`` over the baseline's.

    Absolute limits (``max_*``, ``min_rotation_rpm``) are a drill's ratings: None, unless a
    drill profile (:func:`limits_for`) or a limits file gives them. A signature's probability
    is 0.5 at the limit and 1 at the limit plus the signature's fraction of it. A sample beyond
    any absolute limit is never learnt into the baselines. Only ``tension_n`` is absolute for
    every drill: a drill pushes its bit down, a pull on the auger is the ground screwing it in
    (corkscrewing, Sec. III.A); −50 N clears the force sensor's noise.
    """

    #: Auger-torque excess of a single sample over the baseline: a binding spike.
    auger_torque_spike_nm: float | None = None
    auger_torque_spike_fraction: float = 0.5
    #: Sustained auger-torque excess (median of the last samples): choking.
    auger_torque_rise_nm: float | None = None
    auger_torque_rise_fraction: float = 0.4
    #: Bit-torque excess: a bit-inclusion spike.
    bit_torque_spike_nm: float | None = None
    bit_torque_spike_fraction: float = 0.9
    #: Rotation speed below this fraction of its baseline (or recent median): jamming.
    rpm_drop_fraction: float = 0.6
    #: Rate of penetration below this fraction of its baseline …
    rop_low_fraction: float = 0.45
    #: … with the down-hole force this far above its baseline: hard material.
    downhole_force_rise_n: float | None = None
    downhole_force_rise_fraction: float = 0.5
    #: A torque sample this fraction over the floor of the recent ones: a catch.
    catch_fraction: float = 0.3
    #: The rotation this fraction under its recent median: stick-slip.
    stick_slip_fraction: float = 0.1
    #: Teale's specific energy this many times the baseline's: hard material.
    mse_rise_factor: float = 2.0
    #: Down-hole force below this (N, negative = tension): corkscrewing (absolute).
    tension_n: float = -50.0
    #: Samples in the rolling baselines and learnt before the baseline is established (at
    #: most ``baseline_samples``);
    #: ``sustained_samples`` is kept for limits files (the sustained torque rise of choking is
    #: the floor of the last ``recent_samples``, as are the variability signatures).
    baseline_samples: int = 30
    established_samples: int = 12
    sustained_samples: int = 4
    recent_samples: int = 6
    #: A probability above this decides the condition.
    decision_probability: float = 0.5
    #: Absolute (a drill's ratings): rotary power (W), auger and bit torque (N·m),
    #: compressive down-hole force (N), the slowest rotation of a loaded drill (rpm; below it
    #: with the torque above ``max_auger_torque_nm`` the drill stalls).
    max_power_w: float | None = None
    max_auger_torque_nm: float | None = None
    max_bit_torque_nm: float | None = None
    max_downhole_force_n: float | None = None
    min_rotation_rpm: float | None = None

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

    @property
    def has_absolute_limits(self) -> bool:
        """Whether any drill rating is known."""
        return any(getattr(self, k) is not None for k in _PROFILE_LIMITS.values())


#: Which drill-profile rating sets which absolute limit.
_PROFILE_LIMITS = {
    "rated_auger_torque_nm": "max_auger_torque_nm",
    "rated_bit_torque_nm": "max_bit_torque_nm",
    "max_downhole_force_n": "max_downhole_force_n",
    "power_budget_w": "max_power_w",
    "min_speed_rpm": "min_rotation_rpm",
}


def limits_for(
    profile: DrillProfile | None, base: TelemetryLimits | None = None
) -> TelemetryLimits:
    """``base`` (default: the defaults) with the absolute limits a drill profile states."""
    limits = base or TelemetryLimits()
    if profile is None:
        return limits
    known = profile.known()
    values: dict[str, Any] = {v: known[k] for k, v in _PROFILE_LIMITS.items() if k in known}
    return replace(limits, **values)


def load_limits(path: str | Path | None, profile: DrillProfile | None = None) -> TelemetryLimits:
    """Default limits with the absolute ones of ``profile``, overridden by the keys of a
    JSON object in ``path`` (``--limits`` wins over the profile). Every key is checked
    (known name, type, range); an error is one line naming the file and the key."""
    limits = limits_for(profile)
    if path is None:
        return limits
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
        return TelemetryLimits(**{**asdict(limits), **data})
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
    #: ``learning`` until the baseline is established, then ``established``.
    baseline: str = BASELINE_STATES[0]
    #: The drill profile's name, or ``none``.
    profile: str = NO_PROFILE


def ramp(excess: float, threshold: float) -> float:
    """0 below ``threshold``; 0.5 at the breach (it decides at once), 1 at twice it."""
    if not (math.isfinite(excess) and math.isfinite(threshold) and threshold > 0):
        return 0.0
    ratio = excess / threshold
    return 0.0 if ratio < 1.0 else min(1.0, 0.5 + 0.5 * (ratio - 1.0))


def over(value: float, limit: float | None, fraction: float) -> float:
    """An absolute limit: 0 below ``limit`` (or without one), 0.5 at it, 1 at
    ``limit × (1 + fraction)``."""
    if limit is None:
        return 0.0
    span = fraction * limit
    return ramp(value - limit + span, span)


def power_w(sample: TelemetrySample) -> float:
    """Rotary power, auger torque × angular speed (W)."""
    return sample.auger_torque_Nm * sample.rotation_speed_rpm * 2.0 * math.pi / 60.0


def _above(value: float, limit: float | None) -> bool:
    return limit is not None and value > limit


def limit_breaches(sample: TelemetrySample, limits: TelemetryLimits) -> tuple[str, ...]:
    """The absolute limits ``sample`` breaches (rule names; NaN and unknown limits breach
    nothing)."""
    lim, torque = limits, sample.auger_torque_Nm
    slow = lim.min_rotation_rpm is not None and sample.rotation_speed_rpm < lim.min_rotation_rpm
    checks = {
        "power_limit": _above(power_w(sample), lim.max_power_w),
        "auger_torque_limit": _above(torque, lim.max_auger_torque_nm),
        "bit_torque_limit": _above(sample.bit_torque_Nm, lim.max_bit_torque_nm),
        "downhole_force_limit": _above(sample.downhole_force_N, lim.max_downhole_force_n),
        "stall": slow and _above(torque, lim.max_auger_torque_nm),
        "tension": sample.downhole_force_N < lim.tension_n,
    }
    return tuple(name for name, hit in checks.items() if hit)
