"""``augerviz info`` / ``augerviz import``: output contract and one-line errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import augerviz.cli.parser
from augerviz.cli import main
from augerviz.recording.reader import Telemetry, Truth
from augerviz.recording.writer import write_recording

MODULE = "augerviz.cli.signals_io"


@pytest.fixture(autouse=True)
def registered(monkeypatch: pytest.MonkeyPatch) -> None:
    """Until ``augerviz.cli.parser._MODULES`` lists this module, register it for the tests."""
    if MODULE not in augerviz.cli.parser._MODULES:
        monkeypatch.setattr(
            augerviz.cli.parser, "_MODULES", (*augerviz.cli.parser._MODULES, MODULE)
        )


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def recording(tmp_path: Path) -> Path:
    ldv = np.random.default_rng(0).normal(size=(3000, 2))
    ldv[10:20, 0] = np.nan
    torque = np.array([5.0, np.nan, 7.0])
    telemetry = Telemetry(
        time_s=np.array([0.0, 1.0, 2.0]),
        depth_m=np.array([0.2, 0.3, 0.4]),
        auger_length_m=np.full(3, 2.0),
        rotation_speed_rpm=np.array([20.0, 25.0, 22.0]),
        auger_torque_Nm=torque,
        bit_torque_Nm=torque / 2,
        downhole_force_N=np.array([100.0, -50.0, 0.0]),
        rate_of_penetration_mm_s=np.full(3, 0.1),
    )
    truth = Truth.from_rows([(0.0, "nominal", 0.0, math.nan), (1.5, "binding", 0.4, 1.1)])
    return write_recording(
        tmp_path / "field.h5",
        ldv=ldv,
        sample_rate_hz=1000.0,
        channel_names=["lateral_x", "lateral_y"],
        sensor_position_m=0.35,
        telemetry=telemetry,
        truth=truth,
        title="Devon 2008 run 3",
        site="Haughton crater",
    )


def test_info_json(capsys: pytest.CaptureFixture[str], recording: Path) -> None:
    code, out, _ = run(capsys, "info", str(recording), "--json")
    assert code == 0
    s = json.loads(out)
    assert (s["title"], s["site"], s["gear_teeth"]) == ("Devon 2008 run 3", "Haughton crater", 90)
    assert s["sample_rate_hz"] == 1000.0 and s["duration_s"] == 3.0 and s["n_samples"] == 3000
    assert s["channel_names"] == ["lateral_x", "lateral_y"] and s["sensor_position_m"] == 0.35
    assert s["telemetry_rows"] == 3
    assert s["telemetry_ranges"]["depth_m"] == [0.2, 0.4]
    assert s["telemetry_ranges"]["rotation_speed_rpm"] == [20.0, 25.0]
    assert s["telemetry_ranges"]["auger_length_m"] == [2.0, 2.0]
    assert s["ldv_dropouts"] == {"nan_values": 10, "runs": 1, "runs_s": [[0.01, 0.02]]}
    assert s["telemetry_gaps"]["auger_torque_Nm"]["runs_s"] == [[1.0, 2.0]]
    assert "depth_m" not in s["telemetry_gaps"]
    assert [e["condition"] for e in s["truth_episodes"]] == ["nominal", "binding"]
    assert s["truth_episodes"][1] == {
        "start_s": 1.5,
        "stop_s": 3.0,
        "condition": "binding",
        "severity": 0.4,
        "location_m": 1.1,
    }
    assert s["truth_episodes"][0]["location_m"] is None


def test_info_text(capsys: pytest.CaptureFixture[str], recording: Path) -> None:
    code, out, _ = run(capsys, "info", str(recording))
    assert code == 0
    for fragment in (
        "Devon 2008 run 3",
        "1000 Hz",
        "3.000 s",
        "lateral_x, lateral_y",
        "0.35 m",
        "0.2 – 0.4 m",
        "20 – 25 rpm",
        "10 NaN values in 1 run",
        "auger_torque_Nm",
        "binding (severity 0.40) at 1.1 m",
    ):
        assert fragment in out, fragment


def test_info_invalid_file_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    code, out, err = run(capsys, "info", str(bad))
    assert code == 2 and out == ""
    assert err == f"augerviz info: error: {bad}: not an HDF5 file\n"


def test_import_csv_then_info(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    src = tmp_path / "ldv.csv"
    rows = [f"{i / 500:.4f},{np.sin(i / 10):.6e},{np.cos(i / 10):.6e}" for i in range(250)]
    src.write_text("time_s,lateral_x,axial\n" + "\n".join(rows) + "\n")
    out_h5 = tmp_path / "ldv.h5"
    code, out, err = run(
        capsys,
        "import",
        "csv",
        str(src),
        "-o",
        str(out_h5),
        "--sensor-position",
        "0.4",
        "--depth",
        "0.5",
        "--length",
        "2",
        "--rpm",
        "45",
        "--site",
        "lab",
        "--gear-teeth",
        "80",
        "--json",
    )
    assert code == 0, err
    record = json.loads(out)
    assert record["sample_rate_hz"] == 500.0 and record["n_samples"] == 250
    code, out, _ = run(capsys, "info", str(out_h5), "--json")
    s = json.loads(out)
    assert (s["gear_teeth"], s["site"], s["title"]) == (80, "lab", "ldv")
    assert s["telemetry_ranges"]["depth_m"] == [0.5, 0.5]


def test_import_uff58(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pyuff = pytest.importorskip("pyuff")
    x = np.arange(100) / 200.0
    sets = [
        pyuff.prepare_58(
            func_type=1,
            rsp_node=1,
            rsp_dir=d,
            ref_node=0,
            ref_dir=0,
            data=np.sin(x * d),
            x=x,
            abscissa_spacing=1,
            abscissa_spec_data_type=17,
            ordinate_spec_data_type=11,
            orddenom_spec_data_type=0,
            z_axis_spec_data_type=0,
        )
        for d in (1, 3)
    ]
    src = tmp_path / "modal.uff"
    pyuff.UFF(str(src)).write_sets(sets, "add")
    code, out, err = run(
        capsys,
        "import",
        "uff58",
        str(src),
        "-o",
        str(tmp_path / "m.h5"),
        "--sensor-position",
        "0.2",
        "--depth",
        "0",
        "--length",
        "1",
        "--rpm",
        "0",
        "--channels",
        "front, mirror",
    )
    assert code == 0, err
    assert "2 channel(s) front, mirror, 100 samples at 200 Hz" in out


def test_import_errors_are_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    src = tmp_path / "ldv.csv"
    src.write_text("time_s,a\n0,1\n0.1,2\n")
    out_h5 = str(tmp_path / "o.h5")
    code, _, err = run(capsys, "import", "csv", str(src), "-o", out_h5, "--sensor-position", "0")
    assert code == 2 and err.count("\n") == 1
    assert "depth_m, auger_length_m, rotation_speed_rpm must be given" in err
    code, _, err = run(
        capsys,
        "import",
        "csv",
        str(src),
        "-o",
        out_h5,
        "--sensor-position",
        "0",
        "--depth",
        "0",
        "--length",
        "1",
        "--rpm",
        "1",
        "--channels",
        "x",
    )
    assert code == 2 and "--channels is for uff58" in err
    code, _, err = run(capsys, "import", "csv", str(src), "-o", str(src), "--sensor-position", "0")
    assert code == 2 and "would overwrite the input" in err and src.read_text().startswith("time_s")
    with pytest.raises(SystemExit) as exc:
        main(["import", "csv", str(src), "-o", out_h5])  # --sensor-position is required
    assert exc.value.code == 2
    assert not Path(out_h5).exists()


def test_module_does_not_import_h5py_at_start() -> None:
    code = (
        "import sys, argparse\n"
        "import augerviz.cli.signals_io as m\n"
        "m.register(argparse.ArgumentParser().add_subparsers())\n"
        "bad = 'h5py' in sys.modules or 'augerviz.recording.reader' in sys.modules\n"
        "sys.exit(1 if bad else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("fmt", ["tdms", "mat"])
def test_import_tdms_and_mat(capsys: pytest.CaptureFixture[str], tmp_path: Path, fmt: str) -> None:
    from helpers.field_fixtures import NAMES, samples, telemetry, write_mat_v73, write_tdms

    x = samples(40_000)
    src = tmp_path / f"run.{fmt}"
    if fmt == "tdms":
        write_tdms(src, x, 2000.0, ("a", "b", "c"), ldv_group="LDV", telemetry=telemetry(0, 19))
        extra = ["--ldv-group", "LDV", "--channels", ",".join(NAMES)]
    else:
        write_mat_v73(src, x, 2000.0, NAMES, telemetry=telemetry(0, 19))
        extra = []
    out_h5 = tmp_path / "run.h5"
    code, out, err = run(
        capsys,
        "import",
        fmt,
        str(src),
        "-o",
        str(out_h5),
        "--sensor-position",
        "0.3",
        "--json",
        *extra,
    )
    assert code == 0, err
    record = json.loads(out)
    assert record["channel_names"] == list(NAMES) and record["telemetry_rows"] == 12
    assert record["n_samples"] == 40_000 and record["sample_rate_hz"] == 2000.0
    src.write_bytes(src.read_bytes()[:-5000])  # cut short: refused, the old output kept
    before = out_h5.read_bytes()
    code, _, err = run(
        capsys, "import", fmt, str(src), "-o", str(out_h5), "--sensor-position", "0.3", *extra
    )
    assert code == 2 and err.count("\n") == 1 and str(src) in err
    assert out_h5.read_bytes() == before
