"""Synthetic LDV and telemetry: determinism, fault signatures, power limit, modal content."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from augerviz.models.faults import Condition, DrillState
from augerviz.recording.reader import Telemetry
from augerviz.signals.analysis import analyse_window
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode, Scenario
from augerviz.simulation.synthesis import (
    BLOCK_S,
    DRILL_POWER_W,
    SignalSynthesizer,
    Steering,
    quantise_float32,
)

BASE = Scenario(
    name="t",
    title="t",
    site="s",
    duration_s=60.0,
    auger_length_m=((0.0, 2.0),),
    depth_start_m=0.5,
    rate_of_penetration_mm_s=0.0,
    rotation_speed_rpm=((0.0, 20.0),),
    sensor_position_m=0.3,
    seed=1,
)


def blocks(sc: Scenario) -> list:
    return list(SignalSynthesizer(sc).blocks())


def test_same_seed_same_signal() -> None:
    a, b = blocks(BASE)[:3], blocks(BASE)[:3]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.samples, y.samples)
    c = list(SignalSynthesizer(BASE, seed=2).blocks())[:3]
    assert not np.array_equal(a[1].samples, c[1].samples)


def test_quantise_keeps_values_to_2e_minus_5() -> None:
    x = np.random.default_rng(0).normal(0, 1e-4, 1000)
    q = quantise_float32(x)
    np.testing.assert_allclose(q, x, rtol=2e-5)
    assert q.dtype == np.float32
    assert np.all(q.view(np.uint32) & 0x7F == 0)


@pytest.mark.parametrize(
    ("fault", "check"),
    [
        (
            "jamming",
            lambda nom, f: f["rotation_speed_rpm"].max() < 0.5 * nom["rotation_speed_rpm"].min(),
        ),
        ("binding", lambda nom, f: f["auger_torque_Nm"].max() > nom["auger_torque_Nm"].max() + 8),
        ("bit_inclusion", lambda nom, f: f["bit_torque_Nm"].max() > nom["bit_torque_Nm"].max() + 6),
        ("choking", lambda nom, f: f["auger_torque_Nm"].mean() > nom["auger_torque_Nm"].mean() + 8),
        (
            "hard_material",
            lambda nom, f: (
                (
                    f["rate_of_penetration_mm_s"].mean()
                    < 0.5 * nom["rate_of_penetration_mm_s"].mean()
                )
                and f["downhole_force_N"].mean() > nom["downhole_force_N"].mean() + 150
            ),
        ),
        ("corkscrewing", lambda nom, f: f["downhole_force_N"].max() < -300),
    ],
)
def test_telemetry_signatures(fault: str, check) -> None:
    sc = replace(
        BASE,
        rate_of_penetration_mm_s=0.5,
        episodes=(FaultEpisode(fault, onset_s=20.0, duration_s=40.0, severity=0.9),),
    )
    rows = [b.telemetry for b in blocks(sc)]
    cols = Telemetry.from_rows(rows).columns()
    before = {k: v[cols["time_s"] < 20] for k, v in cols.items()}
    during = {k: v[cols["time_s"] >= 20] for k, v in cols.items()}
    assert check(before, during)


def test_jam_drops_rotation_within_one_sample() -> None:
    sc = replace(
        BASE, episodes=(FaultEpisode("jamming", onset_s=20.0, duration_s=40.0, severity=0.8),)
    )
    rows = [b.telemetry for b in blocks(sc)]
    at_onset = next(r for r in rows if r.time_s >= 20.0)
    assert at_onset.time_s - 20.0 < BLOCK_S
    assert at_onset.rotation_speed_rpm < 5.0


def test_power_limit() -> None:
    sc = replace(
        BASE,
        episodes=(FaultEpisode("choking", onset_s=0.0, duration_s=60.0, severity=1.0),),
        rotation_speed_rpm=((0.0, 60.0),),
    )
    for b in blocks(sc):
        r = b.telemetry
        assert r.auger_torque_Nm * r.rotation_speed_rpm * 2 * math.pi / 60 <= DRILL_POWER_W + 1e-9


def test_ldv_carries_the_model_frequencies() -> None:
    # 25 rpm: mesh harmonics at 37.5, 75, 112.5 Hz, clear of the modes (28.8, 79.0 Hz).
    synth = SignalSynthesizer(replace(BASE, duration_s=24.0, rotation_speed_rpm=((0.0, 25.0),)))
    bs = list(synth.blocks())
    samples = np.concatenate([b.samples for b in bs])[: 20 * 1000]
    rows = [b.telemetry for b in bs]
    tel = Telemetry.from_rows(rows)
    result = analyse_window(
        samples, 1000.0, 0.0, tel, channel_names=BASE.channel_names, sensor_position_m=0.3
    )
    f = bs[5].frequencies_hz
    assert result.f1_hz == pytest.approx(f[0], abs=0.5)
    assert result.f2_hz == pytest.approx(f[1], abs=0.5)


def test_library_sizes_fit_the_budget() -> None:
    total_s = sum(
        sc.duration_s * sc.sample_rate_hz * len(sc.channel_names) for sc in LIBRARY.values()
    )
    assert total_s * 2.6 < 25e6  # ≈ 2.6 bytes per quantised, compressed sample (measured)


def test_steering_imposes_drill_condition_rpm_and_spot_on_ldv_and_telemetry() -> None:
    """A live session's steering replaces the scenario's drill, episodes, rpm and LDV spot:
    the modes and their observability follow it, and so does the telemetry signature."""
    synth = SignalSynthesizer(BASE)
    state = DrillState(3.0, 1.2)
    jam = Steering(state, Condition("jamming", 0.9, 2.5), 30.0, 0.2)
    blocks = [synth.block(i, jam) for i in range(3)]
    for b in blocks:
        assert (b.condition, b.severity, b.location_m) == ("jamming", 0.9, 2.5)
        assert b.telemetry.depth_m == 1.2 and b.telemetry.auger_length_m == 3.0
        assert b.telemetry.rotation_speed_rpm < 0.3 * 30.0  # the jam stops the rotation
    from augerviz.models.modes import mode_set

    modes = mode_set(state, jam.condition, len(blocks[0].frequencies_hz))
    np.testing.assert_allclose(blocks[0].frequencies_hz, modes.frequencies_hz)
    np.testing.assert_allclose(blocks[0].observability, modes.observability(0.2))
    free = synth.block(3, Steering(state, Condition(), 30.0, 0.2))
    assert free.condition == "nominal"
    assert free.telemetry.rotation_speed_rpm == pytest.approx(30.0, rel=0.01)
    # Without steering the scenario takes over again, from the steered depth.
    after = synth.block(4)
    assert after.telemetry.auger_length_m == 2.0 and after.condition == "nominal"
