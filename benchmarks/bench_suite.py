"""The test suite's wall time, quiet and under contention.

Run: ``.venv/bin/python benchmarks/bench_suite.py`` — the README's test command
(``python -m pytest -q``, its ``addopts`` included: three workers) once, from the checkout:
its wall time, the CPU seconds the whole machine was busy meanwhile (``/proc/stat``: the
browser's processes, which a ``getrusage`` of pytest does not see, included) and its summary
line. Not pinned: the suite is meant to use the machine.

``--at-once N --rounds R``: contention. ``R`` rounds of ``N`` suites started together in the
same checkout (a test never writes into it: every test works in its own temporary
directory), each on three workers, so ``3 N`` workers and ``N`` browsers share the cores. Every
run's exit status, wall time and summary line; the log of each failed run is kept and its
path printed. The exit status is 1 if any run failed.

``--pytest-args=ARGS``: more pytest options for every run (``--pytest-args=--durations=30``:
the slowest tests in each run's log, kept with ``--keep-logs DIR``).

``--quiet-check``: refuse to start when the load average is over 1 (a quiet figure measured
beside other work is not one).
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
COMMAND = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]


def machine() -> str:
    """The CPU model, its cores, Python and the date (the benchmark pages' machine line)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next(
                (ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), cpu
            )
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {sys.version.split()[0]}, "
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC"
    )


def busy_cpu_s() -> float:
    """CPU seconds the machine has been busy since boot (all cores; not idle, not iowait)."""
    with open("/proc/stat", encoding="utf-8") as fh:
        ticks = [int(v) for v in fh.readline().split()[1:]]
    return (sum(ticks) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class Run:
    returncode: int
    wall_s: float
    summary: str
    log: Path


def start(log: Path, extra: list[str]) -> tuple[subprocess.Popen[bytes], float]:
    env = {**os.environ, "AUGERVIZ_REQUIRE_BROWSER": "1"}
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [*COMMAND, *extra], cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, env=env
        )
    return proc, time.monotonic()


def finish_all(started: list[tuple[subprocess.Popen[bytes], float, Path]]) -> list[Run]:
    """Wait for every run of a round, each timed to its own end (polled: waiting in order
    would read a run that ended first as ending with the one before it)."""
    ended: dict[int, tuple[int, float]] = {}
    while len(ended) < len(started):
        for k, (proc, _t0, _log) in enumerate(started):
            if k not in ended and (rc := proc.poll()) is not None:
                ended[k] = (rc, time.monotonic())
        time.sleep(0.2)
    runs = []
    for k, (_proc, t0, log) in enumerate(started):
        rc, t1 = ended[k]
        lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
        runs.append(Run(rc, t1 - t0, lines[-1].strip("= ") if lines else "(no output)", log))
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--at-once", type=int, default=1, metavar="N")
    parser.add_argument("--rounds", type=int, default=1, metavar="R")
    parser.add_argument("--quiet-check", action="store_true")
    parser.add_argument("--keep-logs", type=Path, default=None, metavar="DIR")
    parser.add_argument("--pytest-args", default="", metavar="ARGS")
    args = parser.parse_args()
    if args.at_once < 1 or args.rounds < 1:
        parser.error("--at-once and --rounds must be at least 1")
    load = os.getloadavg()[0]
    if args.quiet_check and load > 1.0:
        parser.error(f"load average {load:.2f} > 1: not a quiet machine")
    head = ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"]
    commit = subprocess.run(head, capture_output=True, text=True, check=False).stdout.strip()
    print(f"machine: {machine()}")
    print(f"code: {commit or '?'}; command: python -m pytest -q (README), load before {load:.2f}")
    print(f"{args.rounds} round(s) of {args.at_once} suite(s) at once")
    work = Path(tempfile.mkdtemp(prefix="bench_suite_"))
    keep = args.keep_logs or ROOT / "build" / "bench_suite"
    runs: list[Run] = []
    extra = shlex.split(args.pytest_args)
    try:
        for r in tqdm(range(args.rounds), desc="rounds", unit="round"):
            busy0, t0 = busy_cpu_s(), time.monotonic()
            logs = [work / f"round{r}.{k}.log" for k in range(args.at_once)]
            done = finish_all([(*start(log, extra), log) for log in logs])
            busy, wall = busy_cpu_s() - busy0, time.monotonic() - t0
            for k, run in enumerate(done):
                tqdm.write(
                    f"  round {r + 1} suite {k + 1}: exit {run.returncode}, "
                    f"{run.wall_s:.0f} s wall :: {run.summary}"
                )
            tqdm.write(
                f"  round {r + 1}: {wall:.0f} s, machine busy {busy:.0f} CPU s "
                f"({busy / max(wall, 1e-9):.2f} cores), load {os.getloadavg()[0]:.1f}"
            )
            runs.extend(done)
        failed = [run for run in runs if run.returncode != 0]
        if failed or args.keep_logs:
            keep.mkdir(parents=True, exist_ok=True)
            for run in runs if args.keep_logs else failed:
                kept = keep / run.log.name
                shutil.copy(run.log, kept)
                print(f"  {'failed ' if run.returncode else ''}run's log: {kept}")
        walls = sorted(run.wall_s for run in runs)
        print(
            f"\n{len(runs) - len(failed)} of {len(runs)} runs passed; wall time per run "
            f"{walls[0]:.0f}–{walls[-1]:.0f} s (median {walls[len(walls) // 2]:.0f} s)"
        )
    finally:
        shutil.rmtree(work, ignore_errors=True)
    sys.exit(1 if any(run.returncode != 0 for run in runs) else 0)


if __name__ == "__main__":
    main()
