"""The explorer's Live mode (explorer/live.py): Replay pinned to the newest data of a file a
real writer process is still writing, watched by two browsers at once."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("viser")

from augerviz.explorer.app import ExplorerApp
from augerviz.explorer.live import live_start_s
from augerviz.explorer.replay import ReplayDriver
from augerviz.recording import Recording
from augerviz.simulation.scenarios import LIBRARY
from helpers.explorer_client import HeadlessClient, wait_for

CLI = [sys.executable, "-c", "import sys; from augerviz.cli import main; sys.exit(main())"]


#: ``simulate --realtime`` that holds (the file incomplete) at 30 s until a gate file exists.
HELD_WRITER = """
import sys, time
from pathlib import Path
from augerviz.simulation.live import simulate_live
from augerviz.simulation.scenarios import load_scenario
gate = Path(sys.argv[3])
def held(data_end_s, _wall_s):
    while data_end_s >= 30.0 and not gate.exists():
        time.sleep(0.05)
simulate_live(load_scenario(sys.argv[1]), sys.argv[2], speed=8.0, on_flush=held)
"""


def test_two_browsers_watch_a_growing_recording(tmp_path: Path) -> None:
    scenario = tmp_path / "short.json"
    scenario.write_text(dataclasses.replace(LIBRARY["devon2006_jam"], duration_s=64.0).to_json())
    live, gate = tmp_path / "live.h5", tmp_path / "go"
    writer = subprocess.Popen(
        [sys.executable, "-c", HELD_WRITER, str(scenario), str(live), str(gate)]
    )
    try:
        wait_for(lambda: live.exists() and Recording.open(live).info.duration_s >= 30.0, 120.0)
        with ExplorerApp(port=0, recording=live, recordings_dir=tmp_path) as app:
            clients = [HeadlessClient(app.port), HeadlessClient(app.port)]
            try:
                sessions = app.wait_for_sessions(2)
                for session in sessions:
                    wait_for(lambda s=session: isinstance(s.driver, ReplayDriver))
                replays = [s.driver for s in sessions]
                for replay in replays:
                    wait_for(lambda r=replay: r.live is not None)
                    assert replay.player is not None and replay.player.playing
                    # The first window is diagnosed, the status says how far behind it is.
                    wait_for(lambda r=replay: r.feed.counts["signal"] >= 1, timeout=120.0)
                    wait_for(lambda r=replay: "behind the newest" in r.gui["status"].content, 30.0)
                    assert replay.feed.counts["signal"] == 1  # no data for a second one yet
                gate.touch()  # the writer goes on: windows complete, both views follow
                assert writer.wait(timeout=120) == 0
                for replay in replays:
                    wait_for(lambda r=replay: r.player.finished)
                    # The status of the finished file is written after the player's last chunk.
                    wait_for(
                        lambda r=replay: "live recording finished at 64.0 s"
                        in r.gui["status"].content
                    )
                    assert replay.feed.counts["signal"] == 3
                    assert replay.gui["time"].max == 64
            finally:
                for client in clients:
                    client.close()
    finally:
        if writer.poll() is None:
            writer.kill()
            writer.wait()


def test_a_live_view_starts_two_windows_before_the_newest_sample(tmp_path: Path) -> None:
    with Recording.open(Path("recordings") / "devon2006_jam.h5") as rec:
        info = rec.info
    assert live_start_s(info, newest_s=15.0) == 0.0
    assert live_start_s(info, newest_s=101.3) == 60.0
    assert live_start_s(info) == 200.0
