"""End-to-end: the explorer in a real (headless) Chromium, driven through its controls:
Explore (the depth slider moves the readout), Replay (a recording plays, the diagnostics
timeline grows, the tube is coloured by the diagnosis) and a corrupt upload (notification).

Needs Debian's ``/usr/bin/chromium`` (``apt-get install -y chromium``); skipped without it
unless ``AUGERVIZ_REQUIRE_BROWSER=1``. Takes the README's screenshot into
``$AUGERVIZ_SCREENSHOT`` when set (``AUGERVIZ_SCREENSHOT=assets/screenshot.png``), else into the
test's temporary directory: a test run never rewrites the checkout.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from augerviz.explorer.colours import FAULT_COLOURS
from helpers.browser import (
    by_label,
    charts,
    choose,
    draw_3d_view,
    need_browser,
    page_text,
    served_page,
    type_number,
    wait_for_text,
)
from helpers.explorer_client import WAIT_CEILING_S, wait_for

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = ROOT / "recordings"
JAM = "devon2006_jam.h5"


def _received(page: Any) -> int:
    m = re.search(r"Diagnostics received: (\d+)", page_text(page))
    return int(m[1]) if m else -1


def _changed_pixels(a: bytes, b: bytes) -> int:
    import io

    from PIL import Image

    pa = np.asarray(Image.open(io.BytesIO(a)).convert("RGB"), dtype=int)
    pb = np.asarray(Image.open(io.BytesIO(b)).convert("RGB"), dtype=int)
    return int((np.abs(pa - pb).sum(axis=2) > 30).sum())


def _sees_the_tube_move(page, session) -> None:
    """Mode 1 at 10 cm, no spin, 0.5 Hz: canvas pictures 0.5 s (a quarter period) apart
    differ in the tube's region (the 3D view; nothing else in it moves)."""
    c = session.controls
    c.rpm.value, c.amplitude.value, c.speed.value = 0.0, 10.0, 0.5
    session.client.camera.position = (-1.0, -1.3, 0.2)
    session.client.camera.look_at = (0.0, 0.0, 0.2)
    canvas = page.locator("canvas").first
    changed, end = 0, time.monotonic() + WAIT_CEILING_S
    frames0, sends0 = session.scene.frame_count, session.scene.geometry_sends
    while time.monotonic() < end:
        first = canvas.screenshot()
        page.wait_for_timeout(500)
        changed = _changed_pixels(first, canvas.screenshot())
        if changed > 200:
            break
    assert changed > 200, changed
    assert session.scene.frame_count > frames0
    # The frames were bone poses only: no geometry per frame (the first displaced frame may
    # carry the skin weights the depth change left pending while the tube stood still).
    assert session.scene.geometry_sends - sends0 <= 1


@contextmanager
def _served_page(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[Any, Any]]:
    """:func:`~helpers.browser.served_page` of an explorer started from ``tmp_path`` (not the
    checkout: it must find the bundled recordings by itself): ``(app, page)``."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("AUGERVIZ_SESSIONS", str(tmp_path / "sessions"))
    monkeypatch.delenv("AUGERVIZ_RECORDINGS", raising=False)
    with served_page() as (app, page, _session):
        yield app, page


def test_explorer_in_the_browser(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Explore (depth slider → readout), then Replay a recording (timeline grows, the tube
    is coloured by the diagnosis), then a corrupt upload (error notification). Run from a
    directory other than the checkout: the bundled recordings are found all the same."""
    need_browser()
    from augerviz.explorer.app import LABELS, parse_readout
    from augerviz.explorer.replay import REPLAY_LABELS as R
    from augerviz.models.faults import DrillState, natural_frequencies_hz

    screenshot = Path(os.environ.get("AUGERVIZ_SCREENSHOT") or tmp_path / "screenshot.png")
    with _served_page(tmp_path, monkeypatch) as (app, page):
        assert app.context.recordings_dir == RECORDINGS
        for label in (LABELS["length"], LABELS["kd"], LABELS["jam_strength"]):
            assert page.get_by_text(label).count() >= 1

        def readout() -> dict[int, tuple[float, float, float]]:
            return parse_readout(page_text(page))

        wait_for_text(page, r"f1 = \d+\.\d\d Hz")
        nominal = natural_frequencies_hz(DrillState(1.0, 0.3))[0]
        assert readout()[1][0] == pytest.approx(nominal, abs=0.01)

        type_number(page, LABELS["depth"], 0.55)
        expected = natural_frequencies_hz(DrillState(1.0, 0.55))[0]
        end = time.monotonic() + WAIT_CEILING_S
        while time.monotonic() < end:
            f1 = readout().get(1, (float("nan"),))[0]
            if abs(f1 - expected) < 0.01:
                break
            time.sleep(0.1)
        assert f1 == pytest.approx(expected, abs=0.01)
        (session,) = app.sessions.values()
        assert session.controls.depth.value == pytest.approx(0.55)
        assert re.search(r"f2 = \d+\.\d\d Hz \([+-]", page_text(page))

        # The tube animates from bone poses alone (the geometry was sent once):
        # two pictures a quarter period apart differ where the tube is.
        draw_3d_view(page, True)  # (test pages draw it only when the test reads it)
        session.controls.animate.value = True
        _sees_the_tube_move(page, session)

        # Software WebGL redraws a moving tube at ~1 frame/s, which makes every
        # browser action slow: stand the drawing still for the rest.
        by_label(page, LABELS["animate"]).click(force=True)
        end = time.monotonic() + WAIT_CEILING_S
        while session.controls.animate.value and time.monotonic() < end:
            time.sleep(0.05)
        assert not session.controls.animate.value
        # Nothing below reads the 3D view but the README's screenshot (at full quality).
        draw_3d_view(page, False)

        # Replay: open the jam recording and play it fast; the timeline grows.
        choose(page, LABELS["mode"], "Replay")
        page.get_by_text("Diagnostics received:").first.wait_for()
        choose(page, R["recording"], JAM)
        page.get_by_text("Devon Island 2006").first.wait_for()
        type_number(page, R["speed"], 100)
        # Growth is counted from before Play: at 100x the 4-minute recording can end within
        # the seconds a software-WebGL page takes to show an update, so "more than the
        # count read a moment ago" could wait for an event that never comes.
        before = _received(page)
        page.get_by_role("button", name=R["play"]).click(force=True)
        page.wait_for_function(
            f"() => {{ const m = /Diagnostics received: (\\d+)/"
            f".exec(document.body.innerText); return m && +m[1] >= {before + 40}; }}",
            timeout=120_000,
        )
        replay = session.driver
        assert replay.feed.counts["signal"] >= 1
        assert session.plots.timeline.count("telemetry") >= 20

        # Seek to just before the jam, play slowly, pause while the tube is red. Paused
        # first: a seek while the 100x run still plays would carry on from 146 s at once, and
        # no poll would see the position near 146 s.
        page.get_by_role("button", name=R["pause"]).click(force=True)
        wait_for(lambda: replay.gui["pause"].disabled)  # not playing (paused or ended)
        type_number(page, R["speed"], 5)
        type_number(page, R["time"], 146)

        def latest_fused() -> tuple[str, float]:
            event = replay.feed.latest.get("fused")
            return (event.condition, event.time_s) if event is not None else ("", -1.0)

        # Until the seek has reset the stream, the latest decision (and the page's status)
        # may be from after 146 s (the 100x run may have been inside the jam).
        wait_for(lambda: abs(replay.position_s - 146.0) <= 1.0 and latest_fused()[1] < 146.0)
        page.get_by_role("button", name=R["play"]).click(force=True)

        # The jam's first fused event is at 150 s.
        def jammed_after_the_seek() -> bool:  # (one event read: condition and time agree)
            condition, at_s = latest_fused()
            return condition == "jamming" and at_s >= 146.0

        wait_for(jammed_after_the_seek)
        wait_for_text(page, "fused: jamming")
        page.get_by_role("button", name=R["pause"]).click(force=True)
        red = FAULT_COLOURS["jamming"]
        end = time.monotonic() + WAIT_CEILING_S  # pausing flushes what the stream holds
        colours = session.scene.segment_colours.astype(int)
        while not (np.abs(colours - red).sum(axis=1) < 150).any() and time.monotonic() < end:
            time.sleep(0.05)
            colours = session.scene.segment_colours.astype(int)
        assert (np.abs(colours - red).sum(axis=1) < 150).any(), colours

        # The picture for the README: mid-replay, coloured tube, Fig. 21 timeline.
        page.get_by_role("tab", name="Diagnostics").click(force=True)
        page.wait_for_timeout(1500)
        for close in page.locator(".mantine-Notification-closeButton").all():
            close.click(force=True)  # e.g. the "software WebGL" notice
        page.wait_for_timeout(500)
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(screenshot))

        # A corrupt upload: the reader's error, in a notification.
        page.locator("input[type=file]").set_input_files(
            files=[{"name": "bad.h5", "mimeType": "application/x-hdf5", "buffer": b"no"}]
        )
        page.get_by_text("bad.h5: not an HDF5 file").first.wait_for()
        page.wait_for_timeout(1000)  # viser's own toast would stay 4 s: it is removed
        assert page.get_by_text("File uploaded successfully.").count() == 0
        assert replay.label == JAM  # the loaded recording stays
    assert screenshot.stat().st_size > 10_000


_SOURCES = {"signal": "Signal-based", "telemetry": "Telemetry-based", "fused": "Fused decision"}


def _timelines(page: Any) -> dict[str, dict[str, Any] | None]:
    """The three timelines as drawn (:func:`~helpers.browser.charts`): points ``n`` (and
    ``finite`` of them), the first and last times, the x window, width and auto flag."""
    drawn = charts(page)
    out: dict[str, dict[str, Any] | None] = {}
    for source, prefix in _SOURCES.items():
        c = next((v for k, v in drawn.items() if k.startswith(prefix)), None)
        if c is not None:
            x, y = c["data"][0], c["data"][1]
            finite = sum(1 for v in y if v is not None and np.isfinite(v))
            first, last = (x[0], x[-1]) if x else (None, None)
            c = {**c, "n": len(x), "finite": finite, "first": first, "last": last}
        out[source] = c
    return out


def _shows_its_data(chart: dict[str, Any]) -> bool:
    """The chart's x window holds every point it has (the freeze: 0–4 s of 0–598 s), and
    it is the window sent with the data, not viser's auto scale carried over from the last
    update (``auto`` false: how it stays right whichever tab was open; the freeze itself
    depends on the browser's timing and shows only sometimes)."""
    return chart["min"] <= chart["first"] and chart["max"] >= chart["last"] and not chart["auto"]


def test_the_diagnostics_timeline_keeps_growing_whichever_tab_is_open(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue #12.1: Replay fault_tour.h5 at 25×, open the Diagnostics tab at once; the
    plotted series (read from the page's uPlot instances) keep growing and stay in view,
    also after a tab switch and a seek."""
    need_browser()
    from augerviz.explorer.app import LABELS
    from augerviz.explorer.replay import REPLAY_LABELS as R

    with _served_page(tmp_path, monkeypatch) as (_app, page):
        choose(page, LABELS["mode"], "Replay")
        page.get_by_text("Diagnostics received:").first.wait_for()
        choose(page, R["recording"], "fault_tour.h5")
        page.get_by_text("All six faults").first.wait_for()
        # 25x: the 600 s recording lasts 24 s, twice what the checks below take on a loaded
        # machine (at 50x it ended before the tab switches while another job held a core).
        type_number(page, R["speed"], 25)
        page.get_by_role("button", name=R["play"]).click(force=True)
        tab = page.get_by_role("tab", name="Diagnostics")
        tab.wait_for()  # created with the first diagnosis
        tab.click(force=True)

        seen: list[dict[str, dict]] = []
        sources = ("telemetry", "fused")

        def grown() -> bool:  # a state the replay reaches however loaded the machine is
            return len(seen) >= 3 and all(
                seen[-1][s]["n"] > seen[0][s]["n"] + 20 and seen[-1][s]["last"] > 60.0
                for s in sources
            )

        end = time.monotonic() + WAIT_CEILING_S
        while not grown():
            assert time.monotonic() < end, seen[-1:]
            page.wait_for_timeout(1500)
            drawn = _timelines(page)
            assert all(c is not None for c in drawn.values()), drawn
            seen.append(drawn)
        for source in sources:
            counts = [s[source]["n"] for s in seen]
            assert counts == sorted(counts), counts
        for drawn in seen:
            for source, chart in drawn.items():
                assert chart["width"] > 100 and _shows_its_data(chart), (source, chart)

        # Other tabs while the data keeps coming, then back: nothing blank.
        before = _timelines(page)
        for _ in range(4):
            page.get_by_role("tab", name="Spectrum").click(force=True)
            page.wait_for_timeout(400)
            page.get_by_role("tab", name="Diagnostics").click(force=True)
            page.wait_for_timeout(200)
        end = time.monotonic() + WAIT_CEILING_S  # the replay goes on however slow the page
        after = _timelines(page)
        while not all(after[s]["n"] > before[s]["n"] for s in _SOURCES):
            assert time.monotonic() < end, (before, after)
            page.wait_for_timeout(500)
            after = _timelines(page)
        for source in _SOURCES:
            assert after[source]["finite"] == after[source]["n"]
            assert _shows_its_data(after[source]) and after[source]["min"] >= 0.0

        # A seek back: the timeline keeps what came before, then grows again.
        page.get_by_role("button", name=R["pause"]).click(force=True)
        type_number(page, R["time"], 100)
        page.wait_for_function(
            "() => Object.values(window.__viserTestpoints.uplots).some(({chart}) =>"
            " chart.root.textContent.startsWith('Telemetry') &&"
            " chart.data[0][chart.data[0].length - 1] < 100)",
            timeout=120_000,
        )
        cut = _timelines(page)
        page.get_by_role("button", name=R["play"]).click(force=True)
        end = time.monotonic() + WAIT_CEILING_S  # until both grew past the seek, however slow

        def past_the_seek(drawn: dict[str, Any]) -> bool:
            return all(drawn[s]["n"] > cut[s]["n"] and drawn[s]["last"] > 100.0 for s in sources)

        grown = _timelines(page)
        while not past_the_seek(grown):
            assert time.monotonic() < end, (cut, grown)
            page.wait_for_timeout(500)
            grown = _timelines(page)
        for source in sources:
            assert _shows_its_data(grown[source]), grown[source]
