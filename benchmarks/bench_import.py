# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Peak memory and CPU of ``augerviz import csv`` on a one-hour LDV export.

Writes a one-hour CSV (3 channels at 1 kHz, ``time_s`` + 3 velocity columns, ~150 MB), then
imports it in a fresh process per mode and reads the child's peak RSS and CPU time from
``os.wait4``:

- ``streamed``: :func:`augerviz.recording.importers.import_csv` (shipped: two chunked passes,
  memory holds the time stamps and their line numbers, 12 bytes a row);
- ``in memory``: :func:`read_ldv_csv` then :meth:`ImportOptions.write` (the whole table as
  one array, as the UFF import still does).

``--source DIR`` measures the ``import csv`` command of another checkout (``DIR/src`` on the
path), e.g. the code before streaming: ``git archive 6c72e66 src | tar -x -C /tmp/before``.

Run: ``.venv/bin/python benchmarks/bench_import.py [--hours 1] [--source DIR]``.
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

RATE_HZ = 1000
ROWS_PER_WRITE = 100_000

MODES = {
    "streamed": (
        "from augerviz.recording.importers import ImportOptions, import_csv\n"
        "import_csv(SRC, OUT, OPTIONS)\n"
    ),
    "in memory": (
        "from augerviz.recording.importers import ImportOptions, read_ldv_csv\n"
        "OPTIONS.write(read_ldv_csv(SRC), SRC, OUT)\n"
    ),
}
COMMAND = (
    "import sys\nfrom augerviz.cli import main\n"
    "sys.exit(main(['import', 'csv', SRC, '-o', OUT, '--sensor-position', '0.25',"
    " '--depth', '0.5', '--length', '1.5', '--rpm', '20']))\n"
)


def write_csv(path: Path, hours: float) -> int:
    rng = np.random.default_rng(0)
    n = round(hours * 3600 * RATE_HZ)
    with path.open("w", encoding="utf-8") as fh:
        fh.write("time_s,lateral_x,lateral_y,axial\n")
        for lo in range(0, n, ROWS_PER_WRITE):
            i = np.arange(lo, min(n, lo + ROWS_PER_WRITE))
            block = np.column_stack([i / RATE_HZ, rng.normal(scale=1e-4, size=(i.size, 3))])
            np.savetxt(fh, block, fmt=["%.3f", "%.4e", "%.4e", "%.4e"], delimiter=",")
    return n


def measure(code: str, src: Path, out: Path, python_path: str) -> tuple[float, float]:
    """Peak RSS (MB) and CPU seconds (user + system) of ``code`` in a fresh process."""
    prelude = (
        "from augerviz.recording.importers import ImportOptions\n"
        f"SRC, OUT = {str(src)!r}, {str(out)!r}\n"
        "OPTIONS = ImportOptions(sensor_position_m=0.25, depth_m=0.5, auger_length_m=1.5,"
        " rotation_speed_rpm=20.0)\n"
    )
    env = {**os.environ, "PYTHONPATH": python_path}
    proc = subprocess.Popen([sys.executable, "-c", prelude + code], env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"import failed with exit code {proc.returncode}")
    out.unlink()
    return usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--source", type=Path, help="another checkout to measure (its src/)")
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}")
    here = str(Path(__file__).resolve().parents[1] / "src")
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "ldv.csv", Path(tmp) / "ldv.h5"
        n = write_csv(src, args.hours)
        size_mb = src.stat().st_size / 1e6
        print(f"input: {n} rows × 3 channels at {RATE_HZ} Hz, {size_mb:.0f} MB of CSV")
        runs = [(name, code, here) for name, code in MODES.items()]
        runs.append(("command (this checkout)", COMMAND, here))
        if args.source is not None:
            runs.append((f"command ({args.source})", COMMAND, str(args.source / "src")))
        for name, code, path in runs:
            peak_mb, cpu_s = measure(code, src, out, path)
            print(f"  {name:32s} peak RSS {peak_mb:7.0f} MB   CPU {cpu_s:6.1f} s")


if __name__ == "__main__":
    main()
