"""Explorer speed: mode animation rate, cost and bandwidth, slider round trip, replay
through the pipeline while animating, a classroom of 30 simultaneous clients.

Run: ``.venv/bin/python benchmarks/bench_explorer.py`` (the server pins itself to one core;
``--classroom-only`` runs the bandwidth and classroom rows alone, ``--clients N`` sets the
classroom's size, ``--replay-only`` the rows of :mod:`explorer_replay` alone — seeks to a
decision, Live over a 1-hour file at 20×, slider → readout and recording selection quiet and
with the server's core busy — and ``--no-live`` skips its 3-minute Live row).

Clients are headless viser websocket clients that receive and decode
every message (zstd + msgpack), as a browser would, without rendering: in this process
(``tests/helpers/explorer_client.py``) for the single-client rows, in a child process on the
other core for the classroom, so that the server's process CPU time is the server's alone.
Server sends are counted at the socket (``SocketMeter``: bytes written to each websocket's
TCP transport, frames included).

Budgets: ≥ 30 animation updates/s per client at ≤ 100 kB/s of server sends, a settings
change sends the geometry at most once, 30 clients each get ≥ 25 updates/s at ≤ 0.5 ms of
server CPU per frame per client, slider change → updated scene ≤ 50 ms (server side), a
library recording replayed at 10× keeps up (recording seconds advanced / wall seconds ≥ 9.5)
while the tube animates at ≥ 30 updates/s.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import _pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import explorer_replay
from augerviz.explorer.app import ExplorerApp
from helpers.explorer_client import CAMERA, HeadlessClient, SocketMeter

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"

SEGMENT = "/auger/tube/s00"
rows: list[tuple[str, str, str, bool]] = []


def report(name: str, value: str, budget: str, ok: bool) -> None:
    rows.append((name, value, budget, ok))


def received_rate(clients: list[HeadlessClient], seconds: float) -> list[float]:
    """Animation updates of the first tube segment received per second, per client."""
    start = [c.frame_updates[SEGMENT] for c in clients]
    time.sleep(seconds)
    return [(c.frame_updates[SEGMENT] - s) / seconds for c, s in zip(clients, start, strict=True)]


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
            f"frame: bone poses of the {verts}-vertex tube queued (process_time)",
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
        n0 = client.frame_updates[SEGMENT]
        time.sleep(seconds)
        wall = time.perf_counter() - t0
        achieved = (replay.position_s - pos0) / wall
        process = time.process_time() - c0
        frames1, cpu1 = session.animation_stats()
        rate = (client.frame_updates[SEGMENT] - n0) / wall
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
            n0 = client.frame_updates[SEGMENT]
            time.sleep(seconds)
            wall = time.perf_counter() - t0
            achieved = (synthetic.player.position_s - pos0) / wall
            rate = (client.frame_updates[SEGMENT] - n0) / wall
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


def bench_bandwidth(app: ExplorerApp, seconds: float = 5.0) -> None:
    """One animating client: updates/s and server bytes/s at the socket; then what a
    settings change sends."""
    with SocketMeter() as meter:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            session.plots.wait_idle(60.0)
            time.sleep(1.0)
            b0, n0, t0 = meter.of(client), client.frame_updates[SEGMENT], time.perf_counter()
            time.sleep(seconds)
            wall = time.perf_counter() - t0
            rate = (client.frame_updates[SEGMENT] - n0) / wall
            sent = (meter.of(client) - b0) / wall
            report("1 client animating: updates/s received", f"{rate:.1f}", "≥ 30", rate >= 30)
            report(
                "1 client animating: server sends at the socket",
                f"{sent / 1e3:.1f} kB/s ({sent / max(rate, 1e-9):.0f} B/frame)",
                "≤ 100 kB/s",
                sent <= 100e3,
            )
            n = session.scene.mesh.n_segments
            for label, handle, value in (
                ("depth", session.controls.depth, 0.55),
                ("mode shape", session.controls.shape_mode, "2"),
                ("amplitude", session.controls.amplitude, 5.0),
                ("length (tube rebuilt)", session.controls.length, 2.0),
            ):
                geometry0, bytes0 = dict(client.geometry), client.geometry_bytes
                handle.value = value
                session.plots.wait_idle(60.0)
                time.sleep(0.5)
                sends = [
                    client.geometry[f"/auger/tube/s{i:02d}"]
                    - geometry0.get(f"/auger/tube/s{i:02d}", 0)
                    for i in range(n)
                ]
                kb = (client.geometry_bytes - bytes0) / 1e3
                report(
                    f"settings change ({label}): tube geometry sends per segment (kB)",
                    f"{max(sends)} ({kb:.0f} kB)",
                    "≤ 1",
                    max(sends) <= 1,
                )
        finally:
            client.close()


def _clients_process(port: int, n: int, seconds: float) -> None:
    """The classroom's clients (child process): ``n`` websockets in one event loop, each
    decoding every window; after a line on stdin, count the tube's updates for ``seconds``
    and print one JSON line (per-client updates/s and bytes/s received)."""
    import msgspec
    import viser
    import websockets
    import zstandard

    if hasattr(os, "sched_setaffinity"):  # off the server's core (inherited via _pin)
        cores = set(range(os.cpu_count() or 1))
        if len(cores) > 1:
            os.sched_setaffinity(0, cores - {min(os.sched_getaffinity(0))})

    counts = [0] * n
    received = [0] * n

    async def one(i: int, stop: asyncio.Event) -> None:
        zstd = zstandard.ZstdDecompressor()
        async with websockets.connect(
            f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None
        ) as ws:
            await ws.send(msgspec.msgpack.encode(CAMERA))
            while not stop.is_set():
                try:
                    data = await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    continue
                received[i] += len(data)
                size, comp = (
                    int.from_bytes(data[:8], "little"),
                    int.from_bytes(data[8:16], "little"),
                )
                inner = zstd.decompress(data[16 : 16 + comp], max_output_size=size)
                for msg in msgspec.msgpack.decode(inner)["messages"]:
                    if msg["type"] == "SetBonePositionMessage" and msg["name"] == SEGMENT:
                        counts[i] += 1

    async def main() -> None:
        stop = asyncio.Event()
        tasks = [asyncio.ensure_future(one(i, stop)) for i in range(n)]
        loop = asyncio.get_running_loop()
        print("connected", flush=True)
        await loop.run_in_executor(None, sys.stdin.readline)
        c0, r0, t0 = list(counts), list(received), time.perf_counter()
        await asyncio.sleep(seconds)
        wall = time.perf_counter() - t0
        rates = [(a - b) / wall for a, b in zip(counts, c0, strict=True)]
        rx = [(a - b) / wall for a, b in zip(received, r0, strict=True)]
        print(json.dumps({"rates": rates, "received": rx, "wall": wall}), flush=True)
        stop.set()
        await asyncio.gather(*tasks, return_exceptions=True)

    asyncio.run(main())


def bench_classroom(n: int = 30, seconds: float = 8.0) -> None:
    """``n`` animating clients (another process), each its own session: updates/s each, bytes
    per second each at the server's socket, the server's CPU per frame per client."""
    with SocketMeter() as meter, ExplorerApp(port=0) as app:
        child = subprocess.Popen(
            [sys.executable, __file__, "--clients-process", str(app.port), str(n), str(seconds)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert child.stdin is not None and child.stdout is not None
        try:
            assert child.stdout.readline().strip() == "connected"
            sessions = app.wait_for_sessions(n, timeout=120.0)
            for s in sessions:
                s.plots.wait_idle(300.0)
            time.sleep(2.0)
            before = [s.animation_stats() for s in sessions]
            b0 = sum(meter.bytes.values())
            child.stdin.write("go\n")
            child.stdin.flush()
            t0, p0 = time.perf_counter(), time.process_time()
            result = json.loads(child.stdout.readline())
            elapsed, process = time.perf_counter() - t0, time.process_time() - p0
            sent = sum(meter.bytes.values()) - b0
            after = [s.animation_stats() for s in sessions]
        finally:
            child.wait(30.0)
        frames = sum(a[0] - b[0] for a, b in zip(after, before, strict=True))
        rates, rx = result["rates"], result["received"]
        per_client_bytes = sent / elapsed / n
        report(
            f"{n} clients: updates/s received, min / mean",
            f"{min(rates):.1f} / {statistics.mean(rates):.1f}",
            "≥ 25",
            min(rates) >= 25,
        )
        report(
            f"{n} clients: server sends per client at the socket (received)",
            f"{per_client_bytes / 1e3:.1f} kB/s ({statistics.mean(rx) / 1e3:.1f} kB/s)",
            "",
            True,
        )
        per_frame = process / max(frames, 1)
        report(
            f"{n} clients: server process CPU per frame per client (all threads)",
            f"{per_frame * 1e3:.3f} ms ({frames / elapsed:.0f} frames/s)",
            "≤ 0.5 ms",
            per_frame <= 0.5e-3,
        )
        report(
            f"{n} clients: server process CPU, share of one core",
            f"{100 * process / elapsed:.0f} %",
            "",
            True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--classroom-only", action="store_true")
    parser.add_argument("--clients", type=int, default=30)
    parser.add_argument("--replay-only", action="store_true")
    parser.add_argument("--no-live", action="store_true")
    parser.add_argument("--clients-process", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.clients_process:
        port, n, seconds = args.clients_process
        _clients_process(int(port), int(n), float(seconds))
        return
    print(f"machine: {_pin.machine()}, load average {os.getloadavg()[0]:.1f}")
    if args.replay_only:
        explorer_replay.run(report, live=not args.no_live)
    else:
        with ExplorerApp(port=0) as app:
            bench_bandwidth(app)
        if not args.classroom_only:
            with ExplorerApp(port=0) as app:
                bench_single(app)
            bench_replay()
            bench_synthetic()
            explorer_replay.run(report, live=not args.no_live)
        bench_classroom(args.clients)
    width = max(len(r[0]) for r in rows)
    print(f"\n{'measure':{width}s}  {'value':>30s}  {'budget':>10s}  ok")
    for name, value, budget, ok in rows:
        print(f"{name:{width}s}  {value:>30s}  {budget:>10s}  {'yes' if ok else 'NO'}")
    print(f"load average after: {os.getloadavg()[0]:.1f} (2 cores, shared)")


if __name__ == "__main__":
    main()
