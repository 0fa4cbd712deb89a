"""MATLAB import (v5 with scipy.io, v7.3 with h5py): round trips, damaged files refused."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.recording.importers import ImportOptions
from augerviz.recording.mat import import_mat, mat_version
from augerviz.recording.reader import Recording
from helpers.field_fixtures import CONSTANTS, NAMES, samples, telemetry, write_mat_v5, write_mat_v73

WRITERS = {"5": write_mat_v5, "7.3": write_mat_v73}


@pytest.mark.parametrize("version", ["5", "7.3"])
def test_mat_round_trip_samples_and_telemetry_exactly(tmp_path: Path, version: str) -> None:
    x = samples(300_000)
    rate, t0 = 2000.0, 1.25
    tel = telemetry(t0, t0 + (x.shape[0] - 1) / rate)
    src = WRITERS[version](tmp_path / "run.mat", x, rate, NAMES, start_time_s=t0, telemetry=tel)
    assert mat_version(src) == version
    options = ImportOptions(sensor_position_m=0.3, ldv_dtype=np.float64, site="field")
    info = import_mat(src, tmp_path / "run.h5", options)
    assert (info.sample_rate_hz, info.start_time_s, info.n_samples) == (rate, t0, x.shape[0])
    assert info.channel_names == NAMES and info.site == "field"
    with Recording.open(tmp_path / "run.h5") as rec:
        np.testing.assert_array_equal(rec.read_ldv(), x)
        got = rec.telemetry
        for name in ("time_s", "depth_m", "auger_torque_Nm", "rate_of_penetration_mm_s"):
            np.testing.assert_array_equal(getattr(got, name), getattr(tel, name))
        assert np.isnan(got.bit_torque_Nm).all()


def test_mat_v5_time_vector_default_names_and_constants(tmp_path: Path) -> None:
    x = samples(4000, 2)
    t = 10.0 + np.arange(4000) / 2500.0
    src = write_mat_v5(tmp_path / "a.mat", x, 0.0, None, time_s=t)
    info = import_mat(src, tmp_path / "a.h5", CONSTANTS, velocity_scale=2.0)
    assert (info.sample_rate_hz, info.start_time_s) == (2500.0, 10.0)
    assert info.channel_names == ("ch1", "ch2") and info.telemetry_rows == 2
    with Recording.open(tmp_path / "a.h5") as rec:
        np.testing.assert_array_equal(rec.read_ldv(), (2.0 * x).astype(np.float32))


@pytest.mark.parametrize("version", ["5", "7.3"])
@pytest.mark.parametrize("fraction", [0.3, 0.8, 0.999])
def test_a_cut_short_mat_is_refused(tmp_path: Path, version: str, fraction: float) -> None:
    x = samples(200_000)
    src = WRITERS[version](tmp_path / "full.mat", x, 2000.0, NAMES, telemetry=telemetry(0, 99))
    data = src.read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(InputError) as err:
        import_mat(cut, tmp_path / "cut.h5", CONSTANTS)
    assert str(err.value).startswith(f"{cut}: ") and "\n" not in str(err.value)
    assert not (tmp_path / "cut.h5").exists()


def test_a_v73_velocity_declaring_more_than_it_stores_is_refused(tmp_path: Path) -> None:
    src = write_mat_v73(tmp_path / "a.mat", samples(1000), 2000.0, NAMES)
    with h5py.File(src, "r+") as f:  # a chunked dataset grown past its written chunks
        del f["velocity"]
        ds = f.create_dataset("velocity", shape=(3, 1 << 20), chunks=(3, 1 << 16), dtype="f8")
        ds[:, :10] = 0.0
        f.create_dataset("huge", shape=(3, 1 << 30), chunks=(3, 1 << 16), dtype="f8")
    with pytest.raises(InputError, match=r"velocity: 1 of its 16 chunks are stored"):
        import_mat(src, tmp_path / "a.h5", CONSTANTS)
    with h5py.File(src, "r+") as f:
        del f["velocity"]
        f.move("huge", "velocity")
    with pytest.raises(InputError, match=r"velocity declares 25769803776 bytes"):
        import_mat(src, tmp_path / "a.h5", CONSTANTS)


@pytest.mark.parametrize(
    ("variables", "message"),
    [
        ({"v": np.zeros((10, 3))}, "no 'velocity' variable"),
        ({"velocity": np.zeros((100, 3))}, "no 'sample_rate_hz' and no 'time_s'"),
        ({"velocity": np.zeros((3, 100)), "sample_rate_hz": 2000.0}, r"3 × 100.*transpose"),
        ({"velocity": np.zeros((100, 3)), "sample_rate_hz": -1.0}, "must be positive"),
        (
            {"velocity": np.zeros((100, 3)), "time_s": np.arange(99.0)},
            "99 stamps for 100 velocity samples",
        ),
        (
            {"velocity": np.full((100, 1), np.inf), "sample_rate_hz": 2000.0},
            "sample 0 is Inf",
        ),
        (
            {"velocity": np.zeros((100, 2)), "sample_rate_hz": 2000.0, "channel_names": ["a"]},
            "1 names for 2 channels",
        ),
        (
            {"velocity": np.zeros((100, 1)), "sample_rate_hz": 2000.0, "telemetry": {"d": 1.0}},
            "telemetry: no 'time_s' field",
        ),
    ],
)
def test_bad_mat_variables_are_named(tmp_path: Path, variables: dict, message: str) -> None:
    import scipy.io

    src = tmp_path / "bad.mat"
    scipy.io.savemat(src, variables)
    with pytest.raises(InputError, match=message) as err:
        import_mat(src, tmp_path / "bad.h5", CONSTANTS)
    assert str(err.value).startswith(f"{src}: ")


def test_not_a_mat_file(tmp_path: Path) -> None:
    src = tmp_path / "x.mat"
    src.write_text("time_s,a\n0,1\n")
    with pytest.raises(InputError, match=r"not a MATLAB v5, v7 or v7\.3 file"):
        import_mat(src, tmp_path / "x.h5", CONSTANTS)


def test_a_v5_header_declaring_a_huge_velocity_is_refused_before_reading(tmp_path: Path) -> None:
    import scipy.io

    src = tmp_path / "huge.mat"
    scipy.io.savemat(src, {"velocity": np.zeros((100, 3)), "sample_rate_hz": 2000.0})
    data = bytearray(src.read_bytes())
    # First variable: file header (128), matrix tag (8), array flags (16), dimensions tag (8).
    assert np.frombuffer(bytes(data[160:168]), "<i4").tolist() == [100, 3]
    data[160:164] = np.array([1 << 30], "<i4").tobytes()
    src.write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"velocity declares \d+ bytes, more than a \d+-byte"):
        import_mat(src, tmp_path / "huge.h5", CONSTANTS)
