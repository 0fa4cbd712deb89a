"""``augerviz campaign``: one row per recording, the same on every runner, a corrupt file's
row carries its error and leaves the others alone."""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from augerviz.cli import main
from augerviz.cli.campaign_runners import (
    THREAD_VARIABLES,
    longest_first,
    run_dask,
    run_local,
)
from augerviz.diagnostics.campaign import CampaignSettings, campaign_row, summarise
from augerviz.diagnostics.diagnosis import Diagnostic
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.diagnostics.scorecard import score_timeline
from augerviz.recording.source import RecordingSource
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.simulation import simulate

SETTINGS = CampaignSettings(window_s=10.0)
JAM = replace(
    LIBRARY["fault_tour"],
    duration_s=60.0,
    episodes=(
        FaultEpisode("jamming", onset_s=30.0, duration_s=20.0, severity=0.8, location_m=1.1),
    ),
)


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("campaign")
    simulate(JAM, root / "a_jam.h5")
    simulate(replace(JAM, duration_s=40.0, episodes=()), root / "b_nominal.h5")
    nested = root / "day2"
    nested.mkdir()
    shutil.copy(root / "a_jam.h5", nested / "c_jam_copy.h5")
    data = (root / "a_jam.h5").read_bytes()
    (root / "b_corrupt.h5").write_bytes(data[: len(data) // 3])  # cut short in transfer
    (root / "notes.txt").write_text("not a recording")
    return root


def test_row_is_the_diagnose_pipeline_summarised(campaign_dir: Path) -> None:
    path = str(campaign_dir / "a_jam.h5")
    row = campaign_row(path, SETTINGS)
    source = RecordingSource(path)
    pipeline = Pipeline.for_source(source, window_s=10.0)
    events = pipeline.run(source)
    assert row.error is None and row.duration_s == 60.0
    assert row.windows == sum(e.source == "signal" for e in events) == 6
    fused = score_timeline(events, source.truth, 60.0, 10.0)["fused"]
    assert row.detected == fused.detected and row.faults == ("jamming",)
    assert row.false_alarm_rate == fused.false_positive_rate
    firsts = [e.time_s for e in events if e.source == "fused" and e.condition != "nominal"]
    assert row.first_fault_s == (min(firsts) if firsts else None)
    assert row == summarise(
        path, events, duration_s=60.0, truth=source.truth, end_time_s=60.0, window_s=10.0
    )


def _fused(times: list[float], conditions: list[str]) -> list[Diagnostic]:
    return [
        Diagnostic(t, "fused", 1.0, None, None, {}, c, (), False)
        for t, c in zip(times, conditions, strict=True)
    ]


def test_conditions_first_time_and_total_duration() -> None:
    events = _fused(
        [0.0, 2.0, 4.0, 6.0, 8.0, 10.0],
        ["nominal", "jamming", "jamming", "nominal", "choking", "jamming"],
    )
    row = summarise("r", events, duration_s=12.0, truth=None, end_time_s=12.0, window_s=20.0)
    spans = {c.condition: (c.first_s, c.duration_s) for c in row.conditions}
    assert spans == {"jamming": (2.0, 6.0), "choking": (8.0, 2.0)}  # the last speaks for 2 s
    assert row.first_fault_s == 2.0 and row.detected is None and row.windows == 0


def test_campaign_directory_with_a_corrupt_file(
    campaign_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "summary.csv"
    code = main(["campaign", str(campaign_dir), "-o", str(out), "--json", "--window", "10"])
    stdout, stderr = capsys.readouterr()
    assert code == 0
    rows = [json.loads(line) for line in stdout.splitlines()]
    names = [Path(r["recording"]).name for r in rows]
    assert names == ["a_jam.h5", "b_corrupt.h5", "b_nominal.h5", "c_jam_copy.h5"]
    corrupt = rows[1]
    assert "b_corrupt.h5" in corrupt["error"] and "truncated" in corrupt["error"]
    assert corrupt["duration_s"] is None and "1 of 4 recording(s)" in stderr
    jam, nominal, copy = rows[0], rows[2], rows[3]
    assert jam["error"] is None and jam["faults"] == ["jamming"] and jam["windows"] == 6
    assert {k: v for k, v in copy.items() if k != "recording"} == {
        k: v for k, v in jam.items() if k != "recording"
    }
    assert nominal["faults"] == [] and nominal["duration_s"] == 40.0
    with out.open() as fh:
        table = list(csv.DictReader(fh))
    assert [Path(r["recording"]).name for r in table] == names
    assert table[1]["error"] == corrupt["error"] and table[0]["windows"] == "6"
    assert table[0]["detected"] == "jamming=" + ("yes" if jam["detected"]["jamming"] else "no")
    assert not list(tmp_path.glob(".*staged"))


def test_local_processes_and_dask_give_the_rows_of_one_process(campaign_dir: Path) -> None:
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    paths = [str(campaign_dir / n) for n in ("a_jam.h5", "b_corrupt.h5", "b_nominal.h5")]
    serial = dict(run_local(paths, SETTINGS, 1))
    assert dict(run_local(paths, SETTINGS, 2)) == serial
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        assert dict(run_dask(paths, SETTINGS, cluster.scheduler_address)) == serial
    assert serial[1].error is not None and serial[0].error is None


def test_longest_first_by_file_size_ties_and_missing_in_input_order(tmp_path: Path) -> None:
    sizes = {"a": 10, "b": 30, "c": 10, "d": 30, "e": 20}
    for name, size in sizes.items():
        (tmp_path / name).write_bytes(b"x" * size)
    paths = [str(tmp_path / n) for n in sizes] + [str(tmp_path / "missing")]
    assert longest_first(paths) == [1, 3, 4, 0, 2, 5]
    assert longest_first([]) == []


def test_local_processes_return_rows_under_their_input_index(campaign_dir: Path) -> None:
    # Input order shortest first, so the longest-first hand-out reverses it.
    paths = [str(campaign_dir / n) for n in ("b_corrupt.h5", "b_nominal.h5", "day2/c_jam_copy.h5")]
    assert longest_first(paths) == [2, 1, 0]
    serial = list(run_local(paths, SETTINGS, 1))
    assert [i for i, _ in serial] == [0, 1, 2]
    parallel = dict(run_local(paths, SETTINGS, 2))
    assert parallel == dict(serial)
    assert [parallel[i].recording for i in range(3)] == paths
    assert os.environ.get("OMP_NUM_THREADS") == SAVED_OMP  # the parent's own left as it was


SAVED_OMP = os.environ.get("OMP_NUM_THREADS")


def test_one_thread_each_sizes_the_pools_of_a_process() -> None:
    code = (
        "import numpy, os\n"
        "from augerviz.cli.campaign_runners import THREAD_VARIABLES, one_thread_each\n"
        "one_thread_each()\n"
        "print(all(os.environ[v] == '1' for v in THREAD_VARIABLES))\n"
        "try:\n"
        "    from threadpoolctl import threadpool_info\n"
        "except ImportError:\n"
        "    print(True)\n"
        "else:\n"
        "    print(all(p['num_threads'] == 1 for p in threadpool_info()))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["True", "True"]


def test_bad_arguments_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    for args, message in (
        ([str(tmp_path / "missing.h5")], "no such file or directory"),
        ([str(tmp_path / "empty")], "no .h5 recording"),
        ([str(tmp_path), "--jobs", "0"], "jobs must be 1 to 256"),
        ([str(tmp_path / "x.h5"), "--window", "0.5"], "must be between 1 and 600 s"),
    ):
        (tmp_path / "x.h5").touch()
        try:
            code = main(["campaign", *args])
        except SystemExit as exc:  # argparse's own one-line error
            code = int(exc.code or 0)
        err = capsys.readouterr().err
        assert code == 2 and message in err and err.count("\n") == 1, err


WORKERS_SOLVE_NOTHING = """
import sys
from augerviz.cli import campaign_runners
from augerviz.diagnostics import model_cloud
from augerviz.diagnostics.campaign import CampaignSettings, campaign_row
from augerviz.signals import prior

def forbidden(*_args, **_kwargs):
    raise AssertionError("a diagnosing worker solved a depth node")

def row_without_solver(path, settings, progress=None):
    prior.observed_modes = model_cloud.observed_modes = forbidden
    return campaign_row(path, settings, progress)

campaign_runners.campaign_row = row_without_solver  # what the forked workers run
rows = dict(campaign_runners.run_local(sys.argv[1:], CampaignSettings(window_s=10.0), 2))
print(";".join(str(rows[i].error) for i in range(len(rows))))
"""


def test_the_diagnosing_workers_read_the_nodes_of_the_first_pass(campaign_dir: Path) -> None:
    # The first pass solves every node; a diagnosing worker that solved one would raise.
    paths = [str(campaign_dir / n) for n in ("a_jam.h5", "b_nominal.h5", "b_corrupt.h5")]
    out = subprocess.run(
        [sys.executable, "-c", WORKERS_SOLVE_NOTHING, *paths],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    errors = out.split(";")
    assert errors[:2] == ["None", "None"] and "truncated" in errors[2]


FORKS = """
import multiprocessing, sys
from augerviz.cli import main

methods = []
context = multiprocessing.get_context
multiprocessing.get_context = lambda method=None: methods.append(method) or context(method)
code = main(["campaign", *sys.argv[1:], "--jobs", "2", "--window", "10"])
print(code, *methods)
"""


def test_the_command_forks_its_workers(campaign_dir: Path, tmp_path: Path) -> None:
    # Forked from the command, the workers share its loaded libraries and networks.
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork on this platform")
    paths = [str(campaign_dir / n) for n in ("a_jam.h5", "b_nominal.h5")]
    out = subprocess.run(
        [sys.executable, "-c", FORKS, *paths, "-o", str(tmp_path / "s.csv")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out == ["0", "fork"]
