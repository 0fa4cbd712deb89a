"""Window analysis: search ranges from the models, state from the telemetry."""

from __future__ import annotations

import numpy as np

from augerviz.analysis import analyse_window, drill_reading, search_ranges_hz
from augerviz.faults import CONDITIONS, Condition, DrillState, beam_batch, state_batch
from augerviz.modes import observed_modes
from augerviz.recording import Telemetry
from signal_fixtures import rpm_ramp, synthesize


def test_ranges_contain_every_condition() -> None:
    (lo1, hi1), (lo2, hi2) = search_ranges_hz(2.0, 0.6, 0.3)
    batch = beam_batch(2.0, 0.6, list(CONDITIONS), [0.0] + [0.7] * 6)
    seen = observed_modes(batch, 0.3).observed_hz
    assert np.all((seen[:, 0] >= lo1) & (seen[:, 0] <= hi1))
    assert np.all((seen[:, 1] >= lo2) & (seen[:, 1] <= hi2))


def test_reading_borrows_across_gaps() -> None:
    t = np.arange(0.0, 40.0, 2.0)
    depth = np.linspace(1.0, 1.1, t.size)
    depth[10:] = np.nan
    tel = Telemetry.constant(t, depth_m=1.0, auger_length_m=2.0, rotation_speed_rpm=20.0)
    cols = tel.columns()
    cols["depth_m"] = depth
    tel = Telemetry.from_columns(cols)
    ok = drill_reading(tel, 0.0, 10.0)
    assert not ok.gap and 1.0 <= ok.depth_m <= 1.03
    gap = drill_reading(tel, 22.0, 38.0)
    assert gap.gap and gap.depth_m == depth[9]


def test_a_ramping_rpm_is_tracked_inside_the_window() -> None:
    """12 → 30 rpm in 3 minutes: the window's mean rpm misses the gear harmonics of most of
    its 2 s telemetry rows and the picker lands on them; notching each rpm run recovers the
    modes the LDV sees (benchmarks/bench_rpm_ramp.py measures the same over 10 minutes)."""
    sc = rpm_ramp(180.0)
    samples, telemetry = synthesize(sc)
    f_true = observed_modes(state_batch(DrillState(2.0, 0.6), Condition()), 0.3).frequencies_hz
    n, rate = 20_000, sc.sample_rate_hz
    hits = {True: 0, False: 0}
    starts = np.arange(0.0, 161.0, 10.0)
    for track in hits:
        for t0 in starts:
            i0 = round(t0 * rate)
            w = analyse_window(
                samples[i0 : i0 + n],
                rate,
                float(t0),
                telemetry,
                channel_names=sc.channel_names,
                sensor_position_m=0.3,
                track_rpm=track,
            )
            hits[track] += bool(abs(w.f1_hz / f_true[0, 0] - 1) < 0.03)
    assert hits[True] >= 0.7 * starts.size  # measured 14 of 17; the mean rpm: 2
    assert hits[False] <= 0.4 * starts.size
