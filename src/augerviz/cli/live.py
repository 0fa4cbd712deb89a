"""Live recordings on the command line: ``simulate --realtime``, ``diagnose --follow`` and
``info --repair`` (the handlers; the flags are registered with their commands)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import Any

from augerviz.errors import InputError

__all__ = ["follow", "repair", "simulate_realtime"]


def _status(message: str) -> None:
    print(f"augerviz: {message}", file=sys.stderr, flush=True)


def simulate_realtime(args: argparse.Namespace) -> int:
    """``simulate SCENARIO -o LIVE.h5 --realtime [--speed X]``: the acquisition stand-in."""
    from augerviz.simulation.live import simulate_live
    from augerviz.simulation.scenarios import load_scenario

    if not args.realtime:
        raise InputError("--speed and --flush-log are for --realtime")
    if args.all or args.scenario is None or args.output is None:
        raise InputError("--realtime writes one scenario: give SCENARIO and -o LIVE.h5")
    if not (math.isfinite(args.speed) and args.speed > 0.0):
        raise InputError(f"--speed {args.speed}: must be a finite number > 0")
    scenario = load_scenario(args.scenario)
    _status(
        f"writing {args.output} live at {args.speed:g}× real time "
        f"({scenario.duration_s:g} s of data)"
    )
    verbose = getattr(args, "flush_log", False)

    def flushed(data_end_s: float, wall_s: float) -> None:
        if verbose:  # a machine-readable line per flush point (benchmarks, tests)
            print(f"flushed {data_end_s:.6f} {wall_s:.6f}", file=sys.stderr, flush=True)

    path = simulate_live(scenario, args.output, seed=args.seed, speed=args.speed, on_flush=flushed)
    print(f"{path}: {scenario.title} ({scenario.duration_s:g} s, written live)")
    return 0


def follow(
    args: argparse.Namespace,
    limits_path: Any,
    networks: Any,
    subscribe: Callable[..., None],
    finish: Callable[..., None],
) -> int:
    """``diagnose LIVE.h5 --follow``: the events of ``diagnose`` on the finished file, each as
    soon as its data is in the file. Ctrl-C stops with a summary on stderr (exit 130)."""
    from augerviz.diagnostics.limits import load_limits
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.follower import FollowSource

    timeout = args.idle_timeout
    if not (math.isfinite(timeout) and timeout >= 0.0):
        raise InputError(f"--idle-timeout {timeout}: must be ≥ 0 s (0: wait for ever)")
    source = FollowSource(args.file, idle_timeout_s=timeout or None, status=_status)
    signal_events = telemetry_rows = 0
    try:
        info = source.wait()
        limits = None if limits_path is None else load_limits(limits_path, info.drill_profile)
        pipeline = Pipeline.for_source(
            source, window_s=args.window, networks=networks, limits=limits, method=args.method
        )
        subscribe(pipeline, args.json, sys.stdout, flush=True)
        # The scorecard needs the whole timeline; without truth nothing is kept (flat memory).
        events: list[Any] | None = [] if info.has_truth else None
        for chunk in source.chunks():
            out = pipeline.feed(chunk)
            signal_events += sum(e.source == "signal" for e in out)
            telemetry_rows += len(chunk.telemetry)
            if events is not None:
                events.extend(out)
    except KeyboardInterrupt:
        where = ""
        if source.info is not None:
            where = f" of {source.newest_time_s:.1f} s in the file"
        _status(
            f"stopped following {args.file}: {signal_events} analysis window(s) and "
            f"{telemetry_rows} telemetry row(s) diagnosed{where}; the file is "
            f"{'complete' if source.complete else 'not complete'}"
        )
        return 130
    finally:
        source.close()
    if source.late_rows:
        _status(
            f"{source.late_rows} telemetry row(s) arrived after their LDV: the events may "
            "differ from 'diagnose' on the finished file"
        )
    truth = source.truth() if events is not None else None
    if events is not None and truth is not None:
        finish(events, truth, info.start_time_s + source.duration_s, pipeline, args)
    return 0


def repair(path: str) -> None:
    """``info --repair FILE``: make a recording whose live writer died a normal complete file."""
    from augerviz.recording.live import repair_recording

    if repair_recording(path):
        _status(f"repaired {path}: rewritten as an ordinary file, marked complete")
    else:
        _status(f"{path} is complete and opens normally: nothing to repair")
