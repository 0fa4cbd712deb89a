"""The explorer as a replaying and monitoring user meets it, for
``benchmarks/bench_explorer.py``: a forward seek to a decision on a 240 s and a 1-hour
recording, Live over a 1-hour recording written at 20× (decisions lost against ``diagnose``
on the finished file), and slider → readout and recording selection, quiet and with the
server's core busy (a busy loop this benchmark starts, pinned to the server's core).

Every figure is from a user's edit as the browser sends it (a headless websocket client's
``GuiUpdateMessage``) to the state the page is sent: the readout's text, the recording's
status, the decision at the seek time.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from augerviz.explorer.app import LABELS, ExplorerApp
from augerviz.explorer.replay import REPLAY_LABELS as R
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from helpers.explorer_client import HeadlessClient

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
Report = Callable[[str, str, str, bool], None]
SOURCES = ("signal", "telemetry", "fused")


def hour_scenario() -> Any:
    """A 1-hour run with six faults (as ``bench_pipeline.py``'s)."""
    return replace(
        LIBRARY["devon2008_campaign"],
        name="hour",
        duration_s=3600.0,
        rate_of_penetration_mm_s=0.15,
        episodes=tuple(
            FaultEpisode(c, onset_s=300.0 + 500.0 * i, duration_s=120.0, severity=0.8)
            for i, c in enumerate(
                ("choking", "binding", "bit_inclusion", "jamming", "hard_material", "corkscrewing")
            )
        ),
    )


@contextlib.contextmanager
def busy_core() -> Iterator[None]:
    """A busy loop in another process on this process's (the server's) core."""
    core = min(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    pin = "" if core is None else f"os.sched_setaffinity(0, {{{core}}})\n"
    code = f"import os\n{pin}while True: pass"
    loop = subprocess.Popen([sys.executable, "-c", code])
    try:
        time.sleep(0.5)
        yield
    finally:
        loop.kill()
        loop.wait()


def _until(predicate: Callable[[], bool], timeout: float = 300.0) -> float:
    """Wall seconds until ``predicate()`` holds (polling every 5 ms)."""
    t0 = time.perf_counter()
    while not predicate():
        if time.perf_counter() - t0 > timeout:
            raise TimeoutError(f"not reached in {timeout:g} s")
        time.sleep(0.005)
    return time.perf_counter() - t0


def _replay_tab(app: ExplorerApp) -> tuple[HeadlessClient, Any, Any]:
    client = HeadlessClient(app.port)
    (session,) = app.wait_for_sessions(1, timeout=60.0)
    session.plots.wait_idle(60.0)
    client.set_value(LABELS["mode"], "Replay")
    _until(lambda: type(session.driver).__name__ == "ReplayDriver", 60.0)
    return client, session, session.driver


@dataclass(frozen=True)
class Seek:
    """One forward seek's figures (seconds)."""

    wall_s: float
    #: The server process's CPU (every thread: pipeline, GUI, animation, this client).
    cpu_s: float
    #: The player thread's CPU, and the part of it inside ``Pipeline.feed``.
    player_cpu_s: float
    pipeline_cpu_s: float
    decisions: int


def seek_to_decision(app: ExplorerApp, label: str, target_s: float) -> Seek:
    """Open ``label`` paused at its start, type ``target_s`` into *Time (s)*: wall seconds
    until the page has been sent the decision at ``target_s`` (the stretch before it
    computed and drawn), the CPU seconds meanwhile and the decisions drawn."""
    client, _session, replay = _replay_tab(app)
    try:
        client.set_value(R["recording"], label)
        _until(lambda: replay.label == label and replay.player is not None, 120.0)
        _until(lambda: not replay.computing, 60.0)
        player = replay.player
        t0, c0 = time.perf_counter(), time.process_time()
        p0, f0 = player.cpu_s, player.pipeline_cpu_s
        client.set_value(R["time"], float(target_s))

        def decided() -> bool:
            fused = replay.feed.latest.get("fused")
            return (
                player.position_s == target_s
                and player.state == "ready"  # drawn: timeline, status, spectrum, colours
                and fused is not None
                and fused.time_s >= target_s - 4.0
            )

        _until(decided, 600.0)
        return Seek(
            time.perf_counter() - t0,
            time.process_time() - c0,
            player.cpu_s - p0,
            player.pipeline_cpu_s - f0,
            replay.feed.total,
        )
    finally:
        client.close()


def slider_and_selection(
    app: ExplorerApp, n: int = 15
) -> tuple[list[float], list[float], list[float]]:
    """Wall seconds from a depth edit to the new readout (Explore), from a recording's
    choice to the first status that names it (the *Opening …* note, or the recording's
    status if it is open by then), and from the choice to the recording's status (Replay),
    ``n`` of each."""
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1, timeout=60.0)
        session.plots.wait_idle(60.0)
        slider = []
        for k in range(n):
            before = session.readout_text
            client.set_value(LABELS["depth"], round(0.2 + 0.03 * (k + 1), 2))
            slider.append(_until(lambda b=before: session.readout_text != b, 60.0))
        client.set_value(LABELS["mode"], "Replay")
        _until(lambda: type(session.driver).__name__ == "ReplayDriver", 60.0)
        replay = session.driver
        names = ("devon2006_jam.h5", "jpl2007_blind.h5")
        selection, named = [], []
        for k in range(n):
            name = names[k % 2]
            if replay.label == name:
                name = names[(k + 1) % 2]
            t0 = time.perf_counter()
            client.set_value(R["recording"], name)
            _until(
                lambda nm=name: (
                    f"**{nm}**" in str(replay.gui["status"].content)
                    and nm in (replay.label, replay.opening)
                ),
                120.0,
            )
            named.append(time.perf_counter() - t0)
            _until(
                lambda nm=name: (
                    replay.label == nm and str(replay.gui["status"].content).startswith(f"**{nm}**")
                ),
                120.0,
            )
            selection.append(time.perf_counter() - t0)
        return slider, named, selection
    finally:
        client.close()


def live_hour(speed: float = 20.0) -> tuple[tuple[int, ...], tuple[int, ...], float]:
    """``serve --follow`` on a 1-hour recording written at ``speed``×: the decisions the page
    holds at the end and the ones ``diagnose`` gives on the finished file (per source), and
    the page's lag behind the writer's end (s)."""
    from augerviz.diagnostics.networks import load_networks
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "live.h5"
        with ExplorerApp(port=0, recording=path, recordings_dir=tmp, follow=True) as app:
            client = HeadlessClient(app.port)
            try:
                (session,) = app.wait_for_sessions(1, timeout=60.0)
                # The writer in its own process, as an acquisition (on the other core).
                code = (
                    "import os, sys\n"
                    "cores = set(range(os.cpu_count() or 1)) - {int(sys.argv[4])}\n"
                    "if cores and hasattr(os, 'sched_setaffinity'):\n"
                    "    os.sched_setaffinity(0, cores)\n"
                    "sys.path[:0] = [sys.argv[1], sys.argv[1] + '/../tests']\n"
                    "from explorer_replay import hour_scenario\n"
                    "from augerviz.simulation.live import simulate_live\n"
                    "simulate_live(hour_scenario(), sys.argv[2], speed=float(sys.argv[3]))"
                )
                here = str(Path(__file__).resolve().parent)
                core = min(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else -1
                writer = subprocess.Popen(
                    [sys.executable, "-c", code, here, str(path), str(speed), str(core)]
                )
                if writer.wait() != 0:
                    raise RuntimeError("the live writer failed")
                written = time.perf_counter()
                replay = session.driver
                _until(lambda: replay.player is not None and replay.player.finished, 600.0)
                lag = time.perf_counter() - written
                shown = tuple(len(replay.feed.events(s)) for s in SOURCES)
            finally:
                client.close()
        source = RecordingSource(path)
        events = Pipeline.for_source(source, networks=load_networks()).run(source)
        expected = tuple(sum(e.source == s for e in events) for s in SOURCES)
    return shown, expected, lag


def run(rows: Report, *, live: bool = True) -> None:
    """All of this module's rows (each printed as soon as it is measured, too)."""

    def report(name: str, value: str, budget: str, ok: bool) -> None:
        print(f"{name}: {value} (goal {budget}, {'met' if ok else 'NOT met'})", flush=True)
        rows(name, value, budget, ok)

    from augerviz.simulation.simulation import simulate

    with tempfile.TemporaryDirectory() as tmp:
        hour = Path(tmp) / "hour.h5"
        print("synthesising a 1-hour recording…", flush=True)
        simulate(hour_scenario(), hour)
        (Path(tmp) / "devon2006_jam.h5").symlink_to(RECORDINGS / "devon2006_jam.h5")
        for label, target, goal in (("devon2006_jam.h5", 230.0, 2.0), ("hour.h5", 3590.0, 10.0)):
            with ExplorerApp(port=0, recordings_dir=tmp) as app:
                seek = seek_to_decision(app, label, target)
            report(
                f"forward seek 0 → {target:.0f} s to a decision ({label}), wall",
                f"{seek.wall_s:.2f} s ({seek.decisions} decisions drawn)",
                f"≤ {goal:g} s",
                seek.wall_s <= goal,
            )
            report(
                f"  its CPU: server process / player thread / pipeline ({label})",
                f"{seek.cpu_s:.2f} / {seek.player_cpu_s:.2f} / {seek.pipeline_cpu_s:.2f} s",
                "(measured)",
                True,
            )
    for busy, name in ((False, "quiet"), (True, "one core busy")):
        load = busy_core() if busy else contextlib.nullcontext()
        with load, ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
            slider, named, selection = slider_and_selection(app)
        report(
            f"depth slider → readout, {name}: median / max",
            f"{statistics.median(slider) * 1e3:.0f} / {max(slider) * 1e3:.0f} ms",
            "(measured)",
            True,
        )
        report(
            f"recording selection → the page names it (Opening …), {name}: median / max",
            f"{statistics.median(named) * 1e3:.0f} / {max(named) * 1e3:.0f} ms",
            "(measured)",
            True,
        )
        report(
            f"recording selection → its status, {name}: median / max",
            f"{statistics.median(selection) * 1e3:.0f} / {max(selection) * 1e3:.0f} ms",
            "(measured)",
            True,
        )
    if live:
        print("Live: a 1-hour recording written at 20× (3 minutes)…", flush=True)
        shown, expected, lag = live_hour()
        lost = sum(max(e - s, 0) for s, e in zip(shown, expected, strict=True))
        report(
            "Live, 1-hour recording written at 20×: decisions lost vs diagnose",
            f"{lost} of {sum(expected)} (signal/telemetry/fused {'/'.join(map(str, shown))}); "
            f"done {lag:.1f} s after the writer",
            "0",
            lost == 0 and shown == expected,
        )
