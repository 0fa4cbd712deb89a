"""Take the explorer guide's screenshots (``docs/_static/explorer_*.png``) and, with
``--readme``, the README's ``assets/screenshot.png``, in the headless Chromium.

Run: ``PYTHONPATH=src .venv/bin/python docs/make_screenshots.py [--readme]`` (about two
minutes; needs ``/usr/bin/chromium`` and playwright). Each picture waits on the state it
shows (a decision, a live view, a case), never on a fixed time; the PNGs are scaled to
960 px and palette-quantised to stay small.
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from PIL import Image  # noqa: E402

from augerviz.explorer.app import LABELS  # noqa: E402
from augerviz.explorer.replay import REPLAY_LABELS as R  # noqa: E402
from helpers.browser import choose, served_page, type_number, wait_for_text  # noqa: E402
from helpers.explorer_client import JAM, RECORDINGS, wait_for  # noqa: E402

STATIC = ROOT / "docs" / "_static"


def save(page: object, path: Path, width: int = 960) -> None:
    """The page as a small PNG at ``path``."""
    for close in page.locator(".mantine-Notification-closeButton").all():  # type: ignore[attr-defined]
        close.click(force=True)
    image = Image.open(io.BytesIO(page.screenshot()))  # type: ignore[attr-defined]
    image = image.resize((width, round(image.height * width / image.width)), Image.LANCZOS)
    path.parent.mkdir(parents=True, exist_ok=True)
    image.convert("RGB").quantize(colors=128).save(path, optimize=True)
    print(f"{path.relative_to(ROOT)}: {path.stat().st_size / 1e3:.0f} kB")


def diagnostics_tab(page: object) -> None:
    page.get_by_role("tab", name="Diagnostics").click(force=True)  # type: ignore[attr-defined]
    page.wait_for_function(  # type: ignore[attr-defined]
        "() => Object.values(window.__viserTestpoints.uplots).some(({chart}) =>"
        " chart.root.textContent.startsWith('Telemetry') && chart.data[0].length > 5)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--readme", action="store_true", help="also assets/screenshot.png")
    args = parser.parse_args()
    with served_page(recordings_dir=RECORDINGS) as (_app, page, session):
        wait_for_text(page, r"f1 = \d+\.\d\d Hz")
        save(page, STATIC / "explorer_explore.png")

        choose(page, LABELS["mode"], "Synthetic")
        wait_for(lambda: getattr(getattr(session.driver, "feed", None), "total", 0) > 20)
        diagnostics_tab(page)
        save(page, STATIC / "explorer_synthetic.png")

        choose(page, LABELS["mode"], "Replay")
        choose(page, R["recording"], JAM)
        wait_for_text(page, "Devon Island 2006")
        wait_for(lambda: type(session.driver).__name__ == "ReplayDriver")
        replay = session.driver
        type_number(page, R["time"], 190)
        wait_for(lambda: replay.player.position_s == 190.0 and not replay.computing)
        wait_for_text(page, "fused: jamming")
        diagnostics_tab(page)
        save(page, STATIC / "explorer_replay.png")
        if args.readme:
            save(page, ROOT / "assets" / "screenshot.png", width=1280)

        choose(page, LABELS["mode"], "Training")
        wait_for_text(page, r"Scenario \d+")
        page.get_by_role("tab", name="Spectrum").click(force=True)
        save(page, STATIC / "explorer_training.png")

    from augerviz.simulation.live import simulate_live
    from augerviz.simulation.scenarios import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        live = Path(tmp) / "live.h5"
        with served_page(recording=live, recordings_dir=tmp, follow=True) as (_a, page, s):
            writer = threading.Thread(
                target=simulate_live,
                args=(load_scenario("devon2006_jam"), live),
                kwargs={"speed": 4.0},
            )
            writer.start()
            try:
                wait_for_text(page, r"live · ")
                wait_for(lambda: getattr(getattr(s.driver, "feed", None), "total", 0) > 60)
                diagnostics_tab(page)
                save(page, STATIC / "explorer_live.png")
            finally:
                s.driver.stop()
                writer.join()


if __name__ == "__main__":
    main()
