"""Every example under ``examples/`` runs and prints what it promises; the explorer's start
the served page."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

FINISHING = [
    ("03_training.py", ["--cases", "1"], "truth: "),
    ("04_jam_sensitivity.py", [], "jam at 1.0 m from the head"),
    ("05_diagnose_recording.py", [], ": jamming (p = "),
    ("06_live_acquisition.py", [], ": 30 s, 15 telemetry rows, complete"),
    ("07_other_drill.py", [], "without a profile (profile: none): 27 of 27 decisions"),
    ("08_field_campaign.py", [], "devon_logger.h5: 12 windows, jamming from 150 s"),
    (
        "09_plain_hdf5_recording.py",
        [],
        ": 30 s, 3 channels at 1000 Hz, 15 telemetry rows, complete",
    ),
    ("10_diagnose_json.py", [], "s: jamming (p = 1.00)"),
]
SERVING = ["01_explore.py", "02_replay.py"]


def test_every_example_is_run() -> None:
    run = {name for name, _, _ in FINISHING} | set(SERVING)
    assert {p.name for p in EXAMPLES.glob("*.py")} == run


@pytest.mark.parametrize(("script", "args", "expected"), FINISHING)
def test_example_runs(script: str, args: list[str], expected: str) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        check=False,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert expected in done.stdout


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("script", SERVING)
def test_serving_example_serves_the_page(script: str) -> None:
    port = _free_port()
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    with subprocess.Popen(
        [sys.executable, str(EXAMPLES / script), "--port", str(port)],
        cwd=EXAMPLES.parent,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    ) as proc:
        try:
            assert proc.stdout is not None
            seen = []
            for line in proc.stdout:  # the app prints its URL once it listens
                seen.append(line)
                if "augerviz explorer: http://" in line:
                    break
            else:
                pytest.fail(f"{script} ended before serving: {''.join(seen)}")
            url = line.split("augerviz explorer: ", 1)[1].split()[0]
            with urllib.request.urlopen(url, timeout=30) as page:
                assert page.status == 200
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
