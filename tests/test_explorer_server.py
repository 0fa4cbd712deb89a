"""Server-level tests of the explorer (no browser): sessions, readout, colours, CLI.

Clients are :class:`HeadlessClient` s, minimal viser websocket clients (the wire format of
viser 1.x: zstd-compressed msgpack windows with trailing binary buffers) that announce a
camera, as a browser does, and can move sliders like a user.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

viser = pytest.importorskip("viser")

from augerviz.errors import InputError  # noqa: E402
from augerviz.explorer.app import (  # noqa: E402
    LABELS,
    ExplorerApp,
    format_frequency_line,
    parse_readout,
)
from augerviz.explorer.colours import FAULT_COLOURS, NEUTRAL_GREY, segment_colours  # noqa: E402
from augerviz.models.faults import Condition, DrillState, natural_frequencies_hz  # noqa: E402
from helpers.explorer_client import (  # noqa: E402
    JAM,
    RECORDINGS,
    TUBE_SEGMENT,
    WAIT_CEILING_S,
    HeadlessClient,
    grey_or_not,
    wait_for,
)


@pytest.fixture
def app():
    explorer = ExplorerApp(port=0).start()
    yield explorer
    explorer.stop()


def _f1(session: Any) -> float:
    return parse_readout(session.readout_text)[1][0]


def test_readout_format() -> None:
    assert format_frequency_line(1, 66.5893, 66.5893) == "f1 = 66.59 Hz (+0.00 Hz, +0.0 %)"
    assert format_frequency_line(2, 100.0, 110.0) == "f2 = 100.00 Hz (-10.00 Hz, -9.1 %)"
    assert format_frequency_line(1, 66.589, 66.592) == "f1 = 66.59 Hz (+0.00 Hz, +0.0 %)"
    assert parse_readout("x f3 = 1.50 Hz (+0.25 Hz, +20.0 %) y") == {3: (1.5, 0.25, 20.0)}


def test_session_readout_matches_the_model(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        expected = natural_frequencies_hz(DrillState(1.0, 0.3), n_modes=3)
        lines = parse_readout(session.readout_text)
        assert sorted(lines) == [1, 2, 3]
        for n in (1, 2, 3):
            assert lines[n][0] == pytest.approx(expected[n - 1], abs=0.005)
            assert lines[n][1:] == (0.0, 0.0)
        # A user edit from the websocket recomputes with the library.
        client.set_value(LABELS["depth"], 0.5)
        target = natural_frequencies_hz(DrillState(1.0, 0.5))[0]
        wait_for(lambda: abs(_f1(session) - target) < 0.005)
        # Jamming from the jam sliders: the dropdown follows, Δ is against nominal.
        client.set_value(LABELS["jam_strength"], 0.6)
        wait_for(lambda: session.controls.condition.value == "jamming")
        wait_for(lambda: session.view.settings.jam_strength == 0.6)
        jam = natural_frequencies_hz(DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.85))
        f, d, _ = parse_readout(session.readout_text)[1]
        assert f == pytest.approx(jam[0], abs=0.005)
        assert d == pytest.approx(jam[0] - target, abs=0.006)
    finally:
        client.close()


def test_two_sessions_keep_separate_state(app: ExplorerApp) -> None:
    a, b = HeadlessClient(app.port), HeadlessClient(app.port)
    try:
        sa, sb = app.wait_for_sessions(2)
        f1_b = _f1(sb)
        depth_label = LABELS["depth"]
        # Each client got its own slider (different uuids), not a shared one.
        assert a.wait_for_gui(depth_label) != b.wait_for_gui(depth_label)
        session_a = next(s for s in (sa, sb) if s.controls.depth._impl.uuid == a.gui[depth_label])
        session_b = sb if session_a is sa else sa
        a.set_value(depth_label, 0.6)
        target = natural_frequencies_hz(DrillState(1.0, 0.6))[0]
        wait_for(lambda: abs(_f1(session_a) - target) < 0.005)
        assert session_a.controls.depth.value == pytest.approx(0.6)
        assert session_b.controls.depth.value == pytest.approx(0.3)
        assert _f1(session_b) == f1_b
        # Both keep animating on their own.
        frames_a, frames_b = a.frame_updates[TUBE_SEGMENT], b.frame_updates[TUBE_SEGMENT]
        wait_for(lambda: a.frame_updates[TUBE_SEGMENT] > frames_a + 5)
        wait_for(lambda: b.frame_updates[TUBE_SEGMENT] > frames_b + 5)
    finally:
        a.close()
        b.close()


def test_segment_colours_follow_injected_probabilities(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        grey = np.asarray(NEUTRAL_GREY)
        assert (session.scene.segment_colours == grey).all()  # nominal: all grey
        colours = app.set_fault_colours(session.client_id, {"jamming": 0.9}, location_m=0.9)
        assert (session.scene.segment_colours == colours).all()
        z = session.scene.segment_centres_m
        near, far = int(np.argmin(np.abs(z - 0.9))), int(np.argmin(np.abs(z - 0.1)))
        red = np.asarray(FAULT_COLOURS["jamming"])
        assert np.abs(colours[near].astype(int) - red).sum() < np.abs(grey - red).sum() / 2
        assert (colours[far] == grey).all()
        expected = segment_colours(z, {"bit_inclusion": 1.0}, length_m=1.0, depth_m=0.3)
        got = app.set_fault_colours(session, {"bit_inclusion": 1.0})
        assert (got == expected).all()
        assert (session.scene.segment_colours[-1] != grey).any()
        with pytest.raises(InputError):
            app.set_fault_colours(session, {"wobbling": 0.5})
        # The handles carry the colours the browser is sent.
        handles = session.scene._tube_handles
        assert tuple(handles[-1].color) == tuple(int(c) for c in expected[-1])
    finally:
        client.close()


def test_length_change_rebuilds_the_tube_and_clamps_depth(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        session.controls.length.value = 2.0
        session.controls.depth.value = 1.5
        assert session.scene.mesh.length_m == 2.0
        assert session.controls.jam_location.min == pytest.approx(0.5)
        session.controls.length.value = 1.0  # depth 1.5 > L: clamped to the auger
        assert session.controls.depth.value == pytest.approx(1.0)
        assert session.view.state.depth_m == pytest.approx(1.0)
        assert session.error is None
        wait_for(lambda: client.frame_updates[TUBE_SEGMENT] > 0)
    finally:
        client.close()


def test_plots_are_filled_from_the_library(app: ExplorerApp) -> None:
    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        assert session.plots.wait_idle(WAIT_CEILING_S)
        assert not session.plots._worker.errors
        data = session.plots.depth_plot.data
        depth, f1 = data[0], data[1]
        i = int(np.argmin(np.abs(depth - 0.3)))
        assert f1[i] == pytest.approx(natural_frequencies_hz(DrillState(1.0, 0.3))[0])
        assert np.isfinite(data[3]).sum() == 4  # Table 1: four rows for the 1 m auger
        jam = session.plots.jam_plots[0].data
        assert jam[1][0] == pytest.approx(1.0)  # strength 0 is nominal
        assert np.all(np.isfinite(np.concatenate(jam[1:])))
    finally:
        client.close()


def test_cli_serve_registers_and_validates(tmp_path: Path) -> None:
    from augerviz.cli import explorer as cli

    parser = argparse.ArgumentParser()
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve", "--port", "0", "--recording", str(tmp_path / "none.h5")])
    assert args.host == "127.0.0.1"
    with pytest.raises(InputError, match="no such file"):
        args.handler(args)


def test_cli_serve_prints_the_url_and_exits_0_on_ctrl_c() -> None:
    import signal
    import subprocess
    import sys

    code = "import augerviz.cli as c; raise SystemExit(c.main(['serve', '--port', '0']))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        lines = []
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            line = proc.stdout.readline()
            lines.append(line)
            if "augerviz explorer: http://127.0.0.1:" in line or not line:
                break
        assert any("augerviz explorer: http://127.0.0.1:" in x for x in lines), lines
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30.0) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


# --------------------------------------------------------------------------- driven modes


def test_replay_advances_publishes_diagnostics_and_seeks() -> None:
    from augerviz.explorer.replay import REPLAY_LABELS as R
    from augerviz.explorer.replay import ReplayDriver

    with ExplorerApp(port=0, recordings_dir=RECORDINGS) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            client.set_value(LABELS["mode"], "Replay")
            wait_for(lambda: isinstance(session.driver, ReplayDriver))
            replay = session.driver
            assert JAM in replay.options and "fault_tour.h5" in replay.options
            client.set_value(R["recording"], JAM)
            wait_for(lambda: replay.label == JAM)
            # The drawn drill follows the recording: 3.75 m auger, 2.72 m deep, locked.
            wait_for(lambda: session.view.state.length_m == pytest.approx(3.75))
            assert session.controls.depth.value == pytest.approx(2.72, abs=0.011)
            assert session.controls.depth.disabled
            assert not session.controls.condition_folder.visible
            client.set_value(R["speed"], 100.0)
            client.click(R["play"])
            wait_for(lambda: replay.position_s >= 110.0)
            client.set_value(R["speed"], 10.0)  # the jam (150–220 s) lasts 7 s of wall time
            # The BC system flags the jam (t = 150 s) and the fused result colours the tube.
            wait_for(
                lambda: (
                    replay.feed.latest.get("fused") is not None
                    and replay.feed.latest["fused"].condition == "jamming"
                ),
            )
            wait_for(lambda: grey_or_not(session))
            counts = replay.feed.counts
            assert counts["telemetry"] >= 75 and counts["signal"] >= 7
            assert counts["fused"] == counts["telemetry"]
            t, *columns = session.plots.timeline.data("telemetry")
            assert t.size == counts["telemetry"] and np.all(np.diff(t) > 0)
            truth_jam = columns[6 + 3]  # the truth dots of jamming (faults 0..5, then truths)
            assert np.nanmax(truth_jam) == pytest.approx(0.8)
            assert "f1 = " in session.plots.spectrum.note.content
            assert "Diagnostics received:" in replay.gui["status"].content
            # Depth follows the telemetry as it plays (ROP 0.4 mm/s).
            assert session.view.state.depth_m > 2.72
            client.set_value(R["speed"], 100.0)
            wait_for(lambda: replay.player.finished)
            assert replay.position_s == pytest.approx(240.0)
            # Seek back: the pipeline restarts there; the timeline keeps only what was before.
            client.set_value(R["time"], 60.0)
            wait_for(lambda: replay.position_s == pytest.approx(60.0))
            wait_for(lambda: session.plots.timeline.data("telemetry")[0].max() < 60.0)
            replay.play(speed=20.0)
            wait_for(lambda: replay.position_s >= 70.0)
            replay.pause()
            fed = replay.player.chunks_fed
            time.sleep(0.5)  # a paused player feeds at most the chunk it was feeding, then holds
            assert replay.player.chunks_fed <= fed + 1
            t = session.plots.timeline.data("telemetry")[0]
            assert t.max() >= 66.0 and np.all(np.diff(t) > 0)
        finally:
            client.close()


def test_bad_recordings_give_a_notification_and_the_server_keeps_serving(
    tmp_path: Path,
) -> None:
    from augerviz.explorer.replay import REPLAY_LABELS as R

    (tmp_path / "bad.h5").write_text("this is not HDF5\n")
    (tmp_path / JAM).symlink_to(RECORDINGS / JAM)
    before = sorted(p.name for p in tmp_path.iterdir())
    with ExplorerApp(port=0, recordings_dir=tmp_path) as app:
        a = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            a.set_value(LABELS["mode"], "Replay")
            # The first listed file is opened by default: it is not a recording.
            title, body = a.wait_for_notification("not an HDF5 file")
            assert "bad.h5" in body and title == "Not a valid recording"
            replay = session.driver
            a.set_value(R["recording"], JAM)
            wait_for(lambda: replay.label == JAM)
            a.set_value(R["recording"], "bad.h5")
            a.wait_for_notification("bad.h5: not an HDF5 file")
            wait_for(
                lambda: replay.gui["recording"].value == JAM, timeout=30.0
            )  # the good one stays
            assert replay.label == JAM
            # Uploads: a corrupt file, and one announced above the limit.
            a.upload(R["upload"], "broken.h5", b"\x89HDF\r\n\x1a\n" + b"\0" * 700_000)
            _, body = a.wait_for_notification("broken.h5")
            assert body.startswith("broken.h5: ") and "/tmp" not in body
            a.upload(R["upload"], "huge.h5", b"\0" * 600_000, declared_size=300_000_000)
            title, body = a.wait_for_notification("upload limit")
            assert title == "Upload refused" and "huge.h5" in body and "200 MB" in body
            if replay.guarded:  # refused when announced: nothing of it is buffered
                assert not session.client.gui._current_file_upload_states
            # A valid upload is replayable (a private copy, never in recordings/).
            a.upload(R["upload"], "mine.h5", (RECORDINGS / JAM).read_bytes())
            wait_for(lambda: replay.label == "uploaded: mine.h5")
            assert replay.source.path.parent != tmp_path
            # The server keeps serving: the session animates, a new client works.
            frames = a.frame_updates[TUBE_SEGMENT]
            b = HeadlessClient(app.port)
            try:
                sb = next(s for s in app.wait_for_sessions(2) if s is not session)
                b.set_value(LABELS["depth"], 0.5)
                target = natural_frequencies_hz(DrillState(1.0, 0.5))[0]
                wait_for(lambda: abs(_f1(sb) - target) < 0.005)
                assert not b.notifications
            finally:
                b.close()
            wait_for(lambda: a.frame_updates[TUBE_SEGMENT] > frames + 5)
        finally:
            a.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_synthetic_session_streams_and_saves_a_valid_recording(tmp_path: Path) -> None:
    from augerviz.explorer.replay import ReplayDriver
    from augerviz.explorer.synthetic import SYNTHETIC_LABELS as S
    from augerviz.explorer.synthetic import SyntheticDriver
    from augerviz.recording.reader import Recording

    with ExplorerApp(port=0, recordings_dir=tmp_path) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            client.set_value(LABELS["mode"], "Synthetic")
            wait_for(lambda: isinstance(session.driver, SyntheticDriver))
            synthetic = session.driver
            client.set_value(S["speed"], 20.0)
            wait_for(lambda: synthetic.player.position_s >= 24.0)
            assert synthetic.feed.counts["signal"] >= 1
            client.set_value(LABELS["jam_strength"], 0.9)  # a jam, imposed live
            wait_for(lambda: synthetic.player.position_s >= 44.0)
            # Jamming stops the rotation: the telemetry system sees it at once.
            jam = synthetic.feed.latest["telemetry"]
            assert jam.condition == "jamming", jam
            wait_for(lambda: grey_or_not(session))
            client.click(S["save"])
            wait_for(lambda: synthetic.last_saved is not None)
            path = synthetic.last_saved
            client.wait_for_notification("Session saved")
            # Away and back: the same stream goes on (its generator and pipeline kept).
            t = synthetic.player.position_s
            session.set_driver("Explore")
            session.set_driver("Synthetic")
            assert session.driver is synthetic
            wait_for(lambda: synthetic.player.position_s >= t + 4.0)
            assert synthetic.recorder.duration_s >= t + 4.0
        finally:
            client.close()
        assert path.parent == tmp_path
        assert re.fullmatch(r"session_\d{8}_\d{6}(_\d+)?\.h5", path.name)
        with Recording.open(path) as rec:
            assert rec.info.duration_s >= 44.0
            assert rec.info.sample_rate_hz == 1000.0 and rec.info.n_channels == 3
            assert len(rec.telemetry) == rec.info.duration_s / 2
            assert rec.truth is not None and "jamming" in rec.truth.condition
            state = rec.truth.at(rec.info.end_time_s - 1.0)
            assert state.condition == "jamming" and state.severity == pytest.approx(0.9)
            assert rec.telemetry.depth_m[0] == pytest.approx(0.3)
        # Saved sessions appear in Replay's list.
        client = HeadlessClient(app.port)
        try:
            session = next(s for s in app.wait_for_sessions(1))
            session.set_driver("Replay")
            assert isinstance(session.driver, ReplayDriver)
            assert path.name in session.driver.options
        finally:
            client.close()


def test_training_scores_a_right_and_a_wrong_answer(app: ExplorerApp) -> None:
    from augerviz.explorer.quiz import QUIZ_LABELS as Q
    from augerviz.explorer.quiz import TrainingDriver

    client = HeadlessClient(app.port)
    try:
        (session,) = app.wait_for_sessions(1)
        client.set_value(LABELS["mode"], "Training")
        wait_for(lambda: isinstance(session.driver, TrainingDriver))
        quiz = session.driver
        assert quiz.wait_ready(30.0)
        truth = quiz.run.case.condition
        # The operator's view hides the answer: no fault colours, no diagnostics yet.
        assert not grey_or_not(session)
        assert session.plots.timeline is None or session.plots.timeline.count("fused") == 0
        shown = quiz.gui["question"].content + quiz.gui["telemetry"].content
        assert truth not in shown.replace(" ", "_")
        # Each column is as wide as its widest cell: the case's numbers set the spacing.
        header = next(
            line for line in quiz.gui["telemetry"].content.splitlines() if "depth" in line
        )
        assert [c.strip() for c in header.split("|")] == [
            "t", "depth", "rpm", "torq", "bit", "force", "ROP"
        ]  # fmt: skip
        assert "f1 = " in session.plots.spectrum.note.content
        assert session.controls.settings().condition_name == "nominal"
        client.set_value(Q["answer"], truth)
        client.click(Q["submit"])
        wait_for(lambda: "Correct" in quiz.gui["result"].content)
        assert (quiz.score.correct, quiz.score.attempted) == (1, 1)
        assert quiz.submit(truth) is None  # answered already: not counted twice
        assert session.plots.timeline.count("fused") == 20
        client.click(Q["new"])
        wait_for(lambda: quiz.run is not None and quiz.run.case.number == 2)
        assert quiz.wait_ready(30.0)
        wrong = next(c for c in ("jamming", "choking") if c != quiz.run.case.condition)
        outcome = quiz.submit(wrong)
        assert outcome is not None and not outcome.correct
        assert (quiz.score.correct, quiz.score.attempted) == (1, 2)
        assert "Not quite" in quiz.gui["result"].content
        assert "Score: 1 / 2" in quiz.gui["score"].content
    finally:
        client.close()


def test_training_explains_the_giveaway_in_the_runs_numbers() -> None:
    from augerviz.explorer.quiz import explain, quiz_case, run_case

    jam = run_case(quiz_case(1, "jamming", 0.9, 1.5, 0.6, location_m=1.3, rpm=20.0, seed=3))
    text = explain(jam)
    assert text.startswith("jamming: rotation speed dropped from 20 to ")
    assert "in one telemetry sample" in text and "f1 " in text and "Hz" in text
    nominal = explain(run_case(quiz_case(2, "nominal", 0.0, 2.0, 0.8, seed=4)))
    assert nominal.startswith("nominal: no telemetry signature")
    cork = explain(run_case(quiz_case(3, "corkscrewing", 0.8, 1.5, 0.5, seed=5)))
    assert "(tension)" in cork


def test_serve_recording_is_preselected_and_tabs_start_in_replay(tmp_path: Path) -> None:
    from augerviz.explorer.replay import ReplayDriver

    given = RECORDINGS / JAM
    with ExplorerApp(port=0, recording=given, recordings_dir=tmp_path) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            wait_for(lambda: isinstance(session.driver, ReplayDriver))
            assert session.controls.mode.value == "Replay"
            replay = session.driver
            wait_for(lambda: replay.source is not None)
            assert replay.label == str(given) and replay.options == (str(given),)
            assert not replay.player.playing  # loaded, paused at the start
            session.set_driver("Explore")  # the other modes are one choice away
            assert not session.controls.depth.disabled
            session.set_driver("Replay")  # and back: the same recording, still loaded
            assert session.driver is replay and replay.label == str(given)
        finally:
            client.close()


def test_prewarm_loads_what_a_first_tab_waits_for() -> None:
    app = ExplorerApp(port=0, recording=RECORDINGS / JAM, recordings_dir=RECORDINGS)
    assert app.context.networks_note == ""  # nothing loaded yet
    app.prewarm()  # before the URL is printed (serve_forever)
    assert app.context.networks_note in ("networks loaded", "networks off") or (
        app.context.networks_note.startswith("networks unavailable")
    )
