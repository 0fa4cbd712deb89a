# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Peak memory, wall and CPU time of ``augerviz import`` on a one-hour LDV export, in each
format: CSV, NI TDMS, MATLAB v5 and v7.3.

Writes one hour of 3 channels (default 2 kHz: 21.6 M values) as a CSV (``time_s`` + 3
velocity columns, ~300 MB), a TDMS file (group ``ldv``, NI waveform properties, one segment
per 65,536 samples, as a logger writes) and MAT files v5 (``scipy.io.savemat``, compressed)
and v7.3 (HDF5, chunked, as MATLAB's ``save -v7.3``), the same samples in each; then imports
each in a fresh process per mode and reads the child's peak RSS and CPU time from
``os.wait4``:

- ``csv streamed``: :func:`augerviz.recording.importers.import_csv` (shipped: two chunked
  passes, memory holds the time stamps and their line numbers, 12 bytes a row);
- ``csv in memory``: :func:`read_ldv_csv` then :meth:`ImportOptions.write` (the whole table as
  one array, as the UFF import still does);
- ``tdms``: :func:`augerviz.recording.tdms.import_tdms` (streamed, 2¹⁸ samples at a time);
- ``mat v7.3``: :func:`augerviz.recording.mat.import_mat` on the HDF5 file (streamed);
- ``mat v5``: the same on the v5 file (``scipy.io.loadmat`` reads it whole);
- the ``import csv`` command (start-up included).

``--source DIR`` measures the ``import csv`` command of another checkout (``DIR/src`` on the
path), e.g. a release's: ``git archive <commit> src | tar -x -C ../augerviz-old``.

Run: ``.venv/bin/python benchmarks/bench_import.py [--hours 1] [--rate-hz 2000] [--source DIR]``.
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers.field_fixtures import write_mat_v5, write_mat_v73, write_tdms

ROWS_PER_WRITE = 100_000
NAMES = ("lateral_x", "lateral_y", "axial")

#: (label, input file, code run on it).
MODES = (
    (
        "csv streamed",
        "ldv.csv",
        "from augerviz.recording.importers import import_csv\nimport_csv(SRC, OUT, OPTIONS)\n",
    ),
    (
        "csv in memory",
        "ldv.csv",
        "from augerviz.recording.importers import read_ldv_csv\n"
        "OPTIONS.write(read_ldv_csv(SRC), SRC, OUT)\n",
    ),
    (
        "tdms (streamed)",
        "ldv.tdms",
        "from augerviz.recording.tdms import import_tdms\nimport_tdms(SRC, OUT, OPTIONS)\n",
    ),
    (
        "mat v7.3 (streamed)",
        "ldv_v73.mat",
        "from augerviz.recording.mat import import_mat\nimport_mat(SRC, OUT, OPTIONS)\n",
    ),
    (
        "mat v5 (read whole)",
        "ldv_v5.mat",
        "from augerviz.recording.mat import import_mat\nimport_mat(SRC, OUT, OPTIONS)\n",
    ),
)
COMMAND = (
    "import sys\nfrom augerviz.cli import main\n"
    "sys.exit(main(['import', 'csv', SRC, '-o', OUT, '--sensor-position', '0.25',"
    " '--depth', '0.5', '--length', '1.5', '--rpm', '20']))\n"
)


def write_inputs(directory: Path, hours: float, rate_hz: int) -> int:
    """The same samples as CSV, TDMS, MAT v5 and MAT v7.3 in ``directory``; the row count."""
    rng = np.random.default_rng(0)
    n = round(hours * 3600 * rate_hz)
    samples = rng.normal(scale=1e-4, size=(n, 3)).astype(np.float32).astype(np.float64)
    digits = max(3, len(str(rate_hz)))
    with (directory / "ldv.csv").open("w", encoding="utf-8") as fh:
        fh.write("time_s," + ",".join(NAMES) + "\n")
        for lo in range(0, n, ROWS_PER_WRITE):
            i = np.arange(lo, min(n, lo + ROWS_PER_WRITE))
            block = np.column_stack([i / rate_hz, samples[lo : lo + i.size]])
            np.savetxt(fh, block, fmt=[f"%.{digits}f", "%.7e", "%.7e", "%.7e"], delimiter=",")
    write_tdms(directory / "ldv.tdms", samples, float(rate_hz), NAMES)
    write_mat_v73(directory / "ldv_v73.mat", samples, float(rate_hz), NAMES)
    write_mat_v5(directory / "ldv_v5.mat", samples, float(rate_hz), NAMES)
    return n


def measure(code: str, src: Path, out: Path, python_path: str) -> tuple[float, float, float]:
    """Peak RSS (MB), wall and CPU seconds (user + system) of ``code`` in a fresh process."""
    prelude = (
        "from augerviz.recording.importers import ImportOptions\n"
        f"SRC, OUT = {str(src)!r}, {str(out)!r}\n"
        "OPTIONS = ImportOptions(sensor_position_m=0.25, depth_m=0.5, auger_length_m=1.5,"
        " rotation_speed_rpm=20.0)\n"
    )
    env = {**os.environ, "PYTHONPATH": python_path}
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", prelude + code], env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"import failed with exit code {proc.returncode}")
    out.unlink()
    return usage.ru_maxrss / 1024.0, wall, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--rate-hz", type=int, default=2000)
    parser.add_argument("--source", type=Path, help="another checkout to measure (its src/)")
    parser.add_argument("--write", type=Path, help=argparse.SUPPRESS)  # the inputs' child
    args = parser.parse_args()
    if args.write is not None:
        print(write_inputs(args.write, args.hours, args.rate_hz))
        return
    print(f"machine: {_pin.machine()}")
    here = str(Path(__file__).resolve().parents[1] / "src")
    with tempfile.TemporaryDirectory() as tmp:
        directory, out = Path(tmp), Path(tmp) / "out.h5"
        # Written by a child: the parent's own peak (the samples, the writers' buffers) would
        # otherwise count in every measured child's ru_maxrss (they are forked from it).
        n = int(
            subprocess.run(
                [
                    *(sys.executable, __file__, "--write", str(directory)),
                    *("--hours", str(args.hours), "--rate-hz", str(args.rate_hz)),
                ],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )
        sizes = ", ".join(
            f"{name} {(directory / name).stat().st_size / 1e6:.0f} MB"
            for name in ("ldv.csv", "ldv.tdms", "ldv_v73.mat", "ldv_v5.mat")
        )
        print(f"input: {n} rows × 3 channels at {args.rate_hz} Hz ({sizes})")
        runs = [(name, directory / file, code, here) for name, file, code in MODES]
        runs.append(("command import csv", directory / "ldv.csv", COMMAND, here))
        if args.source is not None:
            src = str(args.source / "src")
            runs.append((f"command ({args.source})", directory / "ldv.csv", COMMAND, src))
        for name, src_path, code, path in runs:
            peak_mb, wall_s, cpu_s = measure(code, src_path, out, path)
            print(
                f"  {name:24s} peak RSS {peak_mb:7.0f} MB   wall {wall_s:6.1f} s   "
                f"CPU {cpu_s:6.1f} s",
                flush=True,
            )


if __name__ == "__main__":
    main()
