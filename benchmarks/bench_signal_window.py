"""Time one 20 s LDV window through harmonic filter + Welch spectrum + peak picking.

Single-threaded (BLAS/OpenMP pools pinned to one thread, process pinned to one CPU) so the
number is what one core of the drill's computer can sustain. Reports the median of repeated
runs after a warm-up (which fills the filter-design caches), plus the first, cold run.

    .venv/bin/python benchmarks/bench_signal_window.py
"""

from __future__ import annotations

import os

# Must precede the numpy import: the thread pools are sized when the libraries load.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402

from augerviz.signals.harmonics import filter_window, gear_mesh_signal  # noqa: E402
from augerviz.signals.peaks import pick_natural_frequencies  # noqa: E402
from augerviz.signals.spectrum import averaged_spectrum  # noqa: E402

WINDOW_S = 20.0
CHANNELS = 3
RPM = 20.0
MODES_HZ = (23.1, 68.0)
BAND_HZ = (2.0, 150.0)
RANGES_HZ = ((0.7 * MODES_HZ[0], 1.3 * MODES_HZ[0]), (0.7 * MODES_HZ[1], 1.3 * MODES_HZ[1]))
REPEATS = 30
GOAL = 500.0


def synthetic_window(rate: float, seed: int = 0) -> np.ndarray:
    """Two ζ = 0.01 modes driven by noise, 3× stronger gear-mesh harmonics, 5 % noise."""
    rng = np.random.default_rng(seed)
    n = int(WINDOW_S * rate)
    t = np.arange(n) / rate
    x = np.zeros((n, CHANNELS))
    for f in MODES_HZ:
        r = np.exp(-0.01 * 2 * np.pi * f / rate)
        theta = 2 * np.pi * f / rate
        mode = scipy.signal.lfilter(
            [1 - r], [1, -2 * r * np.cos(theta), r * r], rng.standard_normal(n)
        )
        x += (mode / mode.std())[:, None] * rng.uniform(0.5, 1.5, CHANNELS)
    x += gear_mesh_signal(t, RPM, 90, np.full(12, 3.0), rng.uniform(0, 2 * np.pi, 12))[:, None]
    return x + 0.05 * rng.standard_normal((n, CHANNELS))


def analyse(x: np.ndarray, rate: float, decimate: bool) -> tuple[float, float]:
    win = filter_window(x, rate, RPM, 90, BAND_HZ[1], decimate=decimate)
    spec = averaged_spectrum(win.samples, win.sample_rate_hz, band_hz=BAND_HZ)
    pick = pick_natural_frequencies(
        spec.frequency_hz, spec.combined, RANGES_HZ, win.harmonics_hz, analysis_band_hz=BAND_HZ
    )
    return pick.f1_hz, pick.f2_hz


def timed(step: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(first call, median of `repeats` further calls), seconds."""
    t0 = time.perf_counter()
    step()
    cold = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        step()
        runs.append(time.perf_counter() - t0)
    return cold, statistics.median(runs)


def main() -> None:
    print(
        f"one {WINDOW_S:.0f} s window, {CHANNELS} channels, {RPM:.0f} rpm, band ≤ {BAND_HZ[1]} Hz,"
    )
    print(f"1 thread, median of {REPEATS} runs (cold = first run, empty design caches)\n")
    header = (
        f"{'rate':>8} {'decimate':>8} {'cold ms':>8} {'filter ms':>9} {'spectrum ms':>11} "
        f"{'peaks ms':>8} {'total ms':>8} {'× real time':>11} {'f1, f2 Hz':>14}"
    )
    print(header)
    print("-" * len(header))
    worst = np.inf
    for rate in (1000.0, 2000.0, 5000.0, 10_000.0):
        x = synthetic_window(rate)
        for decimate in (True, False):
            cold, total = timed(lambda x=x, r=rate, d=decimate: analyse(x, r, d), REPEATS)
            win = filter_window(x, rate, RPM, 90, BAND_HZ[1], decimate=decimate)
            spec = averaged_spectrum(win.samples, win.sample_rate_hz, band_hz=BAND_HZ)
            _, t_filter = timed(
                lambda x=x, r=rate, d=decimate: filter_window(
                    x, r, RPM, 90, BAND_HZ[1], decimate=d
                ),
                REPEATS,
            )
            _, t_spec = timed(
                lambda w=win: averaged_spectrum(w.samples, w.sample_rate_hz, band_hz=BAND_HZ),
                REPEATS,
            )
            _, t_pick = timed(
                lambda s=spec, w=win: pick_natural_frequencies(
                    s.frequency_hz, s.combined, RANGES_HZ, w.harmonics_hz, analysis_band_hz=BAND_HZ
                ),
                REPEATS,
            )
            f1, f2 = analyse(x, rate, decimate)
            factor = WINDOW_S / total
            if decimate:
                worst = min(worst, factor)
            print(
                f"{rate:>8.0f} {'yes' if decimate else 'no':>8} {cold * 1e3:>8.1f} "
                f"{t_filter * 1e3:>9.2f} {t_spec * 1e3:>11.2f} {t_pick * 1e3:>8.2f} "
                f"{total * 1e3:>8.2f} {factor:>11.0f} {f1:>6.2f}, {f2:>6.2f}"
            )
    verdict = "met" if worst >= GOAL else "NOT met"
    print(
        f"\ngoal ≥ {GOAL:.0f}× real time with decimation (default): {verdict} (worst {worst:.0f}×)"
    )


if __name__ == "__main__":
    main()
