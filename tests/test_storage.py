"""What a recording declares against what it stores: declared-huge, sparse, external and
bomb-like files are refused before any sample is read; the scan is bounded and cancellable;
a fuzz of hostile files gives an InputError line or a valid recording, nothing else."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from augerviz.cli import main
from augerviz.errors import InputError
from augerviz.recording import validation as recording_validation
from augerviz.recording.reader import Recording, Telemetry, validate_recording
from augerviz.recording.storage import (
    MAX_COMPRESSION_RATIO,
    MAX_LDV_VALUES,
    ValidationCancelled,
)
from augerviz.recording.writer import write_recording

NAMES = ("lateral_x", "lateral_y", "axial")


def valid(path: Path, n: int = 4000) -> Path:
    t = np.linspace(0.0, n / 1000.0, 3)
    write_recording(
        path,
        ldv=np.random.default_rng(0).normal(scale=1e-3, size=(n, 3)),
        sample_rate_hz=1000.0,
        channel_names=NAMES,
        sensor_position_m=0.25,
        telemetry=Telemetry.constant(t, depth_m=0.5, auger_length_m=1.5, rotation_speed_rpm=20.0),
        title="t",
        site="s",
    )
    return path


def replace_velocity(path: Path, **create: Any) -> Path:
    """Swap /ldv/velocity for another dataset, keeping its attributes."""
    with h5py.File(path, "r+") as f:
        attrs = dict(f["ldv/velocity"].attrs)
        del f["ldv/velocity"]
        ds = f["ldv"].create_dataset("velocity", **create)
        ds.attrs.update(attrs)
    return path


@pytest.fixture
def block_reads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Rows read by the LDV scan, block by block."""
    reads: list[int] = []
    real = recording_validation._read_block

    def counted(ds: h5py.Dataset, start: int, stop: int) -> Any:
        block = real(ds, start, stop)
        reads.append(int(block.shape[0]))
        return block

    monkeypatch.setattr(recording_validation, "_read_block", counted)
    return reads


def one_line_error(path: Path) -> str:
    with pytest.raises(InputError) as caught:
        Recording.open(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    return message


# --- declared against stored ----------------------------------------------------------------


def test_the_issue_file_declares_1e12_samples_and_is_refused_unread(
    tmp_path: Path, block_reads: list[int]
) -> None:
    """43 KB declaring (10¹², 3), chunked and never written: refused, no block read."""
    path = replace_velocity(
        valid(tmp_path / "huge.h5"),
        shape=(10**12, 3),
        chunks=(16384, 3),
        dtype=np.float32,
        compression="gzip",
    )
    assert path.stat().st_size < 100_000
    message = one_line_error(path)
    assert "/ldv/velocity declares shape (1000000000000, 3)" in message
    assert block_reads == []


def test_info_refuses_the_declared_huge_file_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], block_reads: list[int]
) -> None:
    path = replace_velocity(
        valid(tmp_path / "huge.h5"), shape=(10**10, 3), chunks=(16384, 3), dtype=np.float32
    )
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "huge.h5" in err and "/ldv/velocity" in err
    assert block_reads == []


def test_unwritten_chunks_below_the_cap_are_refused_unread(
    tmp_path: Path, block_reads: list[int]
) -> None:
    path = valid(tmp_path / "sparse.h5")
    with h5py.File(path, "r+") as f:
        f["ldv/velocity"].resize(10**8, axis=0)  # declared, never written
    message = one_line_error(path)
    assert "stores only 1 of its 6104 chunks (the rest was never written)" in message
    assert block_reads == []


def test_unallocated_contiguous_data_is_refused(tmp_path: Path) -> None:
    path = replace_velocity(valid(tmp_path / "c.h5"), shape=(10**6, 3), dtype=np.float32)
    assert "declares shape (1000000, 3) (12000000 bytes) but stores 0 bytes" in one_line_error(path)


def test_a_lowered_cap_refuses_what_the_default_accepts(tmp_path: Path) -> None:
    path = valid(tmp_path / "ok.h5")
    assert validate_recording(path).n_samples == 4000
    with pytest.raises(InputError, match=r"\(1.2e\+04 values\), more than the 1e\+04"):
        validate_recording(path, max_values=10_000)
    assert MAX_LDV_VALUES == 2**33


def test_a_compression_bomb_is_refused(tmp_path: Path) -> None:
    """scaleoffset stores constant data in almost nothing: above the gzip ceiling, refused."""
    path = replace_velocity(
        valid(tmp_path / "bomb.h5"),
        data=np.zeros((2_000_000, 3), dtype=np.int32).astype(np.float32),
        chunks=(500_000, 3),
        scaleoffset=0,
        compression="gzip",
        compression_opts=9,
    )
    with h5py.File(path) as f:
        ds = f["ldv/velocity"]
        ratio = ds.size * 4 / ds.id.get_storage_size()
    if ratio <= MAX_COMPRESSION_RATIO:
        pytest.skip(f"this HDF5 compresses zeros only {ratio:.0f}:1")
    assert f"a compression ratio above {MAX_COMPRESSION_RATIO}:1 is refused" in one_line_error(path)


def test_all_zero_ldv_written_by_the_writer_is_accepted(tmp_path: Path) -> None:
    """The legitimate extreme of compression (the laser off): gzip+shuffle, ~920:1."""
    path = tmp_path / "zeros.h5"
    write_recording(
        path,
        ldv=np.zeros((200_000, 3)),
        sample_rate_hz=1000.0,
        channel_names=NAMES,
        sensor_position_m=0.25,
        telemetry=Telemetry.constant(
            [0.0, 199.999], depth_m=0.5, auger_length_m=1.5, rotation_speed_rpm=20.0
        ),
        title="t",
        site="s",
    )
    assert validate_recording(path).n_samples == 200_000


def test_external_links_raw_files_and_virtual_datasets_are_refused(tmp_path: Path) -> None:
    secret = tmp_path / "secret.bin"
    secret.write_bytes(np.ones((4000, 3), dtype=np.float32).tobytes())
    external = replace_velocity(
        valid(tmp_path / "ext.h5"),
        shape=(4000, 3),
        dtype=np.float32,
        external=[(str(secret), 0, h5py.h5f.UNLIMITED)],
    )
    assert "keeps its data in external files" in one_line_error(external)

    other = valid(tmp_path / "other.h5")
    linked = valid(tmp_path / "linked.h5")
    with h5py.File(linked, "r+") as f:
        del f["ldv"]
        f["ldv"] = h5py.ExternalLink(str(other), "/ldv")
    assert "/ldv is an external link to" in one_line_error(linked)

    virtual = valid(tmp_path / "virtual.h5")
    layout = h5py.VirtualLayout(shape=(4000, 3), dtype=np.float32)
    layout[:] = h5py.VirtualSource(str(other), "ldv/velocity", shape=(4000, 3))
    with h5py.File(virtual, "r+") as f:
        attrs = dict(f["ldv/velocity"].attrs)
        del f["ldv/velocity"]
        f["ldv"].create_virtual_dataset("velocity", layout).attrs.update(attrs)
    assert "is a virtual dataset" in one_line_error(virtual)


def test_declared_huge_telemetry_and_attributes_are_refused(tmp_path: Path) -> None:
    path = valid(tmp_path / "tel.h5")
    with h5py.File(path, "r+") as f:
        del f["telemetry/depth_m"]
        f.create_dataset(
            "telemetry/depth_m", shape=(3,), maxshape=(None,), chunks=(1,), dtype=np.float64
        )
    assert "/telemetry/depth_m declares shape (3,) but stores only 0 of its 3" in (
        one_line_error(path)
    )
    names = valid(tmp_path / "names.h5")
    with h5py.File(names, "r+") as f:
        f["ldv/velocity"].attrs["channel_names"] = np.array([b"x"] * 10_000)
    assert "attribute 'channel_names' on /ldv/velocity holds 10000 values" in one_line_error(names)


# --- bounded, cancellable scan ---------------------------------------------------------------


def test_the_scan_reads_each_stored_sample_once(tmp_path: Path, block_reads: list[int]) -> None:
    path = valid(tmp_path / "v.h5", n=50_000)
    assert validate_recording(path).n_samples == 50_000
    assert sum(block_reads) == 50_000


def test_should_stop_cancels_between_blocks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, block_reads: list[int]
) -> None:
    monkeypatch.setattr(recording_validation, "_SCAN_VALUES", 3 * 16384)  # one chunk a block
    path = valid(tmp_path / "v.h5", n=200_000)
    asked: list[int] = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 2

    with pytest.raises(ValidationCancelled, match=r"v\.h5: validation stopped at sample 32768"):
        Recording.open(path, should_stop=stop)
    assert block_reads == [16384, 16384]
    # Nothing cached: the next open scans again, and without a stop it completes.
    assert validate_recording(path).n_samples == 200_000


# --- fuzz: hostile attributes, shapes and bytes ----------------------------------------------

ATTRIBUTE_VALUES = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
    st.binary(max_size=20),
    st.booleans(),
    st.lists(st.floats(allow_nan=True), max_size=5).map(np.array),
    st.lists(st.text(max_size=5), max_size=5).map(lambda v: np.array(v, dtype=object)),
)
TARGETS = st.sampled_from(["/", "/ldv/velocity", "/telemetry/time_s"])
ATTRIBUTE_NAMES = st.sampled_from(
    [
        "format",
        "format_version",
        "title",
        "site",
        "gear_teeth",
        "sample_rate_hz",
        "channel_names",
        "sensor_position_m",
        "start_time_s",
    ]
)
SHAPES = st.tuples(
    st.integers(0, 10**13) | st.sampled_from([0, 1, 4000, 10**9]),
    st.integers(0, 70),
)


def _set_attribute(f: h5py.File, where: str, name: str, value: Any) -> None:
    obj = f[where]
    if isinstance(value, np.ndarray) and value.dtype == object:
        obj.attrs.create(name, value, dtype=h5py.string_dtype())
    else:
        obj.attrs[name] = value


@st.composite
def mutations(draw: st.DrawFn) -> list[tuple[str, Any]]:
    steps: list[tuple[str, Any]] = []
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["attribute", "delete", "shape", "bytes", "truncate"]))
        if kind == "attribute":
            steps.append((kind, (draw(TARGETS), draw(ATTRIBUTE_NAMES), draw(ATTRIBUTE_VALUES))))
        elif kind == "delete":
            steps.append((kind, (draw(TARGETS), draw(ATTRIBUTE_NAMES))))
        elif kind == "shape":
            steps.append((kind, (draw(SHAPES), draw(st.booleans()))))
        elif kind == "bytes":
            steps.append(
                (kind, (draw(st.floats(0.0, 1.0)), draw(st.binary(min_size=1, max_size=64))))
            )
        else:
            steps.append((kind, draw(st.floats(0.0, 1.0))))
    return steps


def _mutate(path: Path, steps: list[tuple[str, Any]]) -> None:
    for kind, arg in steps:
        if kind in {"bytes", "truncate"}:
            data = bytearray(path.read_bytes())
            at = int((arg if kind == "truncate" else arg[0]) * (len(data) - 1))
            data = (
                data[:at] if kind == "truncate" else data[:at] + arg[1] + data[at + len(arg[1]) :]
            )
            path.write_bytes(bytes(data))
            continue
        try:
            with h5py.File(path, "r+") as f:
                if kind == "attribute":
                    _set_attribute(f, *arg)
                elif kind == "delete":
                    where, name = arg
                    if name in f[where].attrs:
                        del f[where].attrs[name]
                else:
                    (rows, cols), chunked = arg
                    attrs = dict(f["ldv/velocity"].attrs)
                    del f["ldv/velocity"]
                    kwargs: dict[str, Any] = {"shape": (rows, cols), "dtype": np.float32}
                    if chunked and rows and cols:
                        kwargs["chunks"] = (min(rows, 16384), cols)
                    f["ldv"].create_dataset("velocity", **kwargs).attrs.update(attrs)
        except (OSError, KeyError, ValueError, TypeError, RuntimeError):
            return  # already too broken for h5py to edit: the reader gets it as it is


@settings(
    derandomize=True,  # CI sees the same examples every run; widen locally
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(steps=mutations())
def test_fuzz_hostile_files_give_one_line_or_a_valid_recording(
    tmp_path_factory: pytest.TempPathFactory, steps: list[tuple[str, Any]]
) -> None:
    path = valid(tmp_path_factory.mktemp("fuzz") / "f.h5", n=2000)
    _mutate(path, steps)
    reads: list[int] = []
    real = recording_validation._read_block

    def counted(ds: h5py.Dataset, start: int, stop: int) -> Any:
        block = real(ds, start, stop)
        reads.append(int(block.shape[0]))
        return block

    recording_validation._read_block = counted  # type: ignore[assignment]
    try:
        info = validate_recording(path)
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(path))
    else:
        assert info.n_samples * info.n_channels <= MAX_LDV_VALUES
        assert math.isfinite(info.sample_rate_hz)
    finally:
        recording_validation._read_block = real  # type: ignore[assignment]
    # Bounded work: never more rows read than the file could store (a valid file: 2000).
    stored_bound = path.stat().st_size * MAX_COMPRESSION_RATIO if path.exists() else 0
    assert sum(reads) * 4 <= max(stored_bound, 0)
