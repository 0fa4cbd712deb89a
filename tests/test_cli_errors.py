"""Every bad input on one line with exit code 2, never a traceback (issue #13 items 5, 6, 9, 10):
bounds on seeds, scenarios, frequencies, recordings and --batch CSV files; a full disk."""

from __future__ import annotations

import errno
import json
import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from augerviz.cli import main
from augerviz.recording import writer as recording_writer
from augerviz.recording.reader import Telemetry
from augerviz.recording.writer import write_recording


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    try:
        rc = main(list(args))
    except SystemExit as exc:  # argparse: the same one line and exit code 2
        rc = int(exc.code or 0)
    out, err = capsys.readouterr()
    return rc, out, err


def one_line(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """Run a command that must fail: exit 2, nothing on stdout, one line on stderr."""
    rc, out, err = run(capsys, *args)
    assert (rc, out) == (2, ""), err
    assert err.count("\n") == 1 and err.startswith(f"augerviz {args[0]}: error: "), err
    return err


SCENARIO: dict[str, Any] = {
    "name": "x",
    "title": "x",
    "site": "x",
    "duration_s": 6.0,
    "auger_length_m": [[0.0, 1.5]],
    "depth_start_m": 0.5,
    "rate_of_penetration_mm_s": 0.3,
    "rotation_speed_rpm": [[0.0, 20.0]],
}


# --- item 5 and 12: simulate ---------------------------------------------------------------


@pytest.mark.parametrize("seed", ["-5", "1.5", str(2**64)])
def test_simulate_refuses_a_bad_seed(capsys: pytest.CaptureFixture[str], seed: str) -> None:
    err = one_line(capsys, "simulate", "devon2006_jam", "-o", "x.h5", "--seed", seed)
    assert "--seed" in err


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("sample_rate_hz", 1e12, "sample_rate_hz = 1e+12 Hz is above the synthesiser's 100000 Hz"),
        ("sample_rate_hz", 1.0, "cannot hold the analysis band 1–60 Hz"),
        ("duration_s", 1e12, "duration_s = 1e+12 s is longer than one day (86400 s)"),
        ("seed", -1, "seed = -1 must be an integer between 0 and 2**64 - 1"),
        ("channel_names", [f"c{i}" for i in range(100)], "channel_names must list 1 to 64"),
    ],
)
def test_simulate_bounds_every_scenario_number(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, field: str, value: Any, message: str
) -> None:
    path = tmp_path / "s.json"
    path.write_text(json.dumps({**SCENARIO, field: value}))
    assert message in one_line(capsys, "simulate", str(path), "-o", str(tmp_path / "o.h5"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_disk_full_during_simulate_is_one_line_and_keeps_the_old_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(SCENARIO))
    out = tmp_path / "o.h5"
    out.write_bytes(b"old recording")
    real = recording_writer.RecordingWriter.append_ldv
    calls: list[int] = []

    def fill_disk(self: Any, block: Any) -> None:
        calls.append(1)
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(self, block)

    monkeypatch.setattr(recording_writer.RecordingWriter, "append_ldv", fill_disk)
    err = one_line(capsys, "simulate", str(scenario), "-o", str(out))
    assert err == "augerviz simulate: error: No space left on device\n"
    assert out.read_bytes() == b"old recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.h5", "s.json"]


# --- item 6: frequencies ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--length", "1e300"), "length = 1e+300 m: must be between 0.1 and 100 m"),
        (("--length", "1e-300"), "length = 1e-300 m: must be between 0.1 and 100 m"),
        (("--kd", "1e16"), "kd = 1e+16 N/m²: must be between 0 and 1e+12 N/m²"),
        (("--kd", "3e13", "--depth", "0.5"), "kd = 3e+13 N/m²: must be between 0 and 1e+12"),
        (
            ("--length", "100", "--depth", "99", "--kd", "1e12"),
            "the model has no finite frequency for mode 1",
        ),
    ],
)
def test_frequencies_never_answers_nonsense(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], message: str
) -> None:
    with np.errstate(all="raise"):  # and no RuntimeWarning escapes either
        assert message in one_line(capsys, "frequencies", *args)


def test_frequencies_help_states_the_ranges(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["frequencies", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "0.1–100 m" in text and "0–1e12 N/m²" in text


def test_kd_at_the_bound_still_answers(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "frequencies", "--depth", "0.5", "--kd", "1e12", "--json")
    freqs = json.loads(out)["frequencies_hz"]
    assert rc == 0 and all(math.isfinite(f) for f in freqs) and 200 < freqs[0] < 210


# --- item 10: --batch CSV ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("length,depth\n1,0.2\n2,0.5,7\n", "b.csv line 3: 3 fields, the header has 2"),
        ("length,depth\n1,0.2\n2\n", "b.csv line 3: 1 fields, the header has 2"),
        ("length,length\n1,2\n", "b.csv: column(s) length appear more than once"),
        ("length,depth\n1,0.2\n\n\n2,x\n", "b.csv line 5: depth: 'x' is not a number"),
        ("length,depth\n1,0.2\n\n\n1e300,0\n", "b.csv line 5: length = 1e+300 m"),
        ("length,kd\n\n1,1e16\n", "b.csv line 3: kd = 1e+16"),
        ("length,depth,kd\n100,99,1e12\n", "b.csv line 2: the model has no finite frequency"),
    ],
)
def test_batch_csv_errors_name_the_real_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, content: str, message: str
) -> None:
    path = tmp_path / "b.csv"
    path.write_text(content)
    assert message in one_line(capsys, "frequencies", "--batch", str(path), "--json")


def test_batch_csv_accepts_a_utf8_bom(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "b.csv"
    path.write_bytes(b"\xef\xbb\xbflength,depth\n1,0.2\n\n2,0.5\n")
    rc, out, err = run(capsys, "frequencies", "--batch", str(path), "--json")
    rows = [json.loads(line) for line in out.splitlines()]
    assert (rc, err) == (0, "") and [r["length_m"] for r in rows] == [1.0, 2.0]


# --- item 9: one validation in the reader -------------------------------------------------


def recording(path: Path, **change: Any) -> Path:
    telemetry = {"depth_m": 0.5, "auger_length_m": 1.5, "rotation_speed_rpm": 20.0}
    telemetry.update(change.pop("telemetry", {}))
    args: dict[str, Any] = {
        "ldv": np.random.default_rng(0).normal(scale=1e-4, size=(4000, 3)),
        "sample_rate_hz": 1000.0,
        "channel_names": ("lateral_x", "lateral_y", "axial"),
        "sensor_position_m": 0.25,
        "telemetry": Telemetry.constant([0.0, 3.999], **telemetry),
        "title": "t",
        "site": "s",
    }
    args.update(change)
    write_recording(path, **args)
    return path


def set_rate(path: Path, rate_hz: float) -> Path:
    with h5py.File(path, "r+") as f:
        f["ldv/velocity"].attrs["sample_rate_hz"] = rate_hz
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"telemetry": {"auger_length_m": -1.0}}, "/telemetry/auger_length_m = -1 m at t = 0 s"),
        ({"telemetry": {"auger_length_m": 0.0}}, "/telemetry/auger_length_m = 0 m at t = 0 s"),
        (
            {"telemetry": {"depth_m": 100.0, "auger_length_m": 3.75}},
            "/telemetry/depth_m = 100 m at t = 0 s (row 0) must be between 0 and the auger "
            "length (3.75 m)",
        ),
        ({"sensor_position_m": 100.0}, "sensor_position_m = 100 m is beyond the auger"),
    ],
)
def test_info_spectrum_diagnose_refuse_an_unphysical_drill_naming_file_and_field(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, change: dict[str, Any], message: str
) -> None:
    path = recording(tmp_path / "r.h5", **change)
    for args in (("info",), ("spectrum", "--at", "2"), ("diagnose",)):
        err = one_line(capsys, args[0], str(path), *args[1:])
        assert f"{path}: " in err and message in err


@pytest.mark.parametrize("rate_hz", [1.0, 1e-6, 100.0])
def test_a_rate_that_cannot_hold_the_band_is_refused_before_any_output(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, rate_hz: float
) -> None:
    path = set_rate(recording(tmp_path / "r.h5"), rate_hz)
    for args in (("info",), ("diagnose", "--json"), ("spectrum", "--at", "1")):
        err = one_line(capsys, args[0], str(path), *args[1:])
        assert "cannot hold the analysis band 1–60 Hz" in err and str(path) in err


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (("--length", "-1"), "/telemetry/auger_length_m = -1 m"),
        (("--length", "0"), "/telemetry/auger_length_m = 0 m"),
        (("--length", "3.75", "--depth", "100"), "/telemetry/depth_m = 100 m"),
        (("--length", "1.5", "--sensor-position", "100"), "sensor_position_m = 100 m is beyond"),
    ],
)
def test_import_refuses_an_unphysical_drill_before_writing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, flags: tuple[str, ...], message: str
) -> None:
    t = np.arange(400) / 1000.0
    src = tmp_path / "l.csv"
    src.write_text("time_s,a\n" + "\n".join(f"{x:.3f},0.001" for x in t) + "\n")
    given = dict(zip(flags[::2], flags[1::2], strict=True))
    args = {"--sensor-position": "0.2", "--depth": "0.5", "--length": "1.5", "--rpm": "20"}
    args.update(given)
    out = tmp_path / "o.h5"
    err = one_line(
        capsys, "import", "csv", str(src), "-o", str(out), *[v for kv in args.items() for v in kv]
    )
    assert message in err and str(src) in err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["l.csv"]


def test_import_refuses_a_slow_rate_before_writing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    src = tmp_path / "l.csv"
    src.write_text("time_s,a\n" + "\n".join(f"{i},0.001" for i in range(100)) + "\n")
    err = one_line(
        capsys, "import", "csv", str(src), "-o", str(tmp_path / "o.h5"),
        "--sensor-position", "0.2", "--depth", "0.5", "--length", "1.5", "--rpm", "20",
    )  # fmt: skip
    assert "sample rate = 1 Hz cannot hold the analysis band 1–60 Hz" in err
    assert not (tmp_path / "o.h5").exists()


def test_an_output_in_a_missing_directory_is_named(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(SCENARIO))
    out = tmp_path / "absent" / "o.h5"
    err = one_line(capsys, "simulate", str(scenario), "-o", str(out))
    assert err == f"augerviz simulate: error: {out}: the directory {out.parent} does not exist\n"
    assert "is a directory" in one_line(capsys, "simulate", str(scenario), "-o", str(tmp_path))
