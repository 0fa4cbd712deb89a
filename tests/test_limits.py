"""The telemetry (BC) system: immediate jam trigger, signatures, limits from a drill profile,
overridable limits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from augerviz.diagnostics.limits import TelemetryLimits, limits_for, load_limits
from augerviz.diagnostics.telemetry_monitor import TelemetryMonitor
from augerviz.errors import InputError
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.reader import TelemetrySample
from augerviz.simulation.scenarios import SYNTHETIC_DRILL

#: The monitor of a recording that carries our synthetic drill's profile.
OURS = limits_for(SYNTHETIC_DRILL)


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


def warm(monitor: TelemetryMonitor, n: int = 14) -> float:
    """Nominal samples until the baseline is established (12 by default)."""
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


def test_without_a_profile_no_drill_level_is_a_limit() -> None:
    """No profile: none of our drill's ratings applies. A 30 N·m, 450 N test rig turning at
    15 rpm is nominal from its first sample (the defaults called it binding/choking)."""
    assert TelemetryLimits().max_auger_torque_nm is None
    assert not TelemetryLimits().has_absolute_limits
    m = TelemetryMonitor()
    rig = dict(
        rotation_speed_rpm=15.0,
        auger_torque_Nm=30.0,
        bit_torque_Nm=12.0,
        downhole_force_N=450.0,
        rate_of_penetration_mm_s=0.5,
    )
    decided = [
        m.update(sample(2.0 * i, **{**rig, "auger_torque_Nm": 30.0 + 0.5 * (-1) ** i}))
        for i in range(20)
    ]
    assert {d.condition for d in decided} == {"nominal"}
    assert decided[0].baseline == "learning" and decided[-1].baseline == "established"
    assert decided[0].profile == "none"


def test_a_fault_present_from_the_first_sample_is_detected() -> None:
    """No baseline to compare with and no profile: the variability signatures decide (the
    rate of penetration jumping between 0.5 and 0.1 mm/s), and the faulty samples are never
    learnt as normal; the first two samples show nothing yet (no history)."""
    m = TelemetryMonitor()
    decided = []
    for i in range(20):
        rop = 0.5 if i % 2 else 0.1
        d = m.update(sample(2.0 * i, auger_torque_Nm=30.0, rate_of_penetration_mm_s=rop))
        decided.append(d.condition)
    assert decided[2:] == ["choking"] * 18
    assert m.baseline_state == "learning" and m.baseline_size <= 2
    # With the profile: the rated torque is breached from the first sample.
    rated = TelemetryMonitor(OURS, SYNTHETIC_DRILL.name)
    first = rated.update(sample(0.0, auger_torque_Nm=30.0))
    assert first.condition == "binding" and "auger_torque_limit" in first.rules
    assert first.profile == SYNTHETIC_DRILL.name
    # A drill that starts stalled (3 rpm under 40 N·m, below its 5 rpm minimum and over its
    # rated torque) is jammed at once when its profile says so …
    stalled = sample(0.0, rotation_speed_rpm=3.0, auger_torque_Nm=40.0)
    assert TelemetryMonitor(OURS).update(stalled).condition == "jamming"
    # … without one, 3 rpm and 40 N·m may be a slow heavy drill's normal.
    assert TelemetryMonitor().update(stalled).condition == "nominal"
    # … and a slow, unloaded drill is a slow command, not a jam.
    slow = TelemetryMonitor(OURS).update(sample(0.0, rotation_speed_rpm=4.0))
    assert slow.condition == "nominal" and "stall" not in slow.rules


def test_the_rotation_collapsing_under_load_is_a_jam_on_any_drill() -> None:
    """The one drill-independent jam: the speed falls under 60 % of its recent median while the
    torque rises, before any baseline is established and without a profile."""
    m = TelemetryMonitor()
    for i in range(4):
        assert m.update(sample(2.0 * i, rotation_speed_rpm=40.0)).condition == "nominal"
    d = m.update(sample(8.0, rotation_speed_rpm=4.0, auger_torque_Nm=25.0))
    assert d.condition == "jamming" and "rotation_collapse" in d.rules
    # A commanded slow-down with the torque falling is not one.
    n = TelemetryMonitor()
    for i in range(4):
        n.update(sample(2.0 * i, rotation_speed_rpm=40.0))
    assert n.update(sample(8.0, rotation_speed_rpm=4.0, auger_torque_Nm=8.0)).condition != (
        "jamming"
    )


@pytest.mark.parametrize(
    ("over", "expected", "rule"),
    [
        ({"bit_torque_Nm": 20.0}, "bit_inclusion", "bit_torque_limit"),
        ({"downhole_force_N": 500.0}, "hard_material", "downhole_force_limit"),
        ({"downhole_force_N": -900.0}, "corkscrewing", "tension"),
    ],
)
def test_absolute_limits_decide_without_a_baseline(over: dict, expected: str, rule: str) -> None:
    d = TelemetryMonitor(OURS).update(sample(0.0, **over))
    assert d.condition == expected and rule in d.rules


def test_tension_is_absolute_for_every_drill() -> None:
    d = TelemetryMonitor().update(sample(0.0, downhole_force_N=-300.0))
    assert d.condition == "corkscrewing" and "tension" in d.rules


@pytest.mark.parametrize(
    ("key", "limit", "over"),
    [
        ("rated_auger_torque_nm", "max_auger_torque_nm", {"auger_torque_Nm": 9.0}),
        ("rated_bit_torque_nm", "max_bit_torque_nm", {"bit_torque_Nm": 3.5}),
        ("max_downhole_force_n", "max_downhole_force_n", {"downhole_force_N": 70.0}),
    ],
)
def test_a_profiles_limits_are_obeyed(key: str, limit: str, over: dict) -> None:
    """A light drill (8 N·m, 3 N·m at the bit, 60 N): each rating is a limit, breached on the
    first sample beyond it and not below it."""
    profile = DrillProfile(
        "light", rated_auger_torque_nm=8.0, rated_bit_torque_nm=3.0, max_downhole_force_n=60.0
    )
    limits = limits_for(profile)
    assert getattr(limits, limit) == getattr(profile, key)
    light = dict(auger_torque_Nm=5.0, bit_torque_Nm=1.5, downhole_force_N=40.0)
    below = TelemetryMonitor(limits).update(sample(0.0, **light))
    assert below.condition == "nominal"
    beyond = TelemetryMonitor(limits).update(sample(0.0, **{**light, **over}))
    assert beyond.condition != "nominal" and any(r.endswith("_limit") for r in beyond.rules)


def test_limits_file_overrides_the_profile(tmp_path: Path) -> None:
    path = tmp_path / "limits.json"
    path.write_text(json.dumps({"max_auger_torque_nm": 40, "max_bit_torque_nm": None}))
    limits = load_limits(path, SYNTHETIC_DRILL)
    assert limits.max_auger_torque_nm == 40 and limits.max_bit_torque_nm is None
    assert limits.max_downhole_force_n == SYNTHETIC_DRILL.max_downhole_force_n


def test_samples_beyond_the_limits_are_not_learnt() -> None:
    m = TelemetryMonitor(OURS)
    warm(m, 5)
    n = m.baseline_size
    # 20 N·m at 50 rpm: under the torque limit, over the 100 W power budget.
    d = m.update(sample(10.0, rotation_speed_rpm=50.0, auger_torque_Nm=20.0))
    assert "power_limit" in d.rules
    assert m.baseline_size == n


def test_a_baseline_still_learning_is_discarded_on_request() -> None:
    """The pipeline discards it when the signal path finds the start anomalous."""
    m = TelemetryMonitor()
    warm(m, 5)
    assert m.baseline_size == 5
    m.discard_learning()
    assert m.baseline_size == 0
    warm(m, 14)
    m.discard_learning()  # established: kept
    assert m.baseline_state == "established" and m.baseline_size == 14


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
        ({"min_rotation_rpm": "5"}, "min_rotation_rpm"),
        ({"catch_fraction": 0}, "catch_fraction"),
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
