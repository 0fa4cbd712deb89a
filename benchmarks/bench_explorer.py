"""Explorer speed: mode animation rate and cost, slider round trip, replay through the
pipeline while animating, 8 simultaneous clients.

Run: ``.venv/bin/python benchmarks/bench_explorer.py`` (pins itself to one core). Clients
are headless viser websocket clients (``tests/test_explorer_server.py``) that receive and
decode every message, as a browser would, without rendering.

Budgets: ≥ 30 animation updates/s per client, ≤ 5 ms server CPU per frame per client,
slider change → updated scene ≤ 50 ms (server side), a library recording replayed at 10×
keeps up (recording seconds advanced / wall seconds ≥ 9.5) while the tube animates at
≥ 30 updates/s.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import _pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from augerviz.explorer.app import ExplorerApp
from test_explorer_server import HeadlessClient

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"

SEGMENT = "/auger/tube/s00"
rows: list[tuple[str, str, str, bool]] = []


def report(name: str, value: str, budget: str, ok: bool) -> None:
    rows.append((name, value, budget, ok))


def received_rate(clients: list[HeadlessClient], seconds: float) -> list[float]:
    """Vertex updates of the first tube segment received per second, per client."""
    start = [c.vertex_updates[SEGMENT] for c in clients]
    time.sleep(seconds)
    return [(c.vertex_updates[SEGMENT] - s) / seconds for c, s in zip(clients, start, strict=True)]


def bench_single(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        session.plots.wait_idle(30.0)
        time.sleep(0.5)
        frames0, cpu0 = session.animation_stats()
        (rate,) = received_rate([client], 3.0)
        frames1, cpu1 = session.animation_stats()
        per_frame = (cpu1 - cpu0) / max(frames1 - frames0, 1)
        report("animation updates/s received (1 client)", f"{rate:.1f}", "≥ 30", rate >= 30)
        report(
            "server CPU per frame, animation thread",
            f"{per_frame * 1e3:.2f} ms",
            "≤ 5 ms",
            per_frame <= 5e-3,
        )

        # Isolated: stop the session's own animation, then time frames in this thread.
        session.controls.animate.value = False
        session.controls.rpm.value = 0.0
        time.sleep(0.2)
        n = 200
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(n):
            session.scene.render_frame(0.03 * ((k % 20) / 10 - 1), 0.01 * k)
        wall, cpu = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
        verts = session.scene.mesh.vertex_count
        report(
            f"vertex computation + assignment ({verts} vertices, process_time)",
            f"{cpu * 1e3:.2f} ms ({wall * 1e3:.2f} ms wall)",
            "≤ 5 ms",
            cpu <= 5e-3,
        )

        # Slider change → recompute (frequencies, modes) + scene update, server side.
        # (As a drag does: the plots recompute once the values settle.)
        def timed(handle, values) -> tuple[list[float], list[float]]:
            wall, cpu = [], []
            for v in values:
                t, c = time.perf_counter(), time.thread_time()
                handle.value = v
                wall.append(time.perf_counter() - t)
                cpu.append(time.thread_time() - c)
            return wall, cpu

        depth = timed(session.controls.depth, [0.1 + 0.02 * k for k in range(30)])
        jam = timed(session.controls.jam_strength, [0.05 + 0.03 * k for k in range(30)])
        for name, (wall, cpu) in (("depth", depth), ("jam strength", jam)):
            med, worst = statistics.median(wall), max(wall)
            report(
                f"slider change → updated scene ({name}), median / max wall (median CPU)",
                f"{med * 1e3:.1f} / {worst * 1e3:.1f} ms ({statistics.median(cpu) * 1e3:.1f})",
                "≤ 50 ms",
                worst <= 50e-3,
            )
        wall, _ = timed(session.controls.length, [1.5, 2.0, 3.0, 4.0, 1.0])
        report(
            "auger length change (tube rebuilt), max wall",
            f"{max(wall) * 1e3:.1f} ms",
            "(slow path)",
            True,
        )
        session.plots.wait_idle(60.0)
    finally:
        client.close()


def _replay_rate(app: ExplorerApp, speed: float, seconds: float) -> None:
    """Replay the 600 s Devon 2008 campaign at ``speed``× for ``seconds`` of wall time."""
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        session.plots.wait_idle(30.0)
        session.set_driver("Replay")
        replay = session.driver
        assert replay.select("devon2008_campaign.h5")
        time.sleep(1.0)  # the opening recompute (length change) settles
        replay.play(speed=speed)
        time.sleep(2.0)  # the networks load on first use; the first window fills
        pos0, t0, c0 = replay.position_s, time.perf_counter(), time.process_time()
        frames0, cpu0 = session.animation_stats()
        n0 = client.vertex_updates[SEGMENT]
        time.sleep(seconds)
        wall = time.perf_counter() - t0
        achieved = (replay.position_s - pos0) / wall
        process = time.process_time() - c0
        frames1, cpu1 = session.animation_stats()
        rate = (client.vertex_updates[SEGMENT] - n0) / wall
        per_frame = (cpu1 - cpu0) / max(frames1 - frames0, 1)
        counts = replay.feed.counts
        replay.pause()
        ok = achieved >= 0.95 * speed
        budget = "≥ 9.5" if speed == 10 else "(max)"
        report(
            f"replay {speed:.0f}× for {wall:.0f} s: recording s advanced / wall s",
            f"{achieved:.1f}×",
            budget,
            ok or speed != 10,
        )
        report(
            f"replay {speed:.0f}×: animation updates/s received while replaying",
            f"{rate:.1f}",
            "≥ 30",
            rate >= 30,
        )
        report(
            f"replay {speed:.0f}×: server CPU per animation frame",
            f"{per_frame * 1e3:.2f} ms",
            "≤ 5 ms",
            per_frame <= 5e-3,
        )
        report(
            f"replay {speed:.0f}×: whole process CPU (pipeline + GUI + animation + client)",
            f"{100 * process / wall:.0f} % of a core",
            "",
            True,
        )
        report(
            f"replay {speed:.0f}×: diagnostics published (signal / telemetry / fused)",
            f"{counts['signal']} / {counts['telemetry']} / {counts['fused']}",
            "",
            True,
        )
    finally:
        client.close()


def bench_replay() -> None:
    for speed, seconds in ((10.0, 30.0), (100.0, 5.0)):
        with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
            _replay_rate(app, speed, seconds)


def bench_synthetic(seconds: float = 10.0) -> None:
    """The live synthetic stream at its top speed-up (20×)."""
    with ExplorerApp(port=0) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            session.plots.wait_idle(30.0)
            session.set_driver("Synthetic")
            synthetic = session.driver
            synthetic.gui["speed"].value = 20.0
            time.sleep(2.0)
            pos0, t0 = synthetic.player.position_s, time.perf_counter()
            n0 = client.vertex_updates[SEGMENT]
            time.sleep(seconds)
            wall = time.perf_counter() - t0
            achieved = (synthetic.player.position_s - pos0) / wall
            rate = (client.vertex_updates[SEGMENT] - n0) / wall
            synthetic.stop_player()
            report(
                "synthetic stream 20×: signal s generated + diagnosed / wall s",
                f"{achieved:.1f}×",
                "(≥ 1)",
                achieved >= 1.0,
            )
            report(
                "synthetic stream 20×: animation updates/s received",
                f"{rate:.1f}",
                "≥ 30",
                rate >= 30,
            )
        finally:
            client.close()


def bench_many(app: ExplorerApp, n: int = 8) -> None:
    clients = [HeadlessClient(app.port) for _ in range(n)]
    try:
        sessions = app.wait_for_sessions(n, timeout=60.0)
        for s in sessions:
            s.plots.wait_idle(60.0)
        time.sleep(1.0)
        before = [s.animation_stats() for s in sessions]
        t0, p0 = time.perf_counter(), time.process_time()
        rates = received_rate(clients, 4.0)
        elapsed, process = time.perf_counter() - t0, time.process_time() - p0
        after = [s.animation_stats() for s in sessions]
        frames = sum(a[0] - b[0] for a, b in zip(after, before, strict=True))
        cpu = sum(a[1] - b[1] for a, b in zip(after, before, strict=True))
        mb = sum(c.bytes for c in clients) / 1e6
        report(
            f"{n} clients: updates/s received, min / mean",
            f"{min(rates):.1f} / {statistics.mean(rates):.1f}",
            "≥ 30",
            min(rates) >= 30,
        )
        report(
            f"{n} clients: server CPU per frame per client",
            f"{cpu / max(frames, 1) * 1e3:.2f} ms ({frames / elapsed:.0f} frames/s total)",
            "≤ 5 ms",
            cpu / max(frames, 1) <= 5e-3,
        )
        report(
            f"{n} clients: whole process CPU per frame per client (incl. sending, and "
            "the headless clients' decoding)",
            f"{process / max(frames, 1) * 1e3:.2f} ms",
            "",
            True,
        )
        report(f"{n} clients: data sent in total", f"{mb:.0f} MB", "", True)
    finally:
        for c in clients:
            c.close()


def main() -> None:
    print(f"machine: {_pin.machine()}")
    with ExplorerApp(port=0) as app:
        bench_single(app)
    bench_replay()
    bench_synthetic()
    with ExplorerApp(port=0) as app:
        bench_many(app)
    width = max(len(r[0]) for r in rows)
    print(f"\n{'measure':{width}s}  {'value':>26s}  {'budget':>10s}  ok")
    for name, value, budget, ok in rows:
        print(f"{name:{width}s}  {value:>26s}  {budget:>10s}  {'yes' if ok else 'NO'}")


if __name__ == "__main__":
    main()
