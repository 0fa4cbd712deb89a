"""The mode animation over the wire: the tube's geometry goes once, a frame is a bone pose.

Server level, with headless clients (tests/test_explorer_server.py) and the server's
websocket writes counted at the transport (:class:`SocketMeter`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("viser")

from augerviz.explorer.app import ExplorerApp
from augerviz.explorer.mesh import deform
from augerviz.explorer.skinning import linear_blend_skinning
from augerviz.models.modes import mode_set
from helpers.explorer_client import (
    TUBE_SEGMENT,
    WAIT_CEILING_S,
    HeadlessClient,
    SocketMeter,
    wait_for,
)

#: One animating browser: ≤ 100 kB/s at ≥ 30 updates/s, i.e. ≤ 3.3 kB a frame.
BYTES_PER_FRAME_BUDGET = 100_000 / 30


@pytest.fixture
def app():
    explorer = ExplorerApp(port=0).start()
    yield explorer
    explorer.stop()


def _settle(session, client: HeadlessClient) -> None:
    """Everything the server sent so far has arrived: its work is done, and the client has
    received tube frames queued after it (a client's messages arrive in order)."""
    session.plots.wait_idle(WAIT_CEILING_S)
    frames = client.frame_updates[TUBE_SEGMENT]
    wait_for(lambda: client.frame_updates[TUBE_SEGMENT] >= frames + 3)


def test_animating_costs_a_bone_pose_a_frame_under_the_byte_budget(app: ExplorerApp) -> None:
    with SocketMeter() as meter:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            wait_for(lambda: client.frame_updates[TUBE_SEGMENT] > 0)
            _settle(session, client)
            bytes0, frames0 = meter.of(client), client.frame_updates[TUBE_SEGMENT]
            geometry0 = sum(client.geometry.values())
            wait_for(lambda: client.frame_updates[TUBE_SEGMENT] >= frames0 + 40)
            sent, frames = meter.of(client) - bytes0, client.frame_updates[TUBE_SEGMENT] - frames0
            assert sent / frames <= BYTES_PER_FRAME_BUDGET, sent / frames
            assert sum(client.geometry.values()) == geometry0  # no geometry while animating
            assert client.vertex_updates[TUBE_SEGMENT] == 0  # no vertex arrays at all
            # Every segment moves with the same frame (one bone pose each).
            segments = [n for n in client.bone_updates if n.startswith("/auger/tube/s")]
            assert len(segments) == session.scene.mesh.n_segments
        finally:
            client.close()


def _geometry_after(client: HeadlessClient, session, change) -> dict[str, int]:
    before = dict(client.geometry)
    version = session.model_version
    change()
    wait_for(lambda: session.model_version > version)
    _settle(session, client)
    return {k: v - before.get(k, 0) for k, v in client.geometry.items() if v != before.get(k, 0)}


def test_a_settings_change_sends_the_geometry_at_most_once(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        wait_for(lambda: client.frame_updates[TUBE_SEGMENT] > 0)
        _settle(session, client)
        n = session.scene.mesh.n_segments
        tube = {f"/auger/tube/s{i:02d}" for i in range(n)}
        c = session.controls
        # A new mode shape: the skin weights of every segment, once.
        sent = _geometry_after(client, session, lambda: setattr(c.depth, "value", 0.6))
        assert {k: v for k, v in sent.items() if k in tube} == dict.fromkeys(tube, 1)
        sent = _geometry_after(client, session, lambda: setattr(c.shape_mode, "value", "2"))
        assert {k: v for k, v in sent.items() if k in tube} == dict.fromkeys(tube, 1)
        # Drawing settings move no geometry.
        for handle, value in ((c.amplitude, 6.0), (c.speed, 1.0), (c.rpm, 30.0)):
            sent = _geometry_after(
                client, session, lambda h=handle, v=value: setattr(h, "value", v)
            )
            assert not tube & sent.keys(), sent
        # A new length: the tube is rebuilt and sent once, its weights included.
        sent = _geometry_after(client, session, lambda: setattr(c.length, "value", 2.0))
        assert {k: v for k, v in sent.items() if k in tube} == dict.fromkeys(tube, 1)
        assert session.scene.geometry_sends == 4  # start, depth, mode, length
    finally:
        client.close()


def test_what_the_browser_is_sent_skins_to_the_exact_mode_shape(app: ExplorerApp) -> None:
    """From the handles' state (exactly what went over the wire): vertices, influences, bind
    and current bone poses, the spin frame; skinned as three.js does; against the exact
    mode shape at every vertex, within 1 % of the amplitude."""
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        c = session.controls
        session.animator.stop()  # only the frames drawn here
        for depth, mode in ((0.7, "3"), (0.2, "1")):
            c.depth.value, c.shape_mode.value = depth, mode
            scene = session.scene
            mesh = scene.mesh
            view = session.view
            exact_modes = mode_set(
                view.state, view.condition, 3, z_m=np.clip(mesh.z_of_vertex, 0, mesh.length_m)
            )
            exact = exact_modes.normalised[int(mode) - 1]
            amplitude = 0.08
            for phase, angle in ((0.3, 0.0), (math.pi / 2, 1.1), (4.0, 2.5)):
                a = amplitude * math.sin(phase)
                scene.render_frame(a, angle)
                spin = scene._spin.wxyz
                for i, handle in enumerate(scene._tube_handles):
                    sl = mesh.segment_slice(i)
                    drawn = linear_blend_skinning(
                        handle.vertices,
                        handle.skin_indices,
                        handle.skin_weights,
                        bind_wxyzs=handle.bone_wxyzs,
                        bind_positions=handle.bone_positions,
                        bone_wxyzs=[b.wxyz for b in handle.bones],
                        bone_positions=[b.position for b in handle.bones],
                        frame_wxyz=spin,
                        frame_position=scene._spin.position,
                    )
                    truth = deform(
                        mesh.rest_vertices[sl], mesh.z_of_vertex[sl], a * exact[sl], angle_rad=angle
                    )
                    error = np.abs(drawn[:, :2] - truth[:, :2]).max()
                    assert error <= 0.01 * amplitude, (depth, mode, phase, i, error / amplitude)
    finally:
        client.close()


def test_fault_colours_reach_the_skinned_segments(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        wait_for(lambda: len(session.scene._tube_handles) > 0)
        colours = app.set_fault_colours(session, {"jamming": 0.9}, location_m=0.9)
        for handle, rgb in zip(session.scene._tube_handles, colours, strict=True):
            assert tuple(handle.color) == tuple(int(v) for v in rgb)
        # Rebuilt at a new length, the segments keep a colour per segment.
        session.controls.length.value = 2.0
        handles = session.scene._tube_handles
        assert len(handles) == len(session.scene.segment_colours)
        assert "jamming" in session.controls.legend.content
    finally:
        client.close()


def test_a_busy_session_animates_at_the_busy_rate() -> None:
    """While the session computes what the page waits for (``busy()``), frames come at
    :data:`BUSY_FRAME_RATE_HZ` at most, a slow frame included (a late frame is not made up
    by an early one); at the full rate again once it is done."""
    import threading
    import time

    from augerviz.explorer.animation import BUSY_FRAME_RATE_HZ, Animator
    from augerviz.explorer.settings import Settings

    times: list[float] = []
    drawn = threading.Event()
    busy = threading.Event()
    busy.set()

    class Scene:
        def render_frame(self, displacement_m: float, angle_rad: float) -> None:
            times.append(time.perf_counter())
            if len(times) == 3:  # one slow frame (a loaded machine): no early one after it
                time.sleep(1.5 / BUSY_FRAME_RATE_HZ)
            if len(times) >= 6:
                drawn.set()

    animator = Animator(Scene(), Settings, lambda _dt: None, 200.0, busy=busy.is_set)
    try:
        assert drawn.wait(WAIT_CEILING_S)
        busy.clear()
        wait_for(lambda: len(times) >= 60)
    finally:
        animator.stop()
    # A loaded machine only lengthens the gaps: the shortest busy one bounds the rate.
    gaps = np.diff(times[:6])
    assert gaps.min() >= 0.9 / BUSY_FRAME_RATE_HZ, gaps
