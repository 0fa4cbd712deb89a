"""``augerviz simulate`` / ``spectrum``: the JSON contract and any valid file."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from augerviz.cli import main
from augerviz.recording.reader import Telemetry
from augerviz.recording.writer import write_recording
from augerviz.simulation.scenarios import LIBRARY

SPECTRUM_KEYS = {
    "time_s",
    "depth_m",
    "rotation_speed_rpm",
    "harmonics_hz",
    "search_ranges_hz",
    "f1_hz",
    "f2_hz",
    "rules",
}


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def short_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sc = replace(LIBRARY["jpl2007_blind"], duration_s=44.0, episodes=())
    path = tmp_path_factory.mktemp("sim") / "scenario.json"
    path.write_text(sc.to_json())
    out = path.with_name("short.h5")
    assert main(["simulate", str(path), "-o", str(out)]) == 0
    return out


def test_spectrum_json(short_recording: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "spectrum", str(short_recording), "--at", "20", "--json")
    assert code == 0
    rec = json.loads(out)
    assert set(rec) >= SPECTRUM_KEYS
    assert rec["rotation_speed_rpm"] == pytest.approx(20.0, rel=0.3)
    assert rec["harmonics_hz"][0] == pytest.approx(90 * rec["rotation_speed_rpm"] / 60, rel=1e-9)
    (lo1, hi1), _ = rec["search_ranges_hz"]
    assert lo1 <= rec["f1_hz"] <= hi1 or "nearest_harmonic_f1" in rec["rules"]


@pytest.mark.parametrize(
    ("rate", "channels", "rpm"), [(1000.0, 1, 20.0), (10000.0, 2, 0.2), (2500.0, 4, 45.0)]
)
def test_spectrum_on_any_valid_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], rate: float, channels: int, rpm: float
) -> None:
    rng = np.random.default_rng(0)
    n = int(25 * rate)
    t = np.arange(n) / rate
    ldv = rng.normal(0, 1e-5, (n, channels)) + 1e-4 * np.sin(2 * np.pi * 41.0 * t)[:, None]
    tel = Telemetry.constant(
        np.arange(0.0, 25.0, 2.0), depth_m=0.1, auger_length_m=1.0, rotation_speed_rpm=rpm
    )
    path = write_recording(
        tmp_path / "any.h5",
        ldv=ldv,
        sample_rate_hz=rate,
        channel_names=[f"lateral_{i}" for i in range(channels)],
        sensor_position_m=0.3,
        telemetry=tel,
        title="t",
        site="s",
    )
    code, out, _ = run(capsys, "spectrum", str(path), "--at", "12", "--json")
    assert code == 0
    assert set(json.loads(out)) >= SPECTRUM_KEYS


def test_bad_inputs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], short_recording: Path
) -> None:
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    for args in (
        ["spectrum", str(bad), "--at", "1"],
        ["spectrum", str(short_recording), "--at", "1e6"],
        ["simulate", "no_such_scenario", "-o", str(tmp_path / "x.h5")],
        ["info", str(bad)],
    ):
        code, _, err = run(capsys, *args)
        assert code == 2 and len(err.strip().splitlines()) == 1, (args, err)


@pytest.mark.parametrize("method", ["paper", "oma"])
def test_spectrum_method_flag(
    short_recording: Path, capsys: pytest.CaptureFixture[str], method: str
) -> None:
    code, out, _ = run(
        capsys, "spectrum", str(short_recording), "--at", "20", "--json", "--method", method
    )
    assert code == 0
    rec = json.loads(out)
    assert set(rec) >= SPECTRUM_KEYS | {"method", "damping_ratios", "uncertainty_hz"}
    assert rec["method"] == method
    if method == "paper":
        assert rec["damping_ratios"] == [None, None]


def test_method_is_listed_in_help(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("spectrum", "diagnose"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        out, _ = capsys.readouterr()
        assert "--method" in out and "oma" in out and "paper" in out
