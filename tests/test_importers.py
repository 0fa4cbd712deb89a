"""CSV and UFF dataset-58 import into recordings."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import pyuff

from augerviz.errors import InputError
from augerviz.recording.importers import (
    ImportOptions,
    import_csv,
    read_ldv_csv,
    read_telemetry_csv,
)
from augerviz.recording.reader import Recording
from augerviz.recording.uff58 import import_uff58, read_uff58

CONSTANTS = ImportOptions(
    sensor_position_m=0.3, depth_m=0.4, auger_length_m=1.8, rotation_speed_rpm=45.0, site="lab"
)


def signals(n: int = 400, channels: int = 3, seed: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).normal(scale=1e-3, size=(n, channels))


def write_csv(
    path: Path,
    time_s: np.ndarray,
    values: np.ndarray,
    header: str,
    *,
    time_format: str = "%.6f",
    delimiter: str = ",",
    preamble: str = "",
) -> Path:
    lines = [preamble + header.replace(",", delimiter)] if preamble or header else []
    for t, row in zip(time_s, values, strict=True):
        cells = [time_format % t] + ["" if math.isnan(v) else f"{v:.12e}" for v in row]
        lines.append(delimiter.join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


# --- CSV ------------------------------------------------------------------------------------


def test_csv_import_round_trip(tmp_path: Path) -> None:
    x = signals()
    x[50, 1] = np.nan  # an empty cell: dropout
    t = 2.0 + np.arange(400) / 2000.0
    src = write_csv(
        tmp_path / "siglab.csv",
        t,
        x,
        "time_s,lateral_x,lateral_y,axial",
        preamble="# SigLab export\n\n",
    )
    info = import_csv(src, tmp_path / "out.h5", CONSTANTS)
    assert info.sample_rate_hz == 2000.0  # exactly, snapped from the printed stamps
    assert info.channel_names == ("lateral_x", "lateral_y", "axial")
    assert (info.start_time_s, info.n_samples, info.title, info.site) == (2.0, 400, "siglab", "lab")
    assert info.ldv_dropouts.nan_values == 1 and info.gear_teeth == 90
    with Recording.open(tmp_path / "out.h5") as rec:
        np.testing.assert_array_equal(rec.read_ldv(), x.astype(np.float32))
        tel = rec.telemetry
        np.testing.assert_array_equal(tel.time_s, [2.0, t[-1]])
        assert (tel.depth_m[0], tel.auger_length_m[0], tel.rotation_speed_rpm[1]) == (0.4, 1.8, 45)
        assert np.isnan(tel.auger_torque_Nm).all()  # not measured: missing, not zero
        assert rec.info.sensor_position_m == 0.3


def test_csv_semicolons_scale_and_float64(tmp_path: Path) -> None:
    x = signals(100, 1)
    t = np.arange(100) / 3000.0
    src = write_csv(
        tmp_path / "a.csv", t, x * 1e3, "time_s,axial", delimiter=";", time_format="%.5f"
    )
    options = ImportOptions(
        sensor_position_m=0.0,
        depth_m=0,
        auger_length_m=1,
        rotation_speed_rpm=20,
        title="T",
        ldv_dtype=np.float64,
    )
    info = import_csv(src, tmp_path / "a.h5", options, velocity_scale=1e-3)
    assert info.sample_rate_hz == 3000.0 and info.title == "T" and info.ldv_dtype == "float64"
    with Recording.open(tmp_path / "a.h5") as rec:
        np.testing.assert_allclose(rec.read_ldv(), x, rtol=1e-11)


def test_csv_with_telemetry_file(tmp_path: Path) -> None:
    src = write_csv(tmp_path / "l.csv", np.arange(500) / 1000.0, signals(500, 2), "time_s,a,b")
    tel = tmp_path / "t.csv"
    tel.write_text(
        "time_s,depth_m,auger_torque_Nm,downhole_force_N,motor_current_A\n"
        "0.0,0.10,12.5,150,3\n0.2,0.11,,-20,3\n0.4,0.12,13.0,-40,3\n"
    )
    options = ImportOptions(sensor_position_m=0.5, telemetry_csv=tel, auger_length_m=2.0)
    info = import_csv(src, tmp_path / "o.h5", options)
    assert info.telemetry_rows == 3 and info.telemetry_gaps["auger_torque_Nm"].nan_values == 1
    with Recording.open(tmp_path / "o.h5") as rec:
        t = rec.telemetry
        np.testing.assert_array_equal(t.depth_m, [0.10, 0.11, 0.12])
        np.testing.assert_array_equal(t.downhole_force_N, [150, -20, -40])  # − = tension
        np.testing.assert_array_equal(t.auger_length_m, [2.0] * 3)  # constant fills the column
        assert np.isnan(t.rotation_speed_rpm).all()  # neither in the file nor given
    assert len(read_telemetry_csv(tel)) == 3


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("time_s,a\n0,1\n0.001,2\n0.003,3\n0.004,4\n", r"not uniformly sampled \(line 4"),
        ("time_s,a\n0,1\n0.001,2\n0.001,3\n", r"not strictly increasing \(line 4: 0.001"),
        ("time_s,a\n0,1\n0.001,abc\n", r"line 3, column 'a': 'abc' is not a number"),
        ("time_s,a\n0,1\n0.001,inf\n", "'inf' is not finite"),
        ("time_s,a\n0,1\n,2\n", "line 3: time_s is empty"),
        ("time_s,a\n0,1\n0.001,2,3\n", "line 3 has 3 fields, the header has 2"),
        ("t,a\n0,1\n0.001,2\n", "no 'time_s' column"),
        ("time_s\n0\n0.001\n", "no LDV channel column"),
        ("time_s,a\n0,1\n", "at least 2 samples"),
        ("time_s,a\n", "no data rows"),
        ("# only a comment\n", "no header line"),
        ("time_s,a,a\n0,1,1\n", "distinct"),
    ],
)
def test_bad_csv_is_named(tmp_path: Path, content: str, message: str) -> None:
    src = tmp_path / "bad.csv"
    src.write_text(content)
    with pytest.raises(InputError, match=message) as err:
        import_csv(src, tmp_path / "out.h5", CONSTANTS)
    assert str(err.value).startswith(f"{src}: ") and "\n" not in str(err.value)
    assert not (tmp_path / "out.h5").exists()


def test_csv_needs_telemetry_or_constants(tmp_path: Path) -> None:
    src = write_csv(tmp_path / "l.csv", np.arange(5) / 10.0, signals(5, 1), "time_s,a")
    with pytest.raises(InputError, match="auger_length_m, rotation_speed_rpm must be given"):
        import_csv(src, tmp_path / "o.h5", ImportOptions(sensor_position_m=0.1, depth_m=0.2))
    with pytest.raises(InputError, match="cannot read CSV"):
        read_ldv_csv(tmp_path / "absent.csv")
    bad_tel = tmp_path / "t.csv"
    bad_tel.write_text("time_s,torque\n0,1\n")
    with pytest.raises(InputError, match="no telemetry column"):
        import_csv(
            src, tmp_path / "o.h5", ImportOptions(sensor_position_m=0, telemetry_csv=bad_tel)
        )
    assert not (tmp_path / "o.h5").exists()


# --- UFF dataset 58 -------------------------------------------------------------------------


def uff_function(data: np.ndarray, x: np.ndarray, direction: int, **extra: Any) -> dict[str, Any]:
    fields: dict[str, Any] = {
        "func_type": 1,
        "rsp_node": 7,
        "rsp_dir": direction,
        "ref_node": 0,
        "ref_dir": 0,
        "data": data,
        "x": x,
        "id1": "LDV",
        "abscissa_spacing": 1,
        "abscissa_spec_data_type": 17,
        "ordinate_spec_data_type": 11,
        "orddenom_spec_data_type": 0,
        "z_axis_spec_data_type": 0,
    }
    fields.update(extra)
    return pyuff.prepare_58(**fields)


def write_uff(path: Path, functions: list[dict[str, Any]]) -> Path:
    pyuff.UFF(str(path)).write_sets(functions, "add")
    return path


@pytest.mark.parametrize("binary", [0, 1])
def test_uff58_import(tmp_path: Path, binary: int) -> None:
    rate = 1024.0  # 1/rate = 9.765625e-4 is stored as 9.76562e-04: snapped back to 1024 Hz
    x = 0.5 + np.arange(512) / rate
    values = signals(512)
    functions = [
        uff_function(values[:, 0], x, 1, binary=binary),
        uff_function(-values[:, 1], x, -2, binary=binary),  # measured along −Y
        uff_function(values[:, 2], x, 3, binary=binary),
        uff_function(np.abs(values[:, 0]) + 0j, np.arange(512.0), 1, func_type=4),  # an FRF
    ]
    src = write_uff(tmp_path / "modal.uff", functions)
    info = import_uff58(src, tmp_path / "m.h5", CONSTANTS)
    assert info.sample_rate_hz == rate
    assert info.channel_names == ("lateral_x", "lateral_y", "axial")
    assert info.start_time_s == 0.5 and info.n_samples == 512
    with Recording.open(tmp_path / "m.h5") as rec:
        np.testing.assert_allclose(rec.read_ldv(), values, rtol=1e-6, atol=1e-12)


def test_uff58_names_uneven_spacing_and_overrides(tmp_path: Path) -> None:
    x = np.arange(200) / 500.0
    v = signals(200, 2)
    functions = [uff_function(v[:, i], x, 1, abscissa_spacing=0) for i in range(2)]
    src = write_uff(tmp_path / "two.uff", functions)
    s = read_uff58(src)
    assert s.channel_names == ("lateral_x", "lateral_x_2")  # redundant LDVs, same direction
    assert s.sample_rate_hz == 500.0
    np.testing.assert_allclose(s.samples, v, rtol=1e-6, atol=1e-12)
    renamed = read_uff58(src, channel_names=["front", "back"], velocity_scale=2.0)
    assert renamed.channel_names == ("front", "back")
    np.testing.assert_allclose(renamed.samples, 2 * v, rtol=1e-6, atol=1e-12)
    with pytest.raises(InputError, match="1 channel names for 2"):
        read_uff58(src, channel_names=["one"])


def test_bad_uff58_is_named(tmp_path: Path) -> None:
    x = np.arange(64) / 100.0
    frf = write_uff(tmp_path / "frf.uff", [uff_function(np.ones(64) + 1j, x, 1, func_type=4)])
    with pytest.raises(InputError, match=r"frf\.uff: no time-response .* types \[4\]"):
        read_uff58(frf)
    accel = write_uff(
        tmp_path / "acc.uff", [uff_function(np.ones(64), x, 3, ordinate_spec_data_type=12)]
    )
    with pytest.raises(InputError, match=r"is acceleration .* not velocity"):
        read_uff58(accel)
    lengths = write_uff(
        tmp_path / "len.uff",
        [uff_function(np.ones(64), x, 1), uff_function(np.ones(32), x[:32], 2)],
    )
    with pytest.raises(InputError, match="another abscissa"):
        read_uff58(lengths)
    garbage = tmp_path / "garbage.uff"
    garbage.write_text("this is not a universal file\n")
    with pytest.raises(InputError, match=r"garbage\.uff: no time-response .*no dataset 58"):
        import_uff58(garbage, tmp_path / "g.h5", CONSTANTS)
    with pytest.raises(InputError, match="no such file"):
        read_uff58(tmp_path / "absent.uff")
    assert not (tmp_path / "g.h5").exists()


@pytest.mark.parametrize("binary", [0, 1])
def test_a_truncated_uff58_is_refused_naming_the_lost_dataset(tmp_path: Path, binary: int) -> None:
    x = np.arange(2048) / 2000.0
    values = np.random.default_rng(3).normal(size=(x.size, 3))
    whole = write_uff(
        tmp_path / "whole.uff",
        [uff_function(values[:, i], x, i + 1, binary=binary) for i in range(3)],
    )
    data = whole.read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(data[: len(data) // 2])  # the second of three channels cut short
    with pytest.raises(InputError, match=r"cut\.uff: truncated: dataset 2 \(type 58, at byte"):
        import_uff58(cut, tmp_path / "c.h5", CONSTANTS)
    assert not (tmp_path / "c.h5").exists()
    junk = tmp_path / "junk.uff"
    junk.write_bytes(data + b"    58\n garbage")
    with pytest.raises(
        InputError, match=r"bytes after the last complete dataset are not a dataset"
    ):
        read_uff58(junk)
    assert read_uff58(whole).samples.shape == (2048, 3)


def test_a_uff58_time_axis_that_does_not_advance_is_refused(tmp_path: Path) -> None:
    zero = write_uff(
        tmp_path / "zero.uff", [uff_function(np.ones(64), np.zeros(64), 1, abscissa_inc=0.0)]
    )
    with pytest.raises(InputError, match=r"zero\.uff: time does not advance \(0.0 to 0.0 s\)"):
        import_uff58(zero, tmp_path / "z.h5", CONSTANTS)
    fast = write_uff(tmp_path / "fast.uff", [uff_function(np.ones(64), np.arange(64) * 1e-12, 1)])
    with pytest.raises(InputError, match=r"fast\.uff: sample rate = 1e\+12 Hz is above"):
        import_uff58(fast, tmp_path / "f.h5", CONSTANTS)
    assert not (tmp_path / "z.h5").exists() and not (tmp_path / "f.h5").exists()


def test_pyuff_is_a_runtime_dependency_and_its_absence_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tomllib

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert any(d.startswith("pyuff") for d in project["project"]["dependencies"])
    src = write_uff(tmp_path / "a.uff", [uff_function(np.ones(64), np.arange(64) / 1e3, 1)])
    monkeypatch.setitem(sys.modules, "pyuff", None)  # as if not installed
    with pytest.raises(InputError, match=r"a\.uff: reading UFF files needs the 'pyuff' package"):
        read_uff58(src)
