# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""What checking an upload costs: CPU seconds of the checker process (one per upload).

Run: ``.venv/bin/python benchmarks/bench_upload_check.py`` (pins itself to one core). For
each library recording, a 1-hour 1 kHz 3-channel recording (≈ 40 MB, written here) and the
43 KB file declaring a (10¹², 3) ``/ldv/velocity`` it never writes: the checker's CPU
(user + system, from ``getrusage`` of the child; process start-up included) and verdict.

Budget (``augerviz.explorer.upload_check.DEFAULT_BUDGET``): no upload check costs more than
20 s of CPU, 60 s of wall time or 2 GiB of address space; the declared-huge file is refused
from its metadata in well under 1 s of CPU.
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import resource
import sys
import tempfile
from pathlib import Path

import numpy as np

from augerviz.explorer.upload_check import DEFAULT_BUDGET, run_check
from augerviz.recording.types import Telemetry
from augerviz.recording.writer import write_recording

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
sys.path.insert(0, str(RECORDINGS.parent / "tests"))
from helpers.upload_fixtures import declared_huge  # noqa: E402


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _hour_long(path: Path) -> Path:
    rng = np.random.default_rng(0)
    n, rows = 3_600_000, 3601
    time_s = np.arange(rows, dtype=np.float64)
    telemetry = Telemetry.from_columns(
        {
            "time_s": time_s,
            "depth_m": np.linspace(0.1, 1.0, rows),
            "auger_length_m": np.full(rows, 2.0),
            "rotation_speed_rpm": np.full(rows, 20.0),
            "auger_torque_Nm": np.full(rows, 5.0),
            "bit_torque_Nm": np.full(rows, 2.0),
            "downhole_force_N": np.full(rows, 100.0),
            "rate_of_penetration_mm_s": np.full(rows, 0.1),
        }
    )
    return write_recording(
        path,
        ldv=rng.normal(0.0, 1e-3, (n, 3)).astype(np.float32),
        sample_rate_hz=1000.0,
        channel_names=["x", "y", "z"],
        sensor_position_m=0.35,
        telemetry=telemetry,
        title="one hour",
        site="bench",
    )


def main() -> int:
    print(f"machine: {_pin.machine()}; budget: {DEFAULT_BUDGET}")
    with tempfile.TemporaryDirectory() as tmp:
        files = sorted(RECORDINGS.glob("*.h5"))
        files += [_hour_long(Path(tmp) / "hour.h5"), declared_huge(Path(tmp) / "huge.h5")]
        print("| file | size | checker CPU (s) | verdict |\n|---|---|---|---|")
        worst = 0.0
        for path in files:
            before = _children_cpu_s()
            verdict = run_check(path)
            cpu_s = _children_cpu_s() - before
            worst = max(worst, cpu_s)
            shown = "valid" if verdict is None else verdict.replace(str(path), path.name)[:70]
            size = path.stat().st_size / 1e6
            print(f"| {path.name} | {size:.2f} MB | {cpu_s:.2f} | {shown} |")
    ok = worst < DEFAULT_BUDGET.cpu_s
    print(f"worst {worst:.2f} s of CPU, budget {DEFAULT_BUDGET.cpu_s} s: {'ok' if ok else 'OVER'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
