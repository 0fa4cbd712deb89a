"""Synthetic signals shared by the tests and the benchmarks (tests only)."""

from __future__ import annotations

import numpy as np

from augerviz.recording import Telemetry
from augerviz.scenarios import Scenario
from augerviz.synthesis import SignalSynthesizer


def rpm_ramp(duration_s: float) -> Scenario:
    """A nominal 2 m auger 0.6 m deep, turning 12 → 30 rpm over ``duration_s`` (the generator
    holds the commanded rpm for each 2 s block, as a telemetry row would report it)."""
    return Scenario(
        name="rpm_ramp",
        title="rpm ramp",
        site="synthetic",
        duration_s=duration_s,
        auger_length_m=((0.0, 2.0),),
        depth_start_m=0.6,
        rate_of_penetration_mm_s=0.0,
        rotation_speed_rpm=((0.0, 12.0), (duration_s, 30.0)),
        sensor_position_m=0.3,
        seed=11,
    )


def synthesize(scenario: Scenario) -> tuple[np.ndarray, Telemetry]:
    """All of a scenario's LDV samples and telemetry, in memory."""
    blocks = list(SignalSynthesizer(scenario).blocks())
    samples = np.concatenate([b.samples for b in blocks])
    return samples, Telemetry.from_rows(b.telemetry for b in blocks)
