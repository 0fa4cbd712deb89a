"""Wall time of ``augerviz campaign`` over a campaign of synthetic recordings: one process,
two local processes, and a local Dask cluster of two single-threaded worker processes
started by the benchmark.

The campaign: ``--recordings`` (default 20) recordings simulated from the library's
``devon2006_jam`` (240 s, a jam) and ``jpl2007_blind`` (360 s, hard material then a bit
inclusion) scenarios, alternately, each with its own seed (written once into ``--dir``, kept
for reruns). Each run is the command as a user types it (``augerviz campaign DIR -o
summary.csv``, start-up included, the Dask cluster started before and not counted), with one
BLAS/OpenMP thread per process so that ``--jobs 2`` measures processes, not threads. The rows
of the three runs must be identical (checked).

Run: ``.venv/bin/python benchmarks/bench_campaign.py [--recordings 20] [--dir DIR]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from datetime import date
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
SCENARIOS = ("devon2006_jam", "jpl2007_blind")
THREADS = {v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


def machine() -> str:
    model = "unknown CPU"
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        model = next(
            line.split(":", 1)[1].strip() for line in lines.splitlines() if "Model name" in line
        )
    except (OSError, subprocess.CalledProcessError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} CPUs, Python {sys.version.split()[0]}, {date.today()}"


def make_campaign(directory: Path, count: int) -> list[Path]:
    from tqdm import tqdm

    from augerviz.simulation.scenarios import LIBRARY
    from augerviz.simulation.simulation import simulate

    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in tqdm(range(count), desc="simulating the campaign", unit="rec"):
        name = SCENARIOS[i % len(SCENARIOS)]
        path = directory / f"{i:02d}_{name}.h5"
        if not path.exists():
            scenario = LIBRARY[name]
            simulate(replace(scenario, title=f"{scenario.title} (seed {1000 + i})"), path, 1000 + i)
        paths.append(path)
    return paths


def run(directory: Path, out: Path, extra: list[str]) -> tuple[float, float]:
    """Wall time of the command and the CPU time of it and its worker processes (the Dask
    workers are not its children: there it is the command's own)."""
    exe = Path(sys.executable).with_name("augerviz")
    env = {**os.environ, **THREADS, "PYTHONPATH": str(SRC)}
    args = [str(exe), "campaign", str(directory), "-o", str(out), *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: exit code {proc.returncode}")
    return time.perf_counter() - t0, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recordings", type=int, default=20)
    parser.add_argument("--dir", type=Path, help="where the campaign is kept (default: temp)")
    args = parser.parse_args()
    sys.path.insert(0, str(SRC))
    os.environ.update(THREADS)
    # The Dask workers are processes of their own: they import this checkout too.
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(SRC), os.environ.get("PYTHONPATH", "")) if p
    )
    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.dir or Path(tmp) / "campaign"
        paths = make_campaign(directory, args.recordings)
        from augerviz.recording.reader import Recording

        hours = 0.0
        for p in paths:
            with Recording.open(p) as rec:
                hours += rec.info.duration_s / 3600.0
        print(f"campaign: {len(paths)} recordings, {hours * 60:.0f} min of LDV in {directory}")
        results = {}
        outputs = {}
        for label, extra in (("--jobs 1", ["--jobs", "1"]), ("--jobs 2", ["--jobs", "2"])):
            outputs[label] = Path(tmp) / f"summary{len(outputs)}.csv"
            results[label], cpu = run(directory, outputs[label], extra)
            print(f"  {label:28s} {results[label]:7.1f} s   (CPU {cpu:6.1f} s)", flush=True)
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            label = "--scheduler (Dask, 2 workers)"
            outputs[label] = Path(tmp) / "summary_dask.csv"
            address = cluster.scheduler_address
            results[label], cpu = run(directory, outputs[label], ["--scheduler", address])
            print(f"  {label:28s} {results[label]:7.1f} s   (CPU here {cpu:6.1f} s)", flush=True)
        texts = {k: v.read_text() for k, v in outputs.items()}
        same = len(set(texts.values())) == 1
        print(f"rows identical on the three runners: {same}")
        one = results["--jobs 1"]
        for label in list(results)[1:]:
            print(f"  speed-up {label}: {one / results[label]:.2f}x")
        if not same:
            raise SystemExit("the runners gave different rows")


if __name__ == "__main__":
    main()
