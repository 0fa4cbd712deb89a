"""Choosing a recording in Replay (:mod:`augerviz.explorer.recordings`): the GUI handler
returns at once, the page says the recording is being opened, the newest choice wins."""

from __future__ import annotations

import threading
from types import SimpleNamespace
from typing import Any

import pytest

viser = pytest.importorskip("viser")

from augerviz.explorer.app import ExplorerApp  # noqa: E402
from augerviz.explorer.replay import REPLAY_LABELS as R  # noqa: E402
from augerviz.explorer.replay import ReplayDriver  # noqa: E402
from helpers.explorer_client import (  # noqa: E402
    JAM,
    RECORDINGS,
    HeadlessClient,
    replay_tab,
    wait_for,
)

OTHER = "jpl2007_blind.h5"


def _gated(replay: ReplayDriver) -> tuple[threading.Event, list[str]]:
    """Make the driver's opening wait on an Event (a slow open, under the test's control);
    returns the Event and the labels whose opening has started."""
    gate, started = threading.Event(), []
    select = replay.select

    def slow_select(label: str) -> bool:
        started.append(label)
        assert gate.wait(60.0), "the test never opened the gate"
        return select(label)

    replay.select = slow_select  # type: ignore[method-assign]
    return gate, started


def _replay(app: ExplorerApp, client: HeadlessClient) -> tuple[Any, ReplayDriver]:
    session, replay = replay_tab(app, client)
    return session, replay


def test_the_choice_handler_returns_while_the_recording_opens() -> None:
    with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
        client = HeadlessClient(app.port)
        try:
            _session, replay = _replay(app, client)
            before = replay.label
            target = OTHER if before != OTHER else JAM
            gate, started = _gated(replay)
            replay.gui["recording"].value = target
            # The handler itself, as viser calls it for a user's choice: it returns while
            # the opening is still blocked.
            replay._on_choice(SimpleNamespace(client=object()))
            wait_for(lambda: started == [target])
            assert not gate.is_set()
            assert replay.label == before  # nothing opened yet
            status = str(replay.gui["status"].content)
            assert "Still working" in status and target in status
            assert replay.opening == target
            replay.play(speed=20.0)  # Play pressed while it opens: it plays once open
            gate.set()
            assert replay.wait_opened()
            assert replay.label == target and replay.opening is None
            assert replay.player is not None and replay.player.playing
            assert replay.player.speed == 20.0
            assert not [n for n in client.notifications if n[0] == "Nothing to play"]
            wait_for(lambda: str(replay.gui["status"].content).startswith(f"**{target}**"))
        finally:
            client.close()


def test_two_quick_choices_end_on_the_second() -> None:
    with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
        client = HeadlessClient(app.port)
        try:
            _session, replay = _replay(app, client)
            first, second = (
                ("fault_tour.h5", OTHER) if replay.label != OTHER else (JAM, "fault_tour.h5")
            )
            gate, started = _gated(replay)
            client.set_value(R["recording"], first)
            wait_for(lambda: started == [first])  # the first is being opened (held)
            client.set_value(R["recording"], second)
            wait_for(lambda: replay.opening == second)
            wait_for(lambda: second in str(replay.gui["status"].content))
            gate.set()
            assert replay.wait_opened()
            wait_for(lambda: replay.label == second and replay.opening is None)
            assert replay.source is not None and replay.source.path.name == second
            assert replay.gui["recording"].value == second
            # The first one's player, stopped on the way, writes nothing afterwards: the
            # status is the second's once its player has opened.
            wait_for(lambda: replay.player is not None and replay.player.state != "")
            assert str(replay.gui["status"].content).startswith(f"**{second}**")
        finally:
            client.close()


def test_the_preselected_default_never_overrides_a_users_choice() -> None:
    with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
        client = HeadlessClient(app.port)
        try:
            _session, replay = _replay(app, client)
            target = OTHER if replay.label != OTHER else "fault_tour.h5"
            gate, started = _gated(replay)
            replay.choose(target)  # the user's choice, while the mode was starting
            wait_for(lambda: started == [target])
            replay.choose(JAM, unless_chosen=True)  # the mode's default, submitted later
            assert replay.opening == target
            gate.set()
            assert replay.wait_opened()
            assert replay.label == target and started == [target]
        finally:
            client.close()
