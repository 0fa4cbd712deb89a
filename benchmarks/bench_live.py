# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Live recordings: follower latency, keeping up at 20× over a 1-hour file, and SIGKILLs.

Run: ``.venv/bin/python benchmarks/bench_live.py [--quick]`` (about 8 minutes; ``--quick``:
a 10-minute file and 10 kills). Real processes: the writer is ``augerviz simulate
--realtime --flush-log`` (pinned to the second core when there is one), the follower
``augerviz diagnose --follow --json`` (pinned to the first core, one BLAS thread). A window's
latency is from the writer's flush point holding its last sample (its wall clock after
``fsync``) to the follower's event line arriving here; a telemetry row's from the flush
holding the row. Wall-clock numbers on a loaded machine are upper bounds.
"""

from __future__ import annotations

import _pin

import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

from augerviz.recording.reader import Recording
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode

CLI = [sys.executable, "-c", "import sys; from augerviz.cli import main; sys.exit(main())"]
WINDOW_S = 20.0


def _cores() -> tuple[set[int], set[int]]:
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [0]
    everything = set((os.cpu_count() and range(os.cpu_count() or 1)) or [0])
    first = {cores[0]}
    other = everything - first or first
    return first, other


def _pin_to(process: subprocess.Popen[str], cores: set[int]) -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(process.pid, cores)


def _realtime(speed: float) -> list[str]:
    return ["--realtime", "--speed", str(speed), "--flush-log"]


def _scenario(tmp: Path, seconds: float) -> Path:
    sc = replace(
        LIBRARY["devon2008_campaign"],
        name="live",
        duration_s=seconds,
        rate_of_penetration_mm_s=0.15,
        episodes=tuple(
            FaultEpisode(c, onset_s=120.0 + 500.0 * i, duration_s=120.0, severity=0.8)
            for i, c in enumerate(("choking", "binding", "jamming", "hard_material"))
            if 120.0 + 500.0 * i + 120.0 < seconds
        ),
    )
    path = tmp / f"live{seconds:.0f}.json"
    path.write_text(sc.to_json())
    return path


def _rss_mb(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a running process."""
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def follow_run(tmp: Path, seconds: float, speed: float) -> dict[str, object]:
    """Writer and follower processes on one file; latencies, lag and follower memory."""
    first, other = _cores()
    scenario = _scenario(tmp, seconds)
    live = tmp / f"live{seconds:.0f}x{speed:g}.h5"
    follower = subprocess.Popen(
        [*CLI, "diagnose", str(live), "--follow", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    _pin_to(follower, first)
    time.sleep(3.0)  # let it load the networks and wait for the file
    writer = subprocess.Popen(
        [*CLI, "simulate", str(scenario), "-o", str(live), *_realtime(speed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _pin_to(writer, other)
    flushes: list[tuple[float, float]] = []

    def read_flushes() -> None:
        assert writer.stderr is not None
        for line in writer.stderr:
            if line.startswith("flushed"):
                _, end_s, wall_s = line.split()
                flushes.append((float(end_s), float(wall_s)))

    reader = threading.Thread(target=read_flushes, daemon=True)
    reader.start()
    arrivals: list[tuple[float, dict]] = []
    cpu_s = float("nan")
    rss: list[tuple[float, float]] = []
    assert follower.stdout is not None
    for line in follower.stdout:
        now = time.time()
        event = json.loads(line)
        arrivals.append((now, event))
        cpu_s = _cpu_s(follower.pid)
        if event.get("source") == "signal" or not rss:
            rss.append((float(event.get("time_s", 0.0)), _rss_mb(follower.pid)))
    follower.wait()
    writer.wait()
    reader.join(5.0)
    ends = [e for e, _ in flushes]

    def flush_wall(predicate) -> float | None:
        for end_s, wall_s in flushes:
            if predicate(end_s):
                return wall_s
        return None

    window_lat, tel_lat = [], []
    for now, event in arrivals:
        if "scorecard" in event:
            continue
        t = float(event["time_s"])
        if event["source"] == "signal":
            wall = flush_wall(lambda e, t=t: e >= t + WINDOW_S / 2 - 1e-9)
            if wall is not None:
                window_lat.append(now - wall)
        elif event["source"] == "telemetry":
            wall = flush_wall(lambda e, t=t: e > t)
            if wall is not None:
                tel_lat.append(now - wall)
    done_lag = arrivals[-1][0] - flushes[-1][1] if flushes and arrivals else float("nan")
    return {
        "seconds": seconds,
        "speed": speed,
        "flushes": len(ends),
        "windows": window_lat,
        "telemetry": tel_lat,
        "finish_lag_s": done_lag,
        "rss": rss,
        "cpu_s": cpu_s,
        "exit": (writer.returncode, follower.returncode),
    }


def _stats(values: list[float]) -> str:
    if not values:
        return "—"
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return (
        f"median {statistics.median(ordered):.3f} s, p95 {p95:.3f} s, max {ordered[-1]:.3f} s "
        f"({len(ordered)} events)"
    )


def report(run: dict[str, object]) -> None:
    rss = run["rss"]
    assert isinstance(rss, list)
    print(
        f"\n## Follow: {run['seconds']:.0f} s of data at {run['speed']:g}× real time "
        f"(exit codes writer/follower {run['exit']}, {run['flushes']} flush points)"
    )
    print(f"  window latency (flush of its last sample → event line): {_stats(run['windows'])}")
    print(f"  telemetry latency (flush of the row → event line):      {_stats(run['telemetry'])}")
    print(f"  last event after the writer's last flush: {run['finish_lag_s']:.3f} s")
    cpu = float(run["cpu_s"])  # type: ignore[arg-type]
    seconds = float(run["seconds"])  # type: ignore[arg-type]
    print(
        f"  follower CPU time (startup and networks included): {cpu:.1f} s for {seconds:.0f} s "
        f"of data = {seconds / cpu:.0f}× real time on one core"
    )
    if rss:
        third = rss[len(rss) // 3]
        print(
            f"  follower RSS: {rss[0][1]:.0f} MB at t = {rss[0][0]:.0f} s, {third[1]:.0f} MB at "
            f"t = {third[0]:.0f} s, {rss[-1][1]:.0f} MB at t = {rss[-1][0]:.0f} s"
        )


def crash_test(tmp: Path, kills: int, speed: float = 1.0, at_once: int = 5) -> None:
    """``kills`` SIGKILLs of a writer at random moments: seconds of acquired data lost,
    and whether the file opened (``Recording.open``, every sample validated)."""
    scenario = _scenario(tmp, 600.0)
    _, other = _cores()
    rng = random.Random(2026)
    rows = []
    for batch in range(0, kills, at_once):
        writers = {}
        for k in range(batch, min(batch + at_once, kills)):
            path = tmp / f"killed{k}.h5"
            writers[path] = subprocess.Popen(
                [*CLI, "simulate", str(scenario), "-o", str(path), *_realtime(speed)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
            )
            _pin_to(writers[path], other)
        started: dict[Path, tuple[float, float]] = {}
        for path, writer in writers.items():
            assert writer.stderr is not None
            while path not in started:  # the first flush point: the pace reference
                line = writer.stderr.readline()
                if not line:
                    break
                if line.startswith("flushed"):
                    _, end_s, wall_s = line.split()
                    started[path] = (float(end_s), float(wall_s))
        for path, writer in writers.items():
            time.sleep(rng.uniform(0.0, 3.0))
            writer.send_signal(signal.SIGKILL)
            killed_at = time.time()
            writer.wait()
            end0, wall0 = started[path]
            acquired_s = end0 + (killed_at - wall0) * speed
            try:
                with Recording.open(path) as rec:
                    held_s, opened, complete = rec.info.end_time_s, True, rec.info.complete
            except Exception:
                held_s, opened, complete = float("nan"), False, False
            rows.append((acquired_s - held_s, opened, complete))
            print(
                f"  kill {len(rows):2d}: acquired {acquired_s:7.2f} s, file holds {held_s:7.2f} s, "
                f"lost {acquired_s - held_s:5.2f} s, opened {opened}, marked complete {complete}"
            )
    lost = [r[0] for r in rows if r[1]]
    print(
        f"\n  {len(rows)} SIGKILLs: opened {sum(r[1] for r in rows)}/{len(rows)}, "
        f"marked incomplete {sum(not r[2] for r in rows)}/{len(rows)}; seconds lost: "
        f"median {statistics.median(lost):.2f}, max {max(lost):.2f} (goal ≤ 2)"
    )


def main() -> None:
    quick = "--quick" in sys.argv
    print(f"machine: {_pin.machine()} (follower on its own core, writer on the other)")
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        report(follow_run(base, 120.0, 1.0))
        report(follow_run(base, 600.0 if quick else 3600.0, 20.0))
        print("\n## Crash test: random SIGKILLs of a writer at 1× real time")
        crash_test(base, 10 if quick else 50)


if __name__ == "__main__":
    main()
