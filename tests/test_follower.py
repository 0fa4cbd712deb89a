"""Following a live recording (recording/follower.py, ``diagnose --follow``, ``simulate
--realtime``) with real writer and follower processes, and real SIGKILLs of the writer."""

from __future__ import annotations

import dataclasses
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.recording import (
    Recording,
    RecordingHeader,
    RecordingWriter,
    TelemetrySample,
    repair_recording,
)
from augerviz.simulation.scenarios import LIBRARY, load_scenario
from augerviz.simulation.simulation import simulate

CLI = [sys.executable, "-c", "import sys; from augerviz.cli import main; sys.exit(main())"]
TIMEOUT_S = 120

#: A writer using the public API: bursts of 3 s of data, then a pause; telemetry every 2 s.
BURST_WRITER = """
import sys, time
import numpy as np
from augerviz.recording import RecordingHeader, RecordingWriter, TelemetrySample
path, seconds, rate_hz = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
header = RecordingHeader(rate_hz, ("lateral_x", "lateral_y", "axial"), 0.3, "burst", "lab")
rng = np.random.default_rng(1)
with RecordingWriter.live(path, header) as w:
    for k in range(round(seconds / 3)):
        for j in range(6):
            t0 = 3 * k + 0.5 * j
            rows = [TelemetrySample(t, 1 + t / 100, 3, 20, 14, 5, 180, 0.1)
                    for t in (t0, t0 + 0.5) if t % 2 == 0 and t0 <= t < t0 + 0.5]
            t = t0 + np.arange(round(0.5 * rate_hz)) / rate_hz
            noise = 1e-5 * rng.standard_normal((t.size, 3))
            ldv = 1e-4 * np.sin(2 * np.pi * 37 * t)[:, None] + noise
            w.append(ldv, rows or None)
        w.flush()
        time.sleep(float(sys.argv[4]))
"""


def _cli(*args: str, **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=TIMEOUT_S, check=False, **kwargs
    )


def _spawn(*args: str, **kwargs) -> subprocess.Popen[str]:
    return subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs
    )


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The Devon jam, shortened to 64 s with the jam inside."""
    sc = LIBRARY["devon2006_jam"]
    episodes = tuple(dataclasses.replace(e, onset_s=30.0, duration_s=20.0) for e in sc.episodes)
    short = dataclasses.replace(sc, duration_s=64.0, episodes=episodes)
    path = tmp_path_factory.mktemp("scenario") / "short.json"
    path.write_text(short.to_json())
    return path


def test_a_follower_process_sees_what_diagnose_sees(scenario: Path, tmp_path: Path) -> None:
    live = tmp_path / "live.h5"
    # The follower starts first: the file does not exist yet.
    follower = _spawn(*CLI, "diagnose", str(live), "--follow", "--json")
    assert follower.stderr is not None
    assert f"waiting for {live} to appear" in follower.stderr.readline()
    writer = _spawn(*CLI, "simulate", str(scenario), "-o", str(live), "--realtime", "--speed", "32")
    _, w_err = writer.communicate(timeout=TIMEOUT_S)
    assert writer.returncode == 0, w_err
    f_out, f_err = follower.communicate(timeout=TIMEOUT_S)
    assert follower.returncode == 0, f_err
    batch = _cli("diagnose", str(live), "--json")
    assert batch.returncode == 0, batch.stderr
    assert f_out == batch.stdout
    lines = f_out.splitlines()
    assert any('"signal"' in line for line in lines) and "scorecard" in lines[-1]
    # The finished live file reads exactly like the same scenario written in one go (so
    # `diagnose` on either prints the same).
    once = simulate(load_scenario(str(scenario)), tmp_path / "once.h5")
    with Recording.open(once) as a, Recording.open(live) as b:
        assert dataclasses.replace(b.info, path=a.info.path) == a.info
        np.testing.assert_array_equal(a.read_ldv(), b.read_ldv())
        for name, column in a.telemetry.columns().items():
            np.testing.assert_array_equal(column, b.telemetry.columns()[name])
        assert a.truth is not None and b.truth is not None
        assert a.truth.condition == b.truth.condition


def _until(condition: Callable[[], bool]) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        assert time.monotonic() < deadline, "the writer did not get there in time"
        time.sleep(0.05)


def test_bursts_and_a_writer_that_died(tmp_path: Path) -> None:
    live = tmp_path / "burst.h5"
    writer = _spawn(sys.executable, "-c", BURST_WRITER, str(live), "120", "500", "0.3")

    def written_s() -> float:
        try:
            return Recording.open(live).info.duration_s if live.exists() else 0.0
        except InputError:  # created, nothing flushed yet
            return 0.0

    _until(lambda: written_s() > 0.0)
    # Idle 8 s: far above the writer's 0.3 s pause between bursts, even on a loaded machine.
    follower = _spawn(*CLI, "diagnose", str(live), "--follow", "--json", "--idle-timeout", "8")
    _until(lambda: written_s() >= 27.0)  # let it write a few bursts, then kill it
    writer.send_signal(signal.SIGKILL)
    writer.wait(timeout=TIMEOUT_S)
    f_out, f_err = follower.communicate(timeout=TIMEOUT_S)
    assert follower.returncode == 0, f_err
    assert "no new data for" in f_err and "not marked complete" in f_err
    batch = _cli("diagnose", str(live), "--json")
    assert f_out == batch.stdout
    assert sum('"signal"' in line for line in f_out.splitlines()) >= 1


def test_a_file_that_is_not_a_recording(tmp_path: Path) -> None:
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "something.else"
    done = _cli("diagnose", str(path), "--follow", "--idle-timeout", "5")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"augerviz diagnose: error: {path}: root attribute 'format' is 'something.else', "
        "expected 'augerviz.recording'"
    ]


#: A live recording (3 channels, 5 s) whose writer keeps it open; once the file ``argv[3]``
#: exists it appends, like a foreign writer bypassing the API's checks, a telemetry row timed
#: before the last one.
_HELD = """
import sys, time
from pathlib import Path
import numpy as np
from augerviz.recording import RecordingHeader, RecordingWriter, TelemetrySample
header = RecordingHeader(float(sys.argv[2]), ("x", "y", "z"), 0.3, "held", "lab")
w = RecordingWriter.live(sys.argv[1], header)
for t in range(5):
    w.append(np.zeros((round(header.sample_rate_hz), 3)), TelemetrySample(t, 1, 3, 20, 1, 1, 1, 0))
w.flush()
print("flushed", flush=True)
trigger = Path(sys.argv[3])
while not trigger.exists():
    time.sleep(0.05)
for name, ds in w._file["telemetry"].items():
    ds.resize(ds.shape[0] + 1, axis=0)
    ds[-1] = 2.5 if name == "time_s" else 1.0
    ds.flush()
w._file.flush()
time.sleep(600)
"""


def _follow_held(tmp_path: Path, rate_hz: str = "500") -> tuple[Path, Any, Any]:
    path = tmp_path / "live.h5"
    writer = _spawn(sys.executable, "-c", _HELD, str(path), rate_hz, str(tmp_path / "go"))
    assert writer.stdout is not None and writer.stdout.readline().startswith("flushed")
    follower = _spawn(*CLI, "diagnose", str(path), "--follow", "--json", "--idle-timeout", "60")
    assert follower.stdout is not None
    assert '"telemetry"' in follower.stdout.readline()  # it is following
    return path, writer, follower


@pytest.fixture
def held(tmp_path: Path):
    started = []

    def start() -> tuple[Path, Any, Any]:
        path, writer, follower = _follow_held(tmp_path)
        started.extend((writer, follower))
        return path, writer, follower

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
        process.wait()


def test_a_header_that_changes(tmp_path: Path, held) -> None:
    path, _, follower = held()
    other = tmp_path / "other.h5"
    with RecordingWriter.live(other, RecordingHeader(1000.0, ("x", "y", "z"), 0.3, "o", "l")) as w:
        w.append(np.zeros((1000, 3)), TelemetrySample(0, 1, 3, 20, 1, 1, 1, 0))
    os.replace(other, path)
    _, err = follower.communicate(timeout=TIMEOUT_S)
    assert follower.returncode == 2
    assert "the header changed while following (" in err
    assert "/ldv/velocity:sample_rate_hz" in err and "/:title" in err
    assert len(err.strip().splitlines()) == 1


def test_time_that_goes_backwards_in_an_appended_block(tmp_path: Path, held) -> None:
    path, _, follower = held()
    (tmp_path / "go").touch()
    _, err = follower.communicate(timeout=TIMEOUT_S)
    assert follower.returncode == 2
    assert err.strip().splitlines() == [
        f"augerviz diagnose: error: {path}: /telemetry/time_s is not strictly increasing "
        "(index 5: 2.5 after 4.0)"
    ]


def test_ctrl_c_gives_a_clean_summary(held) -> None:
    path, _, follower = held()
    follower.send_signal(signal.SIGINT)
    _, err = follower.communicate(timeout=TIMEOUT_S)
    assert follower.returncode == 130
    assert "Traceback" not in err
    assert f"stopped following {path}: 0 analysis window(s)" in err
    assert "the file is not complete" in err


KILLS = 10
KILLS_AT_ONCE = 5


def test_random_sigkills_of_a_real_writer(scenario: Path, tmp_path: Path) -> None:
    """Kill the writer at random moments: the file always opens, holds every flushed block
    (a flush point at least every second of data), says it is incomplete, and repairs into
    an ordinary complete file."""
    with Recording.open(simulate(load_scenario(str(scenario)), tmp_path / "ref.h5")) as rec:
        expected = rec.read_ldv()
    rng = random.Random(11)
    killed = []
    for batch in range(0, KILLS, KILLS_AT_ONCE):  # a few writers at a time: a faster suite
        writers = {}
        for k in range(batch, min(batch + KILLS_AT_ONCE, KILLS)):
            path = tmp_path / f"killed{k}.h5"
            writers[path] = _spawn(
                *CLI, "simulate", str(scenario), "-o", str(path), "--realtime", "--speed", "8",
                "--flush-log",
            )  # fmt: skip
        for writer in writers.values():
            assert writer.stderr is not None
            assert "writing" in writer.stderr.readline()
        for path, writer in writers.items():
            time.sleep(rng.uniform(0.05, 0.8))
            writer.send_signal(signal.SIGKILL)
            writer.wait(timeout=TIMEOUT_S)
            assert writer.stderr is not None
            lines = writer.stderr.read().splitlines()  # (communicate would skip the buffer)
            flushed = [float(line.split()[1]) for line in lines if line.startswith("flushed")]
            if not flushed and not path.exists():  # killed before the first flush point
                continue
            # (A file with no flush logged: killed between publishing it at its first flush
            # point and logging that flush. It must open and hold a prefix all the same.)
            assert np.all(np.diff([0.0, *flushed]) <= 1.0 + 1e-9)
            with Recording.open(path) as rec:
                if rec.info.complete:  # under load the writer can finish before its kill
                    continue
                assert rec.info.duration_s >= (flushed[-1] if flushed else 0.0)
                np.testing.assert_array_equal(rec.read_ldv(), expected[: rec.info.n_samples])
            killed.append(path)
    assert len(killed) >= KILLS // 2
    first = str(killed[0])
    info = _cli("info", first)
    assert info.returncode == 0 and "status           incomplete" in info.stdout
    for path in killed:
        os.utime(path, (time.time() - 60, time.time() - 60))  # its writer is long gone
    repaired = _cli("info", "--repair", "--json", first)
    assert repaired.returncode == 0, repaired.stderr
    assert json.loads(repaired.stdout)["complete"] is True
    for path in killed[1:]:
        assert repair_recording(path)
    for path in killed:
        with h5py.File(path, "r") as f:  # ordinary HDF5 opens it again
            assert f.attrs["complete"] == 1


@pytest.mark.parametrize("seconds", [10.0, 10.7])
def test_on_a_finished_file_it_yields_the_chunks_of_recording_source(
    tmp_path: Path, seconds: float
) -> None:
    """Rows before the first sample, between chunks, and after the last one (which the last
    chunk takes), on a file ending on a chunk boundary and off one."""
    from augerviz.recording import Telemetry, TelemetrySample, write_recording
    from augerviz.recording.follower import FollowSource
    from augerviz.recording.source import RecordingSource

    rate = 200.0
    times = [4.5, 5.0, 6.3, 7.999, 9.0, 10.0, 12.5, 14.0, 30.0]
    telemetry = Telemetry.from_rows([TelemetrySample(t, 1, 3, 20, 1, 1, 1, 0) for t in times])
    ldv = np.random.default_rng(3).standard_normal((round(seconds * rate), 2))
    path = write_recording(
        tmp_path / "done.h5",
        ldv=ldv,
        sample_rate_hz=rate,
        channel_names=("x", "y"),
        sensor_position_m=0.2,
        telemetry=telemetry,
        title="t",
        site="s",
        start_time_s=5.0,
    )
    expected = list(RecordingSource(path).chunks())
    follow = FollowSource(path, idle_timeout_s=None)
    follow.wait()
    got = [c for c in follow.chunks() if c.samples.size or c.telemetry]
    assert [(c.start_time_s, c.telemetry) for c in got] == [
        (c.start_time_s, c.telemetry) for c in expected
    ]
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a.samples, b.samples)


#: A live recording growing fast across several LDV chunks of the file (1 kHz × 3 channels,
#: 16384 rows a chunk): 0.1 s blocks with a telemetry row each, a flush point every 0.2 s.
_FAST = """
import sys, time
import numpy as np
from augerviz.recording import RecordingHeader, RecordingWriter, TelemetrySample
header = RecordingHeader(1000.0, ("x", "y", "z"), 0.3, "fast", "lab")
rng = np.random.default_rng(7)
with RecordingWriter.live(sys.argv[1], header, flush_every_s=0.2) as w:
    for k in range(round(float(sys.argv[2]) * 10)):
        row = TelemetrySample(k / 10, 1, 3, 20, 1, 1, 1, 0)
        w.append(1e-4 * rng.standard_normal((100, 3)), row)
        time.sleep(0.005)
"""
FOLLOWERS = 4


def _merged(chunks: list[Any]) -> list[tuple[float, tuple[Any, ...], np.ndarray]]:
    """Chunks with the rows handed on early (chunks without samples, at the start of the chunk
    they belong to) joined to their chunk: what RecordingSource yields."""
    out, rows, at = [], [], None
    for c in chunks:
        if not c.samples.size:
            assert at in (None, c.start_time_s)
            rows.extend(c.telemetry)
            at = c.start_time_s
            continue
        assert at in (None, c.start_time_s)
        out.append((c.start_time_s, (*rows, *c.telemetry), c.samples))
        rows, at = [], None
    assert not rows
    return out


def test_followers_in_threads_of_one_process(tmp_path: Path) -> None:
    """Several followers of one growing file in threads of one process (the explorer's
    browsers), started one after the other, each yield the chunks of RecordingSource on the
    finished file. HDF5 shares one open file per process: followers refreshing their own opens
    of a dataset broke each other's reads past its first chunk ("can't insert duplicate key",
    or another chunk's samples)."""
    from augerviz.recording import follower as follow
    from augerviz.recording.shared_file import shared_handles
    from augerviz.recording.source import RecordingSource

    path = tmp_path / "live.h5"
    writer = _spawn(sys.executable, "-c", _FAST, str(path), "50")
    got: dict[int, list[Any]] = {}
    errors: dict[int, BaseException] = {}

    def run(k: int) -> None:
        try:
            time.sleep(0.4 * k)
            source = follow.FollowSource(path, chunk_s=0.5, poll_s=0.005, idle_timeout_s=30)
            source.wait()
            got[k] = list(source.chunks())
        except BaseException as exc:  # reported below, with the others
            errors[k] = exc

    threads = [threading.Thread(target=run, args=(k,)) for k in range(FOLLOWERS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=TIMEOUT_S)
    _, w_err = writer.communicate(timeout=TIMEOUT_S)
    assert writer.returncode == 0, w_err
    assert not errors, errors
    assert shared_handles() == 0  # the last follower closed the shared handle
    expected = [
        (c.start_time_s, c.telemetry, c.samples)
        for c in RecordingSource(path, chunk_s=0.5).chunks()
    ]
    assert len(expected) == 100
    for k in range(FOLLOWERS):
        chunks = _merged(got[k])
        assert [(t, rows) for t, rows, _ in chunks] == [(t, rows) for t, rows, _ in expected]
        for (_, _, a), (_, _, b) in zip(chunks, expected, strict=True):
            np.testing.assert_array_equal(a, b)
