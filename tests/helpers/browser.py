"""Driving the explorer in the real (headless) Chromium: launching it on a served app, and
finding viser's controls by their labels. Every wait is on a state of the page or of the
server, never a fixed sleep."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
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
#: Page waits (ms): generous, for a software-WebGL page on a contended machine.
PAGE_TIMEOUT_MS = 120_000
#: Software WebGL (SwiftShader) spends most of a browser test's CPU drawing the 3D view, and
#: no test reads its detail: test pages draw it at half resolution (viser's ``fixedDpr``) on a
#: coarser tube (same segments, fewer vertices). The README's screenshot
#: (``AUGERVIZ_SCREENSHOT``) is taken at full quality.
TEST_DPR = 0.5


#: Test pages whose test reads nothing of the 3D view do not draw it: its wrapper is hidden,
#: and viser stops drawing a canvas that is out of view (its ``useInView``). Software WebGL
#: otherwise spends about a core while a replay updates the scene (colours, depth), and the
#: control panel and the charts (what those tests read) stay as they are. The style sheet is
#: on every test page, enabled or not (:func:`draw_3d_view` switches it).
HIDE_3D_VIEW_JS = """hidden => document.addEventListener("DOMContentLoaded", () => {
  const style = document.createElement("style");
  style.id = "augerviz-test-no-3d";
  style.textContent =
    "div:has(> div > div > canvas[data-engine]) { display: none !important; }";
  document.head.appendChild(style);
  style.disabled = !hidden;
})"""


def draw_3d_view(page: Any, drawn: bool) -> None:
    """Draw the 3D view of a :func:`served_page` page or stop drawing it (see
    :data:`HIDE_3D_VIEW_JS`); always drawn at :func:`full_quality`."""
    page.evaluate(
        "hidden => { document.getElementById('augerviz-test-no-3d').disabled = !hidden; }",
        _hides_3d_view(drawn),
    )


def _hides_3d_view(drawn: bool) -> bool:
    return not (drawn or full_quality())


def full_quality() -> bool:
    """Whether pages draw as a user sees them (a screenshot for the README is being taken)."""
    return bool(os.environ.get("AUGERVIZ_SCREENSHOT"))


def page_url(url: str) -> str:
    """``url`` of an explorer page, drawn at :data:`TEST_DPR` unless :func:`full_quality`."""
    if full_quality():
        return url
    return url + ("&" if "?" in url else "/?") + f"fixedDpr={TEST_DPR:g}"


def light_tube() -> Any:
    """The tube resolution of test pages (:data:`TEST_DPR`); ``None`` (the default) at full
    quality."""
    from augerviz.explorer.mesh import TubeResolution

    return None if full_quality() else TubeResolution(sides=8, rings=48, flute_steps_per_turn=8)


def need_browser() -> None:
    """Skip without Debian's Chromium (fail instead with ``AUGERVIZ_REQUIRE_BROWSER=1``)."""
    if CHROMIUM.exists():
        return
    reason = f"{CHROMIUM} is missing (apt-get install -y chromium)"
    if os.environ.get("AUGERVIZ_REQUIRE_BROWSER") == "1":
        pytest.fail(reason + " and AUGERVIZ_REQUIRE_BROWSER=1")
    pytest.skip(reason)


def by_label(page: Any, label: str) -> Any:
    """The input a viser control's label points at (exact label text)."""
    # The label's text, maybe followed by the hint's icon (no text of its own).
    exact = re.compile(f"^\\s*{re.escape(label)}\\s*$")
    uuid = page.locator("label").filter(has_text=exact).first.get_attribute("for")
    return page.locator(f"[id='{uuid}']")


def slider_box(page: Any, label: str) -> Any:
    """The number box next to a viser slider."""
    return by_label(page, label).locator("xpath=..").locator("input:not([type=hidden])")


def type_number(page: Any, label: str, value: float) -> None:
    """Type ``value`` into a slider's number box and press Enter, as a user does."""
    box = slider_box(page, label)
    box.fill(f"{value:g}", force=True)
    box.press("Enter")


def choose(page: Any, label: str, option: str) -> None:
    """Pick ``option`` in a viser dropdown."""
    by_label(page, label).click(force=True)
    page.get_by_role("option", name=option, exact=True).click(force=True)


def wait_for_text(page: Any, pattern: str, timeout_ms: int = PAGE_TIMEOUT_MS) -> None:
    """Wait until the page's text matches the regular expression ``pattern``."""
    page.wait_for_function(
        "p => new RegExp(p).test(document.body.innerText)", arg=pattern, timeout=timeout_ms
    )


def page_text(page: Any) -> str:
    return str(page.inner_text("body"))


#: The timeline charts as drawn: viser registers every uPlot under
#: ``window.__viserTestpoints.uplots``; ``data`` is what the chart plots, ``min`` / ``max``
#: the x window it shows, ``auto`` whether that window is uPlot's auto scale (not the one
#: sent with the data).
CHARTS_JS = """() => {
  const reg = (window.__viserTestpoints || {}).uplots || {};
  const out = {};
  for (const {chart} of Object.values(reg)) {
    const title = chart.root.querySelector('.u-title');
    const legend = Array.from(chart.root.querySelectorAll('.u-legend .u-label'))
      .map(e => e.textContent);
    out[title ? title.textContent : '?'] = {
      data: chart.data.map(c => Array.from(c)), legend: legend,
      min: chart.scales.x.min, max: chart.scales.x.max, width: chart.width,
      auto: chart.scales.x.auto(chart, false),
    };
  }
  return out;
}"""


def charts(page: Any) -> dict[str, dict[str, Any]]:
    """Every uPlot chart of the page by title: its data columns, legend labels, x window,
    width (px) and whether the window is uPlot's auto scale."""
    return dict(page.evaluate(CHARTS_JS))


def chart(page: Any, prefix: str) -> dict[str, Any] | None:
    """The chart whose title starts with ``prefix`` (None: not drawn yet)."""
    return next((c for t, c in charts(page).items() if t.startswith(prefix)), None)


@contextmanager
def served_page(*, draw_3d: bool = False, **app_kwargs: Any) -> Iterator[tuple[Any, Any, Any]]:
    """An :class:`~augerviz.explorer.app.ExplorerApp` (``app_kwargs``) and a Chromium page on
    it, past the first readout: ``(app, page, session)``, the tube standing still (software
    WebGL redraws a moving tube at about a frame a second, which slows every action). The 3D
    view is drawn only with ``draw_3d`` (or at :func:`full_quality`): see
    :data:`HIDE_3D_VIEW_JS`."""
    sync_api = pytest.importorskip("playwright.sync_api")
    from augerviz.explorer.app import LABELS, ExplorerApp

    app_kwargs.setdefault("resolution", light_tube())
    app = ExplorerApp(port=0, **app_kwargs).start()
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.set_default_timeout(PAGE_TIMEOUT_MS)
                hidden = str(_hides_3d_view(draw_3d)).lower()
                page.add_init_script(f"({HIDE_3D_VIEW_JS})({hidden});")
                page.goto(page_url(app.url))
                page.wait_for_selector("canvas", state="attached", timeout=PAGE_TIMEOUT_MS)
                page.get_by_text(LABELS["depth"]).first.wait_for(timeout=PAGE_TIMEOUT_MS)
                (session,) = app.wait_for_sessions(1)
                session.controls.animate.value = False  # (sent to the page)
                yield app, page, session
            finally:
                browser.close()
    finally:
        app.stop()


def start_live_writer(scenario: str, path: Path, speed: float) -> Any:
    """``augerviz simulate SCENARIO -o PATH --realtime --speed X`` in its own process, as an
    acquisition writes (a writer in the watching process shares its HDF5 library state)."""
    import subprocess
    import sys

    code = "import sys; from augerviz.cli import main; sys.exit(main())"
    args = [sys.executable, "-c", code, "simulate", scenario, "-o", str(path), "--realtime"]
    src = str(Path(__file__).resolve().parents[2] / "src")
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen([*args, "--speed", f"{speed:g}"], env=env)
