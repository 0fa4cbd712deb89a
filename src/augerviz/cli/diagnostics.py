"""``augerviz diagnose``: the automation loop over a whole recording, as fast as possible."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from augerviz.errors import InputError

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "diagnose",
        help="run the SHM loop over a recording; timeline and (with truth) a scorecard",
    )
    p.add_argument("file", type=Path, help="recording (.h5)")
    p.add_argument("--json", action="store_true", help="JSON lines: events, then the scorecard")
    p.add_argument("--window", type=float, default=20.0, help="analysis window, s (default 20)")
    p.add_argument(
        "--limits",
        type=Path,
        help="JSON file overriding the telemetry limits (and the recording's drill profile)",
    )
    p.add_argument("--networks", type=Path, help="directory of trained networks (assets/)")
    p.add_argument(
        "--method",
        choices=("oma", "paper"),
        default="oma",
        help="frequency identification: oma (default) or paper (the 30 %% rule), as in spectrum",
    )
    p.add_argument(
        "--follow",
        action="store_true",
        help="follow a live recording as it is written: each event as soon as its data is "
        "in the file; ends when the file is marked complete (or on Ctrl-C)",
    )
    p.add_argument(
        "--idle-timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="with --follow: after S s without growth take an incomplete file as finished "
        "(its writer died); 0 waits for ever (default 30)",
    )
    p.set_defaults(handler=_diagnose)


def _fmt_probs(p: dict[str, float], n: int = 2) -> str:
    top = sorted(((v, k) for k, v in p.items() if k != "nominal"), reverse=True)[:n]
    return ", ".join(f"{k} {v:.0%}" for v, k in top)


def _print_scorecard(scores: dict[str, Any]) -> None:
    print("\nScorecard")
    faults = sorted({f for s in scores.values() for f in s.detected})
    header = f"{'method':10s}" + "".join(f"{f[:13]:>15s}" for f in faults) + f"{'false +':>10s}"
    print(header)
    for name, s in scores.items():
        cells = []
        for f in faults:
            d = s.delay_s[f]
            cells.append(
                f"{'yes' if s.detected[f] else 'no':>5s} {d:6.1f} s"
                if d is not None
                else f"{'no':>15s}"
            )
        rate = "—" if math.isnan(s.false_positive_rate) else f"{s.false_positive_rate:.1%}"
        print(f"{name:10s}" + "".join(f"{c:>15s}" for c in cells) + f"{rate:>10s}")
    fused = scores["fused"].confusion
    print("\nConfusion (fused; rows truth, columns decided)")
    names = list(fused)
    print(f"{'':14s}" + "".join(f"{n[:8]:>9s}" for n in names))
    for truth_name in names:
        row = fused[truth_name]
        if sum(row.values()):
            print(f"{truth_name:14s}" + "".join(f"{row[n]:9d}" for n in names))


def _diagnose(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from augerviz.diagnostics.limits import load_limits
    from augerviz.diagnostics.networks import load_networks
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource

    if not (math.isfinite(args.window) and 1.0 <= args.window <= 600.0):
        raise InputError(f"window = {args.window}: must be between 1 and 600 s")
    load_limits(args.limits)  # a bad limits file fails before the recording is read
    networks = load_networks(args.networks)
    if args.follow:
        from augerviz.cli.live import follow

        return follow(args, args.limits, networks, subscribe, finish)
    source = RecordingSource(args.file)
    # The recording's drill profile gives the absolute limits; --limits overrides its keys.
    limits = None if args.limits is None else load_limits(args.limits, source.info.drill_profile)
    pipeline = Pipeline.for_source(
        source, window_s=args.window, networks=networks, limits=limits, method=args.method
    )
    subscribe(pipeline, args.json, sys.stdout)
    bar = tqdm(
        total=round(source.duration_s),
        unit="s",
        desc=args.file.name,
        disable=not sys.stderr.isatty(),
        leave=False,
    )
    events = pipeline.run(source, progress=lambda t: bar.update(round(t) - bar.n))
    bar.close()
    if source.truth is not None:
        finish(events, source.truth, source.info.start_time_s + source.duration_s, pipeline, args)
    return 0


def subscribe(pipeline: Any, as_json: bool, out: Any, flush: bool = False) -> None:
    """Print every event of ``pipeline`` to ``out``: JSON lines or the text timeline
    (``flush``: flush after each event, for a live follower)."""
    if as_json:

        def show(e: Any) -> None:
            out.write(e.to_json() + "\n")
    else:

        def show(e: Any) -> None:
            if e.source == "signal":
                f1 = (
                    f"{e.f1_hz:6.1f}"
                    if e.f1_hz is not None and math.isfinite(e.f1_hz)
                    else "   —  "
                )
                f2 = (
                    f"{e.f2_hz:6.1f}"
                    if e.f2_hz is not None and math.isfinite(e.f2_hz)
                    else "   —  "
                )
                flag = " (degraded)" if e.degraded else ""
                anomaly = (
                    "no data"
                    if e.anomaly is None
                    else f"anomaly {e.anomaly['probability']:4.0%}, "
                    f"confidence {e.signal_confidence:.2f}"
                )
                out.write(
                    f"{e.time_s:8.1f} s  depth {e.depth_m:5.2f} m  f1 {f1} f2 {f2} Hz  "
                    f"signal: {e.condition:13s} [{_fmt_probs(e.probabilities['filtered'])}] "
                    f"({anomaly}){flag}\n"
                )
            elif e.source == "telemetry" and e.condition != "nominal":
                out.write(f"{e.time_s:8.1f} s  telemetry: {e.condition} ({', '.join(e.rules)})\n")

    if flush:

        def show_now(e: Any) -> None:
            show(e)
            out.flush()

        pipeline.subscribe(show_now)
    else:
        pipeline.subscribe(show)


def finish(events: Any, truth: Any, end_time_s: float, pipeline: Any, args: Any) -> None:
    """The scorecard of the timeline against the truth (JSON line or table)."""
    from augerviz.diagnostics.scorecard import score_timeline

    scores = score_timeline(events, truth, end_time_s, pipeline.window_s)
    if args.json:
        sys.stdout.write(
            json.dumps({"scorecard": {k: v.to_dict() for k, v in scores.items()}}) + "\n"
        )
    else:
        _print_scorecard(scores)
