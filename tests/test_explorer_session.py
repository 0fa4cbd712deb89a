"""Switching modes (:meth:`augerviz.explorer.session.ExplorerSession.set_driver`): the
handler returns while the old mode's player is still inside a pipeline step, the page says
the new mode is starting, nothing the old player does afterwards reaches the page, and the
newest choice wins."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

viser = pytest.importorskip("viser")

from augerviz.diagnostics.pipeline import Pipeline  # noqa: E402
from augerviz.explorer.app import LABELS, ExplorerApp  # noqa: E402
from augerviz.explorer.replay import ReplayDriver  # noqa: E402
from augerviz.explorer.session import ExploreDriver  # noqa: E402
from augerviz.explorer.synthetic import SyntheticDriver  # noqa: E402
from helpers.explorer_client import (  # noqa: E402
    JAM,
    RECORDINGS,
    WAIT_CEILING_S,
    HeadlessClient,
    wait_for,
)


class FeedGate:
    """Holds every :meth:`Pipeline.feed` on threads named ``thread_name`` once armed: a
    window's analysis that takes as long as the test wants."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, thread_name: str) -> None:
        self.armed, self.entered, self.opened = (threading.Event() for _ in range(3))
        feed = Pipeline.feed

        def gated(pipeline: Pipeline, chunk: Any) -> Any:
            if self.armed.is_set() and threading.current_thread().name == thread_name:
                self.entered.set()
                assert self.opened.wait(WAIT_CEILING_S), "the test never opened the gate"
            return feed(pipeline, chunk)

        monkeypatch.setattr(Pipeline, "feed", gated)

    def hold(self) -> None:
        """Arm and wait until a player is held inside a step."""
        self.armed.set()
        wait_for(self.entered.is_set)


@contextmanager
def _tab(**app_kwargs: Any) -> Iterator[tuple[HeadlessClient, Any]]:
    with ExplorerApp(port=0, **app_kwargs) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            yield client, session
        finally:
            client.close()


def _record_joins(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str]]:
    """Every ``Thread.join`` from now on, as (the waiting thread's name, the joined one's)."""
    joins: list[tuple[str, str]] = []
    join = threading.Thread.join

    def recorded(thread: threading.Thread, timeout: float | None = None) -> None:
        joins.append((threading.current_thread().name, thread.name))
        join(thread, timeout)

    monkeypatch.setattr(threading.Thread, "join", recorded)
    return joins


def _record_writes(driver: Any) -> list[str]:
    """What the driver's player callbacks would write to the page from now on."""
    writes: list[str] = []
    driver._on_chunk = lambda *_a: writes.append("chunk")
    driver._on_state = lambda state, _detail: writes.append(state)
    return writes


def test_leaving_replay_returns_while_its_player_is_inside_a_step(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    with _tab(recordings_dir=RECORDINGS, recording=RECORDINGS / JAM) as (_client, session):
        wait_for(lambda: isinstance(session.driver, ReplayDriver))
        replay = session.driver
        assert replay.wait_opened()
        gate = FeedGate(monkeypatch, f"augerviz-replay-{session.client_id}")
        replay.play(speed=100.0)
        gate.hold()
        old = replay.player
        assert old is not None
        status = str(replay.gui["status"].content)
        writes = _record_writes(replay)
        joins = _record_joins(monkeypatch)
        # What the Mode dropdown's handler calls: it returns with the player still held,
        # never having waited for the player's thread.
        session.set_driver("Synthetic", wait=False)
        assert old.alive and not gate.opened.is_set()
        handler = threading.current_thread().name
        assert not [j for j in joins if j[0] == handler and j[1].startswith("augerviz-replay")]
        # The new mode starts meanwhile (it does not need the old player).
        wait_for(lambda: isinstance(session.driver, SyntheticDriver))
        assert session.starting is None and old.alive
        assert "Still working" not in str(session.controls.mode_hint.content)
        gate.opened.set()
        assert old.join(WAIT_CEILING_S)
        # The old player finished its step and stopped: none of it reached the page.
        assert writes == []
        assert str(replay.gui["status"].content) == status
        assert replay.player is None and not replay.gui["folder"].visible


def test_synthetic_resumes_once_its_stopped_player_has_ended(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    with _tab(initial_mode="Synthetic", use_networks=False) as (_client, session):
        wait_for(lambda: isinstance(session.driver, SyntheticDriver))
        synthetic = session.driver
        wait_for(lambda: synthetic.player is not None and synthetic.player.chunks_fed >= 1)
        gate = FeedGate(monkeypatch, f"augerviz-synthetic-{session.client_id}")
        gate.hold()
        old = synthetic.player
        writes = _record_writes(synthetic)
        session.set_driver("Explore", wait=False)
        wait_for(lambda: isinstance(session.driver, ExploreDriver))
        # Back to Synthetic while the old player is still inside its step: the handler
        # returns, the mode waits (on the switcher) to take the stream over, and says so.
        session.set_driver("Synthetic", wait=False)
        assert old is not None and old.alive
        assert session.starting == "Synthetic" and session.driver is None
        assert "Still working: starting Synthetic" in str(session.controls.mode_hint.content)
        assert writes == []
        del synthetic._on_chunk, synthetic._on_state  # the new player writes as usual
        gate.opened.set()
        wait_for(lambda: session.driver is synthetic and session.starting is None)
        assert "Still working" not in str(session.controls.mode_hint.content)
        assert not old.alive and synthetic.player is not old
        # The same stream goes on from where the old player stopped.
        new = synthetic.player
        assert new is not None
        wait_for(lambda: new.chunks_fed >= 1)
        assert new.position_s > old.position_s


def test_quick_mode_choices_end_on_the_last() -> None:
    with _tab(recordings_dir=RECORDINGS, use_networks=False) as (client, session):
        wait_for(lambda: session.driver is not None)
        for mode in ("Synthetic", "Training", "Replay", "Explore"):
            client.set_value(LABELS["mode"], mode)
        wait_for(lambda: session.controls.mode.value == "Explore")
        wait_for(lambda: isinstance(session.driver, ExploreDriver) and session.starting is None)
        assert session.wait_started()
        assert isinstance(session.driver, ExploreDriver)
        for name, driver in session._instances.items():
            if name != "Explore":  # started on the way, or never: either way not shown
                assert not driver.gui or not driver.gui["folder"].visible
                # (a recording Replay was opening when it was left stops its player itself)
                wait_for(lambda d=driver: getattr(d, "player", None) is None)
