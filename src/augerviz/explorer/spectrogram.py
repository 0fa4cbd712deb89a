"""The explorer's *Spectrogram* tab (Replay and Live): the LDV's time–frequency map.

The map of a recording (:func:`~augerviz.signals.spectrogram.spectrogram_of_blocks`, its
LDV read in blocks through :meth:`~augerviz.recording.reader.Recording.read_samples`, never
whole) is computed once per recording content, in a background thread, and kept in a
process-wide cache (:class:`MapCache`: keyed by the file's identity and modification time,
bounded in bytes, shared by every browser); the tab says while it is computing. Over it: the
gear-mesh harmonics ``k Q f_r`` from the telemetry rpm and the recording's ``gear_teeth``
(:func:`~augerviz.signals.spectrogram.harmonic_tracks_hz`, Eq. 11; red, drawn where they
are at least :data:`MIN_TRACK_SPACING_PX` apart), the f1 (white) and f2 (orange) the
pipeline's signal diagnostics identified so far, and the current time (a white line). Under
it, a Campbell view (:func:`~augerviz.signals.spectrogram.campbell_map`): frequency against
rpm, where the harmonics are rays and the natural frequencies horizontal lines.

A seek moves the marker; the map is not recomputed. Pictures are redrawn off the player's
thread, at most every :data:`PAINT_INTERVAL_S` and only when a marker moved by a pixel or new
picks came, so a fast replay sends a few JPEGs a second at most.

Live (a growing recording): the map is built from the chunks the live player feeds
(:class:`~augerviz.signals.spectrogram.SpectrogramBuilder`), keeping the last
:data:`LIVE_SPAN_S`; it starts where the live view starts.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.explorer.spectrogram_image import MapPicture, map_picture
from augerviz.models.faults import DrillState, natural_frequencies_hz
from augerviz.recording.reader import Recording
from augerviz.signals.spectrogram import (
    CampbellMap,
    Spectrogram,
    SpectrogramBuilder,
    campbell_map,
    harmonic_tracks_hz,
    rpm_at,
    segment_length,
    spectrogram_of_blocks,
)

__all__ = [
    "CACHE_BYTES",
    "JPEG_QUALITY",
    "LIVE_SPAN_S",
    "MAP_INTERVAL_S",
    "PAINT_INTERVAL_S",
    "MapCache",
    "RecordingMap",
    "SpectrogramPanel",
    "display_top_hz",
    "recording_map",
]

#: Samples read from the file per block (a 3-channel block is 1.5 MB of float64).
BLOCK_SAMPLES = 1 << 16
#: Bytes of maps the process keeps (a 720-column, 1024-bin map is 3 MB).
CACHE_BYTES = 64 * 1024 * 1024
#: Seconds of a live recording the map keeps.
LIVE_SPAN_S = 600.0
#: Shortest time between two paints of one browser's tab (the playhead strip, ~2 kB).
PAINT_INTERVAL_S = 0.4
#: Shortest time between two map pictures (~80 kB) while a replay plays: its time line and
#: new picks are redrawn at this pace, the playhead strip under it at every paint.
MAP_INTERVAL_S = 3.0
#: JPEG quality of the map pictures (a noisy map costs ~1 bit per pixel at 70).
JPEG_QUALITY = 70
#: Harmonic orders closer than this on the picture are not drawn (a slow drill's orders
#: would fill the map).
MIN_TRACK_SPACING_PX = 10.0
#: The displayed band, as the default identification caps its own
#: (:func:`~augerviz.signals.identification.modal_band_hz`): this many times the highest
#: nominal second natural frequency of the drill states the recording's telemetry reaches
#: (the models, :func:`~augerviz.models.faults.natural_frequencies_hz`), at least 60 Hz, at
#: most 0.45 × the sample rate.
BAND_FACTOR = 2.5
_DEPTH_SAMPLES = 24
#: rpm bins of the Campbell view, and how many must hold columns for it to be shown.
CAMPBELL_BINS = 60
MIN_CAMPBELL_SPEEDS = 12


def display_top_hz(telemetry: Any, sample_rate_hz: float) -> float:
    """The top of the displayed band for a recording's drill (:data:`BAND_FACTOR`), over at
    most ``_DEPTH_SAMPLES`` of its telemetry rows; 0.45 × the rate without usable rows."""
    ceiling = 0.45 * float(sample_rate_hz)
    length = np.asarray(telemetry.auger_length_m, float)
    depth = np.asarray(telemetry.depth_m, float)
    ok = np.flatnonzero(np.isfinite(length) & np.isfinite(depth) & (length > 0))
    f2 = []
    for i in ok[np.linspace(0, ok.size - 1, min(ok.size, _DEPTH_SAMPLES)).astype(int)]:
        try:
            state = DrillState(float(length[i]), float(min(max(depth[i], 0.0), length[i])))
            f2.append(float(natural_frequencies_hz(state, None, 2)[1]))
        except InputError:
            continue
    finite = [f for f in f2 if math.isfinite(f)]
    top = max(BAND_FACTOR * max(finite), 60.0) if finite else ceiling
    return float(min(ceiling, top))


@dataclass(frozen=True)
class RecordingMap:
    """What the tab shows of one recording: its map, the harmonics over it and its
    Campbell view (``None``: the drill turned at fewer than :data:`MIN_CAMPBELL_SPEEDS` of
    :data:`CAMPBELL_BINS` speeds)."""

    spectrogram: Spectrogram
    #: ``k Q f_r`` per column, shape ``(orders, columns)``.
    tracks_hz: FloatArray
    #: Rotation speed at each column.
    rpm: FloatArray
    campbell: CampbellMap | None
    max_frequency_hz: float
    gear_teeth: int
    compute_s: float
    #: The time span drawn: the recording's, or a live map's so far.
    span_s: tuple[float, float]

    @property
    def nbytes(self) -> int:
        extra = 0 if self.campbell is None else int(self.campbell.level_db.nbytes)
        return self.spectrogram.nbytes + int(self.tracks_hz.nbytes) + extra


def _blocks(rec: Recording, start: int, stop: int) -> Iterator[FloatArray]:
    for lo in range(start, stop, BLOCK_SAMPLES):
        yield rec.read_samples(lo, min(lo + BLOCK_SAMPLES, stop))


def _with_overlays(
    spec: Spectrogram,
    *,
    telemetry_time_s: Any,
    rpm: Any,
    gear_teeth: int,
    top_hz: float,
    compute_s: float,
    span_s: tuple[float, float] | None = None,
) -> RecordingMap:
    tracks = harmonic_tracks_hz(
        spec.time_s, telemetry_time_s, rpm, gear_teeth, max_frequency_hz=top_hz
    )
    speed = rpm_at(spec.time_s, telemetry_time_s, rpm)
    finite = speed[np.isfinite(speed)]
    campbell = None
    if finite.size and float(finite.max() - finite.min()) >= 1.0:
        try:
            campbell = campbell_map(spec, telemetry_time_s, rpm, bins=CAMPBELL_BINS)
        except InputError:
            campbell = None
    if campbell is not None and int((campbell.columns > 0).sum()) < MIN_CAMPBELL_SPEEDS:
        campbell = None  # a drill run at a few speeds: a map of grey gaps says nothing
    span = (spec.start_time_s, spec.end_time_s) if span_s is None else span_s
    return RecordingMap(spec, tracks, speed, campbell, top_hz, gear_teeth, compute_s, span)


def recording_map(
    path: str | os.PathLike[str],
    *,
    max_columns: int = 720,
    progress: Callable[[float], None] | None = None,
) -> RecordingMap:
    """The map of the recording at ``path`` over its whole span (the explorer's and the
    benchmark's one way to it): the LDV streamed in :data:`BLOCK_SAMPLES` blocks."""
    t0 = time.perf_counter()
    with Recording.open(path) as rec:
        info, tel = rec.info, rec.telemetry
        top = display_top_hz(tel, info.sample_rate_hz)
        spec = spectrogram_of_blocks(
            _blocks(rec, 0, info.n_samples),
            info.sample_rate_hz,
            info.n_samples,
            start_time_s=info.start_time_s,
            max_columns=max_columns,
            max_frequency_hz=top,
            progress=progress,
        )
    return _with_overlays(
        spec,
        telemetry_time_s=tel.time_s,
        rpm=tel.rotation_speed_rpm,
        gear_teeth=info.gear_teeth,
        top_hz=top,
        compute_s=time.perf_counter() - t0,
        span_s=(info.start_time_s, info.end_time_s),
    )


def _content_key(path: Path) -> tuple[Any, ...]:
    st = path.stat()
    return (str(path.resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


class _Job:
    def __init__(self) -> None:
        self.done = threading.Event()
        self.progress = 0.0
        self.result: RecordingMap | None = None
        self.error: str | None = None


class MapCache:
    """Recording maps by file content (path, device, inode, size, modification time): each
    computed once, in its own daemon thread (one at a time: the explorer shares two cores),
    kept while the maps total at most ``max_bytes`` (least recently used dropped)."""

    def __init__(self, max_bytes: int = CACHE_BYTES) -> None:
        self.max_bytes = int(max_bytes)
        self._lock = threading.Lock()
        self._jobs: OrderedDict[tuple[Any, ...], _Job] = OrderedDict()
        self._compute = threading.Semaphore(1)
        self.computed = 0

    def request(self, path: Path) -> _Job:
        """The job for ``path``'s map: running, done, or started now."""
        key = _content_key(path)
        with self._lock:
            job = self._jobs.get(key)
            if job is not None:
                self._jobs.move_to_end(key)
                return job
            job = self._jobs[key] = _Job()
        threading.Thread(
            target=self._run, args=(key, path, job), name="augerviz-spectrogram", daemon=True
        ).start()
        return job

    def _run(self, key: tuple[Any, ...], path: Path, job: _Job) -> None:
        with self._compute:
            try:
                job.result = recording_map(path, progress=lambda f: setattr(job, "progress", f))
                self.computed += 1
            except InputError as exc:
                job.error = str(exc)
            except Exception as exc:  # a bug must not hang the tab on "computing"
                job.error = f"{type(exc).__name__}: {exc}"
            finally:
                job.done.set()
        with self._lock:
            if job.error is not None:
                self._jobs.pop(key, None)  # a later request tries again
            self._evict()

    def _evict(self) -> None:
        def size() -> int:
            return sum(j.result.nbytes for j in self._jobs.values() if j.result is not None)

        while size() > self.max_bytes and len(self._jobs) > 1:
            oldest = next(k for k, j in self._jobs.items() if j.done.is_set())
            del self._jobs[oldest]

    @property
    def nbytes(self) -> int:
        with self._lock:
            return sum(j.result.nbytes for j in self._jobs.values() if j.result is not None)


#: The maps of every session of the process.
MAPS = MapCache()


class _LiveMap:
    """A growing recording's map, from the chunks its live player feeds."""

    def __init__(self, rate: float, gear_teeth: int, top_hz: Callable[[], float], start_s: float):
        n = segment_length(rate)
        hop_s = n / 2 / rate
        group = max(1, math.ceil(LIVE_SPAN_S / hop_s / 720))
        self.builder = SpectrogramBuilder(
            rate,
            start_time_s=start_s,
            segment_samples=n,
            segments_per_column=group,
            keep_columns=math.ceil(LIVE_SPAN_S / hop_s / group),
        )
        self.gear_teeth, self.rate = gear_teeth, rate
        self.top_of = top_hz
        self._top: float | None = None
        self.next_s = start_s
        self.rows: deque[tuple[float, float]] = deque(maxlen=4096)
        self.version = 0

    def feed(self, chunk: Any) -> None:
        for row in chunk.telemetry:
            self.rows.append((float(row.time_s), float(row.rotation_speed_rpm)))
        samples = np.asarray(chunk.samples, float)
        if samples.size == 0:
            return
        if abs(chunk.start_time_s - self.next_s) > 0.5 / self.rate:
            return  # not the continuation (a seek): the owner starts a new map
        self.builder.feed(samples)
        self.next_s = chunk.start_time_s + samples.shape[0] / self.rate
        self.version += 1

    @property
    def top_hz(self) -> float:
        """The displayed band (the models' search ranges: computed once, when first drawn)."""
        if self._top is None:
            self._top = self.top_of()
        return self._top

    def snapshot(self) -> RecordingMap | None:
        if self.builder.segments == 0:
            return None
        rows = np.array(self.rows, float).reshape(-1, 2)
        return _with_overlays(
            self.builder.spectrogram(),
            telemetry_time_s=rows[:, 0],
            rpm=rows[:, 1],
            gear_teeth=self.gear_teeth,
            top_hz=self.top_hz,
            compute_s=0.0,
        )


def _picks(events: Sequence[Any]) -> tuple[FloatArray, FloatArray, FloatArray]:
    t = np.array([e.time_s for e in events], float)
    f1 = np.array([np.nan if e.f1_hz is None else e.f1_hz for e in events], float)
    f2 = np.array([np.nan if e.f2_hz is None else e.f2_hz for e in events], float)
    return t, f1, f2


def _thin_tracks(picture_height_px: float, top_hz: float, tracks: FloatArray) -> FloatArray:
    """The tracks with NaN where neighbouring orders are under
    :data:`MIN_TRACK_SPACING_PX` apart (the first order's frequency is the spacing)."""
    if tracks.size == 0:
        return tracks
    spacing_px = tracks[0] / top_hz * picture_height_px
    out = tracks.copy()
    out[:, ~(spacing_px >= MIN_TRACK_SPACING_PX)] = np.nan
    return out


def _dashed(x: FloatArray, tracks: FloatArray, every: int = 6) -> list[tuple[Any, Any]]:
    """Each track as dashes (runs of ``every`` columns on, ``every`` off): the harmonic's
    own energy stays visible under its line."""
    on = (np.arange(x.size) // every) % 2 == 0
    return [(x, np.where(on, row, np.nan)) for row in tracks]


class SpectrogramPanel:
    """The *Spectrogram* tab of one session (see the module docstring)."""

    def __init__(self, gui: Any, tab_group: Any, cache: MapCache = MAPS) -> None:
        self._gui, self._tabs, self._cache = gui, tab_group, cache
        self._cv = threading.Condition()
        self._closed = False
        self._job: _Job | None = None
        self._live: _LiveMap | None = None
        self._label = ""
        self._position_s = math.nan
        self._events: Sequence[Any] = ()
        self._pictures: tuple[tuple[int, int], MapPicture, MapPicture | None] | None = None
        self._sent: tuple[Any, ...] | None = None
        self._strip_sent: int | None = -1
        self._map_sent_at = 0.0
        self._playing = False
        self._dirty = self._busy = False
        self.handles: dict[str, Any] = {}
        #: Pictures sent and their encoded bytes (the JPEG viser transmits).
        self.images_sent = 0
        self.bytes_sent = 0
        self.first_bytes = 0
        self.status = ""
        self._thread = threading.Thread(
            target=self._paint_loop, name="augerviz-spectrogram-paint", daemon=True
        )
        self._thread.start()

    # ------------------------------------------------------------------ owner's calls

    def _ensure_tab(self) -> None:
        if self.handles:
            return
        gui = self._gui
        with self._tabs.add_tab("Spectrogram"):
            self.handles["note"] = gui.add_markdown("")
            blank = np.full((10, 16, 3), 255, np.uint8)
            self.handles["map"] = gui.add_image(blank, format="jpeg", jpeg_quality=JPEG_QUALITY)
            self.handles["playhead"] = gui.add_image(blank, format="png")
            self.handles["campbell"] = gui.add_image(
                blank, format="jpeg", jpeg_quality=JPEG_QUALITY
            )
            self.handles["legend"] = gui.add_markdown(
                "Red dashes: gear-mesh harmonics k·Q·rpm/60 (Eq. 11) from the telemetry. "
                "White / orange circles: f1 / f2 the pipeline identified. White line and the "
                "pointer under the map: now. "
                "Below: the same levels against rpm (Campbell view): harmonics are rays, "
                "natural frequencies horizontal lines."
            )

    def show_recording(self, path: Path, label: str) -> None:
        """Show the map of a complete recording (computed in the background if new)."""
        self._ensure_tab()
        job = self._cache.request(Path(path))
        with self._cv:
            if job is self._job:
                return  # a seek: the marker moves, the map stays
            self._job, self._live, self._label = job, None, label
            self._pictures, self._sent, self._events = None, None, ()
            self._strip_sent = -1
            self._dirty = True
            self._cv.notify_all()

    def show_live(self, info: Any, telemetry: Any, label: str, start_s: float) -> None:
        """Show a growing recording's map, built from the chunks then fed (:meth:`feed`)."""
        self._ensure_tab()
        live = _LiveMap(
            info.sample_rate_hz,
            info.gear_teeth,
            lambda: display_top_hz(telemetry, info.sample_rate_hz),
            start_s,
        )
        with self._cv:
            self._job, self._live, self._label = None, live, label
            self._pictures, self._sent, self._events = None, None, ()
            self._strip_sent = -1
            self._dirty = True
            self._cv.notify_all()

    def show_source(self, source: Any, label: str, start_s: float) -> None:
        """:meth:`show_recording` or, for a growing file, :meth:`show_live` of a
        :class:`~augerviz.diagnostics.pipeline.RecordingSource` opened at ``start_s``."""
        if source.info.complete:
            self.show_recording(source.path, label)
        else:
            self.show_live(source.info, source.telemetry, label, start_s)

    def feed(self, chunk: Any) -> None:
        """A chunk the live player fed (ignored for a complete recording)."""
        live = self._live
        if live is None:
            return
        if abs(chunk.start_time_s - live.next_s) > 0.5 / live.rate and chunk.samples.size:
            live = _LiveMap(live.rate, live.gear_teeth, live.top_of, chunk.start_time_s)
            with self._cv:
                self._live = live
        live.feed(chunk)
        self._request()

    def follow(
        self, position_s: float, signal_events: Sequence[Any], *, playing: bool = False
    ) -> None:
        """The current time and the signal diagnostics so far (the picks drawn). While
        ``playing``, the playhead strip follows the time at once and the map (with its time
        line and the picks) at most every :data:`MAP_INTERVAL_S`; paused, both at once."""
        with self._cv:
            self._position_s, self._events = float(position_s), signal_events
            self._playing = bool(playing)
        self._request()

    def _request(self) -> None:
        with self._cv:
            self._dirty = True
            self._cv.notify_all()

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Wait until the map is computed and the latest state drawn."""
        end = time.monotonic() + timeout
        with self._cv:
            while self._dirty or self._busy:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(min(left, 0.05))
        return True

    @property
    def picture(self) -> MapPicture | None:
        """The time–frequency picture drawn last (its axes place the marker)."""
        drawn = self._pictures
        return None if drawn is None else drawn[1]

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=5.0)

    # ------------------------------------------------------------------ painting

    def _paint_loop(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._dirty or self._closed)
                if self._closed:
                    return
                self._dirty, self._busy = False, True
            again = False
            try:
                again = self._paint()
            except Exception as exc:  # the browser has gone, or a bug: say so, keep serving
                self._set_note(f"Spectrogram unavailable: {type(exc).__name__}: {exc}")
            with self._cv:
                self._busy = False
                self._dirty = self._dirty or again
                self._cv.notify_all()
                self._cv.wait(PAINT_INTERVAL_S)

    def _set_note(self, text: str) -> None:
        if text != self.status and self.handles:
            self.status = text
            self.handles["note"].content = text

    def _current_map(self) -> tuple[tuple[int, int], RecordingMap] | None:
        job, live = self._job, self._live
        if live is not None:
            snap = live.snapshot()
            if snap is None:
                self._set_note(f"**{self._label}** (live): waiting for the first segments…")
                return None
            self._set_note(
                f"**{self._label}** (live): the last {LIVE_SPAN_S / 60:.0f} minutes at most, "
                f"since this view started."
            )
            return (id(live), live.version), snap
        if job is None:
            return None
        if not job.done.is_set():
            self._set_note(
                f"Computing the spectrogram of **{self._label}**… {100 * job.progress:.0f} %"
            )
            return None
        if job.result is None:
            self._set_note(f"No spectrogram of **{self._label}**: {job.error}")
            return None
        m = job.result
        s = m.spectrogram
        self._set_note(
            f"**{self._label}**: {s.time_s.size} columns of {s.segments_per_column} segment(s) "
            f"of {s.segment_samples / s.sample_rate_hz:.2f} s ({s.resolution_hz:.2f} Hz), "
            f"0–{m.max_frequency_hz:.0f} Hz; computed in {m.compute_s:.1f} s."
        )
        return (id(m), 0), m

    def _pictures_of(
        self, version: tuple[int, int], m: RecordingMap
    ) -> tuple[MapPicture, MapPicture | None]:
        cached = self._pictures
        if cached is not None and cached[0] == version:
            return cached[1], cached[2]
        s = m.spectrogram
        height = 500 - 44 - 58
        start, end = m.span_s
        if self._live is not None:
            start = max(start, end - LIVE_SPAN_S)
        spec_pic = map_picture(
            s.level_db,
            s.time_s,
            s.frequency_hz,
            x_range=(start, max(end, start + 1.0)),
            max_frequency_hz=m.max_frequency_hz,
            x_label="time (s)",
            title="LDV spectrogram (channels pooled)",
            tracks=_dashed(s.time_s, _thin_tracks(height, m.max_frequency_hz, m.tracks_hz)),
        )
        camp_pic = None
        c = m.campbell
        if c is not None:
            rays = np.arange(1, 41)[:, None] * (c.rpm_edges[None, [0, -1]] / 60.0 * m.gear_teeth)
            spacing = rays[0, 0] / m.max_frequency_hz * height
            keep = (
                rays[:, 0] <= m.max_frequency_hz
                if spacing >= MIN_TRACK_SPACING_PX
                else (np.arange(40) < 3)
            )
            camp_pic = map_picture(
                c.level_db,
                c.rpm,
                c.frequency_hz,
                x_range=(float(c.rpm_edges[0]), float(c.rpm_edges[-1])),
                max_frequency_hz=m.max_frequency_hz,
                x_label="rotation speed (rpm)",
                title="Campbell view: frequency against rpm",
                tracks=[(c.rpm_edges[[0, -1]], r) for r in rays[keep]],
            )
        self._pictures = (version, spec_pic, camp_pic)
        return spec_pic, camp_pic

    def _paint(self) -> bool:
        """Draw what changed; True while something waits (the map is being computed, or
        new picks wait for :data:`MAP_INTERVAL_S`)."""
        current = self._current_map()
        if current is None:
            job = self._job
            return job is not None and not job.done.is_set()
        version, m = current
        spec_pic, camp_pic = self._pictures_of(version, m)
        with self._cv:
            position, events, playing = self._position_s, self._events, self._playing
        t, f1, f2 = _picks(events)
        column = spec_pic.marker_column(position)
        if column != self._strip_sent:
            self._send("playhead", spec_pic.playhead(position))
            self._strip_sent = column
        sent = self._sent
        fresh = sent is None or sent[0] != version
        moved = not playing and (sent is None or sent[1] != column)
        picked = sent is not None and sent[2] != t.size
        due = sent is None or time.monotonic() - self._map_sent_at >= MAP_INTERVAL_S
        if not (fresh or moved or (picked and (due or not playing))):
            return picked  # new picks while playing: drawn once the interval has passed
        rpm_now = (
            float(np.interp(position, m.spectrogram.time_s, m.rpm))
            if (m.rpm.size and math.isfinite(position) and np.isfinite(m.rpm).any())
            else math.nan
        )
        self._send("map", spec_pic.marked([(t, f1), (t, f2)], position))
        if camp_pic is not None:
            rpm_t = np.interp(t, m.spectrogram.time_s, m.rpm) if t.size else t
            self._send("campbell", camp_pic.marked([(rpm_t, f1), (rpm_t, f2)], rpm_now))
        self.handles["campbell"].visible = camp_pic is not None
        self._sent = (version, column, t.size)
        self._map_sent_at = time.monotonic()
        return False

    def _send(self, name: str, image: NDArray[np.uint8]) -> None:
        handle = self.handles[name]
        handle.image = image
        size = len(getattr(handle, "_data", b"") or b"")  # the encoded JPEG viser sends
        self.images_sent += 1
        self.bytes_sent += size
        if not self.first_bytes:
            self.first_bytes = size
