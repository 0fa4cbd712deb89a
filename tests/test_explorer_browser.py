"""End-to-end: the explorer in a real (headless) Chromium, driven through its controls.

Needs Debian's ``/usr/bin/chromium`` (``apt-get install -y chromium``); skipped without it
unless ``AUGERVIZ_REQUIRE_BROWSER=1``. Saves ``assets/screenshot.png`` for the README.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
SCREENSHOT = Path(__file__).resolve().parents[1] / "assets" / "screenshot.png"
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


def _slider_input(page, label: str):
    """The number box next to a viser slider, found through the slider's label."""
    uuid = page.locator("label", has_text=label).first.get_attribute("for")
    return page.locator(f"[id='{uuid}']").locator("xpath=..").locator("input:not([type=hidden])")


def test_depth_slider_updates_the_readout_in_the_browser() -> None:
    _need_browser()
    sync_api = pytest.importorskip("playwright.sync_api")
    from augerviz.explorer import LABELS, ExplorerApp, parse_readout
    from augerviz.faults import DrillState, natural_frequencies_hz

    started = time.monotonic()
    app = ExplorerApp(port=0).start()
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

                box = _slider_input(page, LABELS["depth"])
                box.fill("0.55")
                box.press("Enter")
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

                # For the picture: a jam near the bit (the tube turns red around L′).
                jam = _slider_input(page, LABELS["jam_strength"])
                jam.fill("0.7")
                jam.press("Enter")
                page.wait_for_function(
                    "() => document.body.innerText.includes('jamming, s = 0.70')",
                    timeout=20_000,
                )
                # Let the plots and a few animation frames arrive, then take the picture.
                assert session.plots.wait_idle(20.0)
                page.wait_for_timeout(1500)
                for close in page.locator(".mantine-Notification-closeButton").all():
                    close.click()  # e.g. the "software WebGL" notice of headless Chromium
                page.wait_for_timeout(300)
                SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(SCREENSHOT))
            finally:
                browser.close()
    finally:
        app.stop()
    assert SCREENSHOT.stat().st_size > 10_000
    assert time.monotonic() - started < 60.0
