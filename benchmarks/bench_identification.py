# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Frequency identification on randomised windows of both spectral models: the paper's picker,
a pyOMA2 FDD reference and the default (``oma``), side by side.

Run: ``.venv/bin/python benchmarks/bench_identification.py [N_PER_MODEL] [--seed S]
[--methods paper,oma,pyoma2]`` (default 160 per model, 320 windows, seed 2026, all three
methods; pins itself to one core and one BLAS thread; other seeds draw other windows, to see
the spread of a 320-window figure; ``500 --seed 3 --methods oma`` a large draw of the
default alone; ``--skip-generator K`` draws but does not score a draw's first K generator
windows, to leave out windows that were looked at while choosing a method's parameters).
Needs the benchmark extra for
the reference: ``pip install -e ".[bench]"`` (pyOMA2, PyPI ``pyoma-2``); without it the
reference column is skipped.

A window is a hit when f1 and f2 are both within 1.5 Hz of the truth (or within 2 % above
75 Hz). The truth is the first two modes the laser sees (:func:`observed_modes`; for the
independent model with its ±2 % model error applied). CPU time per window is
``time.process_time`` around the identification alone (with ``--repeat K`` the least of K runs:
this VM's speed drifts by tens of per cent; the paper's picker caches its filter designs, so its
second run is the cheaper); the windows are synthesised outside it, and the
condition prior is cached per depth node and per millimetre between nodes, and warmed first,
as in a recording.
A second table splits the hits by whether the truth is *marginal*: the observed pair changes
when the observability threshold that defines "seen" (0.3 of the best-seen mode) moves to 0.25
or 0.35 — the lowest mode of a long auger often sits there, and which pair is "the truth" then
hangs on a few per cent of mode-shape amplitude that no spectrum shows. A third table scores
the windows on a *knife edge* (the pair changes at 0.28 or 0.32) as hits by either pair.

The reference: least-squares subtraction of the gear-mesh harmonics at the telemetry rpm (no
refinement, :func:`~augerviz.signals.order_tracking.subtract_orders` with ``refine=False``),
then pyOMA2's cross-spectral density (``SD_est``, Welch, 4 s Hann segments), singular values
(``SD_svalsvec``) and FDD peak picking (``FDD_mpe``, ±1 Hz), the peaks searched as the highest
first singular value in the ranges ``augerviz spectrum --method paper`` prints.
"""

from __future__ import annotations

import _pin

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, Condition, DrillState
from augerviz.models.faults import state_batch
from augerviz.models.modes import OBSERVED_THRESHOLD, observed_modes, seen_frequencies
from augerviz.recording.reader import Telemetry
from augerviz.signals.analysis import analyse_window, search_ranges_hz
from augerviz.signals.prior import mode_prior
from augerviz.signals.order_tracking import subtract_orders
from augerviz.signals.rotation import rpm_per_sample
from augerviz.signals.spectrum import decimate_for_band, fill_dropouts, select_channels
from augerviz.simulation.scenarios import FaultEpisode, Scenario
from augerviz.simulation.spectral_models import random_window
from augerviz.simulation.synthesis import SignalSynthesizer

try:  # the benchmark extra
    import logging

    from pyoma2.functions import fdd as pyoma_fdd

    logging.getLogger("pyoma2").setLevel(logging.WARNING)
    # FDD_mpe wraps its two-peak loop in a tqdm bar: a line of output per window.
    pyoma_fdd.tqdm = lambda items, *args, **kwargs: items
except ImportError:  # pragma: no cover - reported in the output
    pyoma_fdd = None


@dataclass(frozen=True)
class Case:
    samples: np.ndarray
    rate: float
    telemetry: Telemetry
    names: tuple[str, ...]
    sensor: float
    truth: np.ndarray
    model: str
    #: The truth pair changes if the observability threshold moves by ±0.05 (a mode near it).
    marginal: bool = False
    #: The pairs at thresholds 0.28 / 0.32 where they differ from the truth: a mode within
    #: 0.02 of the threshold (a knife edge: 7 % of its amplitude, which no spectrum shows).
    knife_edge: tuple[tuple[float, float], ...] = ()


def pairs_at(
    state: DrillState, cond: Condition, sensor_m: float, thresholds: tuple[float, ...]
) -> list[np.ndarray]:
    """The observed pair at each observability threshold, the model solved once
    (:func:`seen_frequencies` on its modes)."""
    modes = observed_modes(state_batch(state, cond), sensor_m)
    return [
        seen_frequencies(modes.frequencies_hz, modes.observability, threshold=t)[0, :2]
        for t in thresholds
    ]


def marginal_truth(state: DrillState, cond: Condition, sensor_m: float) -> bool:
    """Whether the observed pair differs at thresholds 0.25 / 0.35 from the one at 0.3: a mode
    whose relative amplitude at the spot sits near the threshold, so the truth is decided by a
    few per cent of observability no spectrum shows."""
    t = OBSERVED_THRESHOLD
    pairs = pairs_at(state, cond, sensor_m, (t - 0.05, t, t + 0.05))
    return len({tuple(np.round(p, 6)) for p in pairs}) > 1


def knife_edge_pairs(
    state: DrillState, cond: Condition, sensor_m: float, truth: np.ndarray
) -> tuple[tuple[float, float], ...]:
    """The observed pairs at thresholds ``0.3 ± 0.02`` that differ from the truth's modes; a
    mode of the truth keeps its value in ``truth`` (the independent model's model error)."""
    t = OBSERVED_THRESHOLD
    exact, *others = pairs_at(state, cond, sensor_m, (t, t - 0.02, t + 0.02))
    out: list[tuple[float, float]] = []
    for pair in others:
        if np.allclose(pair, exact, equal_nan=True):
            continue
        moved = tuple(
            float(truth[int(np.argmin(np.abs(exact - f)))])
            if np.any(np.abs(exact - f) < 1e-6)
            else float(f)
            for f in pair
        )
        if all(math.isfinite(f) for f in moved):
            out.append((moved[0], moved[1]))
    return tuple(out)


def generator_case(rng: np.random.Generator) -> Case:
    """A window of our own generator: a random auger, depth, condition, rpm, channel count."""
    while True:
        length = float(rng.choice([1.0, 1.5, 2.0, 2.5, 3.0, 3.75]))
        depth = float(rng.uniform(0.05, min(0.8 * length, 2.8)))
        sensor = float(rng.uniform(0.15, 0.35))
        name = "nominal" if rng.random() < 0.5 else str(rng.choice(CONDITIONS[1:]))
        sev = 0.0 if name == "nominal" else float(rng.uniform(0.3, 0.95))
        loc = (length - depth) + float(rng.uniform(0.05, 0.95)) * depth
        cond = Condition(name, sev, loc if name in LOCATED_CONDITIONS else None)
        state = DrillState(length, depth)
        seen = observed_modes(state_batch(state, cond), sensor).observed_hz[0, :2]
        if np.all(np.isfinite(seen)) and seen[1] < 400.0:
            break
    channels = int(rng.integers(1, 4))
    names = ("lateral_x", "lateral_y", "axial")[:channels]
    rate = float(rng.choice([1000.0, 2000.0, 5000.0]))
    rpm = float(np.exp(rng.uniform(math.log(5.0), math.log(45.0))))
    episodes = ()
    if name != "nominal":
        episodes = (
            FaultEpisode(
                name, 0.0, 30.0, sev, location_m=loc if name in LOCATED_CONDITIONS else None
            ),
        )
    sc = Scenario(
        name="bench",
        title="bench",
        site="synthetic",
        duration_s=24.0,
        auger_length_m=((0.0, length),),
        depth_start_m=depth,
        rate_of_penetration_mm_s=0.0,
        rotation_speed_rpm=((0.0, rpm),),
        episodes=episodes,
        sensor_position_m=sensor,
        sample_rate_hz=rate,
        channel_names=names,
        seed=int(rng.integers(0, 2**31)),
    )
    blocks = list(SignalSynthesizer(sc).blocks())
    x = np.concatenate([b.samples for b in blocks])
    tel = Telemetry.from_rows(b.telemetry for b in blocks)
    i0 = round(2.0 * rate)
    # The generator's jam slows the drill itself; the truth follows its telemetry-free model.
    return Case(
        x[i0 : i0 + round(20 * rate)],
        rate,
        tel,
        names,
        sensor,
        seen,
        "generator",
        marginal_truth(state, cond, sensor),
        knife_edge_pairs(state, cond, sensor, seen),
    )


def independent_case(rng: np.random.Generator) -> Case:
    w = random_window(rng)
    marginal, knife = False, ()
    if w.drill_state is not None and w.fault is not None:
        marginal = marginal_truth(w.drill_state, w.fault, w.sensor_position_m)
        knife = knife_edge_pairs(w.drill_state, w.fault, w.sensor_position_m, np.array(w.f_true_hz))
    return Case(
        w.samples,
        w.sample_rate_hz,
        w.telemetry,
        w.channel_names,
        w.sensor_position_m,
        np.array(w.f_true_hz),
        "independent",
        marginal,
        knife,
    )


def reference_fdd(case: Case, start_s: float) -> tuple[float, float]:
    """LS harmonic subtraction + pyOMA2 FDD, peaks in the paper's printed ranges."""
    tel = case.telemetry
    depth = float(np.nanmean(tel.depth_m))
    length = float(np.nanmean(tel.auger_length_m))
    r1, r2 = search_ranges_hz(length, depth, case.sensor)
    top = min(r2[1] * 1.05, 0.45 * case.rate)
    x, _ = fill_dropouts(case.samples)
    x, rate, q = decimate_for_band(x, case.rate, top)
    rpm = rpm_per_sample(
        tel.time_s, tel.rotation_speed_rpm, start_s, case.samples.shape[0], case.rate
    )
    x = subtract_orders(x, rate, rpm[::q][: x.shape[0]], 90, top, refine=False).samples
    x = x[:, list(select_channels(case.names, x.shape[1]))]
    y = x.T
    freq, sy = pyoma_fdd.SD_est(y, y, 1.0 / rate, nxseg=round(4.0 * rate), method="per")
    sval, svec = pyoma_fdd.SD_svalsvec(sy)
    s1 = sval[0, 0, :]
    picks = []
    for lo, hi in (r1, r2):
        sel = (freq >= lo) & (freq <= min(hi, top))
        if picks:
            sel &= freq > picks[0] + 1.0
        picks.append(float(freq[sel][np.argmax(s1[sel])]) if sel.any() else math.nan)
    if not all(math.isfinite(p) for p in picks):
        return (picks[0], picks[1])
    if sval.shape[0] < 2:  # FDD_mpe needs two channels; one channel: the same ±1 Hz peak
        return (picks[0], picks[1])
    fn, _ = pyoma_fdd.FDD_mpe(sval, svec, freq, picks, DF=1.0)
    return (float(fn[0]), float(fn[1]))


def identify(case: Case, start_s: float, method: str) -> tuple[float, float]:
    """``(f1, f2)`` of one window by ``method`` (``"pyoma2 FDD"`` or an analysis method)."""
    if method == "pyoma2 FDD":
        return reference_fdd(case, start_s)
    a = analyse_window(
        case.samples,
        case.rate,
        start_s,
        case.telemetry,
        channel_names=case.names,
        sensor_position_m=case.sensor,
        method=method,
    )
    return (a.f1_hz, a.f2_hz)


def wrong_answer(f: tuple[float, float], truth: np.ndarray) -> bool:
    """A false alarm of the picker: both frequencies given as an answer, and not a hit (a
    window answered with null is a miss, not a wrong answer)."""
    return all(math.isfinite(x) for x in f) and not hit(f, truth)


def hit(f: tuple[float, float], truth: np.ndarray) -> bool:
    tol = np.maximum(1.5, np.where(truth > 75.0, 0.02 * truth, 0.0))
    return bool(np.all(np.abs(np.array(f) - truth) <= tol))


def main() -> None:
    parser = argparse.ArgumentParser(description="frequency identification, three methods")
    parser.add_argument("per_model", nargs="?", type=int, default=160, help="windows per model")
    parser.add_argument(
        "--seed", type=int, default=2026, help="draw (2026: the documented one; others cross-check)"
    )
    parser.add_argument(
        "--repeat", type=int, default=1, help="time each window this many times, keep the least"
    )
    parser.add_argument(
        "--methods",
        default="paper,oma,pyoma2",
        help="comma-separated subset of paper, oma, pyoma2 (e.g. a large draw of oma alone)",
    )
    parser.add_argument(
        "--skip-generator",
        type=int,
        default=0,
        help="draw but do not score the first K generator windows of the draw",
    )
    args = parser.parse_args()
    asked = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = sorted(set(asked) - {"paper", "oma", "pyoma2"})
    if unknown or not asked:
        parser.error(f"--methods: unknown {', '.join(unknown) or '(none given)'}")
    per_model = args.per_model
    print(f"machine: {_pin.machine()}, seed {args.seed}")
    rng = np.random.default_rng(args.seed)
    methods = [m for m in ("paper", "oma") if m in asked]
    if "pyoma2" in asked:
        if pyoma_fdd is None:
            print("pyOMA2 not installed (pip install -e '.[bench]'): reference skipped")
        else:
            methods.append("pyoma2 FDD")
    rows: list[tuple[str, int, dict[str, bool], dict[str, float], dict[str, bool]]] = []
    marginal: list[bool] = []
    either: list[tuple[bool, dict[str, bool]]] = []  # (on a knife edge, hit by either pair)
    for model, make in (("generator", generator_case), ("independent", independent_case)):
        for i in range(per_model):
            case = make(rng)
            if model == "generator" and i < args.skip_generator:
                continue  # drawn all the same: the later windows stay the seed's
            tel = case.telemetry
            mode_prior(  # warm the per-depth cache, as a recording does after its first window
                float(np.nanmean(tel.auger_length_m)), float(np.nanmean(tel.depth_m)), case.sensor
            )
            start = 2.0 if model == "generator" else 0.0
            hits: dict[str, bool] = {}
            wrong: dict[str, bool] = {}
            tolerant: dict[str, bool] = {}
            cpu: dict[str, float] = {}
            for m in methods:
                cpu[m] = math.inf
                for _ in range(args.repeat):  # the least of the repeats (module doc)
                    t0 = time.process_time()
                    f = identify(case, start, m)
                    cpu[m] = min(cpu[m], time.process_time() - t0)
                hits[m] = hit(f, case.truth)
                wrong[m] = wrong_answer(f, case.truth)
                tolerant[m] = hits[m] or any(hit(f, np.array(p)) for p in case.knife_edge)
            rows.append((model, case.samples.shape[1], hits, cpu, wrong))
            marginal.append(case.marginal)
            either.append((bool(case.knife_edge), tolerant))
            if (i + 1) % 40 == 0:
                print(f"  {model}: {i + 1}/{per_model}", file=sys.stderr, flush=True)
    print(f"\n{len(rows)} windows (20 s each), hit = f1 and f2 within 1.5 Hz (2 % above 75 Hz)\n")
    print(
        f"| {'method':12s} | {'generator':>10s} | {'independent':>11s} | {'all':>6s} "
        f"| {'wrong (gen)':>11s} | {'wrong (ind)':>11s} "
        f"| {'CPU ms/window':>13s} | {'3-ch ms':>10s} |"
    )
    print(
        f"|{'-' * 14}|{'-' * 12}:|{'-' * 12}:|{'-' * 7}:|{'-' * 12}:|{'-' * 12}:"
        f"|{'-' * 14}:|{'-' * 11}:|"
    )
    for m in methods:
        share, wrongs = {}, {}
        for model in ("generator", "independent"):
            sel = [r for r in rows if r[0] == model]
            share[model] = np.mean([r[2][m] for r in sel])
            wrongs[model] = np.mean([r[4][m] for r in sel])
        total = np.mean([r[2][m] for r in rows])
        cpu_all = np.mean([r[3][m] for r in rows]) * 1e3
        three = [r[3][m] for r in rows if r[1] == 3]
        cpu3 = np.mean(three) * 1e3 if three else math.nan
        print(
            f"| {m:12s} | {share['generator']:10.1%} | {share['independent']:11.1%} "
            f"| {total:6.1%} | {wrongs['generator']:11.1%} | {wrongs['independent']:11.1%} "
            f"| {cpu_all:13.1f} | {cpu3:10.1f} |"
        )
    print(
        "\nHits where the truth is marginal (the observed pair changes when the 0.3 "
        "observability threshold moves to 0.25 or 0.35) and elsewhere:\n"
    )
    print("| method       | model       | marginal windows | hits there | hits elsewhere |")
    print("|--------------|-------------|-----------------:|-----------:|---------------:|")
    for m in methods:
        for model in ("generator", "independent"):
            sel = [(r[2][m], g) for r, g in zip(rows, marginal, strict=True) if r[0] == model]
            on = [h for h, g in sel if g]
            off = [h for h, g in sel if not g]
            there = f"{np.mean(on):.1%}" if on else "—"
            print(
                f"| {m:12s} | {model:11s} | {len(on):6d} of {len(sel):<6d} | {there:>10s} "
                f"| {np.mean(off):14.1%} |"
            )
    print(
        "\nWith either pair a hit where a mode's relative observability is within 0.02 of "
        "the 0.3 threshold at the true state (the pair at 0.28 or 0.32 differs: a knife "
        "edge, 7 % of that mode's amplitude):\n"
    )
    print("| method       | knife-edge windows | strict hits, all | either pair there, all |")
    print("|--------------|-------------------:|-----------------:|-----------------------:|")
    edge = sum(e for e, _ in either)
    for m in methods:
        strict = np.mean([r[2][m] for r in rows])
        tol = np.mean([t[m] for _, t in either])
        print(f"| {m:12s} | {edge:8d} of {len(rows):<7d} | {strict:16.1%} | {tol:22.1%} |")
    print(
        f"\nCPU: time.process_time per window (least of {args.repeat}), one core, one BLAS thread; "
        "the machine is shared "
        "with other jobs, so these are upper bounds. '3-ch' = mean over the 3-channel windows "
        "(1–10 kHz). 'wrong' = windows answered with two frequencies that miss (a false "
        "alarm of the picker; an answer of null is a miss, not a wrong answer)."
    )


if __name__ == "__main__":
    main()
