"""The explorer's Spectrogram tab: the recording map, its pictures, the cache and the wiring
into Replay (a headless viser client; the browser check is in
``test_explorer_spectrogram_browser.py``)."""

from __future__ import annotations

import io
import threading
from pathlib import Path

import numpy as np
from PIL import Image

from augerviz.explorer.app import ExplorerApp
from augerviz.explorer.replay import ReplayDriver
from augerviz.explorer.spectrogram import SpectrogramPanel
from augerviz.explorer.spectrogram_image import MARKER_COLOUR, map_picture, nice_ticks
from augerviz.explorer.spectrogram_maps import MapCache, display_top_hz, recording_map
from augerviz.recording import Recording
from augerviz.recording.telemetry import Telemetry
from augerviz.recording.writer import write_recording
from helpers.explorer_client import HeadlessClient, wait_for

ROOT = Path(__file__).resolve().parents[1]
JAM = ROOT / "recordings" / "devon2006_jam.h5"


def test_nice_ticks_are_round_and_inside() -> None:
    np.testing.assert_allclose(nice_ticks(0.0, 600.0), [0, 100, 200, 300, 400, 500, 600])
    ticks = nice_ticks(13.0, 187.0)
    assert ticks[0] >= 13.0 and ticks[-1] <= 187.0 and np.allclose(np.diff(ticks), 50.0)


def test_the_map_of_a_recording_shows_its_harmonics_on_their_tracks() -> None:
    """devon2006_jam: where the drawn harmonic track is, the level stands well above the
    column's median (the mesh lines are there), and the tracks are Q·rpm/60 multiples."""
    m = recording_map(JAM)
    s = m.spectrogram
    with Recording.open(JAM) as rec:
        info, tel = rec.info, rec.telemetry
    assert m.gear_teeth == info.gear_teeth
    assert 0 < m.max_frequency_hz <= info.sample_rate_hz / 2
    assert s.frequency_hz[-1] <= m.max_frequency_hz + s.resolution_hz
    rpm = np.interp(s.time_s, tel.time_s, tel.rotation_speed_rpm)
    np.testing.assert_allclose(m.tracks_hz[0], rpm * info.gear_teeth / 60.0)
    fast = np.flatnonzero(rpm > 15.0)  # mesh above 22 Hz: resolved lines
    bins = np.argmin(np.abs(s.frequency_hz[:, None] - m.tracks_hz[0][fast]), axis=0)
    excess = s.level_db[bins, fast] - np.median(s.level_db[:, fast], axis=0)
    assert np.median(excess) > 10.0
    assert m.campbell is None  # two speeds (20 and 2.4 rpm): no Campbell view


def test_display_band_comes_from_the_drill_not_a_constant(tmp_path: Path) -> None:
    with Recording.open(JAM) as rec:
        tel, info = rec.telemetry, rec.info
    top = display_top_hz(tel, info.sample_rate_hz)
    assert 60.0 <= top <= 0.45 * info.sample_rate_hz
    fixed = {"auger_length_m": 1.0, "depth_m": 0.3}  # a short auger rings higher
    short = Telemetry(
        **{
            name: np.full(len(tel), fixed[name]) if name in fixed else getattr(tel, name)
            for name in tel.__dataclass_fields__
        }
    )
    other = display_top_hz(short, info.sample_rate_hz)
    assert top + 10.0 < other <= 0.45 * info.sample_rate_hz


def test_a_picture_marks_the_time_and_the_picks_without_redrawing_the_map() -> None:
    levels = np.random.default_rng(0).normal(-100, 5, size=(64, 100)).astype(np.float32)
    x = np.linspace(0.5, 99.5, 100)
    pic = map_picture(
        levels,
        x,
        np.linspace(0, 100, 64),
        x_range=(0.0, 100.0),
        max_frequency_hz=100.0,
        x_label="time (s)",
        title="t",
        tracks=[(x, np.full(100, 30.0))],
    )
    a = pic.marked([], 20.0)
    b = pic.marked([], 70.0)
    changed = np.flatnonzero(np.any(a != b, axis=(0, 2)))
    col20, col70 = pic.marker_column(20.0), pic.marker_column(70.0)
    assert col20 is not None and col70 is not None
    assert set(changed) <= set(range(col20 - 10, col20 + 11)) | set(range(col70 - 10, col70 + 11))
    _, top, _, bottom = pic.box
    assert tuple(b[(top + bottom) // 2, col70]) == MARKER_COLOUR
    with_picks = pic.marked([(np.array([50.0]), np.array([60.0]))], None)
    assert np.any(with_picks != pic.base)
    assert pic.marker_column(-5.0) is None


class _FakeGui:
    """Enough of viser's GUI API for a panel: elements that store what they are given."""

    class _Element:
        def __init__(self, **props: object) -> None:
            self.__dict__.update(props)
            self.visible = True

        @property
        def image(self) -> np.ndarray:
            return self._image

        @image.setter
        def image(self, value: np.ndarray) -> None:
            self._image = value
            buf = io.BytesIO()
            Image.fromarray(value).save(buf, format="JPEG", quality=85)
            self._data = buf.getvalue()

    class _Tab:
        def __enter__(self) -> None:
            return None

        def __exit__(self, *exc: object) -> None:
            return None

    def __init__(self) -> None:
        self.elements: list[_FakeGui._Element] = []

    def add_tab(self, _name: str) -> _FakeGui._Tab:
        return self._Tab()

    def add_markdown(self, content: str) -> _FakeGui._Element:
        self.elements.append(self._Element(content=content))
        return self.elements[-1]

    def add_image(self, image: np.ndarray, **_kw: object) -> _FakeGui._Element:
        element = self._Element()
        element.image = image
        self.elements.append(element)
        return element


def _tone_recording(path: Path, seconds: float = 120.0, rate: float = 1000.0) -> None:
    """An independent signal (not the simulator): a 37 Hz resonance in noise, the mesh of a
    drill ramping 10 → 30 rpm with 60 teeth, on two channels."""
    t = np.arange(int(seconds * rate)) / rate
    rpm = 10.0 + 20.0 * t / seconds
    phase = 2 * np.pi * np.cumsum(rpm / 60.0 * 60) / rate
    x = 1e-4 * np.sin(phase) + 3e-5 * np.sin(2 * np.pi * 37.0 * t)
    x = np.stack([x, 0.5 * x], axis=1) + np.random.default_rng(2).normal(
        scale=1e-6, size=(t.size, 2)
    )
    rows = np.arange(0.0, seconds, 1.0)
    write_recording(
        path,
        ldv=x,
        sample_rate_hz=rate,
        sensor_position_m=0.1,
        title="tone",
        site="test",
        telemetry=Telemetry(
            time_s=rows,
            depth_m=np.full(rows.size, 0.3),
            auger_length_m=np.full(rows.size, 1.0),
            rotation_speed_rpm=10.0 + 20.0 * rows / seconds,
            auger_torque_Nm=np.zeros(rows.size),
            bit_torque_Nm=np.zeros(rows.size),
            downhole_force_N=np.zeros(rows.size),
            rate_of_penetration_mm_s=np.zeros(rows.size),
        ),
        channel_names=("lateral_x", "lateral_y"),
        gear_teeth=60,
    )


def test_the_panel_computes_once_per_content_and_follows_the_time(tmp_path: Path) -> None:
    path = tmp_path / "tone.h5"
    _tone_recording(path)
    cache = MapCache()
    gui = _FakeGui()
    panel = SpectrogramPanel(gui, gui, cache)
    other = SpectrogramPanel(_FakeGui(), _FakeGui(), cache)
    try:
        panel.show_recording(path, "tone")
        other.show_recording(path, "tone")
        assert panel.wait_idle(120.0) and other.wait_idle(120.0)
        assert cache.computed == 1  # two sessions, one computation
        assert "computed in" in panel.status and panel.images_sent >= 1
        m = cache.request(path).result
        assert m is not None and m.gear_teeth == 60 and m.campbell is not None
        # the 37 Hz resonance: the Campbell view's horizontal line, at every speed
        c = m.campbell
        row = np.argmin(np.abs(c.frequency_hz - 37.0))
        assert np.all(c.level_db[row] > np.median(c.level_db, axis=0) + 10.0)
        sent, image = panel.images_sent, gui.elements[1].image.copy()
        panel.follow(30.0, ())
        assert panel.wait_idle(120.0)
        assert panel.images_sent > sent
        moved = gui.elements[1].image
        assert np.any(moved != image)
        again = panel.images_sent
        panel.follow(30.0001, ())  # the same pixel column: nothing is sent
        assert panel.wait_idle(120.0) and panel.images_sent == again
        strip = panel.images_sent
        panel.follow(60.0, (), playing=True)  # playing: the playhead moves, the map waits
        assert panel.wait_idle(120.0)
        assert panel.images_sent == strip + 1 and gui.elements[1].image is moved
        panel.follow(60.0, (), playing=False)  # paused there: the map's line follows
        assert panel.wait_idle(120.0) and gui.elements[1].image is not moved
        again = panel.images_sent
        panel.show_recording(path, "tone")  # a seek reopens the stream: the map stays
        assert panel.wait_idle(120.0) and panel.images_sent == again
        path.touch()  # new content (modification time): computed again
        cache.request(path).done.wait(60.0)
        assert cache.computed == 2
    finally:
        panel.close()
        other.close()


def test_the_cache_is_bounded_in_bytes(tmp_path: Path) -> None:
    paths = []
    for k in range(3):
        paths.append(tmp_path / f"r{k}.h5")
        _tone_recording(paths[-1], seconds=30.0)
    cache = MapCache(max_bytes=1)
    for p in paths:
        assert cache.request(p).done.wait(60.0)
    assert cache.computed == 3 and len(cache._jobs) == 1


def test_a_bad_file_says_so_in_the_tab(tmp_path: Path) -> None:
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    gui = _FakeGui()
    panel = SpectrogramPanel(gui, gui, MapCache())
    try:
        panel.show_recording(bad, "bad")
        assert panel.wait_idle(120.0)
        assert "No spectrogram of **bad**" in panel.status and "not an HDF5" in panel.status
    finally:
        panel.close()


def test_replay_shows_the_spectrogram_and_its_marker_follows_a_seek() -> None:
    with ExplorerApp(port=0, recording=JAM) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            wait_for(lambda: isinstance(session.driver, ReplayDriver))
            replay = session.driver
            wait_for(lambda: replay.spectrogram is not None)
            panel = replay.spectrogram
            wait_for(lambda: "computed in" in panel.status)
            assert panel.wait_idle(120.0)
            first = panel.bytes_sent
            assert first > 10_000  # a real picture, not a placeholder
            picture = panel.picture
            assert picture is not None and picture.marker_column(replay.position_s) is not None
            replay.seek(150.0)
            wait_for(lambda: abs(replay.position_s - 150.0) < 1.0)
            # paused: the map is sent again with its time line at 150 s (not recomputed)
            wait_for(lambda: panel.bytes_sent > first + 10_000)
            assert panel.picture is picture
            assert threading.active_count() < 200
        finally:
            client.close()


def test_a_live_map_grows_from_the_chunks_and_is_sent_at_the_map_pace(tmp_path: Path) -> None:
    """Live: the chunks a live view feeds build the map (no file read); while playing, its
    growth is sent at most every MAP_INTERVAL_S, the playhead strip at every paint."""
    from augerviz.recording.source import Chunk, RecordingSource

    path = tmp_path / "tone.h5"
    _tone_recording(path, seconds=60.0)
    source = RecordingSource(path)
    gui = _FakeGui()
    panel = SpectrogramPanel(gui, gui, MapCache())
    try:
        panel.show_live(source.info, source.telemetry, "tone", 0.0)
        assert panel.wait_idle(120.0) and "waiting" in panel.status
        chunks = list(source.chunks())
        for chunk in chunks[:10]:  # 20 s
            panel.feed(chunk)
            panel.follow(chunk.start_time_s + 2.0, (), playing=True)
        assert panel.wait_idle(120.0)
        assert "live" in panel.status and panel.picture is not None
        first = panel.picture.x_range
        panel.feed(chunks[10])
        panel.follow(chunks[10].start_time_s + 2.0, (), playing=True)
        # the grown map is drawn once MAP_INTERVAL_S has passed (a ceiling, not a timing)
        wait_for(lambda: panel.picture.x_range[1] > first[1])
        late = Chunk(100.0, chunks[0].samples, ())  # not the continuation: a new map
        panel.feed(late)
        assert panel.wait_idle(120.0)
        assert panel.picture is not None and panel.picture.x_range != first
    finally:
        panel.close()
