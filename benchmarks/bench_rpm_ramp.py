# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Peak picking under a ramping rotation speed: notches per rpm run vs the window's mean rpm.

A nominal 2 m auger, 0.6 m deep, turning from 12 to 30 rpm over 10 minutes (the generator
holds the commanded rpm for each 2 s block, as a telemetry row would report it). Every 20 s
window (10 s hop) is analysed twice — harmonics notched per run of nearly constant rpm
(shipped) and at the window's mean rpm (the paper's filter) — and its picked f1, f2 compared
with the two modes the LDV sees (:func:`augerviz.models.modes.observed_modes`).

Run: ``.venv/bin/python benchmarks/bench_rpm_ramp.py`` (pins itself to one core).
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers.signal_fixtures import ramp_hits


def main() -> None:
    print(f"machine: {_pin.machine()}")
    for track in (True, False):
        hits = ramp_hits(600.0, track_rpm=track)
        label = "per rpm run (shipped)" if track else "window mean rpm (paper)"
        f1, f2 = hits.sum(axis=0)
        print(f"  {label:26s} f1 within 3 %: {f1:2d}/{len(hits)}, f2: {f2:2d}/{len(hits)}")


if __name__ == "__main__":
    main()
