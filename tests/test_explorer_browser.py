"""End-to-end: the explorer in a real (headless) Chromium, driven through its controls:
Explore (the depth slider moves the readout), Replay (a recording plays, the diagnostics
timeline grows, the tube is coloured by the diagnosis) and a corrupt upload (notification).

Needs Debian's ``/usr/bin/chromium`` (``apt-get install -y chromium``); skipped without it
unless ``AUGERVIZ_REQUIRE_BROWSER=1``. Saves ``assets/screenshot.png`` for the README.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import numpy as np
import pytest

from augerviz.explorer.colours import FAULT_COLOURS

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parents[1]
SCREENSHOT = ROOT / "assets" / "screenshot.png"
RECORDINGS = ROOT / "recordings"
JAM = "devon2006_jam.h5"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _need_browser() -> None:
    if CHROMIUM.exists():
        return
    reason = f"{CHROMIUM} is missing (apt-get install -y chromium)"
    if os.environ.get("AUGERVIZ_REQUIRE_BROWSER") == "1":
        pytest.fail(reason + " and AUGERVIZ_REQUIRE_BROWSER=1")
    pytest.skip(reason)


def _by_label(page, label: str):
    """The input a viser control's label points at (exact label text)."""
    exact = re.compile(f"^{re.escape(label)}$")
    uuid = page.locator("label").filter(has_text=exact).first.get_attribute("for")
    return page.locator(f"[id='{uuid}']")


def _slider_input(page, label: str):
    """The number box next to a viser slider, found through the slider's label."""
    return _by_label(page, label).locator("xpath=..").locator("input:not([type=hidden])")


def _set_number(page, label: str, value: float) -> None:
    box = _slider_input(page, label)
    box.fill(str(value), force=True)
    box.press("Enter")


def _choose(page, label: str, option: str) -> None:
    """Pick ``option`` in a viser dropdown."""
    _by_label(page, label).click(force=True)
    page.get_by_role("option", name=option, exact=True).click(force=True)


def _received(page) -> int:
    m = re.search(r"Diagnostics received: (\d+)", page.inner_text("body"))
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
    changed, end = 0, time.monotonic() + 20.0
    frames0, sends0 = session.scene.frame_count, session.scene.geometry_sends
    while time.monotonic() < end:
        first = canvas.screenshot()
        page.wait_for_timeout(500)
        changed = _changed_pixels(first, canvas.screenshot())
        if changed > 200:
            break
    assert changed > 200, changed
    assert session.scene.frame_count > frames0
    assert session.scene.geometry_sends == sends0  # the frames were bone poses only


def test_explorer_in_the_browser() -> None:
    """Explore (depth slider → readout), then Replay a recording (timeline grows, the tube
    is coloured by the diagnosis), then a corrupt upload (error notification)."""
    _need_browser()
    sync_api = pytest.importorskip("playwright.sync_api")
    from augerviz.explorer.app import LABELS, ExplorerApp, parse_readout
    from augerviz.explorer.replay import REPLAY_LABELS as R
    from augerviz.models.faults import DrillState, natural_frequencies_hz

    started = time.monotonic()
    app = ExplorerApp(port=0, recordings_dir=RECORDINGS).start()
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1600, "height": 1000})
                page.goto(app.url)
                page.wait_for_selector("canvas", timeout=30_000)
                page.get_by_text(LABELS["depth"]).first.wait_for(timeout=30_000)
                for label in (LABELS["length"], LABELS["kd"], LABELS["jam_strength"]):
                    assert page.get_by_text(label).count() >= 1

                def readout() -> dict[int, tuple[float, float, float]]:
                    return parse_readout(page.inner_text("body"))

                page.wait_for_function(
                    "() => /f1 = \\d+\\.\\d\\d Hz/.test(document.body.innerText)",
                    timeout=30_000,
                )
                nominal = natural_frequencies_hz(DrillState(1.0, 0.3))[0]
                assert readout()[1][0] == pytest.approx(nominal, abs=0.01)

                _set_number(page, LABELS["depth"], 0.55)
                expected = natural_frequencies_hz(DrillState(1.0, 0.55))[0]
                end = time.monotonic() + 20.0
                while time.monotonic() < end:
                    f1 = readout().get(1, (float("nan"),))[0]
                    if abs(f1 - expected) < 0.01:
                        break
                    time.sleep(0.1)
                assert f1 == pytest.approx(expected, abs=0.01)
                (session,) = app.sessions.values()
                assert session.controls.depth.value == pytest.approx(0.55)
                assert re.search(r"f2 = \d+\.\d\d Hz \([+-]", page.inner_text("body"))

                # The tube animates from bone poses alone (the geometry was sent once):
                # two pictures a quarter period apart differ where the tube is.
                _sees_the_tube_move(page, session)

                # Software WebGL redraws a moving tube at ~1 frame/s, which makes every
                # browser action slow: stand the drawing still for the rest.
                _by_label(page, LABELS["animate"]).click(force=True)
                end = time.monotonic() + 10.0
                while session.controls.animate.value and time.monotonic() < end:
                    time.sleep(0.05)
                assert not session.controls.animate.value

                # Replay: open the jam recording and play it fast; the timeline grows.
                _choose(page, LABELS["mode"], "Replay")
                page.get_by_text("Diagnostics received:").first.wait_for(timeout=20_000)
                _choose(page, R["recording"], JAM)
                page.get_by_text("Devon Island 2006").first.wait_for(timeout=20_000)
                _set_number(page, R["speed"], 100)
                page.get_by_role("button", name=R["play"]).click(force=True)
                page.wait_for_function(
                    "() => { const m = /Diagnostics received: (\\d+)/"
                    ".exec(document.body.innerText); return m && +m[1] >= 40; }",
                    timeout=30_000,
                )
                first = _received(page)
                page.wait_for_function(
                    f"() => {{ const m = /Diagnostics received: (\\d+)/"
                    f".exec(document.body.innerText); return m && +m[1] > {first}; }}",
                    timeout=30_000,
                )
                replay = session.driver
                assert replay.feed.counts["signal"] >= 1
                assert session.plots.timeline.count("telemetry") >= 20

                # Seek to just before the jam, play slowly, pause while the tube is red.
                _set_number(page, R["speed"], 5)
                _set_number(page, R["time"], 146)
                end = time.monotonic() + 20.0
                while abs(replay.position_s - 146.0) > 1.0 and time.monotonic() < end:
                    time.sleep(0.05)
                page.get_by_role("button", name=R["play"]).click(force=True)
                page.wait_for_function(
                    "() => document.body.innerText.includes('fused: jamming')", timeout=30_000
                )
                page.get_by_role("button", name=R["pause"]).click(force=True)
                red = FAULT_COLOURS["jamming"]
                colours = session.scene.segment_colours.astype(int)
                assert (np.abs(colours - red).sum(axis=1) < 150).any(), colours

                # The picture for the README: mid-replay, coloured tube, Fig. 21 timeline.
                page.get_by_role("tab", name="Diagnostics").click(force=True)
                session.client.camera.position = (-1.5, -2.0, 0.1)
                session.client.camera.look_at = (0.0, 0.0, -0.9)
                page.wait_for_timeout(1500)
                for close in page.locator(".mantine-Notification-closeButton").all():
                    close.click(force=True)  # e.g. the "software WebGL" notice
                page.wait_for_timeout(500)
                SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(SCREENSHOT))

                # A corrupt upload: the reader's error, in a notification.
                page.locator("input[type=file]").set_input_files(
                    files=[{"name": "bad.h5", "mimeType": "application/x-hdf5", "buffer": b"no"}]
                )
                page.get_by_text("bad.h5: not an HDF5 file").first.wait_for(timeout=20_000)
                assert replay.label == JAM  # the loaded recording stays
            finally:
                browser.close()
    finally:
        app.stop()
    assert SCREENSHOT.stat().st_size > 10_000
    assert time.monotonic() - started < 90.0
