"""Streams through the monitoring pipeline, for the explorer's Synthetic and Replay modes.

- :class:`StreamContext` — what the app shares with every session: the ``recordings/``
  directory, the recording given on the command line, the networks (loaded once; the pipeline
  runs without them when they are missing), and a lock for saving recordings.
- :class:`StreamPlayer` — a background thread that takes a source's chunks and feeds them to a
  :class:`~augerviz.diagnostics.pipeline.Pipeline` at ``speed`` × real time (a chunk is fed once the
  playback clock passes its end), with play / pause / speed / seek. A seek reopens the stream
  at the new time (a new source and a new pipeline, from ``open_stream``).
- :class:`DiagnosisFeed` — routes a pipeline's output to one session: the diagnostics timeline,
  the current window's spectrum, the tube colours (fused probabilities) and, for a recording,
  the drill reading (depth, auger length, rotation) that the drawn model follows. GUI updates
  are batched (at most every ``interval_s``), so a 100× replay costs the browser little.

Nothing here computes physics: the pipeline does, the session draws.
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter, defaultdict, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from augerviz.diagnostics.diagnosis import Diagnostic, decide
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.errors import InputError
from augerviz.explorer.timeline import CLASSIFIER_NAMES, TIMELINE_POINTS, signal_extras
from augerviz.recording.source import Chunk

__all__ = ["DiagnosisFeed", "StreamContext", "StreamPlayer", "signal_markdown"]

Stream = tuple[Iterator[Chunk], Pipeline]
#: Seconds between two progress notes (``"computing"``) while a seek's stretch is computed.
PROGRESS_INTERVAL_S = 0.5
#: Truth lookup: time → ``(condition, severity)`` or ``None``.
TruthAt = Callable[[float], tuple[str, float] | None]


@dataclass
class StreamContext:
    """Shared by every session of an app (thread-safe)."""

    recordings_dir: Path = Path("recordings")
    recording: Path | None = None
    use_networks: bool = True
    #: Where saved sessions go (``None``: into :attr:`recordings_dir`).
    sessions_dir: Path | None = None
    #: :attr:`recording` is a live file to follow (``serve --follow``): Replay waits for it
    #: to appear.
    follow: bool = False
    save_lock: threading.Lock = field(default_factory=threading.Lock)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _networks: tuple[Any, Any] | None = None
    _loaded: bool = False
    networks_note: str = ""

    @property
    def save_dir(self) -> Path:
        """The directory saved sessions go to (listed by Replay too)."""
        return self.recordings_dir if self.sessions_dir is None else self.sessions_dir

    def networks(self) -> tuple[Any, Any] | None:
        """``(bank, joint)`` from ``assets/`` once, or ``None`` (then :attr:`networks_note`
        says why, and the signal system runs without networks: nominal probabilities)."""
        with self._lock:
            if not self._loaded:
                self._loaded = True
                if self.use_networks:
                    from augerviz.diagnostics.networks import load_networks

                    try:
                        self._networks = load_networks()
                        self.networks_note = "networks loaded"
                    except InputError as exc:
                        self.networks_note = f"networks unavailable ({exc})"
                else:
                    self.networks_note = "networks off"
            return self._networks


class StreamPlayer:
    """Feeds chunks to a pipeline on its own thread at ``speed`` × real time.

    ``open_stream(start_s)`` returns ``(chunks, pipeline)`` starting at ``start_s``;
    ``on_chunk(chunk, events, pipeline)`` gets each fed chunk and the events it produced;
    ``on_state(state, detail)`` gets ``"opened"``, ``"computing"`` (a seek's catch-up under
    way; ``detail``: the recording time reached), ``"ready"`` (the catch-up reached the seek
    time), ``"playing"``, ``"paused"``, ``"finished"`` and ``"error"`` (``detail``: the
    message). All callbacks run on the player's thread, never on a GUI handler's.

    A seek is answered by the pipeline, not by a cold start: with ``origin_s`` set (a
    recording), every stream opens there, and a seek to ``t`` feeds every chunk up to ``t``
    as fast as the pipeline goes (the stretch of a forward seek from the current position; a
    backward one from ``origin_s`` again, dropping the events before ``t``, which the same
    pipeline gave before and the timeline kept). The decision shown at ``t`` is then the one
    ``augerviz diagnose`` gives there. Without ``origin_s`` (a synthetic stream) a stream opens
    at the seek time. ``unpaced``: feed each chunk as soon as the stream gives it (a live
    file: nothing waits for the clock).
    """

    def __init__(
        self,
        open_stream: Callable[[float], Stream],
        on_chunk: Callable[[Chunk, list[Diagnostic], Pipeline], None],
        on_state: Callable[[str, str], None] | None = None,
        *,
        speed: float = 1.0,
        start_s: float = 0.0,
        playing: bool = False,
        origin_s: float | None = None,
        unpaced: bool = False,
        name: str = "augerviz-stream",
    ) -> None:
        self._open = open_stream
        self._on_chunk = on_chunk
        self._on_state_callback = on_state or (lambda _s, _d: None)
        self._cv = threading.Condition()
        self._speed = float(speed)
        self._playing = playing
        self._seek: float | None = float(start_s)
        self._stop = False
        self.origin_s = origin_s
        self.unpaced = unpaced
        self.position_s = float(start_s)
        self.finished = False
        self.chunks_fed = 0
        #: The seek time the pipeline is still computing up to (``None``: caught up).
        self.computing_to_s: float | None = None
        #: Recording time the pipeline has reached (end of the last chunk fed).
        self.fed_to_s: float | None = None
        #: The last state ``on_state`` has returned from (the page has been told).
        self.state = ""
        #: The chunk taken from the stream but not fed when the player stopped.
        self.pending: Chunk | None = None
        #: CPU seconds of this thread inside the pipeline (``Pipeline.feed``) and in all
        #: (``cpu_s``, as of the last chunk fed), since the player started: the difference
        #: is what handing the results to the page costs.
        self.pipeline_cpu_s = 0.0
        self.cpu_s = 0.0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ control

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        with self._cv:
            self._speed = max(float(value), 1e-3)
            self._cv.notify_all()

    @property
    def playing(self) -> bool:
        return self._playing

    @property
    def computing(self) -> bool:
        """A seek's catch-up is under way (the page says so)."""
        return self.computing_to_s is not None

    def play(self) -> None:
        with self._cv:
            self._playing = True
            self._cv.notify_all()
        self._on_state("playing", "")

    def pause(self) -> None:
        with self._cv:
            self._playing = False
            self._cv.notify_all()
        self._on_state("paused", "")

    def seek(self, time_s: float) -> None:
        """Show the pipeline's decision at ``time_s`` (see the class docstring; coalesced:
        the newest request wins). Returns at once: the player's thread does the work."""
        with self._cv:
            self._seek = float(time_s)
            self._cv.notify_all()

    def stop(self) -> None:
        """Tell the thread to stop and return at once: it ends after the chunk it is feeding
        (a window's analysis may take a while; nothing waits for it but :meth:`join`)."""
        with self._cv:
            self._stop = True
            self._cv.notify_all()

    @property
    def alive(self) -> bool:
        """The thread has not ended yet."""
        return self._thread.is_alive()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the thread to end (after :meth:`stop`); True once it has (its stream and
        files are released). From the player's own thread: False, at once."""
        if threading.current_thread() is self._thread:
            return False
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def _on_state(self, state: str, detail: str) -> None:
        self._on_state_callback(state, detail)
        self.state = state

    def _wait(self, seconds: float) -> None:
        with self._cv:
            if not self._stop and self._seek is None:
                self._cv.wait(max(seconds, 0.0))

    # ------------------------------------------------------------------ thread

    def _reopen(self, open_s: float, seek_s: float) -> Stream | None:
        self.position_s, self.finished, self.fed_to_s = seek_s, False, None
        try:
            stream = self._open(open_s)
        except Exception as exc:  # InputError: the file changed or vanished
            with self._cv:
                self._playing = False
            self.computing_to_s = None
            self._on_state("error", str(exc))
            return None
        self._on_state("opened", "")
        return stream

    def _run(self) -> None:
        stream: Stream | None = None
        chunk: Chunk | None = None
        clock = self.position_s
        last = time.perf_counter()
        # Events before this time are on the timeline already (a backward seek's recompute).
        shown_before = -math.inf
        progress_at = 0.0
        while True:
            with self._cv:
                if self._stop:
                    self.pending = chunk
                    return
                seek, self._seek = self._seek, None
                playing, speed = self._playing, self._speed
            now = time.perf_counter()
            dt, last = now - last, now
            if seek is not None:
                fed = self.fed_to_s
                forward = self.origin_s is not None and fed is not None and seek >= fed
                if stream is None or not forward:
                    open_s = seek if self.origin_s is None else self.origin_s
                    # The timeline keeps what came before both the seek and the stretch
                    # computed so far: those events are not drawn twice.
                    shown_before = (
                        -math.inf if self.origin_s is None else min(seek, fed or self.origin_s)
                    )
                    # The target first: the "opened" handler reads it.
                    self.computing_to_s = seek if open_s < seek else None
                    stream, chunk = self._reopen(open_s, seek), None
                else:
                    self.position_s, self.finished = seek, False
                    self.computing_to_s = seek if fed is not None and fed < seek else None
                clock, progress_at = seek, time.perf_counter()
                if self.computing_to_s is not None:
                    self._on_state("computing", f"{self.fed_to_s or open_s:.1f}")
                continue
            if stream is None or self.finished:
                self._wait(0.1)
                continue
            target = self.computing_to_s
            if target is None and not playing:
                self._wait(0.1)
                continue
            if target is None:
                clock = math.inf if self.unpaced else clock + dt * speed
            if chunk is None:
                chunk = next(stream[0], None)
                if chunk is None:
                    self.finished = True
                    self.computing_to_s = None
                    with self._cv:
                        self._playing = False
                    self._on_state("finished", "")
                    continue
            duration = chunk.samples.shape[0] / stream[1].rate_hz
            end = chunk.start_time_s + duration
            if target is not None and end > target + 1e-9:
                # The stretch up to the seek time is computed: the decision there is shown.
                self.computing_to_s, clock = None, target
                self._on_state("ready", "")
                self.cpu_s = time.thread_time()
                continue
            if target is None and clock < end:
                self._wait(min(0.05, (end - clock) / speed))
                continue
            cpu = time.thread_time()
            try:
                events = stream[1].feed(chunk)
            except Exception as exc:  # a bug or unforeseen data: pause, keep serving
                with self._cv:
                    self._playing = False
                self.computing_to_s = None
                self._on_state("error", f"pipeline failed at {chunk.start_time_s:.1f} s: {exc}")
                chunk = None
                continue
            self.pipeline_cpu_s += time.thread_time() - cpu
            self.fed_to_s, self.chunks_fed = end, self.chunks_fed + 1
            if target is None:
                self.position_s = end
                # After a stall (a window's analysis), catch up at most half a second of wall.
                if not self.unpaced:
                    clock = min(clock, end + max(duration, 0.5 * speed))
            events = [e for e in events if e.time_s >= shown_before]
            self._on_chunk(chunk, events, stream[1])
            self.cpu_s = time.thread_time()
            if target is not None and now - progress_at >= PROGRESS_INTERVAL_S:
                progress_at = now
                self._on_state("computing", f"{end:.1f}")
            chunk = None


def _finite(*values: float | None) -> bool:
    return all(v is not None and math.isfinite(v) for v in values)


def _name(condition: str) -> str:
    return condition.replace("_", " ")


def signal_markdown(event: Diagnostic) -> str:
    """A signal event as the status shows it, each classifier named as in the timeline's
    legend (:data:`~augerviz.explorer.timeline.CLASSIFIER_NAMES`): the anomaly test (its
    probability that the window is not nominal drilling; it decides the event's condition),
    the per-condition networks and the joint classifier (each one's decision and its
    probability), and the picks."""
    anomaly_p, _joint_fault = signal_extras(event)
    if event.signal_status == "no_data":
        head = f"signal, {CLASSIFIER_NAMES['anomaly']}: **no data** (no two frequencies)"
    else:
        head = (
            f"signal, {CLASSIFIER_NAMES['anomaly']}: **{_name(event.condition)}** "
            f"(P anomalous {anomaly_p:.2f})"
        )
    others = []
    for method in ("filtered", "joint"):
        probabilities = event.probabilities.get(method)
        if probabilities:
            decided = decide(probabilities)
            others.append(
                f"{CLASSIFIER_NAMES[method]}: {_name(decided)} "
                f"({probabilities.get(decided, 0.0):.2f})"
            )
    text = head + (" · " + " · ".join(others) if others else "")
    if _finite(event.f1_hz, event.f2_hz):
        text += f" · f1 = {event.f1_hz:.1f} Hz, f2 = {event.f2_hz:.1f} Hz"
    return text


class DiagnosisFeed:
    """Publishes one stream's pipeline output to a session, batched.

    ``truth(t)`` gives the known truth for the timeline (a synthetic recording's, or what a
    synthetic session imposed); ``location()`` the ``L′`` the tube colours are localised at
    (``None``: mid-embedded; a real diagnosis does not know where a jam is);
    ``follow_reading``: the drawn drill follows the telemetry (depth, length, rpm).
    """

    def __init__(
        self,
        session: Any,
        *,
        truth: TruthAt | None = None,
        location: Callable[[], float | None] = lambda: None,
        follow_reading: bool = False,
        interval_s: float = 0.15,
        history: int = TIMELINE_POINTS,
    ) -> None:
        self._session = session
        self.truth = truth
        self._location = location
        self._follow = follow_reading
        self._interval = interval_s
        self._lock = threading.RLock()
        self.counts: Counter[str] = Counter()
        self.latest: dict[str, Diagnostic] = {}
        # The events behind the timeline (as many as it keeps): after a seek back, the
        # status shows the last decision before the seek, and counts what is still plotted.
        self._history: dict[str, deque[Diagnostic]] = defaultdict(lambda: deque(maxlen=history))
        self._analysis: Any = None
        self._previous: Any = None
        self._shown_analysis: Any = None
        self._reading: tuple[float, float, float] | None = None
        self._applied: tuple[float, float, float] | None = None
        self._last_flush = 0.0
        self._dirty = False
        #: Called (under the feed's lock) just before the timeline is drawn or cleared: the
        #: driver writes its status there, so the status and the plots change together.
        self.on_flush: Callable[[], None] | None = None
        #: While a seek's stretch is computed: draw nothing but the status; the timeline,
        #: the spectrum, the colours and the drawn drill follow at once when it reaches the
        #: seek time (:meth:`hold`).
        self.holding = False

    @property
    def lock(self) -> threading.RLock:
        """Held while the feed changes and while it calls :attr:`on_flush`: a driver writing
        its status from another thread holds it too, so that an older status never lands
        after a newer one."""
        return self._lock

    @property
    def total(self) -> int:
        """Diagnostic events received since the last :meth:`reset`."""
        return sum(self.counts.values())

    def events(self, source: str) -> list[Diagnostic]:
        """The events of one system (``"signal"``, ``"telemetry"``, ``"fused"``) the timeline
        still holds, oldest first."""
        with self._lock:
            return list(self._history.get(source, ()))

    def reset(self, after_s: float | None = None, *, counts: bool = True) -> None:
        """Forget the stream (``after_s``: keep what came before a seek time — the timeline,
        the latest decision of each system and the count of events, so that the status and
        the plots agree; ``counts=False`` keeps the counts as they were)."""
        with self._lock:
            for events in self._history.values():
                kept = [e for e in events if after_s is not None and e.time_s < after_s]
                events.clear()
                events.extend(kept)
            self.latest = {k: v[-1] for k, v in self._history.items() if v}
            if counts:
                self.counts = Counter({k: len(v) for k, v in self._history.items() if v})
            self._analysis = self._previous = self._shown_analysis = None
            self._reading = None
            # The next flush redraws the tube in the kept decision's colours: a seek while
            # paused left the colours of the decisions it dropped.
            self._dirty = True
            self._status()
            self._session.plots.clear_diagnosis(after_s)
            if after_s is None:
                self._session.plots.clear_spectrum("Waiting for the first analysis window…")

    def _status(self) -> None:
        if self.on_flush is not None and not self._session.closed:
            self.on_flush()

    def handle(self, chunk: Chunk, events: list[Diagnostic], pipeline: Pipeline) -> bool:
        """Take one chunk's events; returns True if the GUI was updated now (never while
        :attr:`holding`: a seek's stretch is drawn once, when it reaches the seek time)."""
        with self._lock:
            for event in events:
                self.counts[event.source] += 1
                self.latest[event.source] = event
                self._history[event.source].append(event)
                truth = self.truth(event.time_s) if self.truth is not None else None
                self._session.plots.push_diagnosis(
                    event.time_s,
                    event.method_probabilities(),
                    event.source,
                    truth,
                    send=False,
                    extras=signal_extras(event) if event.source == "signal" else (),
                )
            analysis = pipeline.last_analysis
            if analysis is not None and analysis is not self._analysis:
                self._previous, self._analysis = self._analysis, analysis
            for row in chunk.telemetry:
                if _finite(row.auger_length_m, row.depth_m, row.rotation_speed_rpm):
                    self._reading = (row.auger_length_m, row.depth_m, row.rotation_speed_rpm)
            self._dirty = True
            if self.holding or time.perf_counter() - self._last_flush < self._interval:
                return False
        self.flush()
        return True

    def flush(self) -> None:
        """Draw everything pending: timeline, spectrum, colours, drill reading. While
        :attr:`holding`, only the status (the driver's progress note): each timeline redraw
        sends every point, and the pipeline is what the user waits for."""
        if self._session.closed:
            return
        with self._lock:
            if self.holding:
                self._status()
                return
            self._last_flush = time.perf_counter()
            if not self._dirty:
                return
            self._dirty = False
            self._status()
            plots = self._session.plots
            plots.flush_diagnosis()
            if self._analysis is not None and self._analysis is not self._shown_analysis:
                self._shown_analysis = self._analysis
                plots.show_analysis(self._analysis, self._previous)
            reading = self._reading
        if self._follow and reading is not None:
            self._apply_reading(reading)
        self.apply_colours()

    def redraw(self) -> None:
        """Draw this stream's own state again (its mode is shown again after another mode
        drew into the shared plots): the timeline from its events, its latest spectrum or
        an empty one, its colours."""
        plots = self._session.plots
        with self._lock:
            plots.clear_diagnosis()
            for source in ("signal", "telemetry", "fused"):
                for event in self._history.get(source, ()):
                    truth = self.truth(event.time_s) if self.truth is not None else None
                    plots.push_diagnosis(
                        event.time_s,
                        event.method_probabilities(),
                        source,
                        truth,
                        send=False,
                        extras=signal_extras(event) if source == "signal" else (),
                    )
            self._shown_analysis = None
            if self._analysis is None:
                plots.clear_spectrum("Waiting for this stream's first analysis window…")
            self._dirty = True
        self.flush()

    def hold(self, holding: bool) -> None:
        """Start or end holding (see :attr:`holding`); ending it draws what was held."""
        with self._lock:
            self.holding = holding
            self._dirty = self._dirty or not holding
        if not holding:
            self.flush()

    def _apply_reading(self, reading: tuple[float, float, float]) -> None:
        length, depth, rpm = reading
        key = (round(round(length / 0.05) * 0.05, 2), round(depth, 2), round(rpm * 2.0) / 2.0)
        if key != self._applied:
            self._applied = key
            self._session.apply_reading(*key)

    def apply_colours(self) -> None:
        """Colour the tube by the latest fused probabilities (grey before any)."""
        with self._lock:
            fused = self.latest.get("fused")
        probabilities = fused.probabilities if fused is not None else {"nominal": 1.0}
        self._session.set_fault_colours(probabilities, self._location())

    def summary_markdown(self) -> str:
        """The latest decision of each system and the event counter."""
        with self._lock:
            latest, counts = dict(self.latest), Counter(self.counts)
        parts = []
        for source in ("fused", "telemetry"):
            event = latest.get(source)
            if event is None:
                continue
            p = event.method_probabilities().get(event.condition, 0.0)
            parts.append(f"{source}: **{_name(event.condition)}** ({p:.2f})")
        text = " · ".join(parts) or "no diagnosis yet"
        signal = latest.get("signal")
        if signal is not None:
            text += "  \n" + signal_markdown(signal)
        total = sum(counts.values())
        return (
            text + f"  \nDiagnostics received: {total} (signal {counts['signal']}, telemetry "
            f"{counts['telemetry']}, fused {counts['fused']})"
        )


#: The longest :meth:`PlayerDriver.join_players` waits for stopped players when a session
#: closes (their files are released then); a ceiling against a pipeline step that never ends.
PLAYER_JOIN_S = 10.0


class PlayerDriver:
    """What the Replay and Synthetic drivers share: a :class:`StreamPlayer` feeding one
    session through a :class:`DiagnosisFeed`, and a GUI folder shown while active.

    Only the current player reaches the page: each player's callbacks are dropped once a
    newer player (or none) is current (:meth:`new_player`, :meth:`stop_player`), so a
    player told to stop while a window's analysis still runs writes nothing afterwards, and
    nobody waits for it on a GUI handler. :meth:`join_players` waits for the stopped ones
    (a closing session, or a stream they must hand over)."""

    _lock: Any
    feed: DiagnosisFeed | None
    gui: dict[str, Any]

    def __init__(self) -> None:
        self._player: StreamPlayer | None = None
        self._token: object | None = None  # the current player's: the others are muted
        # Held while a player's callback writes to the page, and while muting: once muted,
        # no callback of the player is still writing.
        self._callbacks = threading.RLock()
        self._stopped: list[StreamPlayer] = []  # told to stop, maybe still running

    def _on_chunk(self, chunk: Chunk, events: list[Diagnostic], pipeline: Pipeline) -> None:
        raise NotImplementedError

    def _on_state(self, state: str, detail: str) -> None:
        raise NotImplementedError

    def new_player(self, open_stream: Callable[[float], Stream], **options: Any) -> StreamPlayer:
        """Start a :class:`StreamPlayer` on ``open_stream`` (``options``: its keyword
        arguments) calling this driver's ``_on_chunk`` / ``_on_state`` while it is the current
        one; the previous player is stopped and muted."""
        token = object()

        def on_chunk(chunk: Chunk, events: list[Diagnostic], pipeline: Pipeline) -> None:
            with self._callbacks:
                if self._token is token:
                    self._on_chunk(chunk, events, pipeline)

        def on_state(state: str, detail: str) -> None:
            with self._callbacks:
                if self._token is token:
                    self._on_state(state, detail)

        with self._callbacks:
            self._token = token
        player = StreamPlayer(open_stream, on_chunk, on_state, **options)
        with self._lock:
            old, self._player = self._player, player
        if old is not None:
            self._retire(old)
        return player

    def stop_player(self) -> StreamPlayer | None:
        """Stop and mute the current player (returns at once; the player, if there was one,
        is returned: it may still be finishing a chunk, writing nothing)."""
        self.mute()
        with self._lock:
            player, self._player = self._player, None
        if player is not None:
            self._retire(player)
        return player

    def mute(self) -> None:
        """Drop every later callback of the players started so far (returns once none is
        writing to the page)."""
        with self._callbacks:
            self._token = None

    def _retire(self, player: StreamPlayer) -> None:
        player.stop()
        with self._lock:
            self._stopped = [p for p in self._stopped if p.alive] + [player]

    def join_players(self, timeout: float = PLAYER_JOIN_S) -> bool:
        """Wait (at most ``timeout`` in all) until every stopped player has ended; True if
        they have."""
        end = time.monotonic() + timeout
        with self._lock:
            stopped = list(self._stopped)
        ended = all([p.join(max(end - time.monotonic(), 0.0)) for p in stopped])
        with self._lock:
            self._stopped = [p for p in self._stopped if p.alive]
        return ended

    @property
    def player(self) -> StreamPlayer | None:
        return self._player

    @property
    def computing(self) -> bool:
        """The pipeline is still computing up to a seek time."""
        player = self._player
        return player is not None and player.computing

    def tick(self, dt: float) -> None:
        return None

    def on_model_changed(self, view: Any) -> None:
        if self.feed is not None and self._player is not None:
            self.feed.apply_colours()

    def _hide_folder(self) -> None:
        if self.gui:
            self.gui["folder"].visible = False
