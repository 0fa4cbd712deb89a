"""Issue 29, in the real (headless) Chromium: what a user who replays or monitors meets.

1. A seek, forward or back, shows the decision ``augerviz diagnose`` gives at the seek time
   (the stretch before it computed with a note on the page, the timeline drawn up to it).
2. Live shows every decision ``diagnose`` gives on the finished file, waits for the file to
   appear, takes the finished file's title and draws the truth.
3. The readouts agree: the legend and the status name the same classifiers; the LDV spot is
   the recording's; the jam band sits at the truth's place; the title names the jam's place.
4. Training: the header's model is the case's, the telemetry table fits, the verdict's glyph
   is one the page's fonts have.
5. Every number box keeps to its slider; the camera frames the whole rig.

Waits are on states of the page or the server, never fixed sleeps. Needs ``/usr/bin/chromium``
(skipped without it unless ``AUGERVIZ_REQUIRE_BROWSER=1``).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("viser")

from augerviz.diagnostics.diagnosis import Diagnostic
from augerviz.explorer.app import LABELS
from augerviz.explorer.colours import FAULT_COLOURS
from augerviz.explorer.quiz import QUIZ_LABELS
from augerviz.explorer.replay import REPLAY_LABELS as R
from augerviz.explorer.synthetic import SYNTHETIC_LABELS as S
from augerviz.explorer.timeline import CLASSIFIER_NAMES, SIGNAL_EXTRAS
from helpers.browser import (
    chart,
    choose,
    need_browser,
    page_text,
    served_page,
    slider_box,
    start_live_writer,
    type_number,
    wait_for_text,
)
from helpers.explorer_client import JAM, RECORDINGS, wait_for
from helpers.view import vertical_angles_rad

SOURCES = ("signal", "telemetry", "fused")


def _diagnose(path: Path) -> list[Diagnostic]:
    """What ``augerviz diagnose`` gives on ``path`` (the same pipeline, networks included)."""
    from augerviz.diagnostics.networks import load_networks
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource

    source = RecordingSource(path)
    return Pipeline.for_source(source, networks=load_networks()).run(source)


def _counts(text: str) -> tuple[int, int, int, int]:
    m = re.search(
        r"Diagnostics received: (\d+) \(signal (\d+), telemetry (\d+), fused (\d+)\)", text
    )
    assert m, text
    return int(m[1]), int(m[2]), int(m[3]), int(m[4])


def _watch_for(page: Any, needle: str) -> None:
    """Record in the page whether ``needle`` is ever shown (a note shown for a moment)."""
    page.evaluate(
        """needle => { window.__seen = false; new MutationObserver(() => {
             if (document.body.innerText.includes(needle)) window.__seen = true; })
           .observe(document.body, {subtree: true, childList: true, characterData: true}); }""",
        needle,
    )


def _is_prefix(shown: list[Diagnostic], reference: list[Diagnostic]) -> bool:
    return [e.to_dict() for e in shown] == [e.to_dict() for e in reference[: len(shown)]]


def test_a_seek_shows_the_decision_diagnose_gives_there() -> None:
    """Item 1 (and 3's readouts): devon2006_jam paused at 0 s, type 170 in *Time (s)*: the
    page says it is computing, then shows the jam decided as ``diagnose`` decides it at
    170 s, the timeline drawn to 170 s, the status counting what the timeline holds, each
    classifier named alike in the legend and the status. Back to 100 s: the same."""
    need_browser()
    reference = _diagnose(RECORDINGS / JAM)
    with served_page(recording=RECORDINGS / JAM, recordings_dir=RECORDINGS) as (
        _app,
        page,
        session,
    ):
        wait_for_text(page, "Devon Island 2006")
        replay = session.driver
        wait_for(lambda: replay.player is not None and not replay.computing)
        # 3: the title names the jam's place; the readout is at the recording's LDV spot.
        text = page_text(page)
        assert "L′ = 1.05 m from the head" in text and "jamming at 2.77" not in text
        assert re.search(r"LDV spot 0\.30 m from the head", text), text
        _watch_for(page, "Still working: computing the decisions up to 170.0 s")
        type_number(page, R["time"], 170)
        wait_for_text(page, r"t = 170\.0 s of 240\.0 s · paused")
        wait_for(lambda: not replay.computing and replay.feed.total > 0)
        wait_for_text(page, r"fused: jamming")
        assert page.evaluate("() => window.__seen")  # the progress note was on the page

        shown = {s: replay.feed.events(s) for s in SOURCES}
        for source in SOURCES:
            mine = [e for e in reference if e.source == source]
            assert _is_prefix(shown[source], mine), source
            # Up to the seek time: nothing left out before it, nothing after it.
            assert shown[source][-1].time_s <= 170.0
            later = mine[len(shown[source]) :]
            assert not later or later[0].time_s >= 170.0 - 20.0, (source, later[:1])
        assert [e for e in mine if e.time_s < 150.0]  # the stretch before the jam is drawn
        signal = shown["signal"][-1]
        # The status names the decision's classifier, as the legend does.
        text = page_text(page)
        assert f"signal, {CLASSIFIER_NAMES['anomaly']}: {signal.condition}" in text, text
        assert f"{CLASSIFIER_NAMES['filtered']}: " in text and CLASSIFIER_NAMES["joint"] in text
        total, *per_source = _counts(text)
        assert per_source == [len(shown[s]) for s in SOURCES] and total == sum(per_source)

        page.get_by_role("tab", name="Diagnostics").click(force=True)
        page.wait_for_function(
            """n => Object.values(window.__viserTestpoints.uplots).some(({chart}) =>
                 chart.root.textContent.startsWith('Telemetry') && chart.data[0].length === n)""",
            arg=len(shown["telemetry"]),
            timeout=60_000,
        )
        signal_chart = chart(page, "Signal-based")
        assert signal_chart is not None
        legend = " | ".join(signal_chart["legend"])
        for label in (f"{CLASSIFIER_NAMES['filtered']}: jamming", *SIGNAL_EXTRAS):
            assert label in legend, legend
        # The anomaly test's curve is the status's number.
        anomaly_curve = signal_chart["data"][-2]
        assert anomaly_curve[-1] == pytest.approx(signal.anomaly["probability"], abs=1e-6)
        # The x axis ends at the recording's end, not hundreds of seconds past it.
        assert signal_chart["max"] <= 240.0

        # 3: the jam band is where the truth puts the jam, L′ = 1.05 m from the head.
        red = np.asarray(FAULT_COLOURS["jamming"])

        def jam_drawn() -> bool:
            return bool((np.abs(session.scene.segment_colours - red).sum(axis=1) < 150).any())

        wait_for(jam_drawn)
        centres = session.scene.segment_centres_m
        reddest = centres[np.argmin(np.abs(session.scene.segment_colours - red).sum(axis=1))]
        assert reddest == pytest.approx(1.05, abs=0.25)

        # Back to 100 s: the decision there, the timeline cut there, the counts agreeing.
        type_number(page, R["time"], 100)
        wait_for_text(page, r"t = 100\.0 s of 240\.0 s")
        wait_for(lambda: not replay.computing and replay.feed.latest["fused"].time_s < 100.0)
        wait_for_text(page, r"fused: nominal")
        back = {s: replay.feed.events(s) for s in SOURCES}
        for source in SOURCES:
            mine = [e for e in reference if e.source == source]
            assert _is_prefix(back[source], mine) and back[source][-1].time_s < 100.0
        wait_for(lambda: _counts(page_text(page))[1:] == tuple(len(back[s]) for s in SOURCES))


def test_live_shows_every_decision_of_the_finished_file(tmp_path: Path) -> None:
    """Item 2: ``serve --follow live.h5`` before the acquisition has created the file waits
    for it; the recording written at 30× then reaches the page decision for decision as
    ``diagnose`` gives them on the finished file; the title takes the finished duration,
    and the truth is drawn."""
    need_browser()
    live = tmp_path / "live.h5"
    with served_page(recording=live, recordings_dir=tmp_path, follow=True) as (_a, page, session):
        wait_for_text(page, "Waiting for .*live.h5.* to appear")
        writer = start_live_writer("devon2006_jam", live, speed=30.0)
        try:
            # (At 30× the file is written in 8 s: the playing status, "live · …", can come
            # and go between two polls of a loaded page; the finished status stays.)
            wait_for_text(page, r"live recording finished at 240\.0 s", timeout_ms=240_000)
        finally:
            assert writer.wait(120) == 0
        reference = _diagnose(live)
        expected = tuple(sum(e.source == s for e in reference) for s in SOURCES)
        replay = session.driver
        wait_for(lambda: tuple(len(replay.feed.events(s)) for s in SOURCES) == expected)
        for source in SOURCES:
            shown = replay.feed.events(source)
            assert _is_prefix(shown, [e for e in reference if e.source == source])
        wait_for(lambda: _counts(page_text(page))[1:] == expected)
        text = page_text(page)
        assert "(240 s, with truth" in text, text
        last = [e for e in reference if e.source == "signal"][-1]
        assert f"signal, {CLASSIFIER_NAMES['anomaly']}: {last.condition}" in text
        if last.f2_hz is not None and math.isfinite(last.f2_hz):
            assert f"f2 = {last.f2_hz:.1f} Hz" in text
        # The truth's dots: the jam's 150–220 s on the telemetry plot.
        page.get_by_role("tab", name="Diagnostics").click(force=True)
        page.wait_for_function(
            """() => Object.values(window.__viserTestpoints.uplots).some(({chart}) =>
                 chart.root.textContent.startsWith('Telemetry') &&
                 chart.data.slice(7).some(c => Array.from(c).some(Number.isFinite)))""",
            timeout=60_000,
        )


def test_training_shows_the_cases_own_model_and_a_table_that_fits() -> None:
    """Item 4: after a Synthetic session at κD = 3000 kN/m², Training's header is the nominal
    model at the case's κD; the telemetry table is not clipped; the verdict's mark is drawn
    by a font of the page (not the empty box of a missing glyph)."""
    need_browser()
    from augerviz.explorer.app import parse_readout
    from augerviz.models.faults import DrillState, natural_frequencies_hz

    with served_page(use_networks=False) as (_app, page, session):
        type_number(page, LABELS["kd"], 3000)
        wait_for(lambda: session.controls.kd.value == 3000)
        choose(page, LABELS["mode"], "Training")
        # The mode changes when the server has handled the choice: read the driver then.
        wait_for(lambda: getattr(session.driver, "run", None) is not None)
        quiz = session.driver
        wait_for_text(page, r"Scenario \d+")
        case = quiz.run.case
        last = quiz.run.telemetry[-1]
        state = DrillState(last.auger_length_m, last.depth_m, case.scenario.kd_n_per_m2)
        f1 = natural_frequencies_hz(state)[0]
        wait_for(lambda: abs(parse_readout(page_text(page))[1][0] - f1) < 0.05)
        # The table's every column is shown: its box is as wide as its text.
        page.get_by_text("ROP").first.wait_for(timeout=30_000)
        clipped = page.evaluate(
            """() => Array.from(document.querySelectorAll('pre')).filter(
                 p => p.innerText.includes('ROP')).map(p => p.scrollWidth - p.clientWidth)"""
        )
        assert clipped and max(clipped) <= 1, clipped
        choose(page, QUIZ_LABELS["answer"], "jamming")
        wait_for(lambda: quiz.gui["answer"].value == "jamming")
        page.get_by_role("button", name=QUIZ_LABELS["submit"]).click(force=True)
        wait_for_text(page, "Correct|Not quite")
        glyph = "✔" if "Correct." in page_text(page) else "✘"
        # A glyph no font has draws as the same box as a private-use character.
        tofu = page.evaluate(
            """g => { const c = document.createElement('canvas').getContext('2d');
                 c.font = '16px sans-serif';
                 return c.measureText(g).width === c.measureText('\\uE000').width; }""",
            glyph,
        )
        assert not tofu


def test_number_boxes_keep_to_their_sliders_and_the_camera_frames_the_rig() -> None:
    """Item 5: 200 typed into *Stream speed* (1–20) becomes 20, with a note saying why; the
    camera the browser reports frames the 3.75 m auger pulled up to 0.1 m (bit to mast top)."""
    need_browser()
    from augerviz.explorer.camera import camera_framing, rig_extent_m

    # (The 3D view is not drawn: the camera the browser reports is its three.js camera,
    # drawn or not, and the test reads no pixel.)
    with served_page(use_networks=False) as (_app, page, session):
        # The camera at start-up shows the default rig whole.
        wait_for(lambda: session.framed is not None)
        type_number(page, LABELS["length"], 3.75)
        wait_for(lambda: session.controls.length.value == 3.75)
        type_number(page, LABELS["depth"], 0.1)
        wait_for(lambda: session.controls.depth.value == 0.1)
        wait_for(lambda: session.framed is not None and session.framed[0] == 3.75)
        framed = session.framed
        _, look_at = camera_framing(*framed, float(session.client.camera.fov))
        wait_for(lambda: np.allclose(session.client.camera.look_at, look_at, atol=1e-3))
        # The camera the browser reports has the whole rig at 0.1 m in view, bit to mast top.
        camera = session.client.camera
        bottom, top = rig_extent_m(3.75, 0.1)
        ends = np.array([[0.0, 0.0, bottom], [0.0, 0.1, top]])
        angles = vertical_angles_rad(np.asarray(camera.position), np.asarray(camera.look_at), ends)
        assert np.all(np.abs(angles) < 0.5 * float(camera.fov)), (angles, camera.fov)

        choose(page, LABELS["mode"], "Synthetic")
        # The mode changes when the server has handled the choice: read the driver then.
        from augerviz.explorer.synthetic import SyntheticDriver

        wait_for(lambda: isinstance(session.driver, SyntheticDriver))
        synthetic = session.driver
        wait_for(lambda: getattr(synthetic, "gui", {}).get("speed") is not None)
        type_number(page, S["speed"], 200)
        wait_for_text(page, "out of range")
        wait_for(lambda: synthetic.gui["speed"].value == 20.0)
        page.wait_for_function(
            "el => el.value === '20'", arg=slider_box(page, S["speed"]).element_handle()
        )
        wait_for(lambda: synthetic.player is not None and synthetic.player.speed == 20.0)
        wait_for_text(page, "running at 20×")
        assert "200×" not in page_text(page)
