"""Hostile uploads shared by the tests and the benchmarks (tests only)."""

from __future__ import annotations

from pathlib import Path

import h5py

from augerviz.recording.reader import Recording
from augerviz.recording.writer import write_recording

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"


def declared_huge(path: Path) -> Path:
    """A valid small recording (≈ 43 KB) whose ``/ldv/velocity`` is replaced by a resizable
    chunked dataset declaring 10¹² × 3 samples, never written (issue #13, item 1)."""
    with Recording.open(RECORDINGS / "devon2006_jam.h5") as rec:
        info, telemetry, ldv = rec.info, rec.telemetry, rec.read_samples(0, 1000)
    write_recording(
        path,
        ldv=ldv,
        sample_rate_hz=info.sample_rate_hz,
        channel_names=info.channel_names,
        sensor_position_m=info.sensor_position_m,
        telemetry=telemetry,
        title="declared huge",
        site="nowhere",
    )
    with h5py.File(path, "r+") as f:
        attrs = dict(f["/ldv/velocity"].attrs)
        del f["/ldv/velocity"]
        ds = f.create_dataset(
            "/ldv/velocity", shape=(10**12, 3), maxshape=(None, 3), chunks=(4096, 3), dtype="f4"
        )
        ds.attrs.update(attrs)
    return path
