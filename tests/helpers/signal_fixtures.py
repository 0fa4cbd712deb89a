"""Synthetic signals shared by the tests and the benchmarks (tests only)."""

from __future__ import annotations

import numpy as np

from augerviz.recording.reader import Telemetry
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.synthesis import SignalSynthesizer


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


def ramp_hits(duration_s: float, *, track_rpm: bool, tolerance: float = 0.03) -> np.ndarray:
    """The paper's peak picking on :func:`rpm_ramp`: for each 20 s window (10 s hop), whether
    f1 and f2 are within ``tolerance`` of the two modes the LDV sees, ``(windows, 2)`` booleans."""
    from augerviz.models.faults import Condition, DrillState, state_batch
    from augerviz.models.modes import observed_modes
    from augerviz.signals.analysis import analyse_window

    scenario = rpm_ramp(duration_s)
    samples, telemetry = synthesize(scenario)
    rate, n = scenario.sample_rate_hz, round(20.0 * scenario.sample_rate_hz)
    depth = float(np.nanmedian(telemetry.depth_m))
    state = DrillState(2.0, depth)
    seen = observed_modes(state_batch(state, Condition()), scenario.sensor_position_m)
    f_true = seen.frequencies_hz[0, :2]
    hits = []
    for t0 in np.arange(0.0, duration_s - 20.0 + 1e-9, 10.0):
        i0 = round(t0 * rate)
        w = analyse_window(
            samples[i0 : i0 + n],
            rate,
            float(t0),
            telemetry,
            channel_names=scenario.channel_names,
            sensor_position_m=scenario.sensor_position_m,
            track_rpm=track_rpm,
            method="paper",  # the paper's notch filter, tracked per rpm run or not
        )
        picked = np.array([w.f1_hz, w.f2_hz])
        hits.append(np.isfinite(picked) & (np.abs(picked / f_true - 1.0) <= tolerance))
    return np.array(hits)
