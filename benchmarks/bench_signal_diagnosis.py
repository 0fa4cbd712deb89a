# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""The signal source alone: false alarms on nominal windows, anomaly delays, fused decision.

Run: ``.venv/bin/python benchmarks/bench_signal_diagnosis.py`` (pins itself to one core).

1. Every ``recordings/*.h5`` (so a recording added later is included): the pipeline as
   ``augerviz diagnose`` runs it; per recording the false-alarm rate of the signal source's
   own decision and of the anomaly test on nominal windows (a window whose span holds no
   fault), and per fault episode its model shift — ``max_i |log(f_i / f_i,nominal)|`` at the
   calibrated κD, and the distance from the nominal band over the κD range (the qualifying
   one: an episode at ≥ 3 % must be flagged within two windows, delay ≤ 40 s) — with the
   anomaly test's delay, the likelihood method's and the networks' naming, the fused decision.
   A qualifying episode whose band shift is < 3 % at a threshold of 0.28 or 0.32 is a knife
   edge (which two modes are "the first two seen" is decided by 2 % of observability): it is
   marked, and a second verdict excuses it.
2. Synthetic windows with a noise and κD the detector was not tuned on: random drill states,
   κD continuous over its range, pick noise 1.5 % and 3.5 % with 3 % unflagged wrong picks and
   5 % split resonances; sequences of 10 nominal windows, 4 fault windows (random fault and
   severity), 6 nominal. False alarms per window; detection within two windows by band shift.
   A third run lets the soil's κD walk 1.5 % per window with one ±25 % layer change in a
   nominal stretch (the persistence filter tracks κD: what does a moving soil cost?).
3. CPU time of the anomaly test per window (cache warm and a new depth node).
"""

from __future__ import annotations

import _pin

import glob
import math
import time
from pathlib import Path

import numpy as np

from augerviz.diagnostics.anomaly import assess_picks, nominal_shift
from augerviz.diagnostics.database import observed_frequencies_hz, with_stand_ins
from augerviz.diagnostics.model_cloud import KD_FACTOR_RANGE, condition_cloud
from augerviz.diagnostics.networks import load_networks
from augerviz.diagnostics.persistence import PersistenceFilter
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.source import RecordingSource
from augerviz.diagnostics.scorecard import score_timeline
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch
from augerviz.models.modes import OBSERVED_THRESHOLD, observed_modes, seen_frequencies
from augerviz.models.tube import PAPER_KD_N_PER_M2

ROOT = Path(__file__).resolve().parent.parent
QUALIFYING_SHIFT = 0.03
SENSOR_M = 0.25


#: The observability thresholds of a knife edge (bench_identification's: a mode within 7 % of
#: its amplitude of the threshold, which no spectrum shows); the first is the definition.
_THRESHOLDS = (OBSERVED_THRESHOLD, OBSERVED_THRESHOLD - 0.02, OBSERVED_THRESHOLD + 0.02)


def _observed(
    length: float,
    depth: float,
    sensor: float,
    condition: str,
    thresholds: tuple[float, ...] = _THRESHOLDS[:1],
    **kw: float,
) -> list[np.ndarray]:
    """The pair the LDV sees (:func:`observed_frequencies_hz`'s stand-ins for an unseen slot)
    at each observability threshold, the model solved once."""
    batch = beam_batch(
        length, depth, condition, kw.get("severity", 0.0), kw.get("location", np.nan)
    )
    modes = observed_modes(batch, np.array([sensor]))
    return [
        with_stand_ins(
            seen_frequencies(modes.frequencies_hz, modes.observability, threshold=t),
            modes.frequencies_hz,
        )[0]
        for t in thresholds
    ]


def episode_shifts(source: RecordingSource, window_s: float) -> list[dict[str, object]]:
    """Model shift of every fault episode at its first full window (calibrated κD)."""
    tel, out = source.telemetry, []
    for start, stop, state in source.truth.episodes(source.info.start_time_s + source.duration_s):
        if state.condition == "nominal":
            continue
        i = min(int(np.searchsorted(tel.time_s, start + 0.5 * window_s)), len(tel.time_s) - 1)
        length, depth = float(tel.auger_length_m[i]), float(tel.depth_m[i])
        loc = state.location_m
        if state.condition in LOCATED_CONDITIONS and not math.isfinite(loc):
            loc = length - depth + 0.1 * depth  # the synthesiser's default
        sensor = source.sensor_position_m
        fault, *edges = _observed(
            length,
            depth,
            sensor,
            state.condition,
            _THRESHOLDS,
            severity=state.severity,
            location=loc,
        )
        (nominal,) = _observed(length, depth, sensor, "nominal")
        cloud = condition_cloud(length, depth, sensor, PAPER_KD_N_PER_M2)
        out.append(
            {
                "start": start,
                "stop": stop,
                "condition": state.condition,
                "severity": state.severity,
                "shift": float(np.max(np.abs(np.log(fault / nominal)))),
                "band_shift": nominal_shift(np.log(fault), cloud),
                # The least band shift of the pairs at a threshold 0.02 either side: where it
                # is < 3 % the episode's qualifying shift is the choice of its second seen mode.
                "edge_band_shift": min(nominal_shift(np.log(pair), cloud) for pair in edges),
            }
        )
    return out


def library(networks: object) -> tuple[bool, bool]:
    """Each recording's table; whether every goal is met, strictly and with knife-edge
    episodes excused."""
    print("\n## Library recordings (the signal source alone, the anomaly test, fused)")
    ok = edge_ok = True
    rows = []
    for path in sorted(glob.glob(str(ROOT / "recordings" / "*.h5"))):
        source = RecordingSource(path)
        pipe = Pipeline.for_source(source, networks=networks)
        t0 = time.process_time()
        events = pipe.run(source)
        cpu = time.process_time() - t0
        end = source.info.start_time_s + source.duration_s
        scores = score_timeline(events, source.truth, end, pipe.window_s)
        name = Path(path).stem
        signal = [e for e in events if e.source == "signal"]
        print(
            f"\n{name}: {len(signal)} windows, diagnose CPU {cpu:.1f} s "
            f"({source.duration_s / cpu:.0f}× real time, cold cache)"
        )
        print(
            f"  false alarms on nominal windows: signal {scores['signal'].false_positive_rate:.1%}"
            f", anomaly {scores['anomaly'].false_positive_rate:.1%}"
            f" (of {scores['signal'].nominal_events}); network "
            f"{scores['network'].false_positive_rate:.1%}, filtered "
            f"{scores['filtered'].false_positive_rate:.1%}, joint "
            f"{scores['joint'].false_positive_rate:.1%}; fused "
            f"{scores['fused'].false_positive_rate:.1%}"
        )
        ok &= scores["signal"].false_positive_rate <= 0.05
        ok &= scores["fused"].false_positive_rate <= 0.05
        print(
            f"  {'fault':14s} {'sev':>4s} {'shift':>6s} {'band':>6s} {'anomaly':>8s} "
            f"{'signal':>7s} {'likelihood':>10s} {'filtered':>9s} {'fused':>6s}  "
            "named: signal / networks"
        )
        for ep in episode_shifts(source, pipe.window_s):
            c = str(ep["condition"])
            qualifies = float(ep["band_shift"]) >= QUALIFYING_SHIFT  # type: ignore[arg-type]
            delay = scores["anomaly"].delay_s.get(c)

            def cell(method: str, cond: str = c, sc: dict = scores) -> str:
                d = sc[method].delay_s.get(cond)
                return "no" if d is None else f"{d:.0f} s"

            inside = [
                e
                for e in signal
                if ep["start"] <= e.time_s - 0.5 * pipe.window_s  # type: ignore[operator]
                and e.time_s + 0.5 * pipe.window_s <= ep["stop"]  # type: ignore[operator]
                and e.signal_status == "anomalous"
            ]
            named = sum(e.condition == c for e in inside)
            faults = CONDITIONS[1:]
            by_nets = sum(
                max(faults, key=e.probabilities["filtered"].__getitem__) == c for e in inside
            )
            mark = ""
            if qualifies:
                hit = delay is not None and delay <= 2 * pipe.window_s
                edge = float(ep["edge_band_shift"]) < QUALIFYING_SHIFT  # type: ignore[arg-type]
                ok &= hit
                edge_ok &= hit or edge
                mark = " ✓" if hit else " ✗ (qualifies)"
                if edge and not hit:
                    mark += f" — a knife edge: {100 * ep['edge_band_shift']:.1f} % at 0.3 ± 0.02"  # type: ignore[operator]
            print(
                f"  {c:14s} {ep['severity']:4.2f} {100 * ep['shift']:5.1f}% "  # type: ignore[operator]
                f"{100 * ep['band_shift']:5.1f}% {cell('anomaly'):>8s} {cell('signal'):>7s} "  # type: ignore[operator]
                f"{cell('likelihood'):>10s} {cell('filtered'):>9s} {cell('fused'):>6s}  "
                f"{named}/{len(inside)} / {by_nets}/{len(inside)}{mark}"
            )
            rows.append((name, c, qualifies, delay))
        fused_all = all(scores["fused"].detected.values())
        ok &= fused_all
        edge_ok &= fused_all
        print(f"  fused: every fault detected: {fused_all}")
    return ok, edge_ok


def _nominal_hz(length: float, depth: float, kd_factor: np.ndarray) -> np.ndarray:
    n = kd_factor.size
    batch = beam_batch(
        np.full(n, length), np.full(n, depth), 0, kd_n_per_m2=PAPER_KD_N_PER_M2 * kd_factor
    )
    return observed_frequencies_hz(batch, np.full(n, SENSOR_M))


def _picks(rng: np.random.Generator, f: np.ndarray, sigma: float) -> np.ndarray:
    if rng.uniform() < 0.05:  # a split resonance: both picks on the first mode's flanks
        return f[0] * np.exp(np.array([-1.0, 1.0]) * rng.uniform(0.02, 0.12, 2))
    x = f * np.exp(sigma * rng.standard_normal(2))
    bad = rng.uniform(size=2) < 0.03  # unflagged wrong picks
    x[bad] = np.exp(rng.uniform(np.log(0.5 * f.min()), np.log(3.0 * f.max()), bad.sum()))
    return x


def _soil_kd(rng: np.random.Generator, n: int, walk: float) -> np.ndarray:
    """κD over ``n`` windows: drawn from its range; with ``walk`` > 0 a random walk of that
    step (log) per window and one layer change (±25 % at a random nominal window), kept in
    the range."""
    kd = np.full(n, np.exp(rng.uniform(*np.log(KD_FACTOR_RANGE))))
    if walk > 0:
        kd = kd * np.exp(np.cumsum(np.r_[0.0, walk * rng.standard_normal(n - 1)]))
        step = int(rng.choice([*range(2, 9), *range(16, 19)]))
        kd[step:] *= 1.25 if rng.uniform() < 0.5 else 0.8
    return np.clip(kd, *KD_FACTOR_RANGE)


def synthetic(n_sequences: int = 150) -> None:
    print("\n## Synthetic windows (noise and κD not tuned on)")
    bins = ((0.0, 0.03), (0.03, 0.05), (0.05, 0.1), (0.1, math.inf))
    for sigma, walk in ((0.015, 0.0), (0.035, 0.0), (0.015, 0.015)):
        rng = np.random.default_rng(2026)
        false = nominal = 0
        hits = {b: [0, 0] for b in bins}
        for _ in range(n_sequences):
            length = rng.uniform(1.0, 4.0)
            depth = length * rng.uniform(0.0, 0.9)
            cloud = condition_cloud(length, depth, SENSOR_M, PAPER_KD_N_PER_M2)
            soil = _soil_kd(rng, 20, walk)
            nominal_f = _nominal_hz(length, depth, soil)
            kd = soil[10]
            c = CONDITIONS[int(rng.integers(1, len(CONDITIONS)))]
            loc = length - depth * rng.uniform(0.0, 1.0) if c in LOCATED_CONDITIONS else np.nan
            batch = beam_batch(
                length, depth, c, rng.uniform(0.3, 1.0), loc, kd_n_per_m2=kd * PAPER_KD_N_PER_M2
            )
            fault_f = observed_frequencies_hz(batch, np.array([SENSOR_M]))[0]
            shift = nominal_shift(np.log(fault_f), cloud)
            hmm = PersistenceFilter()
            flags = []
            for k in range(20):
                truth_fault = 10 <= k < 14
                x = _picks(rng, fault_f if truth_fault else nominal_f[k], sigma)
                p = hmm.observe(assess_picks(x[0], x[1], cloud))
                flags.append(p >= 0.5)
                if not truth_fault and not 14 <= k < 16:  # two windows to clear
                    nominal += 1
                    false += p >= 0.5
            b = next(b for b in bins if b[0] <= shift < b[1])
            hits[b][1] += 1
            hits[b][0] += flags[10] or flags[11]
        soil_text = f", soil κD walking {walk:.1%}/window + a ±25 % layer" if walk else ""
        print(
            f"\npick noise σ = {sigma:.1%}{soil_text}: false alarms {false / nominal:.1%} of "
            f"{nominal} windows"
        )
        for (lo, hi), (h, n) in hits.items():
            label = (
                f"{100 * lo:.0f}–{100 * hi:.0f} %" if math.isfinite(hi) else f"≥ {100 * lo:.0f} %"
            )
            rate = f"{h / n:.0%}" if n else "—"
            print(f"  band shift {label:>9s}: flagged within two windows {rate} ({h}/{n})")


def timing() -> None:
    print("\n## CPU time of the anomaly test (time.process_time)")
    cloud = condition_cloud(2.0, 0.8, SENSOR_M, PAPER_KD_N_PER_M2)
    f = _nominal_hz(2.0, 0.8, np.array([1.0]))[0]
    n = 2000
    t0 = time.process_time()
    for _ in range(n):
        assess_picks(f[0], f[1], cloud)
    warm = (time.process_time() - t0) / n
    t0 = time.process_time()
    for k in range(5):
        condition_cloud(3.1, 0.5 + 0.05 * k, SENSOR_M, PAPER_KD_N_PER_M2)
    node = (time.process_time() - t0) / 6
    print(f"per window, model cloud cached: {1e3 * warm:.2f} ms; a new depth node: ", end="")
    print(f"{1e3 * node:.0f} ms")


def main() -> None:
    print(f"machine: {_pin.machine()}")
    ok, edge_ok = library(load_networks(None))
    synthetic()
    timing()
    print(f"\nlibrary goals met: {ok}")
    print(
        "with knife-edge episodes excused (a qualifying band shift at the 0.3 threshold only, "
        f"not at 0.28 or 0.32): {edge_ok}"
    )


if __name__ == "__main__":
    main()
