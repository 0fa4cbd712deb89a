"""The examples that finish on their own run and print what they promise."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(
    ("script", "expected"),
    [
        ("04_jam_sensitivity.py", "jam at 1.0 m from the head"),
        ("05_diagnose_recording.py", ": jamming (p = "),
        ("06_live_acquisition.py", ": 30 s, 15 telemetry rows, complete"),
        ("07_other_drill.py", "without a profile (profile: none): 27 of 27 decisions"),
    ],
)
def test_example_runs(script: str, expected: str) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert expected in done.stdout
