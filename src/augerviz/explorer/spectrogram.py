"""The explorer's *Spectrogram* tab (Replay and Live): the LDV's time–frequency map.

The map of a recording (:func:`~augerviz.signals.spectrogram.spectrogram_of_blocks`, its
LDV read in blocks through :meth:`~augerviz.recording.reader.Recording.read_samples`, never
whole) is computed once per recording content, in a background thread, and kept in a
process-wide cache (:mod:`augerviz.explorer.spectrogram_maps`: keyed by the file's identity
and modification time, bounded in bytes, shared by every browser); the tab says while it is
computing. Over it: the
gear-mesh harmonics ``k Q f_r`` from the telemetry rpm and the recording's ``gear_teeth``
(:func:`~augerviz.signals.spectrogram.harmonic_tracks_hz`, Eq. 11; red, drawn where they
are at least :data:`MIN_TRACK_SPACING_PX` apart), the f1 (white) and f2 (orange) the
pipeline's signal diagnostics identified so far, and the current time (a white line). Under
it, a Campbell view (:func:`~augerviz.signals.spectrogram.campbell_map`): frequency against
rpm, where the harmonics are rays and the natural frequencies horizontal lines.

A seek moves the marker; the map is not recomputed. Pictures are drawn
(:mod:`augerviz.explorer.spectrogram_image`) off the player's thread, at most every
:data:`PAINT_INTERVAL_S` and only when something moved by a pixel: while a replay plays, the
playhead strip under the map (about 1 kB) follows the time and the map itself (its time line,
new picks, a live map's growth) is sent at most every :data:`MAP_INTERVAL_S`; paused or
seeking, at once.

Live (a growing recording): the map is built from the chunks the live player feeds
(:class:`~augerviz.signals.spectrogram.SpectrogramBuilder`), keeping the last
:data:`LIVE_SPAN_S`; it starts where the live view starts.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.explorer.spectrogram_image import MapPicture, map_picture
from augerviz.explorer.spectrogram_maps import (
    LIVE_SPAN_S,
    MAPS,
    LiveMap,
    MapCache,
    MapJob,
    RecordingMap,
    display_top_hz,
)

__all__ = [
    "JPEG_QUALITY",
    "MAP_INTERVAL_S",
    "MIN_TRACK_SPACING_PX",
    "PAINT_INTERVAL_S",
    "SpectrogramPanel",
]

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
#: The longest :meth:`SpectrogramPanel.close` waits for its painter and a cancelled map's
#: thread (one block of the file and one picture; a ceiling against a hang).
CLOSE_WAIT_S = 10.0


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
        self._job: MapJob | None = None
        self._live: LiveMap | None = None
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
            old = self._job
            if job is not old:
                self._job, self._live, self._label = job, None, label
                self._pictures, self._sent, self._events = None, None, ()
                self._strip_sent = -1
                self._dirty = True
                self._cv.notify_all()
        if old is not None:  # a seek (the same job: the marker moves, the map stays) or
            self._cache.release(old)  # another recording (the old map, if computing, stops)

    def show_live(self, info: Any, telemetry: Any, label: str, start_s: float) -> None:
        """Show a growing recording's map, built from the chunks then fed (:meth:`feed`)."""
        self._ensure_tab()
        live = LiveMap(
            info.sample_rate_hz,
            info.gear_teeth,
            lambda: display_top_hz(telemetry, info.sample_rate_hz),
            start_s,
        )
        with self._cv:
            old = self._job
            self._job, self._live, self._label = None, live, label
            self._pictures, self._sent, self._events = None, None, ()
            self._strip_sent = -1
            self._dirty = True
            self._cv.notify_all()
        if old is not None:
            self._cache.release(old)

    def show_source(self, source: Any, label: str, start_s: float) -> None:
        """:meth:`show_recording` or, for a growing file, :meth:`show_live` of a
        :class:`~augerviz.recording.RecordingSource` opened at ``start_s``."""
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
            live = LiveMap(live.rate, live.gear_teeth, live.top_of, chunk.start_time_s)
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

    def close(self, timeout: float = CLOSE_WAIT_S) -> bool:
        """Stop painting and give the map back (a computation nobody else waits for stops
        at its next block); True once both threads have ended within ``timeout``."""
        with self._cv:
            self._closed = True
            job, self._job = self._job, None
            self._cv.notify_all()
        end = time.monotonic() + timeout
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        if job is None:
            return not self._thread.is_alive()
        self._cache.release(job)
        ended = job.users > 0 or job.wait_ended(max(end - time.monotonic(), 0.0))
        return ended and not self._thread.is_alive()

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
        new picks or a live map's growth wait for :data:`MAP_INTERVAL_S`)."""
        current = self._current_map()
        if current is None:
            job = self._job
            return job is not None and not job.done.is_set()
        version, m = current
        drawn, sent = self._pictures, self._sent
        same_map = drawn is not None and drawn[0][0] == version[0]
        if drawn is None or not same_map:
            spec_pic, camp_pic = self._pictures_of(version, m)
        else:
            spec_pic, camp_pic = drawn[1], drawn[2]
        with self._cv:
            position, events, playing = self._position_s, self._events, self._playing
        t, f1, f2 = _picks(events)
        column = spec_pic.marker_column(position)
        if column != self._strip_sent:
            self._send("playhead", spec_pic.playhead(position))
            self._strip_sent = column
        fresh = sent is None or sent[0][0] != version[0]  # another map: drawn at once
        grown = sent is not None and sent[0] != version  # a live map grew
        moved = not playing and (sent is None or sent[1] != column)
        picked = sent is not None and sent[2] != t.size
        due = sent is None or time.monotonic() - self._map_sent_at >= MAP_INTERVAL_S
        if not (fresh or moved or ((picked or grown) and (due or not playing))):
            return picked or grown  # drawn once the interval has passed
        if drawn is not None and drawn[0] != version:
            spec_pic, camp_pic = self._pictures_of(version, m)
            column = spec_pic.marker_column(position)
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
