"""Replay's *Time (s)* slider and the status (:mod:`augerviz.explorer.replay`): a time the user
types is the time the player seeks to, whatever the status writes meanwhile."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

viser = pytest.importorskip("viser")

from augerviz.explorer.app import ExplorerApp  # noqa: E402
from augerviz.explorer.replay import REPLAY_LABELS as R  # noqa: E402
from helpers.explorer_client import (  # noqa: E402
    JAM,
    RECORDINGS,
    HeadlessClient,
    replay_tab,
    wait_for,
)


def test_a_status_written_between_the_typed_time_and_its_handler_keeps_the_time() -> None:
    with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
        client = HeadlessClient(app.port)
        try:
            _session, replay = replay_tab(app, client)
            client.set_value(R["recording"], JAM)
            wait_for(lambda: replay.label == JAM and replay.player is not None)
            player = replay.player
            assert player is not None
            wait_for(lambda: player.state == "opened")
            assert player.position_s == 0.0
            # viser sets the slider to the typed value, then runs the handler on its pool;
            # a status written by another thread in between must leave the value alone.
            replay.gui["time"].value = 170.0
            replay._show_status()
            assert float(replay.gui["time"].value) == 170.0
            replay._on_time(SimpleNamespace(client=object()))
            wait_for(lambda: player.position_s == 170.0 and player.state == "ready")
            fused = replay.feed.latest.get("fused") if replay.feed is not None else None
            assert fused is not None and fused.time_s >= 166.0
            # Once the player has moved there, the slider follows it again.
            replay._show_status()
            assert float(replay.gui["time"].value) == 170.0
        finally:
            client.close()
