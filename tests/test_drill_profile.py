"""The drill profile: optional metadata of the v1 format, validated on read; import sets it,
info shows it, a file without it stays valid."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.cli import main
from augerviz.errors import InputError
from augerviz.recording.drill_profile import PROFILE_UNITS, DrillProfile, load_profile
from augerviz.recording.reader import Recording, Telemetry
from augerviz.recording.writer import write_recording
from augerviz.simulation.scenarios import SYNTHETIC_DRILL, scenario_from_mapping

RIG = DrillProfile(
    name="slow test rig",
    rated_auger_torque_nm=45.0,
    rated_bit_torque_nm=18.0,
    max_downhole_force_n=700.0,
    power_budget_w=120.0,
    top_speed_rpm=25.0,
    min_speed_rpm=3.0,
    bit_diameter_m=0.05,
)


def write(path: Path, profile: DrillProfile | None) -> Path:
    telemetry = Telemetry(
        time_s=np.array([0.0, 1.0]),
        depth_m=np.array([0.2, 0.3]),
        auger_length_m=np.full(2, 2.0),
        rotation_speed_rpm=np.full(2, 15.0),
        auger_torque_Nm=np.full(2, 30.0),
        bit_torque_Nm=np.full(2, 12.0),
        downhole_force_N=np.full(2, 450.0),
        rate_of_penetration_mm_s=np.full(2, 0.5),
    )
    return write_recording(
        path,
        ldv=np.zeros((2000, 1)),
        sample_rate_hz=1000.0,
        channel_names=["lateral_x"],
        sensor_position_m=0.3,
        telemetry=telemetry,
        title="rig",
        site="lab",
        drill_profile=profile,
    )


def test_round_trip_and_absent(tmp_path: Path) -> None:
    with Recording.open(write(tmp_path / "a.h5", RIG)) as rec:
        assert rec.info.drill_profile == RIG
    with Recording.open(write(tmp_path / "b.h5", None)) as rec:
        assert rec.info.drill_profile is None
    partial = DrillProfile("only a name and a torque", rated_auger_torque_nm=9.0)
    with Recording.open(write(tmp_path / "c.h5", partial)) as rec:
        assert rec.info.drill_profile == partial
        assert rec.info.drill_profile.known() == {"rated_auger_torque_nm": 9.0}


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("rated_auger_torque_nm", -1.0),
        ("max_downhole_force_n", math.nan),
        ("power_budget_w", 0.0),
        ("bit_diameter_m", 3.0),
        ("min_speed_rpm", 30.0),  # above the top speed
        ("top_speed_rpm", "fast"),
        ("name", ""),
    ],
)
def test_a_bad_stored_profile_is_one_line(tmp_path: Path, key: str, value: object) -> None:
    path = write(tmp_path / "a.h5", RIG)
    with h5py.File(path, "a") as f:
        f["drill_profile"].attrs[key] = value
    with pytest.raises(InputError) as err:
        Recording.open(path)
    message = str(err.value)
    assert message.startswith(f"{path}: /drill_profile") and key in message
    assert "\n" not in message


def test_a_profile_without_name_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path / "a.h5", RIG)
    with h5py.File(path, "a") as f:
        del f["drill_profile"].attrs["name"]
    with pytest.raises(InputError, match="missing attribute 'name'"):
        Recording.open(path)


@settings(max_examples=60, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(sorted(PROFILE_UNITS)),
        st.one_of(st.floats(allow_nan=True), st.integers(-5, 5), st.text(max_size=3)),
    )
)
def test_from_mapping_accepts_or_says_one_line(values: dict[str, object]) -> None:
    try:
        profile = DrillProfile.from_mapping({"name": "x", **values})
    except InputError as exc:
        assert "\n" not in str(exc)
    else:
        for key, value in profile.known().items():
            assert math.isfinite(value) and value >= 0, key


def test_profile_file(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_text(json.dumps(RIG.to_dict()))
    assert load_profile(path) == RIG
    path.write_text(json.dumps({"name": "x", "rated_torque": 3}))
    with pytest.raises(InputError, match="unknown key"):
        load_profile(path)
    path.write_text("{")
    with pytest.raises(InputError, match=f"^{path}: "):
        load_profile(path)


def test_scenarios_carry_our_drill_and_read_one_from_json() -> None:
    from augerviz.simulation.scenarios import LIBRARY

    assert all(s.drill_profile == SYNTHETIC_DRILL for s in LIBRARY.values())
    data = json.loads(LIBRARY["devon2006_jam"].to_json())
    data["drill_profile"] = RIG.to_dict()
    assert scenario_from_mapping(data, "x.json").drill_profile == RIG
    data["drill_profile"] = None
    assert scenario_from_mapping(data, "x.json").drill_profile is None


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_import_sets_the_profile_and_info_shows_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    src = tmp_path / "ldv.csv"
    rows = [f"{i / 500:.4f},{np.sin(i / 10):.6e}" for i in range(250)]
    src.write_text("time_s,lateral_x\n" + "\n".join(rows) + "\n")
    profile = tmp_path / "rig.json"
    profile.write_text(json.dumps(RIG.to_dict()))
    base = ["import", "csv", str(src), "--sensor-position", "0.4", "--depth", "0.5"]
    base += ["--length", "2", "--rpm", "15"]
    out_h5 = tmp_path / "a.h5"
    code, _, err = run(
        capsys, *base, "-o", str(out_h5), "--drill", str(profile), "--rated-auger-torque", "50"
    )
    assert code == 0, err
    code, out, _ = run(capsys, "info", str(out_h5), "--json")
    stored = json.loads(out)["drill_profile"]
    assert stored == {**RIG.to_dict(), "rated_auger_torque_nm": 50.0}
    code, out, _ = run(capsys, "info", str(out_h5))
    assert "drill profile    slow test rig" in out and "50 N·m" in out
    flags_h5 = tmp_path / "b.h5"
    code, _, err = run(
        capsys, *base, "-o", str(flags_h5), "--drill-name", "light", "--power-budget", "40"
    )
    assert code == 0, err
    with Recording.open(flags_h5) as rec:
        assert rec.info.drill_profile == DrillProfile("light", power_budget_w=40.0)
    none_h5 = tmp_path / "c.h5"
    assert run(capsys, *base, "-o", str(none_h5))[0] == 0
    code, out, _ = run(capsys, "info", str(none_h5))
    assert "drill profile    none" in out
    code, out, err = run(capsys, *base, "-o", str(tmp_path / "d.h5"), "--top-speed", "30")
    assert code == 2 and "needs a name" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "d.h5").exists()
