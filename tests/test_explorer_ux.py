"""The explorer as a new user meets it (issue #12), at the server level: a fault present
when a stream starts, the bundled recordings from any directory, the LDV spot kept, readouts
that agree, and the Training explanations quoting what the trainee sees."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("viser")

from augerviz.explorer.app import LABELS, ExplorerApp
from augerviz.explorer.colours import FAULT_COLOURS
from augerviz.explorer.replay import REPLAY_LABELS as R
from augerviz.explorer.replay import ReplayDriver
from augerviz.explorer.synthetic import SYNTHETIC_LABELS as S
from augerviz.explorer.synthetic import SyntheticDriver
from helpers.explorer_client import (
    JAM,
    RECORDINGS,
    WAIT_CEILING_S,
    HeadlessClient,
    grey_or_not,
    wait_for,
)


@contextmanager
def _tab(mode: str | None = None, **app_kwargs: Any) -> Iterator[tuple[Any, Any]]:
    """An explorer with one headless browser tab on it: the client and its session (in
    ``mode``)."""
    with ExplorerApp(port=0, **app_kwargs) as app:
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            if mode is not None:
                client.set_value(LABELS["mode"], mode)
                wait_for(lambda: session.controls.mode.value == mode)
                wait_for(lambda: type(session.driver).__name__ == f"{mode}Driver")
            yield client, session
        finally:
            client.close()


BUNDLED = {"devon2006_jam.h5", "devon2008_campaign.h5", "fault_tour.h5", "jpl2007_blind.h5"}


# --------------------------------------------------------------------------- 2: a fault at t = 0


def test_a_fault_imposed_before_the_stream_starts_is_detected() -> None:
    """Explore: choking at 0.8; then Synthetic. The telemetry system has no nominal baseline
    to learn from: the absolute limits find the choking, the tube is coloured."""
    with _tab(use_networks=False) as (client, session):
        client.set_value(LABELS["condition"], "choking")
        client.set_value(LABELS["severity"], 0.8)
        wait_for(lambda: session.view.settings.condition_name == "choking")
        wait_for(lambda: session.view.settings.severity == 0.8)
        client.set_value(LABELS["mode"], "Synthetic")
        wait_for(lambda: isinstance(session.driver, SyntheticDriver))
        synthetic = session.driver
        client.set_value(S["speed"], 20.0)
        wait_for(lambda: synthetic.feed.counts["telemetry"] >= 12)
        # Choking is a torque rise *with* a fluctuating rate of penetration: a row whose
        # recent rop happens to be steady reads as binding, so the telemetry is judged on
        # its decisions after the warm-up, not on whichever row came last.
        told = Counter(e.condition for e in synthetic.feed.events("telemetry")[3:])
        assert told.most_common(1)[0][0] == "choking", told
        # The same holds for the fused decision (about 3 % of choking rows read as binding):
        # the readout is awaited on a choking row, not asserted on whichever came last.
        fused = Counter(e.condition for e in synthetic.feed.events("fused")[3:])
        assert fused.most_common(1)[0][0] == "choking", fused
        wait_for(lambda: "fused: **choking**" in synthetic.feed.summary_markdown())
        wait_for(lambda: grey_or_not(session))  # the tube is coloured


# --------------------------------------------------------------------------- 3: any directory


def test_the_bundled_recordings_are_found_from_another_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    work, sessions = tmp_path / "elsewhere", tmp_path / "sessions"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("AUGERVIZ_SESSIONS", str(sessions))
    monkeypatch.delenv("AUGERVIZ_RECORDINGS", raising=False)
    with ExplorerApp(port=0, use_networks=False) as app:
        assert app.context.recordings_dir == RECORDINGS
        note = app.directories_note()
        assert (
            note[0]
            == f"serving {len(list(RECORDINGS.glob('*.h5')))} recording(s) from {RECORDINGS}"
        )
        assert note[-1] == f"saved sessions go to {sessions}"
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1)
            session.set_driver("Replay")
            replay = session.driver
            assert isinstance(replay, ReplayDriver)
            assert set(replay.options) >= BUNDLED
            session.set_driver("Synthetic")
            synthetic = session.driver
            synthetic.player.speed = 20.0
            wait_for(lambda: synthetic.player.position_s >= 4.0)
            client.click(S["save"])
            wait_for(lambda: synthetic.last_saved is not None)
            saved = synthetic.last_saved
            _, body = client.wait_for_notification("Session saved")
            assert body.startswith(f"{saved.resolve()} (")
            assert saved.parent == sessions
            session.set_driver("Replay")  # the saved session is listed next to the library
            assert f"saved: {saved.name}" in replay.options
        finally:
            client.close()
    assert not (work / "recordings").exists()  # nothing created where the command ran
    assert list(work.iterdir()) == []


def test_the_recordings_directory_can_be_chosen(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / JAM).symlink_to(RECORDINGS / JAM)
    monkeypatch.setenv("AUGERVIZ_RECORDINGS", str(tmp_path))
    with ExplorerApp(port=0, use_networks=False) as app:
        assert app.context.recordings_dir == tmp_path
        assert app.directories_note()[0] == f"serving 1 recording(s) from {tmp_path}"
    empty = tmp_path / "empty"
    empty.mkdir()
    with ExplorerApp(port=0, recordings_dir=empty, use_networks=False) as app:
        first = app.directories_note()[0]
        assert first.startswith(f"no recordings in {empty}: pass --recordings DIR")
        assert app.context.save_dir == empty  # --recordings DIR: sessions go there too


def test_serve_from_another_directory_says_what_it_serves(tmp_path: Path) -> None:
    """The real command, run from a directory without recordings/."""
    code = "import augerviz.cli as c; raise SystemExit(c.main(['serve', '--port', '0']))"
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "AUGERVIZ_SESSIONS": str(tmp_path)}
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        lines = []
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            line = proc.stdout.readline()
            lines.append(line)
            if "augerviz explorer: http://" in line or not line:
                break
        text = "".join(lines)
        count = len(list(RECORDINGS.glob("*.h5")))
        assert f"serving {count} recording(s) from {RECORDINGS}\n" in text, text
        assert f"preselected recording {RECORDINGS / JAM}\n" in text
        assert f"saved sessions go to {tmp_path}\n" in text
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60.0) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (tmp_path / "recordings").exists()


# --------------------------------------------------------------------------- 4: the LDV spot


def _spot(session) -> float:
    return float(re.search(r"LDV spot (\d+\.\d\d) m from the head", session.readout_text)[1])


def test_the_ldv_spot_is_kept_while_the_free_length_is_shorter() -> None:
    with _tab(use_networks=False) as (client, session):
        assert _spot(session) == pytest.approx(0.20)
        client.set_value(LABELS["length"], 3.75)
        wait_for(lambda: session.view.settings.length_m == 3.75)
        client.set_value(LABELS["depth"], 3.75)  # fully embedded: nothing above ground
        wait_for(lambda: session.view.settings.depth_m == 3.75)
        assert _spot(session) == 0.0
        assert "the chosen 0.20 m is below ground" in session.readout_text
        client.set_value(LABELS["depth"], 1.0)
        wait_for(lambda: session.view.settings.depth_m == 1.0)
        assert _spot(session) == pytest.approx(0.20)
        assert session.controls.sensor.value == pytest.approx(0.20)
        assert session.view.settings.sensor_position_m == pytest.approx(0.20)
        # A shorter auger (1 m at 1 m depth: nothing free), then a shallower drill.
        client.set_value(LABELS["length"], 1.0)
        wait_for(lambda: session.view.settings.length_m == 1.0)
        assert _spot(session) == 0.0
        client.set_value(LABELS["depth"], 0.3)
        wait_for(lambda: session.view.settings.depth_m == 0.3)
        assert _spot(session) == pytest.approx(0.20)
        # The user's own choice is what is kept.
        client.set_value(LABELS["sensor"], 0.5)
        wait_for(lambda: session.view.settings.sensor_position_m == 0.5)
        client.set_value(LABELS["depth"], 0.9)
        wait_for(lambda: session.view.settings.depth_m == 0.9)
        assert _spot(session) == pytest.approx(0.10)
        client.set_value(LABELS["depth"], 0.2)
        wait_for(lambda: session.view.settings.depth_m == 0.2)
        assert _spot(session) == pytest.approx(0.50)


# --------------------------------------------------------------------------- 5: readouts agree


def test_replay_readouts_agree_with_each_other() -> None:
    with _tab("Replay", recordings_dir=RECORDINGS) as (client, session):
        replay = session.driver
        client.set_value(R["recording"], JAM)
        wait_for(lambda: replay.label == JAM)
        # The header says what it describes: the model, not the diagnosis.
        header = session.readout_text.splitlines()[0]
        assert header.startswith("**Nominal model at the recording's depth")
        assert "nominal drilling**" not in session.readout_text
        replay.play(speed=100.0)
        wait_for(lambda: replay.position_s >= 200.0)
        replay.pause()
        wait_for(lambda: replay.feed.latest["fused"].condition == "jamming")
        # Seek back: the status shows the last decision before the seek time, and counts
        # what the timeline still holds.
        replay.seek(100.0)
        wait_for(lambda: replay.position_s == pytest.approx(100.0))
        wait_for(lambda: session.plots.timeline.data("telemetry")[0].max() < 100.0)
        # the status is written after the timeline is cut (the same reopen, a moment later)
        wait_for(lambda: "t = 100.0 s" in replay.gui["status"].content)
        status = replay.gui["status"].content
        received = int(re.search(r"Diagnostics received: (\d+)", status)[1])
        assert received > 0 and "no diagnosis yet" not in status
        assert received == sum(
            session.plots.timeline.count(s) for s in ("signal", "telemetry", "fused")
        )
        assert replay.feed.latest["fused"].time_s < 100.0
        # The tube shows that decision too, not the jam the seek dropped (the seek came while
        # paused: no event follows to redraw it).
        red = np.asarray(FAULT_COLOURS["jamming"])
        wait_for(lambda: not (np.abs(session.scene.segment_colours - red).sum(axis=1) < 150).any())
        # Back in Explore, the header is the imposed condition again.
        session.set_driver("Explore")
        assert session.readout_text.startswith("**nominal drilling**")


# --------------------------------------------------------------------------- 6: Training


def _table_numbers(table: str, column: int) -> list[float]:
    rows = [line for line in table.splitlines() if re.match(r"\s*\d", line)]
    return [float(line.split("|")[column]) for line in rows]


def test_the_explanation_quotes_the_table_the_trainee_sees() -> None:
    from augerviz.explorer.quiz import explain, quiz_case, run_case
    from augerviz.explorer.quiz_cases import telemetry_table

    run = run_case(quiz_case(1, "binding", 0.8, 3.0, 2.43, location_m=2.12, seed=1167425779))
    table = telemetry_table(run)
    torque = _table_numbers(table, 3)
    times = _table_numbers(table, 0)
    after = [q for t, q in zip(times, torque, strict=True) if t >= 20.0]
    text = explain(run)
    m = re.search(r"spiked from (\d+\.\d) to (\d+\.\d) N·m in (\d+) of the (\d+) rows", text)
    assert m, text
    assert float(m[2]) == max(after)  # the peak is a number of the table
    assert int(m[4]) == len(after)
    assert int(m[3]) == sum(q > float(m[1]) + 7.0 for q in after)
    # Columns never run together: every cell is padded apart.
    assert re.search(r"\d \| +\d", table) and not re.search(r"\d\|\d", table)
    # The default identification finds f2 in both windows: no fallback to speak of.
    assert all(w.pick.modes[1].chosen_by != "nearest_harmonic" for w in run.windows)
    assert "not found" not in text
    # The paper's picker fell back to a gear harmonic for f2 in the first window: said so.
    paper = run_case(run.case, method="paper")
    assert paper.windows[0].pick.modes[1].chosen_by == "nearest_harmonic"
    text = explain(paper)
    assert "f2 was not found in the window 0–20 s" in text
    assert "gear-mesh harmonic at 150.0 Hz (5 × 30.0 Hz)" in text
    assert "f2 stayed" not in text and "f2 rose" not in text


def test_each_training_case_starts_without_a_guess() -> None:
    from augerviz.explorer.quiz import NO_ANSWER
    from augerviz.explorer.quiz import QUIZ_LABELS as Q

    with _tab("Training", use_networks=False) as (client, session):
        quiz = session.driver
        assert quiz.wait_ready(30.0)
        assert quiz.gui["answer"].value == NO_ANSWER
        assert quiz.submit(NO_ANSWER) is None and quiz.score.attempted == 0
        assert "Choose a condition first" in quiz.gui["result"].content
        assert "bit inclusion" in quiz.gui["answer"].options  # words, not identifiers
        client.set_value(Q["answer"], "bit inclusion")
        wait_for(lambda: quiz.gui["answer"].value == "bit inclusion")
        client.click(Q["submit"])
        wait_for(lambda: quiz.score.attempted == 1)
        client.click(Q["new"])
        wait_for(lambda: quiz.run is not None and quiz.run.case.number == 2)
        assert quiz.gui["answer"].value == NO_ANSWER


# --------------------------------------------------------------------------- 7: words


def test_conditions_are_shown_in_words() -> None:
    with _tab(use_networks=False) as (client, session):
        options = session.controls.condition.options
        assert "bit inclusion" in options and "bit_inclusion" not in options
        client.set_value(LABELS["condition"], "hard material")
        wait_for(lambda: session.view.settings.condition_name == "hard_material")
        assert np.isfinite(session.view.frequencies_hz).all()


def test_first_screen_hints_cutoff_mark_and_camera_framing() -> None:
    from augerviz.explorer.camera import camera_framing
    from augerviz.explorer.controls import MODE_HINTS
    from augerviz.explorer.plots import foundation_cutoff_hz
    from augerviz.explorer.rig import MAST_TOP_ABOVE_LENGTH_M

    # The app's initial camera is the framing of the default 1 m auger, 0.3 m deep: the
    # bit and the mast top both in view (test_explorer_camera checks every auger).
    _, look_at = camera_framing(1.0, 0.3)
    assert look_at[2] == pytest.approx((1.0 + MAST_TOP_ABOVE_LENGTH_M - 0.3) / 2, abs=0.02)
    assert foundation_cutoff_hz(1333e3) == pytest.approx(93.6, abs=0.05)
    with _tab(recordings_dir=RECORDINGS, use_networks=False) as (client, session):
        assert MODE_HINTS["Explore"] in session.controls.mode_hint.content
        assert session.plots.wait_idle(WAIT_CEILING_S)
        data = session.plots.depth_plot.data
        assert np.allclose(data[7], 93.6, atol=0.05)  # the dashed cut-off line
        assert "cut-off √(κD/m)/2π = 93.6 Hz" in session.plots.depth_note.content
        client.set_value(LABELS["mode"], "Replay")
        wait_for(lambda: isinstance(session.driver, ReplayDriver))
        assert MODE_HINTS["Replay"] in session.controls.mode_hint.content
        client.set_value(R["recording"], JAM)
        # The 3.75 m auger: the camera looks at the middle of the whole tube.
        wait_for(lambda: session.framed is not None and session.framed[0] == 3.75)
        depth = session.framed[1]
        wait_for(lambda: np.allclose(session.client.camera.look_at, camera_framing(3.75, depth)[1]))
        middle = (3.75 + MAST_TOP_ABOVE_LENGTH_M - depth) / 2.0  # mast top above, bit below
        assert session.client.camera.look_at[2] == pytest.approx(middle, abs=0.2)


def test_an_empty_recordings_directory_is_explained_in_the_page(tmp_path: Path) -> None:
    with _tab("Replay", recordings_dir=tmp_path, use_networks=False) as (_client, session):
        status = session.driver.gui["status"].content
        assert f"No recordings in `{tmp_path}`" in status and "--recordings DIR" in status
