"""The telemetry (BC) system: immediate jam trigger, signatures, overridable limits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from augerviz.diagnostics.limits import TelemetryLimits, TelemetryMonitor, load_limits
from augerviz.errors import InputError
from augerviz.recording.reader import TelemetrySample


def sample(t: float, **over: float) -> TelemetrySample:
    base = dict(
        depth_m=1.0,
        auger_length_m=2.0,
        rotation_speed_rpm=20.0,
        auger_torque_Nm=14.0,
        bit_torque_Nm=5.0,
        downhole_force_N=180.0,
        rate_of_penetration_mm_s=0.5,
    )
    base.update(over)
    return TelemetrySample(t, **base)


def warm(monitor: TelemetryMonitor, n: int = 10) -> float:
    for i in range(n):
        d = monitor.update(sample(2.0 * i, auger_torque_Nm=14.0 + 0.3 * (-1) ** i))
        assert d.condition == "nominal"
    return 2.0 * n


def test_jam_is_flagged_on_the_first_sample() -> None:
    m = TelemetryMonitor()
    t = warm(m)
    d = m.update(sample(t, rotation_speed_rpm=3.0, auger_torque_Nm=40.0))
    assert d.condition == "jamming"
    assert "rpm_drop" in d.rules


@pytest.mark.parametrize(
    ("over", "expected"),
    [
        ({"auger_torque_Nm": 30.0}, "binding"),
        ({"bit_torque_Nm": 20.0}, "bit_inclusion"),
        ({"downhole_force_N": -900.0}, "corkscrewing"),
        ({"rate_of_penetration_mm_s": 0.05, "downhole_force_N": 500.0}, "hard_material"),
    ],
)
def test_single_sample_signatures(over: dict, expected: str) -> None:
    m = TelemetryMonitor()
    t = warm(m)
    assert m.update(sample(t, **over)).condition == expected


def test_choking_needs_a_sustained_rise_and_fluctuating_rop() -> None:
    m = TelemetryMonitor()
    t = warm(m)
    decided = []
    for i in range(6):
        rop = 0.5 if i % 2 else 0.1
        decided.append(
            m.update(
                sample(t + 2 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=rop)
            ).condition
        )
    assert decided[-1] == "choking"


def test_gap_is_degraded_not_a_crash() -> None:
    m = TelemetryMonitor()
    t = warm(m)
    d = m.update(TelemetrySample(t, *([math.nan] * 7)))
    assert d.degraded and d.condition == "nominal"


def test_limits_override_and_errors(tmp_path: Path) -> None:
    path = tmp_path / "limits.json"
    path.write_text(json.dumps({"rpm_drop_fraction": 0.3}))
    assert load_limits(path).rpm_drop_fraction == 0.3
    path.write_text(json.dumps({"rpm_drop": 0.3}))
    with pytest.raises(InputError, match="unknown limit"):
        load_limits(path)
    with pytest.raises(InputError):
        TelemetryLimits(rpm_drop_fraction=2.0)
