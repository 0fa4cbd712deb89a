"""The Spectrogram tab in a real (headless) Chromium: in Replay it appears, shows a picture
of the recording's map (many colours, not a placeholder), and its time marker moves to where
a seek of the *Time* slider puts it.

Needs Debian's ``/usr/bin/chromium`` (skipped without it unless
``AUGERVIZ_REQUIRE_BROWSER=1``). Saves the guide's screenshot into
``$AUGERVIZ_SPECTROGRAM_SCREENSHOT`` when set
(``AUGERVIZ_SPECTROGRAM_SCREENSHOT=docs/_static/explorer_spectrogram.png``), else into the
test's temporary directory.
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from helpers.browser import choose, need_browser, served_page, type_number, wait_for_text
from helpers.explorer_client import WAIT_CEILING_S, wait_for

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
JAM = "devon2006_jam.h5"
_FETCH = """async (img) => {
    const r = await fetch(img.src);
    return Array.from(new Uint8Array(await r.arrayBuffer()));
}"""


def _pictures(page: Any) -> list[np.ndarray]:
    """The pictures of the visible viser image elements, decoded at their own size. An
    image replaced while it is read (its blob URL revoked: "Failed to fetch") is left out:
    the next read sees its successor."""
    error = pytest.importorskip("playwright.sync_api").Error
    out = []
    for img in page.locator("img[src^='blob:']").all():
        try:
            if not img.is_visible():
                continue
            data = bytes(img.evaluate(_FETCH))
        except error as e:
            if "Failed to fetch" not in str(e) and "not attached" not in str(e):
                raise
            continue
        out.append(np.asarray(Image.open(io.BytesIO(data)).convert("RGB")))
    return out


def _marker_column(picture: np.ndarray, box: tuple[int, int, int, int]) -> int:
    """The column of the plot area with the most white pixels (the time marker)."""
    left, top, right, bottom = box
    white = (picture[top:bottom, left:right] > 235).all(axis=2).sum(axis=0)
    return left + int(np.argmax(white))


def test_the_spectrogram_tab_in_replay(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    need_browser()
    from augerviz.explorer.app import LABELS
    from augerviz.explorer.replay import REPLAY_LABELS as R

    screenshot = Path(
        os.environ.get("AUGERVIZ_SPECTROGRAM_SCREENSHOT") or tmp_path / "spectrogram.png"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("AUGERVIZ_SESSIONS", str(tmp_path / "sessions"))
    monkeypatch.setenv("AUGERVIZ_RECORDINGS", str(RECORDINGS))
    # The 3D view is drawn only for the guide's picture: the test reads the map's images.
    guide = bool(os.environ.get("AUGERVIZ_SPECTROGRAM_SCREENSHOT"))
    with served_page(draw_3d=guide) as (_app, page, session):
        choose(page, LABELS["mode"], "Replay")
        page.get_by_text("Diagnostics received:").first.wait_for()
        choose(page, R["recording"], JAM)
        page.get_by_text("Devon Island 2006").first.wait_for()

        tab = page.get_by_role("tab", name="Spectrogram")
        tab.wait_for()
        tab.click(force=True)
        page.get_by_text("computed in").first.wait_for()
        replay = session.driver
        panel = replay.spectrogram
        assert panel is not None and panel.wait_idle(120.0)
        picture = panel.picture
        assert picture is not None

        def shown() -> np.ndarray:
            end = time.monotonic() + WAIT_CEILING_S
            while True:
                pics = [p for p in _pictures(page) if p.shape[:2] == picture.base.shape[:2]]
                if pics:
                    return pics[0]
                assert time.monotonic() < end, "no spectrogram picture on the page"
                page.wait_for_timeout(200)

        first = shown()
        left, top, right, bottom = picture.box
        plot = first[top:bottom, left:right].reshape(-1, 3)
        colours = np.unique(plot // 8, axis=0).shape[0]
        assert colours > 200, colours  # a map, not a blank or a flat placeholder
        assert plot.std(axis=0).mean() > 20.0

        type_number(page, R["time"], 150)
        expected = picture.marker_column(150.0)
        assert expected is not None
        wait_for_text(page, r"t = 150\.0 s")
        assert panel.wait_idle(120.0)
        end = time.monotonic() + WAIT_CEILING_S
        column = _marker_column(shown(), picture.box)
        while abs(column - expected) > 2 and time.monotonic() < end:
            page.wait_for_timeout(500)
            column = _marker_column(shown(), picture.box)
        assert abs(column - expected) <= 2, (column, expected)
        assert abs(_marker_column(first, picture.box) - expected) > 50

        strips = [p for p in _pictures(page) if p.shape[0] < 60]
        assert strips, "no playhead strip under the map"
        strip = strips[0].astype(int)
        red = ((strip[..., 0] > 150) & (strip[..., 1] < 90)).sum(axis=0)
        assert abs(int(np.argmax(red)) - expected) <= 3, (np.argmax(red), expected)

        # Play from the start: the pipeline's f1, f2 appear over the map.
        type_number(page, R["time"], 0)
        wait_for_text(page, r"t = 0\.0 s")
        type_number(page, R["speed"], 50)
        page.get_by_role("button", name=R["play"]).click(force=True)
        # (a ceiling against a hang: a loaded machine analyses a window in seconds)
        wait_for(lambda: replay.feed.counts["signal"] >= 12, 300.0)
        page.get_by_role("button", name=R["pause"]).click(force=True)
        type_number(page, R["time"], 150)  # the guide's picture: the jam's moment
        wait_for_text(page, r"t = 150\.0 s")
        for close in page.locator(".mantine-Notification-closeButton").all():
            close.click(force=True)  # the software-WebGL warning
        assert panel.wait_idle(120.0)
        session.plots.panel.set_width(880)  # the guide's picture: the tab widened
        page.wait_for_timeout(1500)
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(screenshot))
