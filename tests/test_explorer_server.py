"""Server-level tests of the explorer (no browser): sessions, readout, colours, CLI.

Clients are :class:`HeadlessClient` s, minimal viser websocket clients (the wire format of
viser 1.x: zstd-compressed msgpack windows with trailing binary buffers) that announce a
camera, as a browser does, and can move sliders like a user.
"""

from __future__ import annotations

import argparse
import asyncio
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pytest
import zstandard

viser = pytest.importorskip("viser")

from augerviz.colours import FAULT_COLOURS, NEUTRAL_GREY, segment_colours  # noqa: E402
from augerviz.errors import InputError  # noqa: E402
from augerviz.explorer import (  # noqa: E402
    LABELS,
    ExplorerApp,
    format_frequency_line,
    parse_readout,
)
from augerviz.faults import Condition, DrillState, natural_frequencies_hz  # noqa: E402

_CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [-1.2, -1.6, 1.0],
    "fov": 1.0,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": [0.0, 0.0, 0.0],
    "up_direction": [0.0, 0.0, 1.0],
}


class HeadlessClient:
    """A viser websocket client in a background thread: records the GUI elements it is
    sent (label → uuid) and counts vertex updates per scene node."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.gui: dict[str, str] = {}
        self.vertex_updates: Counter[str] = Counter()
        self.update_times: list[float] = []
        self.bytes = 0
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._closed = asyncio.Event()
        self._ws: Any = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        if not self._ready.wait(10.0):
            raise TimeoutError("headless client did not connect")

    def _run(self) -> None:
        self._loop.run_until_complete(self._main())

    async def _main(self) -> None:
        import websockets

        async with websockets.connect(
            f"ws://127.0.0.1:{self.port}",
            subprotocols=[f"viser-v{viser.__version__}"],
            max_size=None,
        ) as ws:
            self._ws = ws
            await ws.send(msgspec.msgpack.encode(_CAMERA))
            self._ready.set()
            receiver = asyncio.ensure_future(self._receive(ws))
            await self._closed.wait()
            receiver.cancel()

    async def _receive(self, ws: Any) -> None:
        zstd = zstandard.ZstdDecompressor()
        while True:
            data = await ws.recv()
            self.bytes += len(data)
            n_inner = int.from_bytes(data[:8], "little")
            n_comp = int.from_bytes(data[8:16], "little")
            inner = zstd.decompress(data[16 : 16 + n_comp], max_output_size=n_inner)
            now = time.perf_counter()
            for msg in msgspec.msgpack.decode(inner)["messages"]:
                kind = msg["type"]
                if kind == "SceneNodeUpdateMessage" and "vertices" in msg["updates"]:
                    self.vertex_updates[msg["name"]] += 1
                    if msg["name"].endswith("s00"):
                        self.update_times.append(now)
                elif kind.startswith("Gui") and "label" in msg.get("props", {}):
                    self.gui[msg["props"]["label"]] = msg["uuid"]

    def wait_for_gui(self, label: str, timeout: float = 10.0) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if label in self.gui:
                return self.gui[label]
            time.sleep(0.02)
        raise TimeoutError(f"no GUI element {label!r}")

    def set_value(self, label: str, value: float | str | bool) -> None:
        """Send a user edit of a GUI element, as the browser does."""
        uuid = self.wait_for_gui(label)
        message = {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}
        asyncio.run_coroutine_threadsafe(
            self._ws.send(msgspec.msgpack.encode(message)), self._loop
        ).result(5.0)

    def close(self) -> None:
        self._loop.call_soon_threadsafe(self._closed.set)
        self._thread.join(5.0)


def _wait(predicate: Any, timeout: float = 10.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


@pytest.fixture
def app():
    explorer = ExplorerApp(port=0).start()
    yield explorer
    explorer.stop()


def _f1(session: Any) -> float:
    return parse_readout(session.readout_text)[1][0]


def test_readout_format() -> None:
    assert format_frequency_line(1, 66.5893, 66.5893) == "f1 = 66.59 Hz (+0.00 Hz, +0.0 %)"
    assert format_frequency_line(2, 100.0, 110.0) == "f2 = 100.00 Hz (-10.00 Hz, -9.1 %)"
    assert format_frequency_line(1, 66.589, 66.592) == "f1 = 66.59 Hz (+0.00 Hz, +0.0 %)"
    assert parse_readout("x f3 = 1.50 Hz (+0.25 Hz, +20.0 %) y") == {3: (1.5, 0.25, 20.0)}


def test_session_readout_matches_the_model(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        expected = natural_frequencies_hz(DrillState(1.0, 0.3), n_modes=3)
        lines = parse_readout(session.readout_text)
        assert sorted(lines) == [1, 2, 3]
        for n in (1, 2, 3):
            assert lines[n][0] == pytest.approx(expected[n - 1], abs=0.005)
            assert lines[n][1:] == (0.0, 0.0)
        # A user edit from the websocket recomputes with the library.
        client.set_value(LABELS["depth"], 0.5)
        target = natural_frequencies_hz(DrillState(1.0, 0.5))[0]
        _wait(lambda: abs(_f1(session) - target) < 0.005)
        # Jamming from the jam sliders: the dropdown follows, Δ is against nominal.
        client.set_value(LABELS["jam_strength"], 0.6)
        _wait(lambda: session.controls.condition.value == "jamming")
        _wait(lambda: session.view.settings.jam_strength == 0.6)
        jam = natural_frequencies_hz(DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.85))
        f, d, _ = parse_readout(session.readout_text)[1]
        assert f == pytest.approx(jam[0], abs=0.005)
        assert d == pytest.approx(jam[0] - target, abs=0.006)
    finally:
        client.close()


def test_two_sessions_keep_separate_state(app: ExplorerApp) -> None:
    a, b = HeadlessClient(app.port), HeadlessClient(app.port)
    try:
        sa, sb = app.wait_for_sessions(2)
        f1_b = _f1(sb)
        depth_label = LABELS["depth"]
        # Each client got its own slider (different uuids), not a shared one.
        assert a.wait_for_gui(depth_label) != b.wait_for_gui(depth_label)
        session_a = next(s for s in (sa, sb) if s.controls.depth._impl.uuid == a.gui[depth_label])
        session_b = sb if session_a is sa else sa
        a.set_value(depth_label, 0.6)
        target = natural_frequencies_hz(DrillState(1.0, 0.6))[0]
        _wait(lambda: abs(_f1(session_a) - target) < 0.005)
        assert session_a.controls.depth.value == pytest.approx(0.6)
        assert session_b.controls.depth.value == pytest.approx(0.3)
        assert _f1(session_b) == f1_b
        # Both keep animating on their own.
        time.sleep(0.5)
        assert a.vertex_updates["/auger/tube/s00"] > 5
        assert b.vertex_updates["/auger/tube/s00"] > 5
    finally:
        a.close()
        b.close()


def test_segment_colours_follow_injected_probabilities(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        grey = np.asarray(NEUTRAL_GREY)
        assert (session.scene.segment_colours == grey).all()  # nominal: all grey
        colours = app.set_fault_colours(session.client_id, {"jamming": 0.9}, location_m=0.9)
        assert (session.scene.segment_colours == colours).all()
        z = session.scene.segment_centres_m
        near, far = int(np.argmin(np.abs(z - 0.9))), int(np.argmin(np.abs(z - 0.1)))
        red = np.asarray(FAULT_COLOURS["jamming"])
        assert np.abs(colours[near].astype(int) - red).sum() < np.abs(grey - red).sum() / 2
        assert (colours[far] == grey).all()
        expected = segment_colours(z, {"bit_inclusion": 1.0}, length_m=1.0, depth_m=0.3)
        got = app.set_fault_colours(session, {"bit_inclusion": 1.0})
        assert (got == expected).all()
        assert (session.scene.segment_colours[-1] != grey).any()
        with pytest.raises(InputError):
            app.set_fault_colours(session, {"wobbling": 0.5})
        # The handles carry the colours the browser is sent.
        handles = session.scene._tube_handles
        assert tuple(handles[-1].color) == tuple(int(c) for c in expected[-1])
    finally:
        client.close()


def test_length_change_rebuilds_the_tube_and_clamps_depth(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        session.controls.length.value = 2.0
        session.controls.depth.value = 1.5
        assert session.scene.mesh.length_m == 2.0
        assert session.controls.jam_location.min == pytest.approx(0.5)
        session.controls.length.value = 1.0  # depth 1.5 > L: clamped to the auger
        assert session.controls.depth.value == pytest.approx(1.0)
        assert session.view.state.depth_m == pytest.approx(1.0)
        assert session.error is None
        time.sleep(0.2)
        assert client.vertex_updates["/auger/tube/s00"] > 0
    finally:
        client.close()


def test_plots_are_filled_from_the_library(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        assert session.plots.wait_idle(20.0)
        assert not session.plots._worker.errors
        data = session.plots.depth_plot.data
        depth, f1 = data[0], data[1]
        i = int(np.argmin(np.abs(depth - 0.3)))
        assert f1[i] == pytest.approx(natural_frequencies_hz(DrillState(1.0, 0.3))[0])
        assert np.isfinite(data[3]).sum() == 4  # Table 1: four rows for the 1 m auger
        jam = session.plots.jam_plots[0].data
        assert jam[1][0] == pytest.approx(1.0)  # strength 0 is nominal
        assert np.all(np.isfinite(np.concatenate(jam[1:])))
    finally:
        client.close()


def test_cli_serve_registers_and_validates(tmp_path: Path) -> None:
    from augerviz.cli import explorer as cli

    parser = argparse.ArgumentParser()
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve", "--port", "0", "--recording", str(tmp_path / "none.h5")])
    assert args.host == "127.0.0.1"
    with pytest.raises(InputError, match="no such file"):
        args.handler(args)


def test_cli_serve_prints_the_url_and_exits_0_on_ctrl_c() -> None:
    import signal
    import subprocess
    import sys

    code = "import augerviz.cli as c; raise SystemExit(c.main(['serve', '--port', '0']))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        lines = []
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            line = proc.stdout.readline()
            lines.append(line)
            if "augerviz explorer: http://127.0.0.1:" in line or not line:
                break
        assert any("augerviz explorer: http://127.0.0.1:" in x for x in lines), lines
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30.0) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
