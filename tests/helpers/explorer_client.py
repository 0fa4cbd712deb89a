"""A headless viser client and the waits the explorer tests share (no browser).

:class:`HeadlessClient` is a minimal viser websocket client (the wire format of viser 1.x:
zstd-compressed msgpack windows with trailing binary buffers) that announces a camera, as a
browser does, and can move sliders like a user; :class:`SocketMeter` counts the bytes the server
writes to each client; :func:`wait_for` waits on a state.
"""

from __future__ import annotations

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

from augerviz.explorer.colours import NEUTRAL_GREY

viser = pytest.importorskip("viser")

#: The longest any test waits for a state before it fails: far above the normal wait (a
#: loaded machine runs the server many times slower); a ceiling against a hang, never a
#: measurement.
WAIT_CEILING_S = 120.0

CAMERA = {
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


#: Scene node properties that are geometry (arrays of the vertex count).
GEOMETRY_PROPS = frozenset({"vertices", "faces", "skin_weights", "skin_indices"})
#: Messages that create a mesh node (geometry included).
MESH_MESSAGES = frozenset({"MeshMessage", "SkinnedMeshMessage"})
TUBE_SEGMENT = "/auger/tube/s00"


class HeadlessClient:
    """A viser websocket client in a background thread: records the GUI elements it is
    sent (label → uuid), the notifications it is shown (title, body), and counts per scene
    node the animation updates (vertex arrays or bone poses: ``frame_updates``) and the
    geometry sent (mesh creations and geometry property updates: ``geometry``, with the
    bytes of the windows that carried it in ``geometry_bytes``), and the markdown texts as
    the page shows them (``markdown``, by uuid). It can move sliders, click buttons and
    upload files."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.gui: dict[str, str] = {}
        self.notifications: list[tuple[str, str]] = []
        self.markdown: dict[str, str] = {}
        self.vertex_updates: Counter[str] = Counter()
        self.bone_updates: Counter[str] = Counter()
        self.frame_updates: Counter[str] = Counter()
        self.geometry: Counter[str] = Counter()
        self.geometry_bytes = 0
        self.update_times: list[float] = []
        self.bytes = 0
        self.local_port = 0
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
            self.local_port = int(ws.local_address[1])
            await ws.send(msgspec.msgpack.encode(CAMERA))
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
            carried_geometry = False
            for msg in msgspec.msgpack.decode(inner)["messages"]:
                kind = msg["type"]
                frame = False
                if kind == "SceneNodeUpdateMessage":
                    if "vertices" in msg["updates"]:
                        self.vertex_updates[msg["name"]] += 1
                        frame = True
                    if GEOMETRY_PROPS & msg["updates"].keys():
                        self.geometry[msg["name"]] += 1
                        carried_geometry = True
                elif kind in MESH_MESSAGES:
                    self.geometry[msg["name"]] += 1
                    carried_geometry = True
                elif kind == "SetBonePositionMessage":
                    self.bone_updates[msg["name"]] += 1
                    frame = True
                elif kind == "GuiMarkdownMessage":
                    self.markdown[msg["uuid"]] = str(msg["props"].get("_markdown", ""))
                elif kind == "GuiUpdateMessage" and "_markdown" in msg["updates"]:
                    if msg["uuid"] in self.markdown:
                        self.markdown[msg["uuid"]] = str(msg["updates"]["_markdown"])
                elif kind.startswith("Gui") and "label" in msg.get("props", {}):
                    self.gui[msg["props"]["label"]] = msg["uuid"]
                elif kind == "NotificationShowMessage":
                    self.notifications.append((msg["props"]["title"], msg["props"]["body"]))
                if frame:
                    self.frame_updates[msg["name"]] += 1
                    if msg["name"] == TUBE_SEGMENT:
                        self.update_times.append(now)
            if carried_geometry:
                self.geometry_bytes += len(data)

    def wait_for_gui(self, label: str, timeout: float = WAIT_CEILING_S) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if label in self.gui:
                return self.gui[label]
            time.sleep(0.02)
        raise TimeoutError(f"no GUI element {label!r}")

    def wait_for_text(self, text: str, timeout: float = WAIT_CEILING_S) -> str:
        """Wait until a markdown element of the page shows ``text``; returns its content."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for content in list(self.markdown.values()):
                if text in content:
                    return content
            time.sleep(0.02)
        raise TimeoutError(f"no markdown shows {text!r}")

    def _send(self, message: dict[str, Any]) -> None:
        asyncio.run_coroutine_threadsafe(
            self._ws.send(msgspec.msgpack.encode(message)), self._loop
        ).result(5.0)

    def set_value(self, label: str, value: float | str | bool) -> None:
        """Send a user edit of a GUI element, as the browser does."""
        uuid = self.wait_for_gui(label)
        self._send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})

    def click(self, label: str) -> None:
        """Click a button, as the browser does."""
        self.set_value(label, True)

    def upload(
        self, label: str, name: str, content: bytes, declared_size: int | None = None
    ) -> None:
        """Upload a file through an upload button, in 512 kB parts as the browser does
        (``declared_size``: announce a file of that size and send only ``content``)."""
        uuid = self.wait_for_gui(label)
        transfer = f"t{time.monotonic_ns()}"
        part = 512 * 1024
        parts = [content[i : i + part] for i in range(0, len(content), part)]
        size = len(content) if declared_size is None else declared_size
        self._send(
            {
                "type": "FileTransferStartUpload",
                "source_component_uuid": uuid,
                "transfer_uuid": transfer,
                "filename": name,
                "mime_type": "",
                "part_count": -(-size // part),
                "size_bytes": size,
            }
        )
        for i, chunk in enumerate(parts):
            self._send(
                {
                    "type": "FileTransferPart",
                    "source_component_uuid": uuid,
                    "transfer_uuid": transfer,
                    "part_index": i,
                    "content": chunk,
                }
            )

    def wait_for_notification(self, text: str, timeout: float = WAIT_CEILING_S) -> tuple[str, str]:
        """The first notification whose title or body contains ``text``."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for note in list(self.notifications):
                if text in note[0] or text in note[1]:
                    return note
            time.sleep(0.02)
        raise AssertionError(f"no notification with {text!r}; got {self.notifications}")

    def close(self) -> None:
        self._loop.call_soon_threadsafe(self._closed.set)
        self._thread.join(5.0)


class _MeteredTransport:
    """A transport that counts what is written through it (everything else forwarded)."""

    def __init__(self, transport: Any, meter: SocketMeter, key: int) -> None:
        self._transport, self._meter, self._key = transport, meter, key

    def write(self, data: bytes) -> None:
        self._meter.add(self._key, len(data))
        self._transport.write(data)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._transport, name)


class SocketMeter:
    """Bytes the server writes to each websocket, counted at the TCP transport (frames with
    their headers), by the client's port (``HeadlessClient.local_port``). A context manager:
    it wraps the transport of every server connection that sends while it is active."""

    def __init__(self) -> None:
        self.bytes: Counter[int] = Counter()
        self._lock = threading.Lock()
        self._original: Any = None

    def add(self, key: int, n: int) -> None:
        with self._lock:
            self.bytes[key] += n

    def of(self, client: HeadlessClient) -> int:
        with self._lock:
            return self.bytes[client.local_port]

    def __enter__(self) -> SocketMeter:
        from websockets.asyncio.server import ServerConnection

        original = self._original = ServerConnection.send_data
        meter = self

        def send_data(connection: Any) -> None:
            transport = connection.transport
            if not isinstance(transport, _MeteredTransport):
                port = int(connection.remote_address[1])
                connection.transport = _MeteredTransport(transport, meter, port)
            original(connection)

        ServerConnection.send_data = send_data  # type: ignore[method-assign]
        return self

    def __exit__(self, *exc: object) -> None:
        from websockets.asyncio.server import ServerConnection

        ServerConnection.send_data = self._original  # type: ignore[method-assign]


def wait_for(predicate: Any, timeout: float = WAIT_CEILING_S) -> None:
    """Wait until ``predicate()`` holds (polled every 20 ms); ``timeout``: the ceiling."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
JAM = "devon2006_jam.h5"


def grey_or_not(session: Any) -> bool:
    return bool((session.scene.segment_colours != np.asarray(NEUTRAL_GREY)).any())


def replay_tab(app: Any, client: HeadlessClient) -> tuple[Any, Any]:
    """Switch ``client``'s tab to Replay, as a user does; its session and Replay driver once
    no chosen recording is still being opened."""
    from augerviz.explorer.app import LABELS
    from augerviz.explorer.replay import ReplayDriver

    (session,) = app.wait_for_sessions(1)
    client.set_value(LABELS["mode"], "Replay")
    wait_for(lambda: isinstance(session.driver, ReplayDriver))
    replay = session.driver
    assert isinstance(replay, ReplayDriver)
    assert replay.wait_opened()
    return session, replay
