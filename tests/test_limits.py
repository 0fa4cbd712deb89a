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


def test_a_choking_diagnosis_survives_a_few_steadier_rop_samples() -> None:
    """The spread of four rop samples is noisy: one steadier stretch (10 % of the baseline)
    under a still-risen torque keeps the choking; the same stretch after nominal drilling
    is not choking (it never fluctuated by 15 %)."""
    steadier = [0.45 if i % 2 else 0.55 for i in range(4)]
    choked, fresh = TelemetryMonitor(), TelemetryMonitor()
    t = warm(choked)
    warm(fresh)
    for i in range(6):
        rop = 0.5 if i % 2 else 0.1
        last = choked.update(sample(t + 2 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=rop))
    assert last.condition == "choking"
    t += 12.0
    kept = [
        choked.update(sample(t + 2 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=r))
        for i, r in enumerate(steadier)
    ]
    assert [d.condition for d in kept] == ["choking"] * 4
    new = [
        fresh.update(sample(t + 2 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=r))
        for i, r in enumerate(steadier)
    ]
    assert [d.condition for d in new] == ["binding"] * 4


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


# --------------------------------------------------------------------------- absolute limits


def test_a_fault_present_from_the_first_sample_is_detected() -> None:
    """No baseline to compare with: the absolute limits (the drill's specification) decide,
    and the faulty samples are never learnt as normal."""
    m = TelemetryMonitor()
    decided = []
    for i in range(20):
        rop = 0.5 if i % 2 else 0.1
        d = m.update(sample(2.0 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=rop))
        decided.append(d.condition)
    assert decided[0] == "binding"  # one high sample: a spike, until it is sustained
    assert decided[2:] == ["choking"] * 18
    assert m.baseline_size == 0
    # A drill that starts stalled (turning at 3 rpm under 40 N·m) is jammed at once.
    assert (
        TelemetryMonitor()
        .update(sample(0.0, rotation_speed_rpm=3.0, auger_torque_Nm=40.0))
        .condition
        == "jamming"
    )
    # … but a slow, unloaded drill is a slow command, not a jam.
    slow = TelemetryMonitor().update(sample(0.0, rotation_speed_rpm=5.0))
    assert slow.condition == "nominal" and "stall" not in slow.rules


@pytest.mark.parametrize(
    ("over", "expected", "rule"),
    [
        ({"bit_torque_Nm": 20.0}, "bit_inclusion", "bit_torque_limit"),
        ({"downhole_force_N": 500.0}, "hard_material", "downhole_force_limit"),
        ({"downhole_force_N": -900.0}, "corkscrewing", "tension"),
    ],
)
def test_absolute_limits_decide_without_a_baseline(over: dict, expected: str, rule: str) -> None:
    d = TelemetryMonitor().update(sample(0.0, **over))
    assert d.condition == expected and rule in d.rules


def test_samples_beyond_the_limits_are_not_learnt() -> None:
    m = TelemetryMonitor()
    warm(m, 5)
    n = m.baseline_size
    # 20 N·m at 45 rpm: under the torque limit, over the 100 W power budget.
    d = m.update(sample(10.0, rotation_speed_rpm=50.0, auger_torque_Nm=20.0))
    assert "power_limit" in d.rules
    assert m.baseline_size == n


def test_a_recording_that_starts_mid_fault_is_diagnosed(tmp_path: Path) -> None:
    """Library level, end to end: a recording that starts in choking at 0.8."""
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource
    from augerviz.simulation.scenarios import FaultEpisode, Scenario
    from augerviz.simulation.simulation import simulate

    scenario = Scenario(
        name="mid_fault",
        title="Starts choking",
        site="test",
        duration_s=60.0,
        auger_length_m=((0.0, 2.0),),
        depth_start_m=0.8,
        rate_of_penetration_mm_s=0.4,
        rotation_speed_rpm=((0.0, 20.0),),
        episodes=(FaultEpisode("choking", 0.0, 60.0, 0.8),),
        seed=7,
    )
    source = RecordingSource(simulate(scenario, tmp_path / "mid_fault.h5"))
    pipeline = Pipeline.for_source(source)
    events = pipeline.run(source)
    telemetry = [e.condition for e in events if e.source == "telemetry"]
    fused = [e.condition for e in events if e.source == "fused"]
    assert len(telemetry) == 30
    assert telemetry.count("choking") >= 24, telemetry
    assert fused[-10:] == ["choking"] * 10
    assert "nominal" not in telemetry[3:]
    assert pipeline.monitor.baseline_size == 0


# --------------------------------------------------------------------------- limits files


@pytest.mark.parametrize(
    ("content", "key"),
    [
        ({"sustained_samples": 1.5}, "sustained_samples"),
        ({"baseline_samples": 1e12}, "baseline_samples"),
        ({"baseline_samples": 10**12}, "baseline_samples"),
        ({"baseline_samples": True}, "baseline_samples"),
        ({"max_power_w": -1}, "max_power_w"),
        ({"max_auger_torque_nm": "20"}, "max_auger_torque_nm"),
        ({"tension_n": 5.0}, "tension_n"),
        ({"decision_probability": 0}, "decision_probability"),
        ({"min_rotation_rpm": None}, "min_rotation_rpm"),
        ({"sustained_samples": 40}, "sustained_samples"),  # > baseline_samples (30)
        ({"max_torque": 20}, "max_torque"),
    ],
)
def test_every_key_of_a_limits_file_is_validated(tmp_path: Path, content: dict, key: str) -> None:
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(content))
    with pytest.raises(InputError) as err:
        load_limits(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and key in message and "\n" not in message


def test_a_limits_file_must_be_an_object(tmp_path: Path) -> None:
    path = tmp_path / "limits.json"
    for text in ("[1, 2]", "{", "3"):
        path.write_text(text)
        with pytest.raises(InputError, match=f"^{path}: "):
            load_limits(path)
    path.write_text(json.dumps({"max_auger_torque_nm": 25, "baseline_samples": 10}))
    limits = load_limits(path)
    assert limits.max_auger_torque_nm == 25 and limits.baseline_samples == 10


CLI = "import augerviz.cli as c; raise SystemExit(c.main())"


@pytest.mark.parametrize("content", ['{"sustained_samples": 1.5}', '{"baseline_samples": 1e12}'])
def test_diagnose_with_a_bad_limits_file_says_one_line_and_exits_2(
    tmp_path: Path, content: str
) -> None:
    import subprocess
    import sys

    path = tmp_path / "limits.json"
    path.write_text(content)
    recording = Path(__file__).resolve().parents[1] / "recordings" / "devon2006_jam.h5"
    proc = subprocess.run(
        [sys.executable, "-c", CLI, "diagnose", str(recording), "--limits", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0], proc.stderr
    assert ("sustained_samples" if "sustained" in content else "baseline_samples") in lines[0]
