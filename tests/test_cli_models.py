"""``augerviz frequencies`` / ``calibrate``: output contract and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from augerviz.cli import main
from augerviz.models.faults import Condition, DrillState, natural_frequencies_hz


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_frequencies_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "frequencies", "--length", "1", "--depth", "0.3", "--json")
    assert code == 0
    rec = json.loads(out)
    assert rec["frequencies_hz"] == pytest.approx(
        list(natural_frequencies_hz(DrillState(1.0, 0.3))), rel=1e-12
    )
    for key in ("length_m", "depth_m", "kd_n_per_m2", "ks_n_per_m", "bs_nm_per_rad"):
        assert key in rec


def test_jam_by_strength_and_by_springs(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = run(
        capsys,
        "frequencies",
        "--length",
        "1",
        "--depth",
        "0.5",
        "--fault",
        "jamming",
        "--strength",
        "0.6",
        "--location",
        "0.8",
        "--json",
    )
    rec = json.loads(out)
    expected = natural_frequencies_hz(DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.8))
    assert rec["frequencies_hz"] == pytest.approx(list(expected))
    _code, out, _ = run(
        capsys,
        "frequencies",
        "--length",
        "1",
        "--depth",
        "0.5",
        "--kz",
        str(rec["kz_n_per_m"]),
        "--bz",
        str(rec["bz_nm_per_rad"]),
        "--location",
        "0.8",
        "--json",
    )
    again = json.loads(out)
    assert again["fault"] == "jamming"
    assert again["frequencies_hz"] == pytest.approx(rec["frequencies_hz"], rel=1e-9)
    assert again["strength"] == pytest.approx(0.6)


@pytest.mark.parametrize(
    "args",
    [
        ["--length", "-1"],
        ["--depth", "2"],
        ["--depth", "0.3", "--fault", "jamming", "--location", "0.1"],
        ["--fault", "unknown"],
        ["--length", "abc"],
        ["--depth", "0.3", "--fault", "choking", "--kz", "5"],
        ["--fault", "jamming", "--strength", "2"],
    ],
)
def test_bad_input_is_one_line_exit_2(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    code = None
    try:
        code = main(["frequencies", *args])
    except SystemExit as exc:  # argparse type errors exit directly
        code = exc.code
    _out, err = capsys.readouterr()
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_batch_rows_in_order(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv = tmp_path / "sweep.csv"
    csv.write_text(
        "length,depth,kd,ks,bs,fault,strength,location,kz,bz\n"
        "1,0.3,,,,,,,,\n"
        "2,0.5,,,,jamming,0.6,1.8,,\n"
        "1,0.5,,,,binding,0.4,,,\n"
        "3,1.0,1.0e6,,,choking,0.5,,,\n"
    )
    code, out, _ = run(capsys, "frequencies", "--batch", str(csv), "--modes", "2", "--json")
    assert code == 0
    recs = [json.loads(line) for line in out.splitlines()]
    assert [r["fault"] for r in recs] == ["nominal", "jamming", "binding", "choking"]
    expected = natural_frequencies_hz(DrillState(3.0, 1.0, 1.0e6), Condition("choking", 0.5), 2)
    np.testing.assert_allclose(recs[3]["frequencies_hz"], expected, rtol=1e-9)


def test_batch_in_chunks_is_the_batch_in_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from augerviz.cli import models_batch

    csv = tmp_path / "sweep.csv"
    csv.write_text(
        "length,depth,fault,strength\n1,0.3,,\n2,0.5,jamming,0.6\n1,0.5,binding,0.4\n"
        "3,1.0,choking,0.5\n2,1.2,hard_material,0.3\n"
    )
    args = ("frequencies", "--batch", str(csv), "--json")
    whole = run(capsys, *args)[1]
    monkeypatch.setattr(models_batch, "BATCH_CHUNK", 2)
    assert run(capsys, *args)[1] == whole


def test_batch_error_names_the_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv = tmp_path / "bad.csv"
    csv.write_text("length,depth\n1,0.3\n1,5\n")
    code, _, err = run(capsys, "frequencies", "--batch", str(csv), "--json")
    assert code == 2
    assert "line 3" in err and "depth" in err


def test_calibrate_json(capsys: pytest.CaptureFixture[str]) -> None:
    _code, out, _ = run(capsys, "calibrate", "--json")
    rec = json.loads(out)
    assert {"ks_n_per_m", "bs_nm_per_rad", "kd_n_per_m2", "table1"} <= set(rec)
    assert len(rec["table1"]) == 9


def test_model_commands_do_not_import_viser_or_torch() -> None:
    code = (
        "import sys; from augerviz.cli import main; "
        "main(['frequencies', '--depth', '0.2']); "
        "bad = [m for m in ('viser', 'torch', 'h5py', 'trimesh') if m in sys.modules]; "
        "sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    from augerviz import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    out = capsys.readouterr().out.strip()  # the version's words first, then the root scan
    assert out in (
        f"augerviz {__version__} (root scan: compiled, C extension)",
        f"augerviz {__version__} (root scan: numpy, no C extension)",
    )


def test_a_buckling_load_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ("frequencies", "--length", "4", "--depth", "0", "--fault", "hard_material")
    code, out, err = run(capsys, *args, "--strength", "1", "--load", "20000")
    assert code == 2 and out == ""
    assert "load = 20000 N buckles the auger (1 unstable mode)" in err
    assert len(err.strip().splitlines()) == 1
    csv = tmp_path / "sweep.csv"
    csv.write_text("length,depth,fault,strength,load\n1,0.3,,,\n4,0,hard_material,1,50000\n")
    code, out, err = run(capsys, "frequencies", "--batch", str(csv), "--json")
    assert code == 2 and out == ""  # nothing printed before the error
    assert f"{csv} line 3: load = 50000 N buckles the auger (2 unstable modes)" in err
