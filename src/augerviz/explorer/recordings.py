"""The recordings of the explorer's *Replay* mode: what it lists, opening one, the uploads.

The recording comes from ``recordings/`` (the dropdown lists its ``*.h5``; the file given to
``augerviz serve --recording`` is preselected and opened first) or is uploaded from the
browser. Opening one loads it paused at its start (a growing one plays live,
:mod:`augerviz.explorer.live`); :class:`RecordingChooser` is this part of
:class:`~augerviz.explorer.replay.ReplayDriver`.

Bad input never stops the server: a file that is not a valid recording (selected or
uploaded) gives a notification with the reader's one-line error in that browser only.
Uploads go to a private temporary directory (never into ``recordings/``), are validated
there and deleted when the session ends; uploads above
:data:`~augerviz.explorer.uploads.MAX_UPLOAD_BYTES` are refused as soon as the browser
announces them (before they are buffered) and again on arrival; each is checked in a
separate process within a budget (:class:`~augerviz.explorer.uploads.UploadIntake`), off
viser's threads.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from augerviz.errors import InputError
from augerviz.explorer.live import LIVE_SPEED, LiveTruth
from augerviz.explorer.stream import DiagnosisFeed, StreamContext, StreamPlayer
from augerviz.explorer.upload_check import UploadChecker
from augerviz.explorer.uploads import UploadGuard, UploadIntake, UploadStore
from augerviz.explorer.worker import LatestOnlyWorker
from augerviz.recording.source import RecordingSource

if TYPE_CHECKING:
    from augerviz.explorer.session import ExplorerSession

__all__ = ["NO_RECORDINGS", "RecordingChooser", "list_recordings"]

#: The recording chooser's one option when the directory holds none.
NO_RECORDINGS = "(no recordings)"


def list_recordings(directory: str | Path) -> list[Path]:
    """The ``*.h5`` files of ``directory`` (sorted; hidden and temporary files skipped)."""
    base = Path(directory)
    if not base.is_dir():
        return []
    return sorted(p for p in base.glob("*.h5") if p.is_file() and not p.name.startswith("."))


class RecordingChooser:
    """The recordings of one session's Replay (see the module docstring): a mixin of
    :class:`~augerviz.explorer.replay.ReplayDriver`, which holds the state and plays what
    is opened."""

    context: StreamContext
    intake: UploadIntake
    _session: ExplorerSession | None
    _lock: Any
    _paths: dict[str, Path]
    _ready: str | None
    _active: bool
    _resume_s: float | None
    source: RecordingSource | None
    label: str | None
    feed: DiagnosisFeed | None
    gui: dict[str, Any]
    _opener: LatestOnlyWorker | None
    opening: str | None
    _choice: int
    _loading: tuple[RecordingSource, str] | None
    play_on_open: float | None

    if TYPE_CHECKING:  # the driver's, used here

        def stop_player(self) -> StreamPlayer | None: ...

        def _start_player(self, start_s: float, *, playing: bool) -> None: ...

        def play(self, speed: float | None = None) -> None: ...

        def _close_live(self) -> None: ...

        def _set_quietly(self, name: str, value: Any) -> None: ...

        def _notify_error(self, title: str, body: str) -> None: ...

        def _show_status(self, state: str | None = None) -> None: ...

    # ------------------------------------------------------------------ choosing

    @property
    def options(self) -> tuple[str, ...]:
        return tuple(self.gui["recording"].options) if self.gui else ()

    def refresh(self) -> None:
        """Re-list ``recordings/`` (a saved synthetic session appears), keep the choice."""
        paths = {p.name: p for p in list_recordings(self.context.recordings_dir)}
        saved = self.context.save_dir
        if saved.resolve() != self.context.recordings_dir.resolve():
            paths.update({f"saved: {p.name}": p for p in list_recordings(saved)})
        given = self.context.recording
        if given is not None and given.resolve() not in {p.resolve() for p in paths.values()}:
            paths[str(given)] = given
        paths.update(self.uploads.paths)
        with self._lock:
            self._paths = paths
        if self.gui:
            current = self.gui["recording"].value
            self.gui["recording"].options = tuple(paths) or (NO_RECORDINGS,)
            if self.label in paths and current != self.label:
                self._set_quietly("recording", self.label)

    def _preselected(self) -> str | None:
        given = self.context.recording
        if given is not None:
            for label, path in self._paths.items():
                if path.resolve() == given.resolve():
                    return label
        return next(iter(self._paths), None)

    def choose(self, label: str, *, unless_chosen: bool = False) -> None:
        """Open ``label`` on the opener's thread and return at once (a GUI handler never
        waits for the old player to stop or for the model): the status says *Opening …*
        until it is open; a newer choice supersedes this one. ``unless_chosen``: a default
        (the preselected recording), dropped if a recording is open or being opened (the
        user chose while the mode was starting)."""
        with self._lock:
            if unless_chosen and (
                self.opening is not None or self._loading is not None or self.source is not None
            ):
                return
            self._choice += 1
            number, self.opening = self._choice, label
            if self._opener is None:
                client = "" if self._session is None else f"-{self._session.client_id}"
                name = f"augerviz-open{client}"
                self._opener = LatestOnlyWorker(name=name, delay_s=0.0)
            opener = self._opener
        self._show_status()
        opener.submit(lambda: self._open_chosen(number, label))

    def _open_chosen(self, number: int, label: str) -> None:
        if number != self._choice:
            return  # superseded before it started
        try:
            if self._active:
                self.select(label)
            else:  # the user switched modes meanwhile: open it on return
                self._ready = label
        finally:
            with self._lock:
                newest = number == self._choice
                if newest:
                    self.opening = None
                play, self.play_on_open = self.play_on_open if newest else None, None
            self._show_status()
            if play is not None and self._active:
                self.play(play)  # Play was pressed while it opened

    def wait_opened(self, timeout: float = 60.0) -> bool:
        """Wait until no chosen recording is still being opened."""
        opener = self._opener
        return opener is None or opener.wait_idle(timeout)

    def select(self, label: str) -> bool:
        """Open the recording listed as ``label``; False (and a notification) if it is not
        a valid recording — the previous one stays loaded."""
        path = self._paths.get(label)
        if path is None:
            self._notify_error("Cannot open recording", f"{label}: not in the list")
            return False
        ok = self.open(path, label)
        if not ok and self.label is not None:
            self._set_quietly("recording", self.label)
        return ok

    def open(self, path: Path, label: str, shown: str | None = None) -> bool:
        """Validate and load ``path`` (paused at its start); errors name it ``shown``."""
        shown = shown or label
        try:
            source = RecordingSource(path)
        except InputError as exc:
            self._notify_error("Not a valid recording", str(exc).replace(str(path), shown))
            return False
        except Exception as exc:  # the reader should raise InputError; stay up regardless
            self._notify_error("Not a valid recording", f"{shown}: cannot read ({exc})")
            return False
        if not self._active:  # the user left Replay while it was read: opened on return
            self._ready = label
            return True
        self.stop_player()
        with self._lock:  # the status says it is opening until source, label and player are in
            self._loading, self._resume_s = (source, label), None
        try:
            if self.gui:
                self._set_quietly("recording", label)
                start, end = source.info.start_time_s, source.info.end_time_s
                slider = self.gui["time"]
                slider.min, slider.max = round(start), max(round(end), round(start) + 1)
                self._set_quietly("time", float(round(start)))
            assert self.feed is not None
            live = not source.info.complete
            self.feed.truth = LiveTruth(path, source.truth) if live else self._truth_lookup(source)
            self.feed.reset()
            assert self._session is not None
            self._session.plots.set_time_end(None if live else source.info.end_time_s)
            self._apply_first_reading(source)
            if live:  # a growing recording: Live, every decision from its start, then the newest
                if self.gui:
                    self._set_quietly("speed", LIVE_SPEED)
                self._start_player(source.info.start_time_s, playing=True)
            else:
                self._close_live()
                self._start_player(source.info.start_time_s, playing=False)
            with self._lock:
                self.source, self.label = source, label
        finally:
            self._loading = None
        self._show_status()
        return True

    @staticmethod
    def _truth_lookup(source: RecordingSource) -> Any:
        truth = source.truth
        if truth is None:
            return None

        def at(time_s: float) -> tuple[str, float] | None:
            state = truth.at(time_s)
            return None if state is None else (state.condition, state.severity)

        return at

    def _apply_first_reading(self, source: RecordingSource) -> None:
        tel = source.telemetry
        for k in range(len(tel)):
            row = tel.row(k)
            values = (row.auger_length_m, row.depth_m, row.rotation_speed_rpm)
            if all(math.isfinite(v) for v in values):
                assert self._session is not None
                self._session.apply_reading(*values, sensor_m=source.info.sensor_position_m)
                return

    # ------------------------------------------------------------------ uploads

    @property
    def uploads(self) -> UploadStore:
        return self.intake.store

    @property
    def checker(self) -> UploadChecker:
        return self.intake.checker

    @property
    def guarded(self) -> UploadGuard | None:
        """The byte limits on the upload button (None: viser internals missing)."""
        return self.intake.guard

    def upload(self, name: str, content: bytes) -> threading.Thread | None:
        """Take an uploaded file (:meth:`UploadIntake.take`): size check, private copy, then
        in the background a budgeted check and the opening; returns the check's thread."""
        return self.intake.take(name, content)

    def _accept_upload(self, label: str, path: Path, shown: str) -> bool:
        with self._lock:
            self._paths[label] = path
        if not self._active:  # the user switched modes during the check: open it on return
            self._ready = label
            return True
        if not self.open(path, label, shown=shown):
            with self._lock:
                self._paths.pop(label, None)
            return False
        self.refresh()
        return True
