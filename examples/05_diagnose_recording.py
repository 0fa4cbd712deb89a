"""Run the SHM loop over a field-test recording and print every change of the decision.

Run: ``.venv/bin/python examples/05_diagnose_recording.py [recordings/devon2006_jam.h5]``.
The same pipeline as ``augerviz diagnose`` and the explorer's Replay mode: harmonic filter,
peak picking, the seven networks and the heuristic filter on each 20 s window, the telemetry
(boundary-condition) system on each row, and the fused decision.
"""

from __future__ import annotations

import sys
from pathlib import Path

from augerviz.diagnostics.networks import load_networks
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.source import RecordingSource

DEFAULT = Path(__file__).resolve().parents[1] / "recordings" / "devon2006_jam.h5"


def main() -> None:
    source = RecordingSource(sys.argv[1] if len(sys.argv) > 1 else DEFAULT)
    pipeline = Pipeline.for_source(source, networks=load_networks())
    events = pipeline.run(source)
    print(f"{source.info.title}: {len(events)} events")
    decided = None
    for e in events:
        if e.source == "fused" and e.condition != decided:
            decided = e.condition
            depth = "" if e.depth_m is None else f" at {e.depth_m:.2f} m"
            p = e.probabilities.get(e.condition)
            detail = f" (p = {p:.2f})" if isinstance(p, float) else ""
            print(f"  t = {e.time_s:6.1f} s{depth}: {decided}{detail}")


if __name__ == "__main__":
    main()
