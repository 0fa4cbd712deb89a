"""Rotation speed inside a window: held per sample, split into runs of nearly constant rpm."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.signals.rotation import rotation_runs, rpm_per_sample

RATE = 100.0


def test_constant_and_noisy_rpm_are_one_run() -> None:
    assert len(rotation_runs(np.full(2000, 20.0), RATE, 203.0, 0.75)) == 1
    # 0.1 % steps: the top harmonic moves 0.2 Hz, well inside half a 0.75 Hz half-width.
    wobble = 20.0 * (1 + 0.001 * np.repeat([0, 1, 0, 1], 500))
    assert len(rotation_runs(wobble, RATE, 203.0, 0.75)) == 1


def test_a_step_starts_a_run_and_a_blip_is_merged() -> None:
    rpm = np.concatenate([np.full(1000, 20.0), np.full(1000, 25.0)])
    runs = rotation_runs(rpm, RATE, 203.0, 0.75)
    assert [(r.start, r.stop, r.rotation_speed_rpm) for r in runs] == [
        (0, 1000, 20.0),
        (1000, 2000, 25.0),
    ]
    blip = rpm.copy()
    blip[400:450] = 2.4  # 0.5 s: shorter than a run may be
    merged = rotation_runs(blip, RATE, 203.0, 0.75)
    assert [(r.start, r.stop, r.rotation_speed_rpm) for r in merged] == [
        (0, 1000, 20.0),
        (1000, 2000, 25.0),
    ]


def test_missing_rpm_continues_the_run() -> None:
    rpm = np.full(1000, 20.0)
    rpm[300:500] = np.nan
    (run,) = rotation_runs(rpm, RATE, 203.0, 0.75)
    assert run.rotation_speed_rpm == 20.0
    (empty,) = rotation_runs(np.full(10, np.nan), RATE, 203.0, 0.75)
    assert math.isnan(empty.rotation_speed_rpm)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 600), st.floats(0.0, 60.0)), min_size=1, max_size=8))
def test_runs_partition_the_window(pieces: list[tuple[int, float]]) -> None:
    rpm = np.concatenate([np.full(n, v) for n, v in pieces])
    runs = rotation_runs(rpm, RATE, 203.0, 0.75)
    assert runs[0].start == 0 and runs[-1].stop == rpm.size
    assert all(a.stop == b.start for a, b in itertools.pairwise(runs))
    assert len(runs) == 1 or min(r.stop - r.start for r in runs) >= 2.0 * RATE


def test_rpm_is_held_from_row_to_row() -> None:
    rows_t = np.array([0.0, 2.0, 4.0, 6.0])
    rows_rpm = np.array([20.0, np.nan, 25.0, 30.0])
    rpm = rpm_per_sample(rows_t, rows_rpm, 1.0, 6, 1.0, fallback_rpm=7.0)
    np.testing.assert_array_equal(rpm, [20.0, 20.0, 20.0, 25.0, 25.0, 30.0])
    before = rpm_per_sample(rows_t, rows_rpm, -2.0, 3, 1.0, fallback_rpm=7.0)
    np.testing.assert_array_equal(before, [7.0, 7.0, 20.0])
    assert np.isnan(rpm_per_sample([], [], 0.0, 3, 1.0)).all()


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    rows=st.lists(st.integers(-40, 400), max_size=8),
    on_sample=st.booleans(),
    start=st.sampled_from([0.0, -2.0, 0.1, 1.0, 123.456]),
    rate=st.sampled_from([1.0, 7.3, 100.0, 2500.0, 10000.0]),
    n=st.integers(0, 400),
)
def test_held_rpm_is_the_last_row_at_or_before_each_sample(
    rows: list[int], on_sample: bool, start: float, rate: float, n: int
) -> None:
    """Sample by sample, against the definition (rows found by boundary, not per sample: a
    row exactly on a sample time starts there; equal row times, the later row)."""
    t_rows = np.sort(np.array(rows, dtype=float)) * (1.0 / rate if on_sample else 0.1) + (
        start if on_sample else 0.0
    )
    rpm_rows = np.arange(1.0, t_rows.size + 1.0)
    got = rpm_per_sample(t_rows, rpm_rows, start, n, rate, fallback_rpm=-1.0)
    for i in range(n):
        t = start + i / rate
        at = [r for tr, r in zip(t_rows, rpm_rows, strict=True) if tr <= t]
        assert got[i] == (at[-1] if at else -1.0)
    between = rpm_per_sample(t_rows, rpm_rows, start, n, rate, fallback_rpm=-1.0, interpolate=True)
    if n and t_rows.size:
        t = start + np.arange(n) / rate
        upto = int(np.searchsorted(t_rows, t[-1], side="right"))
        want = np.interp(t, t_rows[:upto], rpm_rows[:upto]) if upto else np.full(n, -1.0)
        np.testing.assert_array_equal(between, np.where(t >= t_rows[0], want, -1.0))


def test_interpolated_rpm_reads_only_rows_up_to_the_last_sample() -> None:
    """Between rows the speed is interpolated; a row after the window's last sample is not
    read (a live follower has not seen it yet), so the window ends on the last row's value."""
    rows_t = np.array([0.0, 1.0, 2.0, 3.0])
    rows_rpm = np.array([10.0, 12.0, 14.0, 40.0])
    rpm = rpm_per_sample(rows_t, rows_rpm, 0.0, 250, 100.0, interpolate=True)
    assert rpm[50] == 11.0 and rpm[150] == 13.0  # halfway between rows
    assert rpm[-1] == 14.0  # the 40 rpm row at 3 s lies after the last sample (2.49 s)
    held = rpm_per_sample(rows_t, rows_rpm, 0.0, 250, 100.0)
    assert held[50] == 10.0 and held[150] == 12.0
