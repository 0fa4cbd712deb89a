"""A v1 recording written with h5py alone, as an acquisition program in any language would.

Run: ``.venv/bin/python examples/09_plain_hdf5_recording.py [OUT.h5]`` (default: a temporary
directory). Everything below follows ``docs/format.md`` and nothing else: no augerviz code
writes the file. augerviz then opens it with every check of its reader and prints its
summary, so the specification and the reader cannot drift apart unnoticed.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

RATE_HZ = 1000.0
SECONDS = 30
CHANNELS = ("lateral_x", "lateral_y", "axial")


def write(path: Path) -> None:
    rng = np.random.default_rng(0)
    t = np.arange(round(SECONDS * RATE_HZ)) / RATE_HZ
    mesh = 1e-4 * np.sin(2 * np.pi * 30.0 * t)  # 20 rpm × 90 teeth / 60 s
    ldv = (mesh[:, None] + 2e-5 * rng.standard_normal((t.size, len(CHANNELS)))).astype("f4")
    rows = np.arange(0.0, SECONDS, 2.0)  # one telemetry row every 2 s
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "augerviz.recording"
        f.attrs["format_version"] = np.int64(1)
        f.attrs["title"] = "plain HDF5 example"
        f.attrs["site"] = "bench"
        f.attrs["gear_teeth"] = np.int64(90)
        velocity = f.create_dataset(
            "ldv/velocity",
            data=ldv,
            chunks=(16384, len(CHANNELS)),
            compression="gzip",
            shuffle=True,
        )
        velocity.attrs["sample_rate_hz"] = RATE_HZ
        velocity.attrs["channel_names"] = np.array(CHANNELS, dtype=h5py.string_dtype())
        velocity.attrs["sensor_position_m"] = 0.3
        velocity.attrs["start_time_s"] = 0.0
        velocity.attrs["units"] = "m/s"
        telemetry = {
            "time_s": rows,
            "depth_m": 1.0 + 0.001 * rows,
            "auger_length_m": np.full(rows.size, 3.0),
            "rotation_speed_rpm": np.full(rows.size, 20.0),
            "auger_torque_Nm": np.full(rows.size, 14.0),
            "bit_torque_Nm": np.full(rows.size, 5.0),
            "downhole_force_N": np.full(rows.size, 180.0),
            "rate_of_penetration_mm_s": np.full(rows.size, 0.1),
        }
        for name, column in telemetry.items():
            f.create_dataset(f"telemetry/{name}", data=column.astype("f8"))


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "plain.h5"
    write(out)
    from augerviz.recording import Recording

    with Recording.open(out) as recording:
        info = recording.info
    state = "complete" if info.complete else "incomplete"
    print(
        f"{out}: {info.duration_s:g} s, {info.n_channels} channels at {info.sample_rate_hz:g} Hz, "
        f"{info.telemetry_rows} telemetry rows, {state}"
    )


if __name__ == "__main__":
    main()
