"""``augerviz simulate`` and ``augerviz spectrum``: synthetic recordings and window analysis."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from augerviz.cli.interrupts import checkpoint, deferred, staged
from augerviz.errors import InputError
from augerviz.json_values import json_clean

__all__ = ["register"]

#: Where the shipped scenario library lives (rebuilt by ``augerviz simulate --all``).
RECORDINGS_DIR = Path("recordings")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    s = sub.add_parser(
        "simulate",
        help="synthesise a recording from a scenario (library name or scenario.json)",
        description="Synthesise LDV + telemetry for a drilling scenario. Library: "
        "devon2006_jam, jpl2007_blind, devon2008_campaign, fault_tour, independent_tour.",
    )
    s.add_argument("scenario", nargs="?", help="library scenario name or scenario.json")
    s.add_argument("-o", "--output", type=Path, help="output recording (.h5)")
    s.add_argument(
        "--seed", type=_seed, help="random seed, 0 … 2**64 - 1 (default: the scenario's)"
    )
    s.add_argument(
        "--all",
        action="store_true",
        help="rebuild the whole library into recordings/ (bit-for-bit from seeds)",
    )
    s.add_argument(
        "--realtime",
        action="store_true",
        help="write a live recording at wall-clock pace (HDF5 SWMR; follow it with "
        "'diagnose --follow' or 'serve --follow')",
    )
    s.add_argument(
        "--speed", type=float, default=1.0, help="with --realtime: × real time (default 1)"
    )
    s.add_argument(
        "--flush-log",
        action="store_true",
        help="with --realtime: a line 'flushed DATA_END_S WALL_S' on stderr per flush point",
    )
    s.set_defaults(handler=_simulate)

    p = sub.add_parser(
        "spectrum",
        help="analyse the window centred at a time: harmonics, search ranges, f1, f2, rules",
    )
    p.add_argument("file", type=Path, help="recording (.h5)")
    p.add_argument("--at", type=float, required=True, help="window centre, s")
    p.add_argument("--window", type=float, default=20.0, help="window length, s (default 20)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--method",
        choices=("oma", "paper"),
        default="oma",
        help="identification: oma (default: harmonics subtracted, channels combined by FDD, "
        "resonance fits ranked by the condition prior) or paper (Eq. 12 notches and the 30 %% "
        "/ nearest-harmonic rule, Sec. III.D.2)",
    )
    p.set_defaults(handler=_spectrum)


def _seed(text: str) -> int:
    from augerviz.simulation.scenarios import check_seed

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    try:
        return check_seed(value)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _progress(label: str) -> Any:
    from tqdm import tqdm

    bar = tqdm(total=0, desc=label, unit="block", disable=not sys.stderr.isatty(), leave=False)

    def update(done: int, total: int) -> None:
        checkpoint()
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar


def _simulate(args: argparse.Namespace) -> int:
    from augerviz.simulation.scenarios import LIBRARY, load_scenario
    from augerviz.simulation.simulation import simulate

    if args.realtime or args.speed != 1.0 or args.flush_log:
        from augerviz.cli.live import simulate_realtime

        return simulate_realtime(args)
    if args.all:
        RECORDINGS_DIR.mkdir(exist_ok=True)
        jobs = [(sc, RECORDINGS_DIR / f"{name}.h5") for name, sc in LIBRARY.items()]
    else:
        if args.scenario is None or args.output is None:
            raise InputError("give SCENARIO and -o OUT.h5 (or --all)")
        jobs = [(load_scenario(args.scenario), args.output)]
    with deferred():  # a signal stops at the next block; the old file stays (cli.interrupts)
        for scenario, out in jobs:
            update, bar = _progress(scenario.name)
            try:
                with staged(Path(out)) as stage:
                    simulate(scenario, stage, seed=args.seed, progress=update)
            finally:
                bar.close()
            print(f"{out}: {scenario.title} ({scenario.duration_s:g} s)")
    return 0


def _spectrum(args: argparse.Namespace) -> int:
    from augerviz.recording.reader import Recording
    from augerviz.signals.analysis import analyse_window

    if not (math.isfinite(args.window) and args.window > 0):
        raise InputError(f"window = {args.window}: must be > 0 s")
    with Recording.open(args.file) as rec:
        info = rec.info
        start = args.at - 0.5 * args.window
        end = info.start_time_s + info.duration_s
        if not (info.start_time_s <= args.at <= end):
            raise InputError(
                f"{args.file}: --at {args.at:g} s is outside the recording "
                f"[{info.start_time_s:g}, {end:g}] s"
            )
        start = min(max(start, info.start_time_s), max(end - args.window, info.start_time_s))
        samples = rec.read_ldv(start, start + args.window)
        if samples.shape[0] < 16:
            raise InputError(f"{args.file}: the window at {args.at:g} s holds no samples")
        result = analyse_window(
            samples,
            info.sample_rate_hz,
            start,
            rec.telemetry,
            channel_names=info.channel_names,
            sensor_position_m=info.sensor_position_m,
            gear_teeth=info.gear_teeth,
            method=args.method,
        )
    record = {
        "time_s": result.time_s,
        "depth_m": result.reading.depth_m,
        "auger_length_m": result.reading.auger_length_m,
        "rotation_speed_rpm": result.reading.rotation_speed_rpm,
        "harmonics_hz": [float(h) for h in result.harmonics_hz],
        "search_ranges_hz": [list(r) for r in result.search_ranges_hz],
        "f1_hz": result.f1_hz,
        "f2_hz": result.f2_hz,
        "rules": list(result.rules),
        "degraded": result.degraded,
        "method": result.method,
        "damping_ratios": list(result.damping_ratios),
        "uncertainty_hz": list(result.uncertainty_hz),
    }
    if args.json:
        # Per value: a window without data has f1, f2 null (not NaN, which is not JSON).
        print(json.dumps({k: json_clean(v) for k, v in record.items()}))
        return 0
    print(f"window {result.start_time_s:.1f}–{result.start_time_s + result.duration_s:.1f} s")
    print(
        f"  depth {record['depth_m']:.3f} m, auger {record['auger_length_m']:.2f} m, "
        f"{record['rotation_speed_rpm']:.1f} rpm"
    )
    shown = ", ".join(f"{h:.1f}" for h in result.harmonics_hz[:8])
    more = " …" if len(result.harmonics_hz) > 8 else ""
    print(f"  harmonics removed ({len(result.harmonics_hz)}): {shown}{more} Hz")
    (a, b), (c, d) = result.search_ranges_hz
    print(f"  search ranges: f1 {a:.1f}–{b:.1f} Hz, f2 {c:.1f}–{d:.1f} Hz")
    f1, f2 = (
        f"{v:.2f} Hz" if math.isfinite(v) else "— (none)" for v in (result.f1_hz, result.f2_hz)
    )
    print(f"  f1 = {f1}, f2 = {f2}  [{result.method}]")
    print(f"  rules: {', '.join(result.rules)}{'  (degraded)' if result.degraded else ''}")
    return 0
