"""TDMS import: round trips from a recording, NI waveform properties, damaged files refused."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.recording.importers import ImportOptions
from augerviz.recording.reader import Recording
from augerviz.recording.tdms import check_segments, import_tdms
from helpers.field_fixtures import CONSTANTS, NAMES, samples, telemetry, write_tdms


def test_tdms_round_trip_samples_and_telemetry_exactly(tmp_path: Path) -> None:
    x = samples()
    rate, t0 = 2000.0, 3.5
    tel = telemetry(t0, t0 + (x.shape[0] - 1) / rate)
    src = write_tdms(tmp_path / "run.tdms", x, rate, NAMES, start_time_s=t0, telemetry=tel)
    options = ImportOptions(sensor_position_m=0.3, ldv_dtype=np.float64)
    info = import_tdms(src, tmp_path / "run.h5", options)
    assert (info.sample_rate_hz, info.start_time_s, info.n_samples) == (rate, t0, x.shape[0])
    assert info.channel_names == NAMES and info.title == "run"
    with Recording.open(tmp_path / "run.h5") as rec:
        np.testing.assert_array_equal(rec.read_ldv(), x)
        got = rec.telemetry
        for name in ("time_s", "depth_m", "auger_torque_Nm", "downhole_force_N"):
            np.testing.assert_array_equal(getattr(got, name), getattr(tel, name))
        assert np.isnan(got.bit_torque_Nm).all()


def test_tdms_ldv_group_units_names_and_constants(tmp_path: Path) -> None:
    x = samples(5000, 2)
    src = write_tdms(
        tmp_path / "a.tdms", x * 1e3, 1000.0, ("u", "v"), ldv_group="LDV 1", unit="mm/s"
    )
    info = import_tdms(
        src, tmp_path / "a.h5", CONSTANTS, ldv_group="LDV 1", channel_names=["lateral_x", "axial"]
    )
    assert info.channel_names == ("lateral_x", "axial") and info.telemetry_rows == 2
    with Recording.open(tmp_path / "a.h5") as rec:
        np.testing.assert_allclose(rec.read_ldv(), x.astype(np.float32), rtol=1e-6)
        assert rec.telemetry.depth_m[0] == 0.4
    with pytest.raises(InputError, match=r"a\.tdms: no group 'ldv' \(groups: 'LDV 1'\)"):
        import_tdms(src, tmp_path / "b.h5", CONSTANTS)


def test_tdms_without_telemetry_needs_the_constants(tmp_path: Path) -> None:
    src = write_tdms(tmp_path / "a.tdms", samples(3000), 2000.0, NAMES)
    with pytest.raises(InputError, match="depth_m, auger_length_m, rotation_speed_rpm must be"):
        import_tdms(src, tmp_path / "a.h5", ImportOptions(sensor_position_m=0.3))
    assert not (tmp_path / "a.h5").exists()


@pytest.mark.parametrize("fraction", [0.5, 0.93, 0.9999])
def test_a_cut_short_tdms_is_refused(tmp_path: Path, fraction: float) -> None:
    x = samples(100_000)
    src = write_tdms(tmp_path / "full.tdms", x, 2000.0, NAMES, telemetry=telemetry(0, 49))
    data = src.read_bytes()
    cut = tmp_path / "cut.tdms"
    cut.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(InputError, match=r"cut\.tdms: truncated: segment \d+ at byte") as err:
        import_tdms(cut, tmp_path / "cut.h5", CONSTANTS)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "cut.h5").exists()


def test_a_segment_declaring_more_than_the_file_holds_is_refused_at_once(tmp_path: Path) -> None:
    src = write_tdms(tmp_path / "a.tdms", samples(1000), 2000.0, NAMES)
    data = bytearray(src.read_bytes())
    struct.pack_into("<Q", data, 12, 1 << 60)  # the first segment claims an exabyte
    src.write_bytes(bytes(data))
    with pytest.raises(InputError, match="declares 1152921504606846976 bytes"):
        import_tdms(src, tmp_path / "a.h5", CONSTANTS)
    assert check_segments(write_tdms(tmp_path / "b.tdms", samples(1000), 2000.0, NAMES)) >= 2


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "empty file"),
        (b"PK\x03\x04" + b"\x00" * 40, "not a TDMS file"),
    ],
)
def test_not_a_tdms_file(tmp_path: Path, content: bytes, message: str) -> None:
    src = tmp_path / "x.tdms"
    src.write_bytes(content)
    with pytest.raises(InputError, match=message):
        import_tdms(src, tmp_path / "x.h5", CONSTANTS)


def test_tdms_unit_rate_and_inf_are_named(tmp_path: Path) -> None:
    x = samples(3000)
    src = write_tdms(tmp_path / "g.tdms", x, 2000.0, NAMES, unit="g")
    with pytest.raises(InputError, match=r"channel 'lateral_x': unit 'g' is not a velocity"):
        import_tdms(src, tmp_path / "g.h5", CONSTANTS)
    x[100, 2] = np.inf
    src = write_tdms(tmp_path / "i.tdms", x, 2000.0, NAMES)
    with pytest.raises(InputError, match=r"channel 'axial': sample 100 is Inf"):
        import_tdms(src, tmp_path / "i.h5", CONSTANTS)
    assert not (tmp_path / "i.h5").exists()
    src = write_tdms(tmp_path / "r.tdms", x[:, :1], 50.0, ("axial",))
    with pytest.raises(InputError, match=r"r\.tdms: .*sample rate"):
        import_tdms(src, tmp_path / "r.h5", CONSTANTS)
