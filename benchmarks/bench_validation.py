# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""CPU cost of validating a recording, per stored and per declared byte, and of refusing the
declared-huge file: the numbers behind the budget in :mod:`augerviz.recording.storage`.

Three files, 3 float32 channels, gzip + shuffle as the writer stores them:

- noise: random LDV samples (compresses ~1.1:1, the usual case);
- zeros: all-zero samples (~920:1, the most the writer's filters give: the worst case per
  stored byte that validation accepts);
- declared-huge: ``(10¹², 3)`` chunked and never written (refused before any sample is read).

CPU time of :func:`validate_recording` (``time.process_time``, best of 3; the cache of
validated files is cleared between runs).

Run: ``.venv/bin/python benchmarks/bench_validation.py [--samples 10000000]``.
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import argparse
import contextlib
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from augerviz.errors import InputError
from augerviz.recording import reader
from augerviz.recording.reader import Telemetry, validate_recording
from augerviz.recording.writer import RecordingWriter

BLOCK = 1 << 20


def write(path: Path, n: int, zeros: bool) -> None:
    rng = np.random.default_rng(0)
    with RecordingWriter(
        path,
        sample_rate_hz=1000.0,
        channel_names=("lateral_x", "lateral_y", "axial"),
        sensor_position_m=0.25,
        title="bench",
        site="bench",
    ) as writer:
        for lo in range(0, n, BLOCK):
            rows = min(BLOCK, n - lo)
            block = np.zeros((rows, 3)) if zeros else rng.normal(scale=1e-4, size=(rows, 3))
            writer.append_ldv(block)
        writer.append_telemetry(
            Telemetry.constant(
                [0.0, (n - 1) / 1000.0], depth_m=0.5, auger_length_m=1.5, rotation_speed_rpm=20.0
            )
        )
        writer.close()


def cpu_of(path: Path) -> float:
    best = float("inf")
    for _ in range(3):
        reader._VALIDATED.clear()
        t0 = time.process_time()
        with contextlib.suppress(InputError):  # the declared-huge file is refused
            validate_recording(path)
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000_000)
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, zeros in (("noise", False), ("zeros", True)):
            path = Path(tmp) / f"{name}.h5"
            write(path, args.samples, zeros)
            with h5py.File(path) as f:
                ds = f["ldv/velocity"]
                declared = ds.size * ds.dtype.itemsize
                stored = ds.id.get_storage_size()
            cpu = cpu_of(path)
            print(
                f"  {name:6s} {args.samples} samples: {declared / 1e6:7.1f} MB declared, "
                f"{stored / 1e6:7.2f} MB stored ({declared / stored:5.0f}:1), CPU {cpu:6.2f} s "
                f"= {cpu / (declared / 1e9):5.2f} s per declared GB, "
                f"{cpu / (stored / 1e9):7.1f} s per stored GB"
            )
        huge = Path(tmp) / "huge.h5"
        write(huge, 1000, zeros=False)
        with h5py.File(huge, "r+") as f:
            attrs = dict(f["ldv/velocity"].attrs)
            del f["ldv/velocity"]
            f["ldv"].create_dataset(
                "velocity", shape=(10**12, 3), chunks=(16384, 3), dtype=np.float32
            ).attrs.update(attrs)
        print(
            f"  declared (1e12, 3), {huge.stat().st_size / 1e3:.0f} KB on disk: refused in "
            f"{cpu_of(huge) * 1e3:.1f} ms CPU"
        )


if __name__ == "__main__":
    main()
