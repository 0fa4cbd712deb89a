"""The independent telemetry model, and the telemetry system on drills far from ours:
nominal stays nominal with and without a profile; a recording that starts inside a fault is
called abnormal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.reader import Recording
from augerviz.recording.source import RecordingSource
from augerviz.simulation.scenarios import FaultEpisode
from augerviz.simulation.telemetry_models import (
    DrillModel,
    drill_telemetry,
    random_drill,
    write_drill_recording,
)

#: The issue's slow test rig: 15 rpm, 30 N·m, 12 N·m at the bit, 450 N, 0.5 mm/s (47 W) — the
#: old defaults called it binding/choking on every nominal window. Its telemetry period, 2.3 s,
#: is no multiple of half its 4 s revolution: a period that is (2 s at 15 rpm) samples the same
#: two phases of every revolution and can miss a catch for ever — only the signal path can
#: then see the binding.
RIG = DrillModel(
    name="slow test rig",
    rotation_speed_rpm=15.0,
    auger_torque_nm=30.0,
    bit_torque_nm=12.0,
    downhole_force_n=450.0,
    rate_of_penetration_mm_s=0.5,
    period_s=2.3,
    noise_fraction=0.03,
    drift_fraction=0.05,
    drift_period_s=400.0,
    auger_length_m=2.0,
    depth_start_m=0.4,
)


def test_random_drills_span_the_ranges() -> None:
    rng = np.random.default_rng(3)
    drills = [random_drill(rng, f"d{i}") for i in range(200)]
    for d in drills:
        assert 5 <= d.rotation_speed_rpm <= 60 and 3 <= d.auger_torque_nm <= 40
        assert 1 <= d.bit_torque_nm <= 15 and 50 <= d.downhole_force_n <= 600
        assert 0.2 <= d.rate_of_penetration_mm_s <= 3 and 1 <= d.period_s <= 5
    assert (
        min(d.auger_torque_nm for d in drills) < 5 and max(d.auger_torque_nm for d in drills) > 30
    )


def test_binding_catches_once_per_revolution_and_sticks() -> None:
    """The drive, at the physics rate: the rotation dips once per revolution under the
    catches (stick-slip), the samples fall between catches or on them."""
    run = drill_telemetry(RIG, (FaultEpisode("binding", 0.0, 60.0, 1.0),), 60.0, seed=1)
    rpm = run.rotation_speed_rpm
    assert rpm.min() < 0.8 * RIG.rotation_speed_rpm and rpm.max() > 0.95 * RIG.rotation_speed_rpm
    spectrum = np.abs(np.fft.rfft(rpm - rpm.mean()))
    freqs = np.fft.rfftfreq(rpm.size, 1 / 50.0)
    assert freqs[np.argmax(spectrum)] == pytest.approx(15.0 / 60.0, abs=0.05)  # 1 per rev
    torque = run.telemetry.auger_torque_Nm
    assert torque.max() > 1.4 * RIG.auger_torque_nm  # some samples land on a catch …
    assert np.min(torque) < 1.1 * RIG.auger_torque_nm  # … and some between two
    assert np.allclose(np.diff(run.telemetry.time_s), RIG.period_s)
    assert run.rpm_at(np.array([10.0]))[0] == pytest.approx(np.interp(10.0, run.time_s, rpm))


def test_a_jam_stops_the_auger_and_corkscrewing_pulls() -> None:
    jam = drill_telemetry(RIG, (FaultEpisode("jamming", 0.0, 20.0, 0.9),), 20.0, seed=2)
    assert jam.telemetry.rotation_speed_rpm[-1] < 0.1 * RIG.rotation_speed_rpm
    cork = drill_telemetry(RIG, (FaultEpisode("corkscrewing", 0.0, 20.0, 0.5),), 20.0, seed=2)
    assert np.all(cork.telemetry.downhole_force_N < 0)


def decisions(path: Path, with_profile: bool) -> tuple[list[str], list[str]]:
    source = RecordingSource(path)
    kwargs = {} if with_profile else {"drill_profile": None}
    events = Pipeline.for_source(source, **kwargs).run(source)
    fused = [e.condition for e in events if e.source == "fused"]
    telemetry = [e.condition for e in events if e.source == "telemetry"]
    return fused, telemetry


@pytest.fixture(scope="module")
def nominal_rig(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_drill_recording(tmp_path_factory.mktemp("rig") / "rig.h5", RIG, (), 160.0, seed=11)


@pytest.mark.parametrize("with_profile", [True, False])
def test_a_far_from_ours_nominal_drill_stays_nominal(nominal_rig: Path, with_profile: bool) -> None:
    with Recording.open(nominal_rig) as rec:
        assert rec.info.drill_profile is not None
        assert rec.info.drill_profile.rated_auger_torque_nm == pytest.approx(48.0)
    fused, telemetry = decisions(nominal_rig, with_profile)
    assert len(telemetry) == 70
    assert telemetry.count("nominal") >= 68, telemetry  # ≤ 3 % false alarms
    assert fused.count("nominal") >= 67, fused


@pytest.mark.parametrize("fault", ["choking", "hard_material", "binding"])
def test_a_recording_that_starts_inside_a_fault_is_abnormal(tmp_path: Path, fault: str) -> None:
    """No profile, no nominal stretch to learn from: the variability signatures (binding's
    catches, choking's jumping rate of penetration) or the signal path's model-based test
    (hard material: it needs no baseline) call it within 30 s."""
    path = write_drill_recording(
        tmp_path / f"{fault}.h5",
        RIG,
        (FaultEpisode(fault, 0.0, 80.0, 0.9),),
        80.0,
        seed=5,
        with_profile=False,
    )
    fused, _ = decisions(path, with_profile=False)
    within_30_s = fused[: int(30.0 / RIG.period_s) + 1]
    assert any(c != "nominal" for c in within_30_s), fused
