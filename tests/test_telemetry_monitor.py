"""The telemetry monitor over time: a hard layer's end is seen on its first sample, and a
drill whose rotation noise has heavy tails stays nominal in the held decision."""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from augerviz.diagnostics.decision_hold import DecisionHold
from augerviz.diagnostics.telemetry_monitor import TelemetryMonitor
from augerviz.recording.reader import TelemetrySample


def row(t: float, rng: np.random.Generator, **scale: float) -> TelemetrySample:
    """A drill far from ours (12 rpm, 30 N·m, 450 N), 2 % noise; ``scale`` multiplies a
    level."""
    level = dict(
        rotation_speed_rpm=12.0,
        auger_torque_Nm=30.0,
        bit_torque_Nm=11.0,
        downhole_force_N=450.0,
        rate_of_penetration_mm_s=0.6,
    )
    values = {
        k: v * scale.get(k, 1.0) * (1.0 + 0.02 * float(rng.standard_normal()))
        for k, v in level.items()
    }
    return TelemetrySample(t, depth_m=1.0, auger_length_m=2.0, **values)


def test_a_hard_layer_clears_on_the_first_sample_after_its_end() -> None:
    """The specific energy over the recent medians lags the layer's end by half the recent
    samples; the latest sample back in the nominal band ends it at once."""
    rng = np.random.default_rng(3)
    monitor = TelemetryMonitor()
    hard = dict(bit_torque_Nm=1.3, rate_of_penetration_mm_s=0.55, downhole_force_N=1.4)
    period_s = 4.0
    for i in range(20):
        assert monitor.update(row(period_s * i, rng)).condition == "nominal"
    inside = [monitor.update(row(period_s * (20 + i), rng, **hard)).condition for i in range(15)]
    assert inside[-5:] == ["hard_material"] * 5
    after = monitor.update(row(period_s * 35, rng))
    assert after.condition == "nominal"


def test_a_heavy_tailed_nominal_drill_stays_nominal() -> None:
    """Rotation noise with heavy tails (Student's t, 3 degrees of freedom) at a 1 s period:
    now and then one sample dips well under the recent median and reads as stick-slip. Each
    is one sample, not an episode: the held decision names a fault on at most 5 % of the
    samples."""
    rng = np.random.default_rng(11)
    monitor, hold = TelemetryMonitor(), DecisionHold()
    faults = 0
    n = 600
    for i in range(n):
        sample = row(float(i), rng)
        dip = 1.0 + 0.02 * float(rng.standard_t(3))
        sample = TelemetrySample(
            sample.time_s,
            sample.depth_m,
            sample.auger_length_m,
            12.0 * dip,
            sample.auger_torque_Nm,
            sample.bit_torque_Nm,
            sample.downhole_force_N,
            sample.rate_of_penetration_mm_s,
        )
        diagnosis = monitor.update(sample)
        condition = diagnosis.condition
        held, _ = hold.update(sample.time_s, condition, diagnosis.probabilities[condition])
        faults += held != "nominal"
    assert faults <= 0.05 * n


def test_nominal_rows_skip_the_bit_torques_spread(monkeypatch: pytest.MonkeyPatch) -> None:
    """The specific energy's steadiness test (an exact spread of the recent bit torques, the
    costliest sum of a row) runs only where the latest sample's specific energy is out of the
    nominal band: on 100 nominal rows, at most a tenth of them (none is expected); inside a
    hard layer it runs and names it."""
    calls = 0
    pstdev = statistics.pstdev

    def counted(data: list[float]) -> float:
        nonlocal calls
        calls += 1
        return pstdev(data)

    monkeypatch.setattr(statistics, "pstdev", counted)
    rng = np.random.default_rng(3)
    monitor = TelemetryMonitor()
    for i in range(100):
        assert monitor.update(row(4.0 * i, rng)).condition == "nominal"
    assert calls <= 10
    hard = dict(bit_torque_Nm=1.3, rate_of_penetration_mm_s=0.55, downhole_force_N=1.4)
    inside = [monitor.update(row(4.0 * (100 + i), rng, **hard)).condition for i in range(15)]
    assert inside[-1] == "hard_material"
    assert calls > 10


def test_catches_on_the_first_samples_are_seen_once_the_floor_is_known() -> None:
    """A binding present from the first sample whose catches land on the first two samples
    (torque ×2, rotation −30 %), then between catches: the old monitor never judged the
    first samples (no floor yet) and called every sample nominal; they read as catches on the
    sixth sample, against the four after them. A nominal opening stays nominal."""
    rng = np.random.default_rng(5)
    monitor = TelemetryMonitor()
    catch = dict(auger_torque_Nm=2.0, rotation_speed_rpm=0.7)
    rows = [row(0.0, rng, **catch), row(4.0, rng, **catch)]
    rows += [row(4.0 * i, rng) for i in range(2, 8)]
    conditions = [monitor.update(r).condition for r in rows]
    assert conditions[5] == "binding"
    assert conditions[:5] == ["nominal"] * 5
    assert conditions[6:] == ["nominal"] * 2
    pebble = TelemetryMonitor()
    first = [row(0.0, rng, bit_torque_Nm=1.8)] + [row(4.0 * i, rng) for i in range(1, 6)]
    assert [pebble.update(r).condition for r in first][5] == "bit_inclusion"
    quiet = TelemetryMonitor()
    assert {quiet.update(row(4.0 * i, rng)).condition for i in range(30)} == {"nominal"}
