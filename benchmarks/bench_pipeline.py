# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""A 1-hour recording: streamed analysis with flat memory, and `diagnose` vs real time.

Run: ``.venv/bin/python benchmarks/bench_pipeline.py`` (pins itself to one core; writes a
1-hour synthetic recording to a temporary directory first, ~30 MB, not kept).
"""

from __future__ import annotations

import _pin

import resource
import shutil
import sys
import tempfile
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

from augerviz.signals.analysis import analyse_window
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.source import RecordingSource
from augerviz.recording.reader import Recording
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.simulation import simulate


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    print(f"machine: {_pin.machine()}")
    hour = replace(
        LIBRARY["devon2008_campaign"],
        name="hour",
        duration_s=3600.0,
        rate_of_penetration_mm_s=0.15,
        episodes=tuple(
            FaultEpisode(c, onset_s=300.0 + 500.0 * i, duration_s=120.0, severity=0.8)
            for i, c in enumerate(
                ("choking", "binding", "bit_inclusion", "jamming", "hard_material", "corkscrewing")
            )
        ),
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hour.h5"
        t0 = time.perf_counter()
        simulate(hour, path)
        print(
            f"\nsynthesised 1 h at 1 kHz × 3 channels in {time.perf_counter() - t0:.1f} s, "
            f"{path.stat().st_size / 1e6:.1f} MB"
        )

        print("\n## Streamed analysis (filter + spectrum + peaks), window by window")
        rss0 = peak_rss_mb()
        tracemalloc.start()
        t0 = time.perf_counter()
        n = 0
        with Recording.open(path) as rec:
            info = rec.info
            for w in rec.windows(20.0):
                analyse_window(
                    w.samples,
                    w.sample_rate_hz,
                    w.start_time_s,
                    rec.telemetry,
                    channel_names=info.channel_names,
                    sensor_position_m=info.sensor_position_m,
                )
                n += 1
        dt = time.perf_counter() - t0
        _, traced_peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        print(
            f"  {n} windows in {dt:.1f} s → {3600 / dt:.0f}× real time; "
            f"peak Python allocations {traced_peak / 1e6:.1f} MB "
            f"(the whole LDV would be {info.n_samples * 3 * 8 / 1e6:.0f} MB as float64); "
            f"process peak RSS {rss0:.0f} → {peak_rss_mb():.0f} MB"
        )

        print("\n## Replay seek: re-opening the recording at 30 min (explorer Replay mode)")
        copy = Path(tmp) / "copy.h5"  # a file this process has not validated yet
        shutil.copyfile(path, copy)
        t0 = time.perf_counter()
        RecordingSource(copy, start_s=1800.0)
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        next(RecordingSource(copy, start_s=1800.0).chunks())
        again = time.perf_counter() - t0
        print(
            f"  first open (every sample validated) {first * 1e3:.0f} ms; "
            f"a seek after it, first chunk read: {again * 1e3:.1f} ms"
        )

        print("\n## augerviz diagnose (the full loop, networks included)")
        try:
            from augerviz.diagnostics.networks import load_networks

            networks = load_networks()
        except Exception as exc:  # a benchmark reports, it does not fail
            print(f"  networks unavailable ({exc}); running without them")
            networks = None
        source = RecordingSource(path)
        pipeline = Pipeline.for_source(source, networks=networks)
        t0, c0 = time.perf_counter(), time.process_time()
        events = pipeline.run(source)
        dt, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(
            f"  {len(events)} events in {dt:.1f} s wall, {cpu:.1f} s CPU → {3600 / dt:.0f}× "
            f"(wall) / {3600 / cpu:.0f}× (CPU) faster than real time (goal ≥ 300×; under load "
            f"the CPU figure is the one to compare)"
        )
    sys.stdout.flush()


if __name__ == "__main__":
    main()
