"""``augerviz campaign``: diagnose every recording of a field campaign, one summary row each.

The rows (:mod:`augerviz.diagnostics.campaign`) go to a CSV written atomically (``-o``; without
it, to stdout) and, with ``--json``, to stdout as JSON lines in input order. ``--jobs N`` runs
on N local processes, ``--scheduler tcp://HOST:PORT`` on a Dask distributed cluster
(:mod:`augerviz.cli.campaign_runners`); the rows are the same either way.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

from augerviz.errors import InputError

__all__ = ["register"]


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= 256:
        raise argparse.ArgumentTypeError(f"jobs must be 1 to 256, got {value}")
    return value


def register(sub: argparse._SubParsersAction[Any]) -> None:
    p = sub.add_parser(
        "campaign",
        help="diagnose every recording of a campaign; one summary row per recording",
        description="Run the SHM loop of 'augerviz diagnose' over each recording (FILE.h5, or "
        "every .h5 under DIR) and write one row per recording: recording, duration_s, "
        "windows, conditions (fault@first_s/duration_s of the fused decision), "
        "first_fault_s; with truth the fused scorecard (faults, detected, delay_s, "
        "false_alarm_rate, nominal_events); error for a file that could not be diagnosed "
        "(the others are unaffected).",
    )
    p.add_argument("inputs", nargs="+", metavar="FILE.h5|DIR", help="recordings or directories")
    p.add_argument("-o", "--output", type=Path, metavar="SUMMARY.csv", help="CSV to write")
    p.add_argument("--jobs", type=_jobs, default=1, metavar="N", help="local processes (1)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask distributed scheduler, tcp://HOST:PORT"
    )
    p.add_argument("--json", action="store_true", help="the rows as JSON lines on stdout")
    p.add_argument("--window", type=float, default=20.0, help="analysis window, s (default 20)")
    p.add_argument("--limits", type=Path, help="JSON file overriding the telemetry limits")
    p.add_argument("--networks", type=Path, help="directory of trained networks (assets/)")
    p.add_argument(
        "--method", choices=("oma", "paper"), default="oma", help="frequency identification"
    )
    p.set_defaults(handler=_campaign)


def recordings(inputs: list[str]) -> list[str]:
    """The recordings named: files as given, directories expanded to their ``.h5`` files
    (recursively, sorted; hidden files such as a staged output skipped), each once."""
    out: list[str] = []
    for text in inputs:
        path = Path(text)
        if path.is_dir():
            found = sorted(
                p for p in path.rglob("*.h5") if p.is_file() and not p.name.startswith(".")
            )
            if not found:
                raise InputError(f"{path}: no .h5 recording in this directory")
            out.extend(str(p) for p in found)
        elif path.exists():
            out.append(str(path))
        else:
            raise InputError(f"{path}: no such file or directory")
    return list(dict.fromkeys(out))


def _csv_text(rows: list[Any]) -> str:
    from augerviz.diagnostics.campaign import CSV_COLUMNS

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(row.to_csv())
    return buffer.getvalue()


def _campaign(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from augerviz.cli.campaign_runners import run_dask, run_local
    from augerviz.cli.interrupts import deferred, staged
    from augerviz.diagnostics.campaign import CampaignSettings, load_inputs

    paths = recordings(args.inputs)
    if args.scheduler is not None and args.jobs != 1:
        raise InputError("--jobs and --scheduler: one or the other (Dask sizes its own workers)")
    if args.output is not None and str(args.output.resolve()) in {
        str(Path(p).resolve()) for p in paths
    }:
        raise InputError(f"{args.output}: the output would overwrite a recording")
    settings = CampaignSettings(
        window_s=args.window,
        method=args.method,
        limits_path=None if args.limits is None else str(args.limits),
        networks_dir=None if args.networks is None else str(args.networks),
    )
    load_inputs(settings)  # a bad --limits or --networks: one line now, not one per row
    if args.scheduler is not None:
        runner = run_dask(paths, settings, args.scheduler)
    else:
        runner = run_local(paths, settings, args.jobs)
    rows: list[Any] = [None] * len(paths)
    shown = 0
    # No tqdm monitor thread: the local runner forks its workers only from a single-threaded
    # command (a spawned worker imports the libraries and loads the networks again).
    tqdm.monitor_interval = 0
    bar = tqdm(total=len(paths), unit="rec", disable=not sys.stderr.isatty(), leave=False)
    try:
        for i, row in runner:
            rows[i] = row
            bar.update(1)
            while args.json and shown < len(rows) and rows[shown] is not None:
                sys.stdout.write(json.dumps(rows[shown].to_dict(), allow_nan=False) + "\n")
                sys.stdout.flush()
                shown += 1
    finally:
        runner.close()  # stops the workers on Ctrl-C or an error
        bar.close()
    if args.output is not None:
        with deferred(), staged(args.output) as stage:
            stage.write_text(_csv_text(rows), encoding="utf-8")
    elif not args.json:
        sys.stdout.write(_csv_text(rows))
    failed = sum(row.error is not None for row in rows)
    if failed:
        print(
            f"augerviz campaign: {failed} of {len(rows)} recording(s) could not be diagnosed "
            "(see their error column)",
            file=sys.stderr,
        )
    return 0
