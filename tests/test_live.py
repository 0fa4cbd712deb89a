"""Live recordings (recording/live.py): growing files read like one-shot files, every flush
point is a valid recording, bad input gets the reader's errors, repair of a killed file."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.recording import (
    LiveRecordingWriter,
    Recording,
    RecordingHeader,
    RecordingWriter,
    Telemetry,
    TelemetrySample,
    Truth,
    repair_recording,
    write_recording,
)

HEADER = RecordingHeader(
    sample_rate_hz=500.0,
    channel_names=("lateral_x", "axial"),
    sensor_position_m=0.3,
    title="live test",
    site="bench",
    gear_teeth=72,
    start_time_s=10.0,
)


def _row(time_s: float, depth_m: float = 1.0) -> TelemetrySample:
    return TelemetrySample(time_s, depth_m, 3.0, 20.0, 14.0, 5.0, 180.0, 0.1)


def _data(seconds: float, seed: int = 0) -> tuple[np.ndarray, Telemetry, Truth]:
    rng = np.random.default_rng(seed)
    n = round(seconds * HEADER.sample_rate_hz)
    ldv = rng.standard_normal((n, 2)).astype(np.float32).astype(np.float64)
    ldv[n // 3 : n // 3 + 7, 1] = np.nan  # a dropout
    times = HEADER.start_time_s + np.arange(0.0, seconds, 2.0)
    telemetry = Telemetry.from_rows([_row(t, 1.0 + 0.01 * k) for k, t in enumerate(times)])
    truth = Truth.from_rows([(10.0, "nominal", 0.0, math.nan), (14.0, "jamming", 0.7, 1.2)])
    return ldv, telemetry, truth


def _write_live(path: Path, seconds: float, block_s: float = 0.3) -> LiveRecordingWriter:
    """Append like a DAQ: blocks of ``block_s``, each with the telemetry rows timed in it."""
    ldv, telemetry, truth = _data(seconds)
    rate = HEADER.sample_rate_hz
    step = round(block_s * rate)
    writer = RecordingWriter.live(path, HEADER, truth=True)
    with writer:
        writer.append(truth=truth)
        for lo in range(0, ldv.shape[0], step):
            t0 = HEADER.start_time_s + lo / rate
            t1 = HEADER.start_time_s + min(lo + step, ldv.shape[0]) / rate
            rows = [
                telemetry.row(k) for k in range(len(telemetry)) if t0 <= telemetry.time_s[k] < t1
            ]
            writer.append(ldv[lo : lo + step], rows or None)
    return writer


def test_a_complete_growing_file_reads_like_one_written_in_one_go(tmp_path: Path) -> None:
    ldv, telemetry, truth = _data(9.0)
    once = write_recording(
        tmp_path / "once.h5",
        ldv=ldv,
        telemetry=telemetry,
        truth=truth,
        **{f.name: getattr(HEADER, f.name) for f in dataclasses.fields(HEADER)},
    )
    _write_live(tmp_path / "live.h5", 9.0)
    with Recording.open(once) as a, Recording.open(tmp_path / "live.h5") as b:
        assert dataclasses.replace(b.info, path=a.info.path) == a.info
        assert b.info.complete
        np.testing.assert_array_equal(a.read_ldv(), b.read_ldv())
        for name, column in a.telemetry.columns().items():
            np.testing.assert_array_equal(column, b.telemetry.columns()[name])
        assert a.truth is not None and b.truth is not None
        assert a.truth.condition == b.truth.condition
        np.testing.assert_array_equal(a.truth.time_s, b.truth.time_s)
    with h5py.File(tmp_path / "live.h5", "r") as f:  # a clean close: ordinary HDF5 opens it
        assert f.attrs["complete"] == 1
        assert f["ldv/velocity"].chunks is not None and f["ldv/velocity"].maxshape[0] is None


#: A live recording (1 kHz, 2 channels, a telemetry row a second) written in another process:
#: 19 s, a flush point, then — once the file ``argv[2]`` exists — the 20th second and a clean
#: close.
_PAUSED_WRITER = """
import sys, time
from pathlib import Path
import numpy as np
from augerviz.recording import RecordingHeader, RecordingWriter, TelemetrySample
header = RecordingHeader(1000.0, ("x", "y"), 0.3, "paused", "lab")
rng = np.random.default_rng(0)
with RecordingWriter.live(sys.argv[1], header) as w:
    for k in range(20):
        if k == 19:
            w.flush()
            print("flushed", flush=True)
            while not Path(sys.argv[2]).exists():
                time.sleep(0.01)
        w.append(rng.standard_normal((1000, 2)), TelemetrySample(k, 1, 3, 20, 1, 1, 1, 0))
"""


def test_a_file_finished_while_a_follower_held_it_reads_in_full_once_let_go(
    tmp_path: Path,
) -> None:
    """HDF5 shares one open file per process: opened while a follower holds it, a live file
    its writer has since finished shows the follower's view (its length then, not complete).
    The reader cached that view under the finished file's size and time, and every later open
    in the process read 19000 of its 20000 samples, as not complete."""
    from augerviz.recording.shared_file import attach, release

    path, go = tmp_path / "live.h5", tmp_path / "go"
    writer = subprocess.Popen(
        [sys.executable, "-c", _PAUSED_WRITER, str(path), str(go)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert writer.stdout is not None and writer.stdout.readline() == "flushed\n"
        with Recording.open(path) as rec:
            assert (rec.info.n_samples, rec.info.complete) == (19_000, False)
        shared = attach(path)  # a follower (diagnostics.follow) of the growing file
        try:
            with shared.lock:
                assert shared.dataset("/ldv/velocity").shape[0] == 19_000
            go.touch()
            _, err = writer.communicate(timeout=120)
            assert writer.returncode == 0, err
            with Recording.open(path) as rec:  # the follower's view (what this test is about)
                assert (rec.info.n_samples, rec.info.complete) == (19_000, False)
        finally:
            release(shared)
    finally:
        if writer.poll() is None:
            writer.kill()
        writer.communicate()
    with Recording.open(path) as rec:
        assert (rec.info.n_samples, rec.info.telemetry_rows) == (20_000, 20)
        assert rec.info.complete


def test_every_flush_point_is_a_valid_incomplete_recording(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    writer = RecordingWriter.live(path, HEADER, flush_every_s=0.5)
    rate = HEADER.sample_rate_hz
    seen = []
    writer.append(np.zeros((100, 2)))  # no telemetry yet: nothing published
    assert not path.exists()
    writer.flush()
    assert not path.exists()
    writer.append(np.zeros((100, 2)), _row(HEADER.start_time_s + 0.2))
    for k in range(12):
        writer.append(np.full((50, 2), k), _row(HEADER.start_time_s + 0.5 + 0.1 * k))
        if writer.flushed_samples == writer.n_samples:
            with Recording.open(path) as rec:
                assert not rec.info.complete
                assert rec.info.n_samples == writer.flushed_samples
                assert rec.info.telemetry_rows == writer.telemetry_rows
                seen.append(rec.info.n_samples)
    assert len(seen) >= 2 and seen == sorted(seen)
    assert writer.flushed_samples >= writer.n_samples - 0.5 * rate
    writer.close()
    with Recording.open(path) as rec:
        assert rec.info.complete and rec.info.n_samples == 800


def _reader_error(tmp_path: Path, edit) -> str:
    """The reader's message for a one-shot file whose attributes ``edit`` spoils."""
    ldv, telemetry, _ = _data(2.0)
    path = write_recording(
        tmp_path / "bad.h5",
        ldv=ldv,
        telemetry=telemetry,
        **{f.name: getattr(HEADER, f.name) for f in dataclasses.fields(HEADER)},
    )
    with h5py.File(path, "r+") as f:
        edit(f)
    with pytest.raises(InputError) as err:
        Recording.open(path)
    return str(err.value).removeprefix(f"{path}: ")


@pytest.mark.parametrize(
    ("changes", "edit"),
    [
        (
            {"sample_rate_hz": -5.0},
            lambda f: f["ldv/velocity"].attrs.modify("sample_rate_hz", -5.0),
        ),
        (
            {"sensor_position_m": -0.1},
            lambda f: f["ldv/velocity"].attrs.modify("sensor_position_m", -0.1),
        ),
        (
            {"channel_names": ("a", "a")},
            lambda f: f["ldv/velocity"].attrs.modify(
                "channel_names", np.array(["a", "a"], dtype=h5py.string_dtype())
            ),
        ),
        ({"gear_teeth": 0}, lambda f: f.attrs.modify("gear_teeth", 0)),
        (
            {"start_time_s": math.inf},
            lambda f: f["ldv/velocity"].attrs.modify("start_time_s", math.inf),
        ),
    ],
)
def test_a_bad_header_gets_the_readers_error(tmp_path: Path, changes, edit) -> None:
    expected = _reader_error(tmp_path, edit)
    path = tmp_path / "live.h5"
    with pytest.raises(InputError) as err:
        RecordingWriter.live(path, dataclasses.replace(HEADER, **changes))
    assert str(err.value) == f"{path}: {expected}"
    assert list(tmp_path.glob("*live*")) == []  # nothing left behind


def test_bad_blocks_get_the_readers_errors_and_leave_the_file_valid(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    t0 = HEADER.start_time_s
    writer = RecordingWriter.live(path, HEADER)
    writer.append(np.zeros((600, 2)), [_row(t0), _row(t0 + 1.0)])
    assert writer.flushed_samples == 600
    bad_ldv = np.zeros((10, 2))
    bad_ldv[3, 1] = np.inf
    cases = [
        ((bad_ldv, None), "/ldv/velocity contains Inf (sample 603, channel 1, t = 11.206 s)"),
        ((np.full((2, 2), 1e39), None), "/ldv/velocity contains Inf (sample 600, channel 0"),
        ((np.zeros((5, 3)), None), "LDV block has shape (5, 3), expected (n, 2)"),
        (  # time going backwards in an appended block
            (np.zeros((5, 2)), [_row(t0 + 1.2), _row(t0 + 1.1)]),
            "/telemetry/time_s is not strictly increasing (index 3: 11.1 after 11.2)",
        ),
        (
            (np.zeros((5, 2)), [_row(t0 + 1.0)]),
            "/telemetry/time_s is not strictly increasing (index 2: 11.0 after 11.0)",
        ),
        ((None, [_row(t0 + 1.1)]), "/telemetry/time_s row 2 at 11.1 s is before the end"),
        ((None, [_row(math.nan)]), "/telemetry/time_s has a non-finite value at index 2"),
        (
            (None, [TelemetrySample(t0 + 9, 1, 2, math.inf, 4, 5, 6, 7)]),
            "/telemetry/rotation_speed_rpm contains Inf at index 2",
        ),
        ((None, None, Truth.from_rows([(10.0, "nominal", 0, math.nan)])), "truth rows given"),
    ]
    for args, message in cases:
        with pytest.raises(InputError) as err:
            writer.append(*args)
        assert str(err.value).startswith(f"{path}: {message}"), str(err.value)
    writer.close()
    with Recording.open(path) as rec:  # nothing of a refused block was kept
        assert rec.info.complete and rec.info.n_samples == 600 and rec.info.telemetry_rows == 2


def test_an_exception_keeps_the_data_marked_incomplete(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    with pytest.raises(RuntimeError), RecordingWriter.live(path, HEADER) as writer:
        writer.append(np.ones((50, 2)), _row(HEADER.start_time_s))
        raise RuntimeError("the DAQ failed")
    with Recording.open(path) as rec:
        assert not rec.info.complete and rec.info.n_samples == 50


def test_a_recording_without_data_is_refused_and_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    writer = RecordingWriter.live(path, HEADER)
    writer.append(np.ones((50, 2)))
    with pytest.raises(InputError, match="no telemetry rows were written"):
        writer.close()
    assert list(tmp_path.iterdir()) == []


def test_the_complete_attribute(tmp_path: Path) -> None:
    ldv, telemetry, _ = _data(2.0)
    fields = {f.name: getattr(HEADER, f.name) for f in dataclasses.fields(HEADER)}
    old = write_recording(tmp_path / "old.h5", ldv=ldv, telemetry=telemetry, **fields)
    assert Recording.open(old).info.complete  # written the old way: complete
    for value, problem in ((0, None), (2, "must be 0 or 1, got 2"), ("yes", "must be a number")):
        with h5py.File(old, "r+") as f:
            f.attrs["complete"] = value
        if problem is None:
            assert not Recording.open(old).info.complete
        else:
            with pytest.raises(InputError, match=f"root attribute 'complete' {problem}"):
                Recording.open(old)


def test_repair_leaves_a_complete_file_alone(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    _write_live(path, 3.0)
    before = path.read_bytes()
    assert repair_recording(path, min_idle_s=0.0) is False
    assert path.read_bytes() == before


def test_repair_cuts_a_table_left_ragged_by_a_kill(tmp_path: Path) -> None:
    """A writer killed between extending two telemetry columns leaves them of unequal length
    (the reader reads their common length); the repaired, complete file agrees."""
    path = tmp_path / "live.h5"
    with RecordingWriter.live(path, HEADER) as writer:
        writer.append(np.ones((700, 2)), _row(HEADER.start_time_s))
        writer.append(np.ones((100, 2)), _row(HEADER.start_time_s + 1.5))
        writer.close(complete=False)
    with h5py.File(path, "r+") as f:  # the kill: time_s got its row, this column did not
        f["/telemetry/bit_torque_Nm"].resize((1,))
    with Recording.open(path) as rec:
        assert not rec.info.complete and rec.info.telemetry_rows == 1
    assert repair_recording(path, min_idle_s=0.0) is True
    with Recording.open(path) as rec:
        assert rec.info.complete and rec.info.telemetry_rows == 1 and rec.info.n_samples == 800


def test_repair_marks_a_cut_short_file_complete(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    with RecordingWriter.live(path, HEADER) as writer:
        writer.append(np.ones((700, 2)), _row(HEADER.start_time_s))
        writer.close(complete=False)
    with pytest.raises(InputError, match="its writer may still be running"):
        repair_recording(path, min_idle_s=3600.0)
    assert repair_recording(path, min_idle_s=0.0) is True
    with Recording.open(path) as rec:
        assert rec.info.complete and rec.info.n_samples == 700
