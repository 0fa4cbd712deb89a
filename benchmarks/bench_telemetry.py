# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Telemetry that holds on drills other than ours: false alarms, detection, naming, jams, clearing.

Run: ``.venv/bin/python benchmarks/bench_telemetry.py`` (one core; ~30 drills, progress bar).
Options: ``--drills N`` (default 30), ``--seeds tune|report`` (default ``report``: the drills
the thresholds were never tuned on), ``--skip-drills``, ``--skip-library``, ``--skip-cost``,
``--instructions`` (diagnose's instruction count under callgrind, beside the same commits),
``--beside COMMIT`` (the cost beside this commit's code; repeatable, default 1e59b88).

Drills come from the independent telemetry model (:mod:`augerviz.simulation.telemetry_models`,
other physics than the generator's), LDV from the independent spectral model. Per drill: a
300 s nominal run, a tour of all six faults (random order, abrupt or gradual onsets, severity
0.5–1), and a recording that starts inside one fault (drill ``i`` gets fault ``i mod 6``).
Each recording is diagnosed twice, with the drill's profile and without any. Beside it, in the
same run, the paper's telemetry system (Sec. IV.C: relative thresholds over a rolling
baseline, no absolute limit; the code of commit 1e59b88 with its absolute limits removed) on
the same telemetry, per sample.

Scoring (``fused`` = the held fused decision, ``telemetry`` = the per-sample decision):
false alarms — the share of a nominal run's decisions that name a fault; detected — some
fused decision inside the episode names a fault; named right — the most frequent fault the
fused decision names inside the episode is the truth; jam — the first fused ``jamming`` at
most one telemetry period after the onset, and, as the paper means it (a jam's sudden stop is
flagged on the first telemetry sample that shows it), on the first sample at which the stall is
visible (the rotation under :data:`STALL_FRACTION` of its median over the 20 s before the onset),
with the delay from the onset in telemetry periods; inside — after the first detection, the share of
the episode's fused decisions that are nominal; clears — the first nominal fused decision
within 10 s of the episode's end; start — a fused fault within 30 s of a recording that
starts inside one.
"""

from __future__ import annotations

import _pin

import argparse
import importlib.util
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import io
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.models.faults import CONDITIONS
from augerviz.simulation.scenarios import FaultEpisode
from augerviz.recording.source import RecordingSource
from augerviz.simulation.telemetry_models import DrillModel, random_drill, write_drill_recording

ROOT = Path(__file__).resolve().parents[1]
OLD_COMMIT = "1e59b88"
SEED_SETS = {"tune": 1000, "report": 2000}
FAULTS = CONDITIONS[1:]
CLEAR_S = 10.0
#: A jam is visible in the telemetry once the rotation is under this share of its baseline.
STALL_FRACTION = 0.5
START_S = 30.0


@dataclass
class Tally:
    """Scores of one system over many recordings."""

    false_alarms: list[float] = field(default_factory=list)  # per drill
    episodes: int = 0
    detected: int = 0
    named: int = 0
    jams: int = 0
    jams_at_once: int = 0
    jams_on_visible: int = 0
    jam_periods: list[float] = field(default_factory=list)
    inside_nominal: int = 0
    inside_total: int = 0
    ends: int = 0
    cleared: int = 0
    starts: int = 0
    starts_found: int = 0
    confusion: Counter[tuple[str, str]] = field(default_factory=Counter)
    inside_by_fault: Counter[str] = field(default_factory=Counter)
    late_by_fault: Counter[str] = field(default_factory=Counter)
    starts_missed_by_fault: Counter[str] = field(default_factory=Counter)

    def report(self, name: str) -> list[str]:
        fa = self.false_alarms
        lines = [f"  {name}"]
        if fa:
            lines.append(
                f"    nominal runs: false alarms median {100 * statistics.median(fa):.1f} %, "
                f"worst drill {100 * max(fa):.1f} %, drills ≤ 5 %: "
                f"{sum(v <= 0.05 for v in fa)}/{len(fa)}  (goal ≤ 2 % median, ≤ 5 % every drill)"
            )
        if self.episodes:
            lines.append(
                f"    fault episodes: detected {self.detected}/{self.episodes} "
                f"({100 * self.detected / self.episodes:.1f} %, goal ≥ 95 %), named right "
                f"{self.named}/{self.episodes} ({100 * self.named / self.episodes:.1f} %, "
                "goal ≥ 80 %)"
            )
        if self.jams:
            lines.append(
                f"    jams within one telemetry sample: {self.jams_at_once}/{self.jams} "
                f"({100 * self.jams_at_once / self.jams:.1f} %)"
            )
            lines.append(
                f"    jams flagged on the first sample showing the stall (rotation < "
                f"{100 * STALL_FRACTION:.0f} % of baseline): {self.jams_on_visible}/{self.jams} "
                f"({100 * self.jams_on_visible / self.jams:.1f} %)"
            )
            if self.jam_periods:
                delays = self.jam_periods
                lines.append(
                    f"    jam delay from onset, telemetry periods: median "
                    f"{statistics.median(delays):.2f}, worst {max(delays):.2f}"
                )
        if self.inside_total:
            lines.append(
                f"    inside episodes, once detected: {self.inside_nominal}/{self.inside_total} "
                f"decisions nominal ({100 * self.inside_nominal / self.inside_total:.1f} %, "
                "goal ≤ 5 %)"
            )
        if self.inside_by_fault:
            shown = ", ".join(f"{k} {v}" for k, v in self.inside_by_fault.most_common() if v)
            lines.append(f"      nominal decisions inside, by fault: {shown or 'none'}")
        if self.ends:
            lines.append(
                f"    clears within {CLEAR_S:g} s of the end: {self.cleared}/{self.ends} "
                f"({100 * self.cleared / self.ends:.1f} %)"
            )
            if self.late_by_fault:
                shown = ", ".join(f"{k} {v}" for k, v in self.late_by_fault.most_common())
                lines.append(f"      late, by fault: {shown}")
        if self.starts:
            lines.append(
                f"    recordings starting inside a fault, abnormal within {START_S:g} s: "
                f"{self.starts_found}/{self.starts} "
                f"({100 * self.starts_found / self.starts:.1f} %, goal ≥ 90 %)"
            )
            if self.starts_missed_by_fault:
                shown = ", ".join(f"{k} {v}" for k, v in self.starts_missed_by_fault.most_common())
                lines.append(f"      missed, by fault: {shown}")
        if self.confusion:
            wrong = [(k, v) for k, v in self.confusion.items() if k[0] != k[1]]
            if wrong:
                shown = ", ".join(
                    f"{a}→{b} {v}" for (a, b), v in sorted(wrong, key=lambda x: -x[1])
                )
                lines.append(f"    misnamed episodes (truth→named): {shown}")
        return lines


def decisions(events: list[Any], source: str) -> list[tuple[float, str]]:
    return [(e.time_s, e.condition) for e in events if e.source == source]


def score_episodes(
    tally: Tally,
    timeline: list[tuple[float, str]],
    episodes: list[tuple[float, float, str]],
    period_s: float,
    end_s: float,
    *,
    telemetry: tuple[np.ndarray, np.ndarray] | None = None,
) -> None:
    """Detection, naming, jam delay, nominal share inside, clearing (module doc)."""
    for onset, stop, condition in episodes:
        inside = [(t, c) for t, c in timeline if onset <= t < stop]
        faults = [c for _, c in inside if c != "nominal"]
        tally.episodes += 1
        if faults:
            tally.detected += 1
            named = Counter(faults).most_common(1)[0][0]
            tally.confusion[(condition, named)] += 1
            tally.named += named == condition
            first = next(i for i, (_, c) in enumerate(inside) if c != "nominal")
            after = inside[first:]
            tally.inside_total += len(after)
            tally.inside_nominal += sum(c == "nominal" for _, c in after)
            tally.inside_by_fault[condition] += sum(c == "nominal" for _, c in after)
        else:
            tally.confusion[(condition, "nominal")] += 1
        if condition == "jamming":
            tally.jams += 1
            jam = [t for t, c in inside if c == "jamming"]
            tally.jams_at_once += bool(jam) and jam[0] - onset <= period_s + 1e-9
            if jam:
                tally.jam_periods.append((jam[0] - onset) / period_s)
            visible = stall_visible_s(telemetry, onset, stop)
            tally.jams_on_visible += bool(jam) and visible is not None and jam[0] <= visible + 1e-9
        if stop + CLEAR_S <= end_s:
            tally.ends += 1
            cleared = any(stop <= t <= stop + CLEAR_S and c == "nominal" for t, c in timeline)
            tally.cleared += cleared
            if not cleared:
                tally.late_by_fault[condition] += 1


def stall_visible_s(
    telemetry: tuple[np.ndarray, np.ndarray] | None, onset_s: float, stop_s: float
) -> float | None:
    """The first telemetry sample in the jam whose rotation is under :data:`STALL_FRACTION` of
    the median rotation over the 20 s before the onset."""
    if telemetry is None:
        return None
    time_s, rpm = telemetry
    before = rpm[(time_s >= onset_s - 20.0) & (time_s < onset_s)]
    if not before.size:
        return None
    baseline = float(np.median(before))
    stalled = (time_s >= onset_s) & (time_s < stop_s) & (rpm < STALL_FRACTION * baseline)
    return float(time_s[stalled][0]) if stalled.any() else None


def truth_episodes(source: RecordingSource) -> list[tuple[float, float, str]]:
    truth = source.truth
    assert truth is not None
    return [
        (a, b, s.condition)
        for a, b, s in truth.episodes(source.info.end_time_s)
        if s.condition != "nominal"
    ]


def load_paper_monitor(tmp: Path) -> Any:
    """The telemetry system of commit 1e59b88 with no absolute limits: the paper's relative
    thresholds over a rolling baseline (Sec. IV.C)."""
    text = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{OLD_COMMIT}:src/augerviz/diagnostics/limits.py"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    path = tmp / "paper_limits.py"
    path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("paper_limits", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["paper_limits"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    none = dict(
        max_power_w=1e5,
        max_auger_torque_nm=1e4,
        max_bit_torque_nm=1e4,
        max_downhole_force_n=1e6,
        min_rotation_rpm=0.0,
    )  # the tension rule (-250 N) stays: a pull on the auger is corkscrewing on any drill
    limits = module.TelemetryLimits(**none)
    return lambda: module.TelemetryMonitor(limits)


def paper_timeline(make_monitor: Any, source: RecordingSource) -> list[tuple[float, str]]:
    monitor = make_monitor()
    tel = source.telemetry
    return [(float(tel.time_s[i]), monitor.update(tel.row(i)).condition) for i in range(len(tel))]


def tour(rng: np.random.Generator) -> tuple[tuple[FaultEpisode, ...], float]:
    order = list(rng.permutation(FAULTS))
    t = 90.0
    episodes = []
    for condition in order:
        duration = float(rng.uniform(40.0, 80.0))
        abrupt = condition in ("jamming",) or rng.random() < 0.5
        ramp = 0.0 if abrupt else float(rng.uniform(10.0, 30.0))
        episodes.append(
            FaultEpisode(str(condition), t, duration, float(rng.uniform(0.5, 1.0)), ramp_s=ramp)
        )
        t += duration + float(rng.uniform(40.0, 60.0))
    return tuple(episodes), t


def build(index: int, seed: int, folder: Path) -> tuple[DrillModel, dict[str, Path]]:
    rng = np.random.default_rng(seed)
    drill = random_drill(rng, f"drill-{seed}")
    episodes, duration = tour(rng)
    start_fault = FAULTS[index % len(FAULTS)]
    start = (FaultEpisode(start_fault, 0.0, 80.0, float(rng.uniform(0.6, 1.0))),)
    paths = {
        "nominal": write_drill_recording(folder / f"{seed}_nominal.h5", drill, (), 300.0, seed),
        "tour": write_drill_recording(
            folder / f"{seed}_tour.h5", drill, episodes, duration, seed + 1
        ),
        "start": write_drill_recording(folder / f"{seed}_start.h5", drill, start, 150.0, seed + 2),
    }
    return drill, paths


def run(path: Path, with_profile: bool) -> tuple[RecordingSource, list[Any]]:
    source = RecordingSource(path)
    kwargs = {} if with_profile else {"drill_profile": None}
    pipeline = Pipeline.for_source(source, **kwargs)
    return source, pipeline.run(source)


def drills_section(args: argparse.Namespace, tmp: Path) -> None:
    first = SEED_SETS[args.seeds]
    print(
        f"\n## {args.drills} drills of the independent telemetry model, seed set "
        f"'{args.seeds}' (seeds {first}–{first + args.drills - 1})"
    )
    print(
        "  thresholds were tuned on seed set 'tune' (seeds 1000–); seed set 'report' "
        "(seeds 2000–) was never looked at while tuning"
    )
    paper = load_paper_monitor(tmp)
    tallies = {
        k: Tally() for k in ("fused+profile", "fused", "telemetry+profile", "telemetry", "paper")
    }
    levels = []
    for i in tqdm(range(args.drills), desc="drills", unit="drill"):
        seed = first + i
        folder = tmp / str(seed)
        folder.mkdir()
        drill, paths = build(i, seed, folder)
        levels.append(drill)
        for with_profile in (True, False):
            suffix = "+profile" if with_profile else ""
            for kind, path in paths.items():
                source, events = run(path, with_profile)
                timelines = {
                    f"fused{suffix}": decisions(events, "fused"),
                    f"telemetry{suffix}": decisions(events, "telemetry"),
                }
                if not with_profile:
                    timelines["paper"] = paper_timeline(paper, source)
                for name, timeline in timelines.items():
                    tally = tallies[name]
                    if kind == "nominal":
                        faults = sum(c != "nominal" for _, c in timeline)
                        tally.false_alarms.append(faults / max(1, len(timeline)))
                    elif kind == "tour":
                        score_episodes(
                            tally,
                            timeline,
                            truth_episodes(source),
                            drill.period_s,
                            source.info.end_time_s,
                            telemetry=(
                                np.asarray(source.telemetry.time_s, float),
                                np.asarray(source.telemetry.rotation_speed_rpm, float),
                            ),
                        )
                    else:
                        tally.starts += 1
                        found = any(c != "nominal" and t <= START_S for t, c in timeline)
                        tally.starts_found += found
                        if not found:
                            tally.starts_missed_by_fault[FAULTS[i % len(FAULTS)]] += 1
        shutil.rmtree(folder)
    rpm = [d.rotation_speed_rpm for d in levels]
    torque = [d.auger_torque_nm for d in levels]
    print(
        f"  drills: {min(rpm):.0f}–{max(rpm):.0f} rpm, auger torque {min(torque):.1f}–"
        f"{max(torque):.1f} N·m, telemetry period {min(d.period_s for d in levels):.1f}–"
        f"{max(d.period_s for d in levels):.1f} s"
    )
    for name, tally in tallies.items():
        label = {
            "fused+profile": "fused decision, with the drill's profile",
            "fused": "fused decision, no profile",
            "telemetry+profile": "telemetry (per sample), with the drill's profile",
            "telemetry": "telemetry (per sample), no profile",
            "paper": "the paper's telemetry system (relative thresholds only, per sample)",
        }[name]
        print("\n".join(tally.report(label)))


def library_section() -> None:
    print("\n## Our own library (recordings/*.h5, with their drill profile)")
    for path in sorted((ROOT / "recordings").glob("*.h5")):
        source, events = run(path, True)
        fused = decisions(events, "fused")
        episodes = truth_episodes(source)
        tally = Tally()
        tel = source.telemetry
        score_episodes(
            tally,
            fused,
            episodes,
            2.0,
            source.info.end_time_s,
            telemetry=(np.asarray(tel.time_s, float), np.asarray(tel.rotation_speed_rpm, float)),
        )
        quiet = [c for t, c in fused if not any(a <= t < b + CLEAR_S for a, b, _ in episodes)]
        alarms = sum(c != "nominal" for c in quiet) / max(1, len(quiet))
        print(
            f"  {path.stem:20s} detected {tally.detected}/{tally.episodes}, named "
            f"{tally.named}/{tally.episodes}; false alarms {100 * alarms:.1f} % of "
            f"{len(quiet)} nominal decisions; inside {tally.inside_nominal}/"
            f"{tally.inside_total} nominal; clears ≤ {CLEAR_S:g} s {tally.cleared}/{tally.ends}"
        )
        for a, b, c in episodes:
            inside = [x for t, x in fused if a <= t < b]
            first = next((i for i, x in enumerate(inside) if x != "nominal"), None)
            after = inside[first:] if first is not None else []
            print(
                f"    {c:14s} {a:5.0f}–{b:5.0f} s: {sum(x == 'nominal' for x in after)} of "
                f"{len(after)} fused decisions nominal once detected"
            )


COST = """
import sys, time
sys.path.insert(0, sys.argv[1])
from augerviz.diagnostics.pipeline import Pipeline
try:
    from augerviz.recording.source import RecordingSource
except ImportError:  # the older code: the source lived beside the pipeline
    from augerviz.diagnostics.pipeline import RecordingSource
best = float("inf")
for _ in range(3):
    source = RecordingSource(sys.argv[2])
    pipeline = Pipeline.for_source(source)
    c0 = time.process_time()
    pipeline.run(source)
    best = min(best, time.process_time() - c0)
print(best)
"""


#: One ``Pipeline.run`` under callgrind: the process is counted with and without the run
#: (``setup``), and the difference is the run's own instructions.
INSTRUCTIONS = """
import sys
sys.path.insert(0, sys.argv[1])
from augerviz.diagnostics.pipeline import Pipeline
try:
    from augerviz.recording.source import RecordingSource
except ImportError:  # the older code: the source lived beside the pipeline
    from augerviz.diagnostics.pipeline import RecordingSource
source = RecordingSource(sys.argv[2])
pipeline = Pipeline.for_source(source)
if sys.argv[3] == "run":
    pipeline.run(source)
"""


def _instructions(src: Path, recording: Path, what: str, env: dict[str, str]) -> int:
    """The instructions callgrind counts for :data:`INSTRUCTIONS` (``what``: run or setup)."""
    done = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            "--callgrind-out-file=/dev/null",
            sys.executable,
            "-c",
            INSTRUCTIONS,
            str(src),
            str(recording),
            what,
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    for line in done.stderr.splitlines():
        if "Collected :" in line:
            return int(line.rsplit(":", 1)[1].strip())
    raise RuntimeError(f"no instruction count from callgrind: {done.stderr[-500:]}")


def instructions_section(tmp: Path, beside: list[str]) -> None:
    """``diagnose``'s instructions (callgrind) for the code of each commit in ``beside`` and the
    present code: a count that does not move with the load or a virtual machine's stolen
    time, as CPU seconds do. Slow (~4 min a process): fault_tour only."""
    if shutil.which("valgrind") is None:
        print("\n## diagnose instructions: valgrind is not installed (apt-get install valgrind)")
        return
    print(f"\n## diagnose instructions beside the code of {', '.join(beside)} (callgrind)")
    sources = {c: extract(c, tmp / f"ir-{i}") for i, c in enumerate(beside)}
    sources["present"] = ROOT / "src"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0"}
    recording = ROOT / "recordings" / "fault_tour.h5"
    counts = {}
    for label, src in tqdm(list(sources.items()), desc="codes", unit="code"):
        run = _instructions(src, recording, "run", env)
        counts[label] = run - _instructions(src, recording, "setup", env)
    now = counts["present"]
    for c in beside:
        print(f"  fault_tour: {c} {counts[c] / 1e9:.3f} G instructions")
    shown = ", ".join(f"{c} {100 * (now / counts[c] - 1):+.1f} %" for c in beside)
    print(f"  fault_tour: present code {now / 1e9:.3f} G instructions; beside {shown}")


def extract(commit: str, folder: Path) -> Path:
    """The ``src`` of ``commit`` in ``folder``, with the compiled root scan copied in."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src"], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    for so in (ROOT / "src" / "augerviz" / "models").glob("_roots*.so"):
        shutil.copy(so, folder / "src" / "augerviz" / "models" / so.name)
    return folder / "src"


def cost_section(tmp: Path, beside: list[str]) -> None:
    """``diagnose``'s CPU time for the code of each commit in ``beside`` and the present
    code, in fresh processes, best of 3, on the same file, one after the other."""
    names = ", ".join(beside)
    print(f"\n## diagnose cost beside the code of {names} (CPU s, best of 3, same file)")
    sources = {c: extract(c, tmp / f"old-{i}") for i, c in enumerate(beside)}
    sources["present"] = ROOT / "src"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    for name in ("devon2008_campaign", "fault_tour"):
        recording = ROOT / "recordings" / f"{name}.h5"
        figures = {}
        for label, src in sources.items():
            out = subprocess.run(
                [sys.executable, "-c", COST, str(src), str(recording)],
                capture_output=True,
                text=True,
                env=env,
                check=True,
            ).stdout
            figures[label] = float(out.strip().splitlines()[-1])
        now = figures["present"]
        shown = ", ".join(
            f"{c} {figures[c]:.2f} s ({100 * (now / figures[c] - 1):+.1f} %)" for c in beside
        )
        print(f"  {name}: present code {now:.2f} s; beside {shown}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drills", type=int, default=30)
    parser.add_argument("--seeds", choices=tuple(SEED_SETS), default="report")
    parser.add_argument("--skip-library", action="store_true")
    parser.add_argument("--skip-cost", action="store_true")
    parser.add_argument("--skip-drills", action="store_true")
    parser.add_argument(
        "--instructions",
        action="store_true",
        help="also count diagnose's instructions under callgrind beside each commit (slow)",
    )
    parser.add_argument(
        "--beside",
        action="append",
        metavar="COMMIT",
        help=f"measure the cost beside this commit's code (repeatable; default {OLD_COMMIT})",
    )
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_drills:
            drills_section(args, Path(tmp))
        if not args.skip_library:
            library_section()
        if not args.skip_cost:
            cost_section(Path(tmp), args.beside or [OLD_COMMIT])
        if args.instructions:
            instructions_section(Path(tmp), args.beside or [OLD_COMMIT])
    print(f"\n(benchmark ran {time.perf_counter() - t0:.0f} s)")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
