"""The explorer's *Replay* mode: a recording played through the monitoring pipeline.

The recording comes from ``recordings/`` or is uploaded from the browser (what is listed,
how one is validated and opened, the uploads: :mod:`augerviz.explorer.recordings`). Play,
pause, speed 1×–100× and a timeline slider (seconds). A seek, forward or back, shows the
decision the pipeline gives at that time, as ``augerviz diagnose`` does: the stretch before
it is computed on the player's thread as fast as the pipeline goes (the status says how far
it is), the timeline is drawn up to it (:class:`~augerviz.explorer.stream.StreamPlayer`).
As it plays, the drawn drill follows the telemetry (depth, auger length, rotation; the modes
are recomputed for the drawn tube) at the recording's LDV spot, the tube colours follow the
fused probabilities — a located fault (jamming, binding) drawn at the truth's ``L′`` (m from
the drill head) when the recording has a truth, else mid-embedded, since a diagnosis alone
does not say where a jam is — and the plots show the current window's spectrum and the
diagnostics timeline, with the truth if the recording has one.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.errors import InputError
from augerviz.explorer.clamping import clamp_sliders
from augerviz.explorer.live import LiveStream, LiveTruth
from augerviz.explorer.recordings import NO_RECORDINGS, RecordingChooser, list_recordings
from augerviz.explorer.spectrogram import SpectrogramPanel
from augerviz.explorer.stream import (
    DiagnosisFeed,
    PlayerDriver,
    Stream,
    StreamContext,
    StreamPlayer,
)
from augerviz.explorer.uploads import MAX_UPLOAD_BYTES, UploadIntake
from augerviz.explorer.worker import LatestOnlyWorker
from augerviz.recording.source import RecordingSource

if TYPE_CHECKING:
    from augerviz.explorer.session import ExplorerSession

__all__ = ["MAX_UPLOAD_BYTES", "REPLAY_LABELS", "ReplayDriver", "list_recordings"]

#: Labels of the Replay GUI elements (tests find them by these).
REPLAY_LABELS = {
    "recording": "Recording",
    "upload": "Upload recording",
    "play": "Play",
    "pause": "Pause",
    "speed": "Replay speed (×)",
    "time": "Time (s)",
}
#: The readout's header in Replay: the model drawn is not the diagnosis (that is in the
#: Replay status).
READOUT_SUBJECT = "Nominal model at the recording's depth"


class ReplayDriver(RecordingChooser, PlayerDriver):
    """Replay mode of one session (see the module docstring)."""

    def __init__(self, context: StreamContext) -> None:
        self.context = context
        self._session: ExplorerSession | None = None
        self._lock = threading.RLock()
        self._paths: dict[str, Path] = {}
        self.intake = UploadIntake(self._accept_upload, self._notify_error)
        self._ready: str | None = None  # a checked upload, to open when Replay is back
        self._active = False
        self._player: StreamPlayer | None = None
        self.source: RecordingSource | None = None
        self.label: str | None = None
        self._resume_s: float | None = None
        #: The player position the *Time (s)* slider was last set to (``None``: not yet).
        self._time_shown: float | None = None
        self.feed: DiagnosisFeed | None = None
        self.gui: dict[str, Any] = {}
        #: The follower of a growing recording (Live mode), else None.
        self.live: LiveStream | None = None
        self.spectrogram: SpectrogramPanel | None = None
        self._waiter: threading.Thread | None = None
        self._waiting = threading.Event()  # set: stop waiting for a live file
        #: Opens a chosen recording off the GUI handlers (the newest choice only).
        self._opener: LatestOnlyWorker | None = None
        #: The recording being opened for the newest choice (``None``: none pending).
        self.opening: str | None = None
        self._choice = 0  # the newest choice's number: an older one's result is dropped
        self._token: object | None = None  # the current player's (older players are muted)
        #: The recording :meth:`open` is loading (published as ``source`` / ``label`` with
        #: its player, at once), else ``None``.
        self._loading: tuple[RecordingSource, str] | None = None
        #: The speed to play at once the recording being opened is open (Play pressed
        #: meanwhile), else ``None``.
        self.play_on_open: float | None = None

    # ------------------------------------------------------------------ Driver

    def start(self, session: ExplorerSession) -> None:
        self._session = session
        session.controls.set_layout(follow_drill=True, show_faults=False)
        session.set_readout_subject(READOUT_SUBJECT)
        if self.gui and self.feed is not None:
            self.feed.redraw()  # another mode drew into the plots meanwhile
        if not self.gui:
            self.feed = DiagnosisFeed(session, follow_reading=True, location=self._truth_location)
            self.feed.on_flush = self._show_status
            self._build(session)
            self.spectrogram = SpectrogramPanel(session.client.gui, session.plots.panel)
        self.gui["folder"].visible = True
        self._active = True
        self.refresh()
        ready, self._ready = self._ready, None
        if ready is not None and ready in self._paths:
            self.choose(ready)  # the upload checked (or chosen) while another mode was shown
        elif self.source is None and self._awaits_live_file():
            self._wait_for_live_file()
        elif self.source is None:
            first = self._preselected()
            if first is not None:
                self.choose(first, unless_chosen=True)
        elif self._resume_s is not None:
            self._start_player(self._resume_s, playing=False)
        self._show_status()

    def _awaits_live_file(self) -> bool:
        given = self.context.recording
        return self.context.follow and given is not None and not given.is_file()

    def _wait_for_live_file(self) -> None:
        """``serve --follow FILE`` before FILE exists: wait for it on a thread (as
        ``diagnose --follow`` does), saying so in the status, then open it live."""
        given = self.context.recording
        if given is None or (self._waiter is not None and self._waiter.is_alive()):
            return
        self._waiting.clear()
        if self.gui:
            self.gui["status"].content = (
                f"Waiting for `{given}` to appear (`augerviz serve --follow`): it opens live "
                "as soon as the acquisition has written its first samples."
            )

        def wait() -> None:
            while not self._waiting.wait(0.25):
                if not given.is_file():
                    continue
                try:
                    RecordingSource(given)
                except InputError:
                    continue  # created, not yet a recording with samples
                if self._active and not self._waiting.is_set():
                    self.refresh()
                    label = self._preselected()
                    if label is not None:
                        self.select(label)
                return

        self._waiter = threading.Thread(target=wait, name="augerviz-await-live", daemon=True)
        self._waiter.start()

    def stop_player(self) -> None:
        with self._lock:
            self._token = None  # the stopping player's last callbacks are dropped
        super().stop_player()

    def stop(self) -> None:
        self._active = False
        self._waiting.set()
        with self._lock:
            player, self._player = self._player, None
            self._token = None
        self._close_live()
        if player is not None:
            self._resume_s = player.position_s
            player.stop()
        self._hide_folder()
        if self._session is not None:
            self._session.set_readout_subject(None)

    def close(self) -> None:
        self.intake.close()
        self.stop()
        if self._opener is not None:
            self._opener.close()
        if self.spectrogram is not None:
            self.spectrogram.close()

    # ------------------------------------------------------------------ GUI

    def _build(self, session: ExplorerSession) -> None:
        gui, L = session.client.gui, REPLAY_LABELS
        with gui.add_folder("Replay", order=session.controls.driver_order) as folder:
            self.gui["folder"] = folder
            self.gui["recording"] = gui.add_dropdown(
                L["recording"],
                (NO_RECORDINGS,),
                hint=f"Recordings (*.h5) in {self.context.recordings_dir}, the sessions "
                f"saved in {self.context.save_dir}, and the ones you uploaded.",
            )
            self.gui["upload"] = gui.add_upload_button(
                L["upload"],
                icon="upload",
                mime_type=".h5,.hdf5,application/x-hdf5",
                hint=f"An augerviz recording (HDF5), at most {MAX_UPLOAD_BYTES / 1e6:.0f} MB; "
                "kept for this browser tab only.",
            )
            self.gui["play"] = gui.add_button(L["play"], icon="player-play")
            self.gui["pause"] = gui.add_button(L["pause"], icon="player-pause", disabled=True)
            self.gui["speed"] = gui.add_slider(L["speed"], 1.0, 100.0, 1.0, 10.0)
            self.gui["time"] = gui.add_slider(
                L["time"], 0.0, 1.0, 1.0, 0.0, hint="Seek: the pipeline restarts here."
            )
            self.gui["status"] = gui.add_markdown("")
        clamp_sliders(self.gui["speed"], self.gui["time"])
        self.gui["recording"].on_update(self._on_choice)
        self.gui["play"].on_click(lambda _e: self.play())
        self.gui["pause"].on_click(lambda _e: self.pause())
        self.gui["speed"].on_update(self._on_speed)
        self.gui["time"].on_update(self._on_time)
        self.intake.install(session.client, self.gui["upload"])

    def _on_choice(self, event: Any) -> None:
        if event.client is not None:  # a user's choice, not ours
            self.choose(str(self.gui["recording"].value))

    def _on_speed(self, _event: Any) -> None:
        player = self._player
        if player is not None:
            player.speed = float(self.gui["speed"].value)
        self._show_status()

    def _on_time(self, event: Any) -> None:
        if event.client is not None:
            self.seek(float(self.gui["time"].value))

    def _set_quietly(self, name: str, value: Any) -> None:
        """Set a GUI value; the callbacks ignore it (``event.client is None``)."""
        self.gui[name].value = value

    # ------------------------------------------------------------------ playing

    def _current(self) -> tuple[RecordingSource | None, str | None]:
        """The recording being loaded, else the one loaded (and its label)."""
        loading = self._loading
        return loading if loading is not None else (self.source, self.label)

    def _open_stream(self, start_s: float) -> Stream:
        source, label = self._current()
        if source is None:
            raise InputError("no recording loaded")
        if self.spectrogram is not None:
            self.spectrogram.show_source(source, label or source.path.name, start_s)
        if not source.info.complete:
            self._close_live()
            live = LiveStream(source.path, start_s, self.context.networks())
            self.live = live
            return live.stream()
        src = RecordingSource(source.path, start_s=start_s)
        return src.chunks(), Pipeline.for_source(src, networks=self.context.networks())

    def _truth_location(self) -> float | None:
        """``L′`` (m from the drill head, the truth's and the models' convention) of the
        located fault the recording's truth holds at the latest fused decision; ``None``
        (mid-embedded) without one: a diagnosis alone does not say where a jam is."""
        feed, source = self.feed, self.source
        fused = feed.latest.get("fused") if feed is not None else None
        truth = source.truth if source is not None else None
        if fused is None or truth is None:
            return None
        state = truth.at(fused.time_s)
        if state is None or not math.isfinite(state.location_m):
            return None
        return state.location_m

    def _live_truth(self) -> bool:
        truth = self.feed.truth if self.feed is not None else None
        return isinstance(truth, LiveTruth) and truth.truth is not None

    def _live_finished(self) -> None:
        """The writer has finished: the title, the duration and the truth marks from the
        finished file (its truth is complete now)."""
        source, feed = self.source, self.feed
        if source is None or feed is None or self._session is None:
            return
        try:
            finished = RecordingSource(source.path)
        except InputError:
            return  # the file went: keep what is shown
        with self._lock:
            self.source = finished
        feed.truth = self._truth_lookup(finished)
        self._session.plots.set_time_end(finished.info.end_time_s)
        if feed.truth is not None:
            self._session.plots.retruth_diagnosis(feed.truth)
        if self.gui:
            self.gui["time"].max = max(round(finished.info.end_time_s), self.gui["time"].min + 1)

    def _close_live(self) -> None:
        live, self.live = self.live, None
        if live is not None:
            live.close()

    def _start_player(self, start_s: float, *, playing: bool) -> None:
        assert self._session is not None
        speed = float(self.gui["speed"].value) if self.gui else 10.0
        source, _label = self._current()
        # An older player still stopping must not write into the feed or the status: its
        # callbacks are dropped once a newer player (or none) is current.
        token = self._token = object()

        def on_chunk(chunk: Any, events: list[Any], pipeline: Pipeline) -> None:
            if self._token is token:
                self._on_chunk(chunk, events, pipeline)

        def on_state(state: str, detail: str) -> None:
            if self._token is token:
                self._on_state(state, detail)

        player = StreamPlayer(
            self._open_stream,
            on_chunk,
            on_state,
            speed=speed,
            start_s=start_s,
            playing=playing,
            origin_s=None if source is None else source.info.start_time_s,
            unpaced=source is not None and not source.info.complete,
            name=f"augerviz-replay-{self._session.client_id}",
        )
        with self._lock:
            old, self._player = self._player, player
        if old is not None:
            old.stop()

    @property
    def position_s(self) -> float:
        player = self._player
        return player.position_s if player is not None else 0.0

    def play(self, speed: float | None = None) -> None:
        """Play (from the start again once finished); ``speed`` sets the slider."""
        player = self._player
        if self.opening is not None or self._loading is not None:
            with self._lock:  # still opening: it plays once open
                self.play_on_open = float(self.gui["speed"].value if speed is None else speed)
            return
        if player is None or self.source is None:
            self._notify_error("Nothing to play", "choose or upload a recording first")
            return
        if speed is not None and self.gui:
            self.gui["speed"].value = float(min(max(speed, 1.0), 100.0))
            player.speed = float(self.gui["speed"].value)
        if player.finished:
            self.seek(self.source.info.start_time_s)
        player.play()

    def pause(self) -> None:
        player = self._player
        if player is not None:
            player.pause()

    def seek(self, time_s: float) -> None:
        """Show the decision at ``time_s`` (clamped to the recording): the pipeline computes
        the stretch before it on the player's thread (:class:`StreamPlayer`), the status
        says how far it is."""
        player, source = self._player, self.source
        if player is None or source is None:
            return
        end_s = source.info.end_time_s
        if self.live is not None:
            end_s = max(end_s, self.live.source.newest_time_s)
        t = min(max(float(time_s), source.info.start_time_s), end_s - 1e-6)
        player.seek(t)

    def _on_chunk(self, chunk: Any, events: list[Any], pipeline: Pipeline) -> None:
        if self.spectrogram is not None:
            self.spectrogram.feed(chunk)
        if self.feed is not None:
            self.feed.handle(chunk, events, pipeline)

    def _on_state(self, state: str, detail: str) -> None:
        if state == "error":
            self._notify_error("Replay stopped", detail)
        if state == "opened" and self.feed is not None and self._player is not None:
            self.feed.reset(after_s=self._player.position_s)
        if state == "finished" and self.live is not None:
            self._live_finished()
        feed, player = self.feed, self._player
        if feed is not None:
            computing = player is not None and player.computing
            if computing != feed.holding:
                feed.hold(computing)  # ending it draws the stretch computed, at once
            elif not computing:
                feed.flush()
        if self.gui and not (self._session is not None and self._session.closed):
            player = self._player
            playing = player is not None and player.playing
            self.gui["play"].disabled = playing
            self.gui["pause"].disabled = not playing
        self._show_status(state)

    # ------------------------------------------------------------------ text

    def _notify_error(self, title: str, body: str) -> None:
        if self._session is not None:
            self._session.notify(title, body, error=True)

    def _show_status(self, state: str | None = None) -> None:
        if self.feed is None:
            self._write_status(state)
            return
        with self.feed.lock:  # after the player's status, never before it
            self._write_status(state)

    def _write_status(self, state: str | None = None) -> None:
        if not self.gui or (self._session is not None and self._session.closed):
            return
        source, player = self.source, self._player
        if source is None and self._awaits_live_file():
            return  # the waiting note stays
        loading = self._loading
        opening = self.opening if loading is None else loading[1]
        if opening is not None:
            self.gui["status"].content = (
                f"*Still working: opening **{opening}** (the recording, its model and the "
                "pipeline)…*"
            )
            return
        if source is None or player is None:
            listed = self._paths or list_recordings(self.context.recordings_dir)
            self.gui["status"].content = (
                "No recording loaded: choose one or upload a file."
                if listed
                else f"No recordings in `{self.context.recordings_dir}`: upload a file, or "
                "start `augerviz serve --recordings DIR` (or set `$AUGERVIZ_RECORDINGS`)."
            )
            return
        info = source.info
        pos = player.position_s
        # The slider follows the player only when the player has moved: a time the user has
        # just typed (viser sets the slider, then calls the seek handler on another thread)
        # is not put back to the old position by a status written meanwhile.
        shown = float(round(pos))
        if shown != self._time_shown:
            self._time_shown = shown
            if abs(float(self.gui["time"].value) - shown) >= 1:
                self._set_quietly("time", shown)
        what = (
            "finished"
            if player.finished
            else state
            if state == "error"
            else ("playing" if player.playing else "paused")
        )
        assert self.feed is not None
        live = self.live
        end_s, duration_s = info.end_time_s, info.duration_s
        if live is not None and live.source.info is not None:
            newest = end_s = live.source.newest_time_s
            duration_s = newest - info.start_time_s
            top = max(self.gui["time"].max, round(newest))
            if top != self.gui["time"].max:  # the timeline grows with the file
                self.gui["time"].max = top
            what = live.status(pos)
        truth = "with" if source.truth is not None or self._live_truth() else "no"
        computing = ""
        target = player.computing_to_s
        if target is not None:
            reached = player.fed_to_s if player.fed_to_s is not None else info.start_time_s
            computing = (
                f"  \n*Still working: computing the decisions up to {target:.1f} s: "
                f"{reached:.0f} s of {target:.0f} s done…*"
            )
        self.gui["status"].content = (
            f"**{self.label}** — {info.title} ({duration_s:.0f} s, {truth} truth; "
            f"LDV spot {info.sensor_position_m:.2f} m from the head)  \n"
            f"t = {pos:.1f} s of {end_s:.1f} s · {what} at {player.speed:.0f}× · "
            f"{self.context.networks_note or 'networks not loaded yet'}"
            + computing
            + "  \n"
            + self.feed.summary_markdown()
        )
        if self.spectrogram is not None and target is None:
            # After the status: it reads what the feed holds (the picks of a seek's stretch
            # once it is computed: the map is not redrawn for each window on the way).
            self.spectrogram.follow(pos, self.feed.events("signal"), playing=player.playing)
