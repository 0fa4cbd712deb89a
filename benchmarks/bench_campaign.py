"""Wall time of ``augerviz campaign`` over a campaign of synthetic recordings: one process,
two local processes, and a local Dask cluster of two single-threaded worker processes
started by the benchmark.

The campaign (``--campaign field``, the default): ``--recordings`` (default 20) runs like a
field campaign's, of mixed lengths: every library scenario as bundled (4-10 min), then the
library's scenarios stretched to lengths drawn from 5-20 min (:func:`field_campaign`).
``--campaign short``: ``devon2006_jam`` (4 min) and ``jpl2007_blind`` (6 min) alternately.
Each run has its own seed; the recordings are written once into ``--dir`` and kept for
reruns. Each measurement is the command as a user types it (``augerviz campaign DIR -o
summary.csv``, start-up included), with one BLAS/OpenMP thread per process so that ``--jobs
2`` measures processes, not threads; the Dask cluster (two single-threaded worker processes)
is started before, its start-up reported apart. The rows of the three runs must be
identical (checked).

Run: ``.venv/bin/python benchmarks/bench_campaign.py [--campaign field|short]
[--recordings 20] [--dir DIR]``.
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
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from augerviz.simulation.scenarios import Scenario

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


def load() -> str:
    """The load average (1, 5, 15 min): other work on the machine inflates wall and CPU
    times alike, so each figure is read beside it."""
    return "load average " + ", ".join(f"{v:.1f}" for v in os.getloadavg())


def _stretched(scenario: Scenario, duration_s: float, seed: int) -> Scenario:
    """``scenario`` with every time (episodes, rpm and auger-length steps, gaps) scaled to
    last ``duration_s``: the same story told over a longer or shorter run."""
    k = duration_s / scenario.duration_s

    def times(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        return tuple((t * k, v) for t, v in points)

    def spans(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        return tuple((a * k, b * k) for a, b in points)

    return replace(
        scenario,
        title=f"{scenario.title} ({duration_s / 60:.0f} min, seed {seed})",
        duration_s=duration_s,
        auger_length_m=times(scenario.auger_length_m),
        rotation_speed_rpm=times(scenario.rotation_speed_rpm),
        telemetry_gaps_s=spans(scenario.telemetry_gaps_s),
        ldv_dropouts_s=spans(scenario.ldv_dropouts_s),
        episodes=tuple(
            replace(e, onset_s=e.onset_s * k, duration_s=e.duration_s * k, ramp_s=e.ramp_s * k)
            for e in scenario.episodes
        ),
    )


def field_campaign(count: int) -> list[tuple[str, Scenario, int]]:
    """A field campaign of ``count`` runs: every library scenario as bundled (4–10 min), then
    the library's scenarios in turn stretched to lengths drawn uniformly from 5–20 min (a
    fixed draw, seed 2026); each run with its own seed."""
    from augerviz.simulation.scenarios import LIBRARY

    rng = np.random.default_rng(2026)
    runs = []
    names = sorted(LIBRARY)
    for i in range(count):
        seed = 1000 + i
        if i < len(names):
            scenario = LIBRARY[names[i]]
            runs.append(
                (
                    f"{i:02d}_{scenario.name}",
                    replace(scenario, title=f"{scenario.title} (seed {seed})"),
                    seed,
                )
            )
        else:
            scenario = LIBRARY[names[i % len(names)]]
            minutes = float(rng.uniform(5.0, 20.0))
            runs.append(
                (
                    f"{i:02d}_{scenario.name}_{minutes:.0f}min",
                    _stretched(scenario, round(minutes * 60), seed),
                    seed,
                )
            )
    return runs


def short_campaign(count: int) -> list[tuple[str, Scenario, int]]:
    """The short campaign: ``devon2006_jam`` (4 min) and ``jpl2007_blind`` (6 min),
    alternately, each with its own seed."""
    from augerviz.simulation.scenarios import LIBRARY

    runs = []
    for i in range(count):
        scenario = LIBRARY[SCENARIOS[i % len(SCENARIOS)]]
        seed = 1000 + i
        runs.append(
            (
                f"{i:02d}_{scenario.name}",
                replace(scenario, title=f"{scenario.title} (seed {seed})"),
                seed,
            )
        )
    return runs


def make_campaign(directory: Path, runs: list[tuple[str, Scenario, int]]) -> list[Path]:
    from tqdm import tqdm

    from augerviz.simulation.simulation import simulate

    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, scenario, seed in tqdm(runs, desc="simulating the campaign", unit="rec"):
        path = directory / f"{stem}.h5"
        if not path.exists():
            simulate(scenario, path, seed)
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
    parser.add_argument(
        "--campaign",
        choices=("field", "short"),
        default="field",
        help="field: the library plus runs of 5-20 min (default); short: 4- and 6-min runs",
    )
    parser.add_argument("--dir", type=Path, help="where the campaign is kept (default: temp)")
    args = parser.parse_args()
    sys.path.insert(0, str(SRC))
    os.environ.update(THREADS)
    # The Dask workers are processes of their own: they import this checkout too.
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(SRC), os.environ.get("PYTHONPATH", "")) if p
    )
    print(f"machine: {machine()}; {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.dir or Path(tmp) / "campaign"
        runs = (field_campaign if args.campaign == "field" else short_campaign)(args.recordings)
        paths = make_campaign(directory, runs)
        from augerviz.recording.reader import Recording

        hours = 0.0
        for p in paths:
            with Recording.open(p) as rec:
                hours += rec.info.duration_s / 3600.0
        print(
            f"{args.campaign} campaign: {len(paths)} recordings, {hours * 60:.0f} min of LDV"
            f" in {directory}"
        )
        results = {}
        outputs = {}
        for label, extra in (("--jobs 1", ["--jobs", "1"]), ("--jobs 2", ["--jobs", "2"])):
            outputs[label] = Path(tmp) / f"summary{len(outputs)}.csv"
            results[label], cpu = run(directory, outputs[label], extra)
            print(f"  {label:28s} {results[label]:7.1f} s   (CPU {cpu:6.1f} s)", flush=True)
        import dask
        from distributed import LocalCluster

        # distributed's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which also
        # fixes glibc's mmap threshold: every numpy temporary above 128 kB is then mapped and
        # unmapped anew, and a diagnosis runs ~3x slower than in a plain process (measured on
        # one recording). The cluster started here leaves glibc's default.
        environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
        environ.pop("MALLOC_TRIM_THRESHOLD_", None)
        dask.config.set({"distributed.nanny.pre-spawn-environ": environ})
        t0 = time.perf_counter()
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            print(f"  Dask cluster start-up (not counted below) {time.perf_counter() - t0:5.1f} s")
            label = "--scheduler (Dask, 2 workers)"
            outputs[label] = Path(tmp) / "summary_dask.csv"
            address = cluster.scheduler_address
            results[label], cpu = run(directory, outputs[label], ["--scheduler", address])
            print(f"  {label:28s} {results[label]:7.1f} s   (CPU here {cpu:6.1f} s)", flush=True)
        texts = {k: v.read_text() for k, v in outputs.items()}
        same = len(set(texts.values())) == 1
        print(f"rows identical on the three runners: {same}; {load()}")
        one = results["--jobs 1"]
        for label in list(results)[1:]:
            print(f"  speed-up {label}: {one / results[label]:.2f}x")
        if not same:
            raise SystemExit("the runners gave different rows")


if __name__ == "__main__":
    main()
