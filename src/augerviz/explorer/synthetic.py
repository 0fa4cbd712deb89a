"""The explorer's *Synthetic* mode: a live LDV + telemetry stream from the sliders.

Every 2 s of wall time (÷ the speed-up) the synthetic generator
(:class:`~augerviz.simulation.synthesis.SignalSynthesizer`, via
:class:`~augerviz.simulation.synthetic_source.SyntheticSource`) produces one block from the
session's current sliders — auger length, depth, κD, the imposed condition, the rotation speed as
the commanded rpm — and the whole monitoring pipeline runs on it (harmonic filter, peak picking,
networks, heuristic filter, telemetry system, fusion): probabilities → tube colours, the
spectrum and the diagnostics timeline, in real time. A slider change acts on the next block.

*Save session as recording* writes what was streamed (the last :data:`MAX_SAVED_S` seconds:
LDV, telemetry, and truth rows of what was imposed) atomically into the sessions directory
(``StreamContext.save_dir``: ``--recordings DIR`` if given, else
:func:`~augerviz.recording.library.default_sessions_dir`) under a timestamped name
(:class:`~augerviz.recording.writer.RecordingWriter`); it then appears in the Replay list,
so an instructor can craft scenarios by hand.

The generator is steered by :class:`~augerviz.explorer.steering.SteeredSynthesizer` (its
telemetry follows the sliders too) and the session is kept by
:class:`~augerviz.explorer.steering.SessionRecorder`.
"""

from __future__ import annotations

import threading
from functools import partial
from itertools import chain
from pathlib import Path
from typing import TYPE_CHECKING, Any

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.errors import InputError
from augerviz.explorer.clamping import clamp_sliders
from augerviz.explorer.settings import imposed_text
from augerviz.explorer.steering import (
    MAX_SAVED_S,
    SessionRecorder,
    SteeredSynthesizer,
    session_scenario,
)
from augerviz.explorer.stream import (
    PLAYER_JOIN_S,
    DiagnosisFeed,
    PlayerDriver,
    Stream,
    StreamContext,
    StreamPlayer,
)
from augerviz.simulation.synthetic_source import SyntheticSource

if TYPE_CHECKING:
    from augerviz.explorer.session import ExplorerSession

__all__ = [
    "MAX_SAVED_S",
    "SYNTHETIC_LABELS",
    "SessionRecorder",
    "SteeredSynthesizer",
    "SyntheticDriver",
    "session_scenario",
]

SYNTHETIC_LABELS = {
    "speed": "Stream speed (×)",
    "run": "Run",
    "hold": "Hold",
    "restart": "Restart stream",
    "save": "Save session as recording",
}


class SyntheticDriver(PlayerDriver):
    """Synthetic mode of one session (see the module docstring)."""

    def __init__(self, context: StreamContext) -> None:
        PlayerDriver.__init__(self)
        self.context = context
        self._session: ExplorerSession | None = None
        self._lock = threading.Lock()
        self.recorder: SessionRecorder | None = None
        self.source: SyntheticSource | None = None
        self.feed: DiagnosisFeed | None = None
        self.gui: dict[str, Any] = {}
        self.last_saved: Path | None = None
        self._stream: Stream | None = None
        self._resume_s = 0.0
        #: The player stopped when the user left the mode: its position and the chunk it
        #: had taken are where the stream resumes.
        self._left: StreamPlayer | None = None

    # ------------------------------------------------------------------ Driver

    def start(self, session: ExplorerSession) -> None:
        self._session = session
        session.controls.set_layout(follow_drill=False, show_faults=True)
        if not self.gui:
            self.feed = DiagnosisFeed(
                session,
                location=lambda: session.controls.settings().fault_location_m,
            )
            self._build(session)
        self.gui["folder"].visible = True
        if self._stream is None or not self._take_over():
            self.restart()
        else:  # back from another mode: the same stream goes on
            assert self.feed is not None
            self.feed.redraw()
            self._start_player(self._resume_s)

    def stop(self) -> None:
        """Leave the mode at once: the player is told to stop and muted (its last chunk is
        taken back when the mode starts again, :meth:`_take_over`)."""
        left = self.stop_player()
        if left is not None:
            self._left = left
        self._hide_folder()

    def close(self) -> None:
        self.stop()
        self.join_players()

    def _take_over(self) -> bool:
        """Wait (off the GUI handlers: the mode starts on the session's switcher) until the
        player stopped on leaving has ended, and resume the stream where it stopped; False
        if it is still inside a step after :data:`PLAYER_JOIN_S` (a fresh stream then: one
        pipeline is never fed by two threads)."""
        left, self._left = self._left, None
        if left is None:
            return True
        if not left.join(PLAYER_JOIN_S):
            return False
        self._resume_s = left.position_s
        if self._stream is not None and left.pending is not None:
            self._stream = (chain([left.pending], self._stream[0]), self._stream[1])
        return True

    # ------------------------------------------------------------------ GUI

    def _build(self, session: ExplorerSession) -> None:
        gui, L = session.client.gui, SYNTHETIC_LABELS
        with gui.add_folder("Synthetic stream", order=session.controls.driver_order) as folder:
            self.gui["folder"] = folder
            self.gui["speed"] = gui.add_slider(
                L["speed"], 1.0, 20.0, 1.0, 1.0, hint="1×: one 2 s block per 2 s of wall time."
            )
            self.gui["run"] = gui.add_button(L["run"], icon="player-play", disabled=True)
            self.gui["hold"] = gui.add_button(L["hold"], icon="player-pause")
            self.gui["restart"] = gui.add_button(
                L["restart"], icon="refresh", hint="A new stream from the sliders, from t = 0."
            )
            self.gui["save"] = gui.add_button(
                L["save"],
                icon="device-floppy",
                hint="Writes the stream so far (LDV, telemetry, truth of what you imposed) "
                "into the sessions directory (printed by augerviz serve), listed by Replay.",
            )
            self.gui["status"] = gui.add_markdown("")
        clamp_sliders(self.gui["speed"])
        self.gui["speed"].on_update(self._on_speed)
        self.gui["run"].on_click(lambda _e: self._run(True))
        self.gui["hold"].on_click(lambda _e: self._run(False))
        self.gui["save"].on_click(lambda _e: self.save())
        self.gui["restart"].on_click(lambda _e: self.restart())

    def _on_speed(self, _event: Any) -> None:
        if self._player is not None:
            self._player.speed = float(self.gui["speed"].value)

    def _run(self, running: bool) -> None:
        player = self._player
        if player is None:
            return
        player.play() if running else player.pause()
        self.gui["run"].disabled = running
        self.gui["hold"].disabled = not running

    # ------------------------------------------------------------------ stream

    def restart(self) -> None:
        """A fresh stream from the current sliders (time restarts at 0, the kept session
        is dropped)."""
        session = self._session
        assert session is not None and self.feed is not None
        self.stop_player()
        self._left = None  # its stream is dropped: nothing to take over
        base = session_scenario(session.controls.settings())
        with self._lock:
            self.recorder = SessionRecorder(base)
            self._stream = None
        self.feed.truth = self.recorder.truth_at
        self.feed.reset()
        self._start_player(0.0)

    def _start_player(self, start_s: float) -> None:
        session, recorder = self._session, self.recorder
        assert session is not None and recorder is not None
        self.new_player(
            partial(self._open_stream, recorder),
            speed=float(self.gui["speed"].value),
            start_s=start_s,
            playing=True,
            name=f"augerviz-synthetic-{session.client_id}",
        )
        self.gui["run"].disabled, self.gui["hold"].disabled = True, False

    def _open_stream(self, recorder: SessionRecorder, _start_s: float) -> Stream:
        """The stream of ``recorder``'s session, created on first use (the generator and
        pipeline keep their state across mode switches); a player of an older session
        (restarted since) gets none."""
        session = self._session
        assert session is not None
        with self._lock:
            current, stream = recorder is self.recorder, self._stream
        if current and stream is None:  # one player opens a session's stream (not locked:
            # a restart on a GUI handler never waits for the networks or the pipeline)
            synth = SteeredSynthesizer(recorder.scenario, session.controls.settings, recorder.add)
            source = SyntheticSource(synth, steer=synth.steer)
            pipeline = Pipeline.for_source(source, networks=self.context.networks())
            with self._lock:
                current = recorder is self.recorder
                if current:
                    self.source, self._stream = source, (source.chunks(), pipeline)
                    stream = self._stream
        if not current or stream is None:
            raise InputError("the stream was restarted")
        return stream

    def _on_chunk(self, chunk: Any, events: list[Any], pipeline: Pipeline) -> None:
        if self.source is not None:
            self.source.blocks.clear()  # the recorder keeps what is needed
        if self.feed is not None and self.feed.handle(chunk, events, pipeline):
            self._show_status()

    def _on_state(self, state: str, detail: str) -> None:
        if state == "error" and self._session is not None:
            self._session.notify("Synthetic stream stopped", detail, error=True)
        if self.feed is not None:
            self.feed.flush()
        self._show_status()

    def save(self) -> Path | None:
        """Save the session so far into the sessions directory (``context.save_dir``);
        notifies the browser either way, with the file's absolute path."""
        session, recorder = self._session, self.recorder
        if session is None or recorder is None:
            return None
        try:
            path = recorder.save(self.context.save_dir, self.context.save_lock)
        except InputError as exc:
            session.notify("Session not saved", str(exc), error=True)
            return None
        self.last_saved = path
        session.notify(
            "Session saved",
            f"{path.resolve()} ({recorder.duration_s:.0f} s); it is now in Replay's list",
        )
        return path

    def _show_status(self) -> None:
        session, player, recorder = self._session, self._player, self.recorder
        if not self.gui or session is None or session.closed or player is None or recorder is None:
            return
        s = session.controls.settings()
        what = imposed_text(s)
        assert self.feed is not None
        self.gui["status"].content = (
            f"t = {player.position_s:.0f} s · imposed now: **{what}** · "
            f"{'running' if player.playing else 'held'} at {player.speed:.0f}× · LDV spot "
            f"{recorder.scenario.sensor_position_m:.2f} m (fixed per stream) · "
            f"{self.context.networks_note or 'networks not loaded yet'}  \n"
            + self.feed.summary_markdown()
            + f"  \nKept for saving: {recorder.duration_s:.0f} s"
        )
