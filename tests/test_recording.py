"""The HDF5 recording format v1: round trips, streaming, validation errors, atomic writes."""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from augerviz.errors import InputError
from augerviz.recording import layout as recording_layout
from augerviz.recording import validation as recording_validation
from augerviz.recording.bounds import MAX_AUGER_LENGTH_M, MAX_SAMPLE_RATE_HZ, MIN_SAMPLE_RATE_HZ
from augerviz.recording.reader import (
    TELEMETRY_FIELDS,
    Recording,
    Telemetry,
    TelemetrySample,
    Truth,
    TruthState,
    validate_recording,
)
from augerviz.recording.validation import NanRunCounter
from augerviz.recording.writer import RecordingWriter, write_recording

RATE_HZ = 1000.0
NAMES = ("lateral_x", "lateral_y", "axial")


def telemetry_table(n_rows: int = 5, span_s: float = 4.0, t0: float = 0.0) -> Telemetry:
    t = t0 + np.linspace(0.0, span_s, n_rows)
    ramp = np.linspace(0.0, 1.0, n_rows)
    return Telemetry(
        time_s=t,
        depth_m=0.1 + 0.2 * ramp,
        auger_length_m=np.full(n_rows, 1.5),
        rotation_speed_rpm=45.0 + ramp,
        auger_torque_Nm=10.0 * ramp,
        bit_torque_Nm=5.0 * ramp,
        downhole_force_N=100.0 - 300.0 * ramp,  # compression → tension
        rate_of_penetration_mm_s=0.5 + ramp,
    )


TRUTH = Truth.from_rows([(0.0, "nominal", 0.0, math.nan), (2.0, "jamming", 0.7, 0.9)])


def ldv_samples(n: int = 4000, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(scale=1e-3, size=(n, len(NAMES)))


def write(path: Path, ldv: np.ndarray | None = None, **kwargs: Any) -> Path:
    args: dict[str, Any] = {
        "ldv": ldv_samples() if ldv is None else ldv,
        "sample_rate_hz": RATE_HZ,
        "channel_names": NAMES,
        "sensor_position_m": 0.25,
        "telemetry": telemetry_table(),
        "truth": TRUTH,
        "title": "bench test",
        "site": "Devon Island",
    }
    args.update(kwargs)
    return write_recording(path, **args)


def tmp_files(directory: Path) -> list[Path]:
    return [p for p in directory.iterdir() if p.name.endswith(".tmp")]


# --- round trips --------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_round_trip_every_field(tmp_path: Path, dtype: type) -> None:
    ldv = ldv_samples()
    ldv[100:110, 1] = np.nan
    ldv[3990:, :] = np.nan  # a dropout reaching the end
    telemetry = telemetry_table()
    path = write(
        tmp_path / "r.h5",
        ldv,
        ldv_dtype=dtype,
        gear_teeth=72,
        start_time_s=-0.5,
        telemetry=telemetry,
    )
    with Recording.open(path) as rec:
        info = rec.info
        assert (info.title, info.site, info.gear_teeth) == ("bench test", "Devon Island", 72)
        assert info.sample_rate_hz == RATE_HZ
        assert info.channel_names == NAMES
        assert info.sensor_position_m == 0.25
        assert info.start_time_s == -0.5
        assert info.n_samples == 4000
        assert info.duration_s == pytest.approx(4.0)
        assert info.ldv_dtype == np.dtype(dtype).name
        assert info.telemetry_rows == 5
        assert info.has_truth
        expected = ldv.astype(dtype).astype(np.float64)
        np.testing.assert_array_equal(rec.read_ldv(), expected)
        for name, column in telemetry.columns().items():
            np.testing.assert_array_equal(getattr(rec.telemetry, name), column)
        assert rec.truth is not None
        np.testing.assert_array_equal(rec.truth.time_s, TRUTH.time_s)
        assert rec.truth.condition == ("nominal", "jamming")
        np.testing.assert_array_equal(rec.truth.severity, TRUTH.severity)
        np.testing.assert_array_equal(rec.truth.location_m, TRUTH.location_m)
        gaps = info.ldv_dropouts
        assert gaps.nan_values == 10 + 30 and gaps.run_count == 2
        np.testing.assert_allclose(gaps.runs_s, [(-0.4, -0.39), (3.49, 3.5)])
    with h5py.File(path) as f:
        assert f.attrs["format"] == "augerviz.recording" and f.attrs["format_version"] == 1
        assert f["ldv/velocity"].dtype == np.dtype(dtype)
        assert f["telemetry/time_s"].dtype == np.float64


def test_without_truth_and_uncompressed(tmp_path: Path) -> None:
    path = write(tmp_path / "r.h5", truth=None, compression=False, ldv_dtype=np.float64)
    with Recording.open(path) as rec:
        assert rec.truth is None and not rec.info.has_truth
        np.testing.assert_array_equal(rec.read_ldv(), ldv_samples())
        assert not rec.info.ldv_dropouts.any and not rec.info.has_telemetry_gaps


def test_telemetry_nan_gaps_preserved_and_reported(tmp_path: Path) -> None:
    base = telemetry_table(n_rows=6, span_s=5.0)
    torque = base.auger_torque_Nm.copy()
    torque[[1, 2, 5]] = np.nan
    columns = base.columns() | {"auger_torque_Nm": torque}
    path = write(tmp_path / "r.h5", telemetry=Telemetry.from_columns(columns))
    info = validate_recording(path)
    gaps = info.telemetry_gaps["auger_torque_Nm"]
    assert (gaps.nan_values, gaps.run_count) == (3, 2)
    assert gaps.runs_s == ((1.0, 3.0), (5.0, 5.0))  # until the next valid row / the last row
    assert not info.telemetry_gaps["depth_m"].any and info.has_telemetry_gaps
    with Recording.open(path) as rec:
        np.testing.assert_array_equal(rec.telemetry.auger_torque_Nm, torque)
        flags = [w.has_telemetry_gap for w in rec.windows(0.5)]
    # rows at 0,1,…,5 s; the row holding at a window's start counts: gaps in [1, 3) s and ≥ 5 s
    assert flags == [False, False, True, True, True, True, False, False]


def test_gap_report_survives_block_boundaries(tmp_path: Path, monkeypatch: Any) -> None:
    monkeypatch.setattr(recording_layout, "LDV_CHUNK_ROWS", 8)
    monkeypatch.setattr(recording_validation, "_SCAN_VALUES", 30)  # → blocks of 8 rows
    ldv = ldv_samples(1000)
    ldv[5:25, 2] = np.nan  # crosses three block boundaries
    ldv[40:48, :] = np.nan  # exactly one block
    ldv[999, 0] = np.nan
    path = write(tmp_path / "r.h5", ldv)
    with h5py.File(path) as f:
        assert recording_validation.scan_block_rows(f["ldv/velocity"]) == 8
    gaps = validate_recording(path).ldv_dropouts
    assert (gaps.nan_values, gaps.run_count) == (20 + 24 + 1, 3)
    np.testing.assert_allclose(gaps.runs_s, [(0.005, 0.025), (0.040, 0.048), (0.999, 1.0)])


@settings(max_examples=200, deadline=None)
@given(
    mask=hnp.arrays(np.bool_, st.integers(0, 60)),
    cuts=st.lists(st.integers(0, 60), max_size=6),
)
def test_nan_run_counter_merges_across_blocks(mask: np.ndarray, cuts: list[int]) -> None:
    edges = sorted({0, mask.size, *(c for c in cuts if c <= mask.size)})
    counter = NanRunCounter()
    for lo, hi in itertools.pairwise(edges):
        counter.feed(mask[lo:hi], lo, int(mask[lo:hi].sum()))
    counter.finish()
    expected, start = [], None
    for i, m in enumerate([*mask.tolist(), False]):
        if m and start is None:
            start = i
        elif not m and start is not None:
            expected.append((start, i))
            start = None
    assert counter.runs == expected and counter.run_count == len(expected)
    assert counter.nan_values == int(mask.sum())


# --- streaming ----------------------------------------------------------------------------


@pytest.mark.parametrize(("window_s", "hop_s"), [(1.0, None), (0.3, None), (0.5, 0.25)])
def test_windows_stream_and_agree_with_full_read(
    tmp_path: Path, monkeypatch: Any, window_s: float, hop_s: float | None
) -> None:
    ldv = ldv_samples()
    ldv[1234, 0] = np.nan
    path = write(tmp_path / "r.h5", ldv, start_time_s=10.0)
    requested: list[int] = []
    original = Recording.read_samples

    def spy(self: Recording, start: int, stop: int) -> np.ndarray:
        requested.append(stop - start)
        return original(self, start, stop)

    with Recording.open(path) as rec:
        full = rec.read_ldv()
        monkeypatch.setattr(Recording, "read_samples", spy)
        windows = list(rec.windows(window_s, hop_s))
    size = round(window_s * RATE_HZ)
    hop = round((hop_s or window_s) * RATE_HZ)
    assert max(requested) == size  # never the whole file
    assert [w.start_index for w in windows] == list(range(0, 4000 - size + hop, hop))[
        : len(windows)
    ]
    assert windows[-1].start_index + windows[-1].n_samples == 4000
    for w in windows:
        np.testing.assert_array_equal(w.samples, full[w.start_index : w.start_index + w.n_samples])
        assert w.start_time_s == pytest.approx(10.0 + w.start_index / RATE_HZ)
        assert w.sample_rate_hz == RATE_HZ
        assert w.has_dropout == (w.start_index <= 1234 < w.start_index + w.n_samples)
    if hop_s is None:  # back to back: every sample exactly once
        np.testing.assert_array_equal(np.concatenate([w.samples for w in windows]), full)


def test_windows_full_only_and_time_range(tmp_path: Path) -> None:
    path = write(tmp_path / "r.h5")
    with Recording.open(path) as rec:
        sizes = [w.n_samples for w in rec.windows(0.3, include_partial=False)]
        assert sizes == [300] * 13
        part = list(rec.windows(0.5, start_s=1.0, stop_s=2.2))
        assert [w.start_index for w in part] == [1000, 1500, 2000]
        assert part[-1].n_samples == 200
        np.testing.assert_array_equal(rec.read_ldv(1.0, 1.5), rec.read_samples(1000, 1500))
        assert rec.read_ldv(5.0, 6.0).shape == (0, 3)
        with pytest.raises(InputError, match="shorter than one sample"):
            next(rec.windows(1e-6))


def test_telemetry_and_truth_lookups() -> None:
    tel = telemetry_table(n_rows=5, span_s=4.0)  # rows at 0..4 s
    assert tel.at(1.5) == tel.row(1)
    assert tel.at(1.0).time_s == 1.0
    assert math.isnan(tel.at(-1.0).depth_m)
    mid = tel.interpolate(1.5)
    assert mid.depth_m == pytest.approx((tel.depth_m[1] + tel.depth_m[2]) / 2)
    assert mid.time_s == 1.5 and math.isnan(tel.interpolate(9.0).depth_m)
    assert len(tel.window(1.0, 3.0)) == 2 and len(tel.window(1.2, 1.8)) == 0
    assert isinstance(tel.at(0.0), TelemetrySample) and not tel.at(0.0).has_gap
    assert TRUTH.at(-1.0) is None
    assert TRUTH.at(1.99)[:2] == ("nominal", 0.0) and math.isnan(TRUTH.at(1.99).location_m)
    assert TRUTH.at(2.0) == TruthState("jamming", 0.7, 0.9)
    assert [e[:2] for e in TRUTH.episodes(10.0)] == [(0.0, 2.0), (2.0, 10.0)]


# --- invalid files ------------------------------------------------------------------------


def rewrite(path: Path, dataset: str, data: Any, attrs: dict[str, Any] | None = None) -> None:
    with h5py.File(path, "r+") as f:
        old = dict(f[dataset].attrs)
        del f[dataset]
        f.create_dataset(dataset, data=data)
        f[dataset].attrs.update(old if attrs is None else attrs)


def set_attr(obj: str, name: str, value: Any) -> Callable[[Path], None]:
    def apply(path: Path) -> None:
        with h5py.File(path, "r+") as f:
            if value is None:
                del f[obj].attrs[name]
            else:
                f[obj].attrs[name] = value

    return apply


def delete(name: str) -> Callable[[Path], None]:
    def apply(path: Path) -> None:
        with h5py.File(path, "r+") as f:
            del f[name]

    return apply


def replace(name: str, make: Callable[[Any], Any]) -> Callable[[Path], None]:
    def apply(path: Path) -> None:
        with h5py.File(path) as f:
            data = f[name][()]
        rewrite(path, name, make(data))

    return apply


def inf_late(v: np.ndarray) -> np.ndarray:
    v = v.copy()
    v[3999, 2] = np.inf
    return v


def repeat_time(t: np.ndarray) -> np.ndarray:
    t = t.copy()
    t[3] = t[2]
    return t


BAD_FILES: list[tuple[str, Callable[[Path], None], str]] = [
    ("missing velocity", delete("ldv/velocity"), "missing dataset /ldv/velocity"),
    ("missing telemetry", delete("telemetry/depth_m"), "missing dataset /telemetry/depth_m"),
    ("1-D velocity", replace("ldv/velocity", lambda v: v[:, 0]), "must be 2-D"),
    ("no channels", replace("ldv/velocity", lambda v: v[:, :0]), r"got shape \(4000, 0\)"),
    ("int velocity", replace("ldv/velocity", lambda v: (v * 1e6).astype(np.int32)), "dtype int32"),
    ("zero samples", replace("ldv/velocity", lambda v: v[:0]), "zero samples"),
    (
        "Inf in velocity",
        replace("ldv/velocity", inf_late),
        r"contains Inf \(sample 3999, channel 2",
    ),
    ("rate 0", set_attr("ldv/velocity", "sample_rate_hz", 0.0), "sample_rate_hz must be > 0"),
    ("rate NaN", set_attr("ldv/velocity", "sample_rate_hz", np.nan), "must be finite"),
    ("rate text", set_attr("ldv/velocity", "sample_rate_hz", "fast"), "must be a number"),
    (
        "no rate",
        set_attr("ldv/velocity", "sample_rate_hz", None),
        "missing attribute 'sample_rate_hz' on /ldv/velocity",
    ),
    ("names", set_attr("ldv/velocity", "channel_names", ["a", "b"]), "lists 2"),
    ("position", set_attr("ldv/velocity", "sensor_position_m", -1.0), "must be ≥ 0"),
    ("format", set_attr("/", "format", "other"), "'format' is 'other'"),
    ("version", set_attr("/", "format_version", 2), "unsupported format_version 2"),
    ("no title", set_attr("/", "title", None), "missing attribute 'title' on the root group"),
    ("teeth", set_attr("/", "gear_teeth", 2.5), "gear_teeth' must be a positive integer"),
    (
        "time repeated",
        replace("telemetry/time_s", repeat_time),
        r"/telemetry/time_s is not strictly increasing \(index 3: 2.0 after 2.0\)",
    ),
    (
        "telemetry short",
        replace("telemetry/bit_torque_Nm", lambda v: v[:-1]),
        "has 4 rows, expected 5",
    ),
    ("telemetry int", replace("telemetry/depth_m", lambda v: v.astype(np.int64)), "dtype int64"),
    ("telemetry Inf", replace("telemetry/downhole_force_N", lambda v: v + np.inf), "contains Inf"),
    (
        "telemetry empty",
        lambda p: [
            replace(f"telemetry/{n}", lambda v: v[:0])(p) for n in ("time_s", *TELEMETRY_FIELDS)
        ],
        "zero rows",
    ),
    (
        "truth condition",
        replace("truth/condition", lambda v: np.array([b"nominal", b"drilling"])),
        "/truth/condition 'drilling' at index 1 is unknown",
    ),
    ("truth severity", replace("truth/severity", lambda v: v + 1.0), "outside 0–1"),
    ("truth time", replace("truth/time_s", lambda v: v[::-1].copy()), "not strictly increasing"),
    ("truth missing", delete("truth/location_m"), "missing dataset /truth/location_m"),
]


@pytest.mark.parametrize(("case", "damage", "message"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_file_gives_one_clear_error(
    tmp_path: Path, case: str, damage: Callable[[Path], None], message: str
) -> None:
    path = write(tmp_path / "bad.h5")
    damage(path)
    with pytest.raises(InputError, match=message) as err:
        Recording.open(path)
    text = str(err.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, case


def test_not_hdf5_missing_and_truncated(tmp_path: Path) -> None:
    text = tmp_path / "notes.h5"
    text.write_text("time_s,lateral_x\n0,1\n")
    with pytest.raises(InputError, match=r"notes\.h5: not an HDF5 file$"):
        Recording.open(text)
    with pytest.raises(InputError, match="no such file"):
        validate_recording(tmp_path / "absent.h5")
    good = write(tmp_path / "good.h5", ldv_samples(50_000), compression=False)
    data = good.read_bytes()
    for fraction in (0.5, 0.99):
        cut = tmp_path / f"cut{fraction}.h5"
        cut.write_bytes(data[: int(len(data) * fraction)])
        with pytest.raises(InputError, match="truncated or corrupt") as err:
            Recording.open(cut)
        assert str(err.value).startswith(f"{cut}: ") and "\n" not in str(err.value)
    compressed = bytearray(write(tmp_path / "z.h5", ldv_samples(200_000)).read_bytes())
    middle = len(compressed) // 2
    compressed[middle : middle + 2000] = bytes(2000)  # a damaged LDV chunk, header intact
    (tmp_path / "damaged.h5").write_bytes(compressed)
    with pytest.raises(InputError, match=r"damaged\.h5: cannot read the HDF5 data, truncated"):
        Recording.open(tmp_path / "damaged.h5")


def test_extra_datasets_and_attributes_are_ignored(tmp_path: Path) -> None:
    path = write(tmp_path / "r.h5")
    with h5py.File(path, "r+") as f:
        f.attrs["operator"] = "A. N. Other"
        f["ldv/velocity"].attrs["laser_model"] = "OFV-505"
        f.create_dataset("telemetry/motor_current_A", data=np.ones(5))
        f.create_dataset("notes/anything", data=np.arange(3))
    assert validate_recording(path).n_samples == 4000


def test_file_from_another_tool(tmp_path: Path) -> None:
    """A minimal file written without augerviz: fixed-length strings, no optional attrs."""
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs.update(
            {
                "format": np.bytes_("augerviz.recording"),
                "format_version": 1,
                "title": "x",
                "site": "y",
            }
        )
        v = f.create_dataset("ldv/velocity", data=np.zeros((10, 1)))
        v.attrs.update(
            {
                "sample_rate_hz": 1000,
                "channel_names": np.array([b"axial"]),
                "sensor_position_m": 0.1,
            }
        )
        for name in ("time_s", *TELEMETRY_FIELDS):
            f.create_dataset(f"telemetry/{name}", data=np.array([0.0], dtype=np.float32))
        f["telemetry/auger_length_m"][0] = 1.0
    info = validate_recording(path)
    assert (info.gear_teeth, info.start_time_s, info.channel_names) == (90, 0.0, ("axial",))


# --- atomic writes ------------------------------------------------------------------------


@pytest.mark.parametrize("existing", [False, True])
def test_exception_inside_writer_leaves_nothing(tmp_path: Path, existing: bool) -> None:
    final = tmp_path / "live.h5"
    before = write(final).read_bytes() if existing else None
    with (
        pytest.raises(RuntimeError, match="operator stop"),
        RecordingWriter(
            final,
            sample_rate_hz=RATE_HZ,
            channel_names=NAMES,
            sensor_position_m=0.2,
            title="t",
            site="s",
        ) as writer,
    ):
        writer.append_ldv(ldv_samples(100))
        assert tmp_files(tmp_path)  # the data goes to a temporary file meanwhile
        raise RuntimeError("operator stop")
    assert not tmp_files(tmp_path)
    if before is None:
        assert not final.exists()
    else:
        assert final.read_bytes() == before  # the previous recording is untouched


def test_failed_write_keeps_existing_file(tmp_path: Path, monkeypatch: Any) -> None:
    final = write(tmp_path / "r.h5")
    before = final.read_bytes()
    calls = {"n": 0}
    original = h5py.Dataset.__setitem__

    def failing(self: h5py.Dataset, key: Any, value: Any) -> None:
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError("disk full")
        original(self, key, value)

    monkeypatch.setattr(h5py.Dataset, "__setitem__", failing)
    with pytest.raises(OSError, match="disk full"):
        write(final, ldv_samples(600_000))  # several blocks: fails part-way through the LDV
    monkeypatch.undo()
    assert final.read_bytes() == before and not tmp_files(tmp_path)
    assert validate_recording(final).n_samples == 4000


def test_incomplete_or_abandoned_writer_publishes_nothing(tmp_path: Path) -> None:
    final = tmp_path / "x.h5"
    kwargs: dict[str, Any] = {
        "sample_rate_hz": RATE_HZ,
        "channel_names": ["axial"],
        "sensor_position_m": 0.0,
        "title": "t",
        "site": "s",
    }
    writer = RecordingWriter(final, **kwargs)
    writer.append_ldv(np.zeros(10))
    with pytest.raises(InputError, match="no telemetry rows"):
        writer.close()
    assert writer.closed and not final.exists() and not tmp_files(tmp_path)
    with pytest.raises(InputError, match="no LDV samples"), RecordingWriter(final, **kwargs):
        pass
    abandoned = RecordingWriter(final, **kwargs)
    abandoned.append_ldv(np.zeros(10))
    del abandoned  # garbage collected without close
    assert not final.exists() and not tmp_files(tmp_path)


def test_incremental_writer_matches_one_shot(tmp_path: Path) -> None:
    ldv = ldv_samples()
    tel = telemetry_table()
    path = tmp_path / "live.h5"
    with RecordingWriter(
        path,
        sample_rate_hz=RATE_HZ,
        channel_names=NAMES,
        sensor_position_m=0.25,
        title="bench test",
        site="lab",
    ) as w:
        for i, lo in enumerate(range(0, 4000, 700)):
            w.append_ldv(ldv[lo : lo + 700])
            if i < len(tel):
                w.append_telemetry(tel.row(i))
        w.append_truth_row(0.0, "nominal", 0.0)
        w.append_truth_row(2.0, "jamming", 0.7, 0.9)
        with pytest.raises(InputError, match="does not follow"):
            w.append_telemetry(tel.row(0))
        assert w.n_samples == 4000 and w.telemetry_rows == 5
    with Recording.open(path) as rec:
        np.testing.assert_array_equal(rec.read_ldv(), ldv.astype(np.float32))
        np.testing.assert_array_equal(rec.telemetry.depth_m, tel.depth_m)
        assert rec.truth is not None and rec.truth.at(3.0) == TruthState("jamming", 0.7, 0.9)
    assert not tmp_files(tmp_path)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"ldv": np.array([[np.inf, 0.0, 0.0]])}, "sample 0, channel 0 is Inf"),
        ({"ldv": np.array([[0.0, 1e39, 0.0]])}, "exceeds the float32 range"),
        ({"ldv": np.zeros((5, 2))}, r"shape \(5, 2\), expected \(n, 3\)"),
        ({"ldv": np.zeros(5)}, "must be 2-D"),
        ({"sample_rate_hz": 0.0}, "sample_rate_hz must be finite and > 0"),
        ({"channel_names": ("a", "a", "b")}, "channel_names must be distinct"),
        ({"gear_teeth": 0}, "gear_teeth"),
        ({"ldv_dtype": np.int16}, "ldv_dtype must be float32 or float64"),
        ({"site": "a\x00b"}, "site must be a string without NUL"),
        ({"channel_names": ("x", "y", 3)}, "channel name must be a string"),
    ],
)
def test_writer_refuses_bad_data(tmp_path: Path, bad: dict[str, Any], message: str) -> None:
    final = tmp_path / "w.h5"
    with pytest.raises(InputError, match=message):
        write(final, **bad)
    assert not final.exists() and not tmp_files(tmp_path)


def test_value_types_refuse_bad_tables() -> None:
    with pytest.raises(InputError, match="not strictly increasing"):
        Telemetry.constant([0.0, 0.0], depth_m=0, auger_length_m=1, rotation_speed_rpm=1)
    with pytest.raises(InputError, match="unknown"):
        Truth.from_rows([(0.0, "wobbling", 0.5, math.nan)])
    with pytest.raises(InputError, match="outside 0–1"):
        Truth.from_rows([(0.0, "binding", -0.1, 1.0)])


# --- property: random valid recordings round-trip -----------------------------------------

finite64 = st.floats(allow_nan=True, allow_infinity=False, width=64)
finite32 = st.floats(allow_nan=True, allow_infinity=False, width=32)


@st.composite
def recordings(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(1, 300))
    channels = draw(st.integers(1, 4))
    use64 = draw(st.booleans())
    ldv = draw(hnp.arrays(np.float64, (n, channels), elements=finite64 if use64 else finite32))
    rows = draw(st.integers(1, 8))
    steps = draw(hnp.arrays(np.float64, rows, elements=st.floats(1e-3, 1e3)))
    t0 = draw(st.floats(-1e4, 1e4))
    columns = {"time_s": t0 + np.cumsum(steps)}
    for name in TELEMETRY_FIELDS:
        values = st.floats(-1e6, 1e6) | st.just(math.nan)
        columns[name] = draw(hnp.arrays(np.float64, rows, elements=values))
    # The drill must be physical (0 < length ≤ 100 m, 0 ≤ depth ≤ length, sensor on the auger).
    length = st.floats(0.01, MAX_AUGER_LENGTH_M) | st.just(math.nan)
    columns["auger_length_m"] = draw(hnp.arrays(np.float64, rows, elements=length))
    fraction = draw(hnp.arrays(np.float64, rows, elements=st.floats(0.0, 1.0)))
    columns["depth_m"] = fraction * columns["auger_length_m"]
    shortest = float(np.nanmin(columns["auger_length_m"], initial=10.0))
    return {
        "ldv": ldv,
        "ldv_dtype": np.float64 if use64 else np.float32,
        "sample_rate_hz": draw(st.floats(MIN_SAMPLE_RATE_HZ, MAX_SAMPLE_RATE_HZ)),
        "channel_names": [f"ch{i}" for i in range(channels)],
        "sensor_position_m": draw(st.floats(0.0, shortest)),
        "start_time_s": t0,
        "telemetry": Telemetry.from_columns(columns),
        "truth": None,
        "title": draw(
            st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=20)
        ),
        "site": draw(st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=20)),
        "compression": draw(st.booleans()),
    }


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(recordings())
def test_random_valid_recordings_round_trip(rec: dict[str, Any]) -> None:
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "h.h5"
        write_recording(path, **rec)
        with Recording.open(path) as back:
            expected = rec["ldv"].astype(rec["ldv_dtype"]).astype(np.float64)
            np.testing.assert_array_equal(back.read_ldv(), expected)
            assert back.info.title == rec["title"] and back.info.site == rec["site"]
            assert back.info.sample_rate_hz == rec["sample_rate_hz"]
            assert back.info.start_time_s == rec["start_time_s"]
            assert back.info.ldv_dropouts.nan_values == int(np.isnan(expected).sum())
            for name, column in rec["telemetry"].columns().items():
                np.testing.assert_array_equal(getattr(back.telemetry, name), column)
            joined = np.concatenate([w.samples for w in back.windows(7 / rec["sample_rate_hz"])])
            np.testing.assert_array_equal(joined, expected)


def test_reopening_an_unchanged_file_does_not_scan_it_again(
    tmp_path: Path, monkeypatch: Any
) -> None:
    """The explorer's replay re-opens its file at every seek: the sample scan runs once."""
    from augerviz.recording import reader as recording

    path = write(tmp_path / "r.h5")
    calls: list[str] = []
    real = recording.load_header
    monkeypatch.setattr(
        recording, "load_header", lambda f, label, **kw: calls.append(label) or real(f, label, **kw)
    )
    first = validate_recording(path)
    again = validate_recording(str(path))
    assert calls == [str(path)]
    assert again == dataclasses.replace(first, path=str(path))


def test_only_an_open_that_has_the_file_to_itself_caches_its_header(
    tmp_path: Path, monkeypatch: Any
) -> None:
    """HDF5 shows an open of a file held open elsewhere in the process the holders' view of it
    (possibly older than the file): that is not cached. An unchanged file held elsewhere (the
    replay's seek while another browser replays it) is still not scanned again."""
    from augerviz.recording import reader as recording

    path = write(tmp_path / "r.h5")
    calls: list[str] = []
    real = recording.load_header
    monkeypatch.setattr(
        recording, "load_header", lambda f, label, **kw: calls.append(label) or real(f, label, **kw)
    )
    with h5py.File(path, "r", swmr=True):  # held elsewhere: validated, not cached
        validate_recording(path)
    assert len(calls) == 1
    first = validate_recording(path)  # alone: validated and cached
    assert len(calls) == 2
    with Recording.open(path):  # held elsewhere: read from the cache
        assert validate_recording(path) == first
    assert len(calls) == 2


def test_a_file_changed_after_validation_is_validated_again(tmp_path: Path) -> None:
    path = write(tmp_path / "r.h5")
    validate_recording(path)
    # Changed in place (h5py may keep the size): the modification time tells.
    with h5py.File(path, "r+") as f:
        f["ldv/velocity"].attrs["sample_rate_hz"] = -1.0
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))
    with pytest.raises(InputError, match="sample_rate_hz must be > 0"):
        validate_recording(path)
    # Replaced by a new file (the atomic writers rename over it): a new inode.
    write(tmp_path / "r.h5", ldv=ldv_samples(seed=5))
    assert validate_recording(path).n_samples == 4000


def test_the_truth_format_names_the_models_conditions() -> None:
    """``TRUTH_CONDITIONS`` is frozen in the file format (version 1) and kept apart from the
    models so that reading a file does not load the solver; the two lists must agree."""
    from augerviz.models.faults import CONDITIONS
    from augerviz.recording.reader import TRUTH_CONDITIONS

    assert TRUTH_CONDITIONS == CONDITIONS
