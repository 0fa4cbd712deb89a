"""An acquisition script writing a live recording that augerviz can follow as it grows.

Run: ``.venv/bin/python examples/06_live_acquisition.py [OUT.h5] [SECONDS] [SPEED]``
(default ``live.h5`` in a temporary directory, 30 s of data at 30× real time). While it
runs, ``augerviz diagnose OUT.h5 --follow`` or ``augerviz serve --follow OUT.h5`` watch it.

A stand-in DAQ hands over 0.5 s LDV blocks (three channels, 1 kHz) and the drill's
telemetry row every 2 s; :meth:`RecordingWriter.live` checks each block as the reader would,
flushes every second of data (a crash loses at most that), and marks the file complete
when the ``with`` block ends.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from augerviz.recording import Recording, RecordingHeader, RecordingWriter, TelemetrySample

RATE_HZ = 1000.0
BLOCK_S = 0.5


def daq(seconds: float, speed: float):
    """Blocks of (LDV samples, telemetry rows timed in them), paced like the hardware."""
    rng = np.random.default_rng(0)
    n = round(BLOCK_S * RATE_HZ)
    start = time.monotonic()
    for k in range(round(seconds / BLOCK_S)):
        t = k * BLOCK_S + np.arange(n) / RATE_HZ
        mesh = 1e-4 * np.sin(2 * math.pi * 30.0 * t)  # 20 rpm × 90 teeth / 60
        ldv = mesh[:, None] + 2e-5 * rng.standard_normal((n, 3))
        rows = []
        if k % round(2.0 / BLOCK_S) == 0:  # telemetry every 2 s
            rows.append(
                TelemetrySample(k * BLOCK_S, 1.0 + 0.001 * k, 3.0, 20.0, 14.0, 5.0, 180.0, 0.1)
            )
        time.sleep(max(0.0, start + (k + 1) * BLOCK_S / speed - time.monotonic()))
        yield ldv, rows


def acquire(out: Path, seconds: float, speed: float) -> None:
    header = RecordingHeader(
        sample_rate_hz=RATE_HZ,
        channel_names=("lateral_x", "lateral_y", "axial"),
        sensor_position_m=0.3,
        title="example live acquisition",
        site="bench",
    )
    with RecordingWriter.live(out, header) as writer:
        for ldv, rows in daq(seconds, speed):
            writer.append(ldv, rows)
    with Recording.open(out) as recording:
        info = recording.info
    state = "complete" if info.complete else "incomplete"
    print(f"wrote {out}: {info.duration_s:g} s, {info.telemetry_rows} telemetry rows, {state}")


def main() -> None:
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
    speed = float(sys.argv[3]) if len(sys.argv) > 3 else 30.0
    if len(sys.argv) > 1:
        acquire(Path(sys.argv[1]), seconds, speed)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            acquire(Path(tmp) / "live.h5", seconds, speed)


if __name__ == "__main__":
    main()
