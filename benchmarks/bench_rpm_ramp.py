# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Peak picking under a ramping rotation speed: notches per rpm run vs the window's mean rpm.

A nominal 2 m auger, 0.6 m deep, turning from 12 to 30 rpm over 10 minutes (the generator
holds the commanded rpm for each 2 s block, as a telemetry row would report it). Every 20 s
window (10 s hop) is analysed twice — harmonics notched per run of nearly constant rpm
(shipped) and at the window's mean rpm (the paper's filter) — and its picked f1, f2 compared
with the two modes the LDV sees (:func:`augerviz.modes.observed_modes`).

Run: ``.venv/bin/python benchmarks/bench_rpm_ramp.py`` (pins itself to one core).
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from augerviz.analysis import analyse_window
from augerviz.faults import DrillState, Condition, state_batch
from augerviz.modes import observed_modes
from signal_fixtures import rpm_ramp, synthesize

WINDOW_S, HOP_S, TOLERANCE = 20.0, 10.0, 0.03


def main() -> None:
    print(f"machine: {_pin.machine()}")
    scenario = rpm_ramp(600.0)
    samples, telemetry = synthesize(scenario)
    rate = scenario.sample_rate_hz
    depth = float(np.nanmedian(telemetry.depth_m))
    truth = observed_modes(state_batch(DrillState(2.0, depth), Condition()), 0.3)
    f_true = truth.frequencies_hz[0, :2]
    print(f"observed modes {f_true[0]:.2f} / {f_true[1]:.2f} Hz, depth {depth:.3f} m")
    n = round(WINDOW_S * rate)
    starts = np.arange(0.0, scenario.duration_s - WINDOW_S + 1e-9, HOP_S)
    for track in (True, False):
        hits = [0, 0]
        for t0 in starts:
            i0 = round(t0 * rate)
            w = analyse_window(
                samples[i0 : i0 + n],
                rate,
                float(t0),
                telemetry,
                channel_names=scenario.channel_names,
                sensor_position_m=scenario.sensor_position_m,
                track_rpm=track,
            )
            for k, f in enumerate((w.f1_hz, w.f2_hz)):
                hits[k] += bool(np.isfinite(f) and abs(f / f_true[k] - 1) <= TOLERANCE)
        label = "per rpm run (shipped)" if track else "window mean rpm (paper)"
        print(
            f"  {label:26s} f1 within 3 %: {hits[0]:2d}/{starts.size}, "
            f"f2: {hits[1]:2d}/{starts.size}"
        )


if __name__ == "__main__":
    main()
