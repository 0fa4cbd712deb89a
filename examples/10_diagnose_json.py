"""Read ``augerviz diagnose --json`` from a script: every change of the fused decision.

Run: ``.venv/bin/python examples/10_diagnose_json.py [recordings/devon2006_jam.h5]``. The
command prints one JSON object per event, then (for a recording with truth) one object with
the ``scorecard``; a script reads the lines as they come, so the same code follows a growing
file with ``--follow``. Exit code 2 means bad input, with the reason on stderr.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

DEFAULT = Path(__file__).resolve().parents[1] / "recordings" / "devon2006_jam.h5"


def augerviz() -> str:
    """The ``augerviz`` command of this interpreter's environment, else the one on PATH."""
    beside = Path(sys.executable).with_name("augerviz")
    return str(beside) if beside.exists() else (shutil.which("augerviz") or "augerviz")


def main() -> None:
    recording = sys.argv[1] if len(sys.argv) > 1 else str(DEFAULT)
    command = [augerviz(), "diagnose", recording, "--json"]
    with subprocess.Popen(command, stdout=subprocess.PIPE, text=True) as run:
        assert run.stdout is not None
        decided = None
        for line in run.stdout:
            event = json.loads(line)
            if "scorecard" in event:
                fused = event["scorecard"]["fused"]
                print(
                    f"fused: detected {fused['detected']}, delay {fused['delay_s']} s, "
                    f"false positives {fused['false_positive_rate']:.0%}"
                )
            elif event["source"] == "fused" and event["condition"] != decided:
                decided = event["condition"]
                p = event["probabilities"][decided]
                print(f"t = {event['time_s']:6.1f} s: {decided} (p = {p:.2f})")
    if run.returncode != 0:
        sys.exit(run.returncode)


if __name__ == "__main__":
    main()
