"""Window analysis: search ranges from the models, state from the telemetry."""

from __future__ import annotations

import numpy as np

from augerviz.models.faults import CONDITIONS, beam_batch
from augerviz.models.modes import observed_modes
from augerviz.recording.reader import Telemetry
from augerviz.signals.reading import drill_reading
from augerviz.signals.search_ranges import search_ranges_hz
from helpers.signal_fixtures import ramp_hits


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
    tracked = ramp_hits(180.0, track_rpm=True)[:, 0]
    mean = ramp_hits(180.0, track_rpm=False)[:, 0]
    assert tracked.sum() >= 0.7 * tracked.size  # measured 14 of 17; the mean rpm: 2
    assert mean.sum() <= 0.4 * mean.size
