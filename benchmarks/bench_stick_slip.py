# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""The signal path under stick-slip, on the independent spectral model.

Run: ``.venv/bin/python benchmarks/bench_stick_slip.py [--windows N] [--runs R] [--seed S]``
(default 100 windows, 40 runs, seed 31; pins itself to one core, shows progress).

The independent model (:mod:`augerviz.simulation.spectral_models`) couples the rotation to the
fault (:mod:`augerviz.simulation.fault_rotation`): during binding and choking the speed drops a
few per cent and droops at one torque catch per revolution, recovering on a 1–2 s scale.

1. **Identification, paired windows.** Binding and choking drills drawn as
   :func:`~augerviz.simulation.spectral_models.random_window` draws them, at 10–45 rpm (a catch
   every 1.3–6 s, the mesh harmonics inside the modal band), each window synthesised twice from
   one seed: the speed only wandering, and sticking and slipping. A hit: f1 and f2 both within
   1.5 Hz of the truth (or 2 % above 75 Hz), as in ``bench_identification.py``. A miss of the
   stick-slip window only is the cost of the stick-slip; it is split by whether the wrong pick
   lies in the band a harmonic's order sweeps (order × the true mesh frequency's range).
2. **Signal source, whole runs.** A 200 s scenario of the independent model per run (a random
   drill of 1.5–3 m, 10–45 rpm, 3 channels at 1 kHz): nominal, then binding or choking
   (severity 0.5–0.95) from 70 to 130 s, then nominal; the pipeline as ``augerviz diagnose``
   runs it. An episode qualifies when its model pair moves ≥ 3 % out of the nominal band over
   the κD range (``bench_signal_diagnosis.py``'s ``band_shift``); a qualifying episode is
   flagged when the anomaly test calls it within two windows. False alarms: the signal source's
   and the anomaly test's on the windows whose span holds no fault.

Goal: ≥ 90 % of the qualifying episodes flagged within two windows, ≤ 5 % false
alarms on the nominal windows around them.

The method was set on windows of seeds 600–603 and 700–711; seeds 31–36 were not looked at while
setting it and check it.
"""

from __future__ import annotations

import _pin

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np
from tqdm import tqdm

from bench_signal_diagnosis import QUALIFYING_SHIFT, episode_shifts
from augerviz.diagnostics.networks import load_networks
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.diagnostics.scorecard import score_timeline
from augerviz.recording.source import RecordingSource
from augerviz.signals.analysis import WindowAnalysis, analyse_window
from augerviz.simulation.scenarios import FaultEpisode, Scenario
from augerviz.simulation.simulation import simulate
from augerviz.simulation.spectral_models import IndependentWindow, random_window, window_of

STICK_SLIP = ("binding", "choking")


def _analyse(w: IndependentWindow) -> WindowAnalysis:
    return analyse_window(
        w.samples,
        w.sample_rate_hz,
        0.0,
        w.telemetry,
        channel_names=w.channel_names,
        sensor_position_m=w.sensor_position_m,
        gear_teeth=w.gear_teeth,
    )


def _hit(f: tuple[float, float], truth: tuple[float, float]) -> bool:
    return all(abs(a - b) <= max(1.5, 0.02 * b) for a, b in zip(f, truth, strict=True))


def _in_sweep(f_hz: float, w: IndependentWindow) -> bool:
    """Whether ``f_hz`` lies in the band some mesh order sweeps over the window."""
    assert w.true_speed_rpm is not None
    mesh = w.true_speed_rpm * w.gear_teeth / 60.0
    lo, hi = float(mesh.min()), float(mesh.max())
    if not (math.isfinite(f_hz) and lo > 0):
        return False
    order = max(1, round(f_hz / (0.5 * (lo + hi))))
    return order * lo - 0.5 <= f_hz <= order * hi + 0.5


def paired_windows(n: int, seed: int) -> None:
    print(f"\n## Identification: {n} binding/choking windows, 10–45 rpm, steady vs stick-slip")
    rng = np.random.default_rng(seed)
    hits = {"steady": 0, "stick-slip": 0}
    only_stick, in_sweep = 0, 0
    k = 0
    with tqdm(total=n, desc="windows", leave=False) as bar:
        while k < n:
            drawn = random_window(rng, duration_s=0.01)
            if drawn.condition not in STICK_SLIP or drawn.drill_state is None:
                continue
            assert drawn.fault is not None
            rpm = float(rng.uniform(10.0, 45.0))
            result = {}
            for label, coupled in (("steady", False), ("stick-slip", True)):
                w = window_of(
                    np.random.default_rng([seed, k]),
                    drawn.drill_state,
                    drawn.fault,
                    drawn.sensor_position_m,
                    rotation_speed_rpm=rpm,
                    fault_rotation=coupled,
                )
                a = _analyse(w)
                result[label] = (_hit((a.f1_hz, a.f2_hz), w.f_true_hz), a, w)
                hits[label] += result[label][0]
            if result["steady"][0] and not result["stick-slip"][0]:
                only_stick += 1
                _, a, w = result["stick-slip"]
                wrong = [
                    f
                    for f, t in zip((a.f1_hz, a.f2_hz), w.f_true_hz, strict=True)
                    if not abs(f - t) <= max(1.5, 0.02 * t)
                ]
                in_sweep += any(_in_sweep(f, w) for f in wrong)
            k += 1
            bar.update()
    for label, h in hits.items():
        print(f"  {label:10s}: {h}/{n} hits ({h / n:.1%})")
    print(
        f"  missed only with stick-slip: {only_stick}; of those, a wrong pick inside a "
        f"harmonic's swept band: {in_sweep}"
    )


def _scenario(rng: np.random.Generator, run: int, seed: int) -> Scenario:
    length = float(rng.choice([1.5, 2.0, 2.5, 3.0]))
    depth = float(rng.uniform(0.2, 0.7 * length))
    condition = str(rng.choice(STICK_SLIP))
    location = None
    if condition == "binding":
        location = length - depth + float(rng.uniform(0.1, 0.9)) * depth
    return Scenario(
        name=f"stick_slip_{run}",
        title="stick-slip run",
        site="synthetic (second spectral model)",
        duration_s=200.0,
        auger_length_m=((0.0, length),),
        depth_start_m=depth,
        rate_of_penetration_mm_s=0.0,
        rotation_speed_rpm=((0.0, float(rng.uniform(10.0, 45.0))),),
        episodes=(
            FaultEpisode(
                condition,
                onset_s=70.0,
                duration_s=60.0,
                severity=float(rng.uniform(0.5, 0.95)),
                location_m=location,
            ),
        ),
        sensor_position_m=float(rng.uniform(0.15, 0.35)),
        seed=seed * 1000 + run,
        spectral_model="independent",
    )


def signal_source(runs: int, seed: int) -> None:
    print(f"\n## Signal source: {runs} runs (nominal, stick-slip 70–130 s, nominal)")
    rng = np.random.default_rng([seed, 1])
    networks = load_networks(None)
    qualifying = flagged = 0
    false = {"signal": [0, 0], "anomaly": [0, 0]}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for run in tqdm(range(runs), desc="runs", leave=False):
            sc = _scenario(rng, run, seed)
            path = simulate(sc, Path(tmp) / f"{sc.name}.h5")
            source = RecordingSource(path)
            pipe = Pipeline.for_source(source, networks=networks)
            events = pipe.run(source)
            end = source.info.start_time_s + source.duration_s
            scores = score_timeline(events, source.truth, end, pipe.window_s)
            for method, tally in false.items():
                tally[0] += round(
                    scores[method].false_positive_rate * scores[method].nominal_events
                )
                tally[1] += scores[method].nominal_events
            for ep in episode_shifts(source, pipe.window_s):
                c = str(ep["condition"])
                band = float(ep["band_shift"])  # type: ignore[arg-type]
                delay = scores["anomaly"].delay_s.get(c)
                hit = delay is not None and delay <= 2 * pipe.window_s
                if band >= QUALIFYING_SHIFT:
                    qualifying += 1
                    flagged += hit
                rows.append((run, c, float(ep["severity"]), band, delay))  # type: ignore[arg-type]
    for run, c, sev, band, delay in rows:
        d = "no" if delay is None else f"{delay:.0f} s"
        mark = " (qualifies)" if band >= QUALIFYING_SHIFT else ""
        print(
            f"  run {run:2d} {c:8s} sev {sev:.2f} band shift {100 * band:5.1f} % anomaly {d}{mark}"
        )
    rate = flagged / qualifying if qualifying else math.nan
    print(
        f"\n  qualifying episodes flagged within two windows: {flagged}/{qualifying} ({rate:.0%})"
    )
    for method, (f, n) in false.items():
        print(f"  false alarms on nominal windows, {method}: {f}/{n} ({f / max(n, 1):.1%})")
    met = rate >= 0.9 and all(f <= 0.05 * n for f, n in false.values())
    print(f"  goal (≥ 90 % flagged, ≤ 5 % false alarms): {met}")


def main() -> None:
    parser = argparse.ArgumentParser(description="the signal path under stick-slip")
    parser.add_argument("--windows", type=int, default=100, help="paired windows (part 1)")
    parser.add_argument("--runs", type=int, default=40, help="scenario runs (part 2)")
    parser.add_argument("--seed", type=int, default=31, help="draw (600–603: development)")
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}, seed {args.seed}")
    if args.windows:
        paired_windows(args.windows, args.seed)
    if args.runs:
        signal_source(args.runs, args.seed)


if __name__ == "__main__":
    main()
