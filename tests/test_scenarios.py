"""Scenario definitions: the library is valid, JSON round-trips, bad scenarios are named."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from augerviz.errors import InputError
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode, load_scenario


def test_library_covers_all_six_faults() -> None:
    faults = {e.condition for sc in LIBRARY.values() for e in sc.episodes}
    assert faults == {
        "binding",
        "choking",
        "bit_inclusion",
        "jamming",
        "hard_material",
        "corkscrewing",
    }
    assert {"devon2006_jam", "jpl2007_blind", "devon2008_campaign"} <= set(LIBRARY)
    jam = LIBRARY["devon2006_jam"]
    assert jam.length_at(0) == 3.75 and jam.commanded_rpm_at(10) == 20


def test_json_round_trip(tmp_path: Path) -> None:
    sc = LIBRARY["jpl2007_blind"]
    path = tmp_path / "s.json"
    path.write_text(sc.to_json())
    assert load_scenario(str(path)) == sc


def test_ramp() -> None:
    e = FaultEpisode("choking", onset_s=10, duration_s=20, severity=0.8, ramp_s=10)
    assert e.severity_at(5) == 0 and e.severity_at(15) == pytest.approx(0.4)
    assert e.severity_at(25) == pytest.approx(0.8) and e.severity_at(31) == 0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"episodes": (FaultEpisode("wobble", 1, 2, 0.5),)}, "not one of"),
        (
            {"episodes": (FaultEpisode("jamming", 1, 20, 0.5), FaultEpisode("binding", 5, 2, 0.5))},
            "overlap",
        ),
        ({"duration_s": -1.0}, "duration_s"),
        ({"depth_start_m": 9.0}, "depth_start_m"),
    ],
)
def test_bad_scenarios_are_named(change: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        replace(LIBRARY["devon2006_jam"], **change)


def test_bad_json_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"name": "x", "colour": "red"}))
    with pytest.raises(InputError, match="unknown scenario field"):
        load_scenario(str(path))
    with pytest.raises(InputError, match="neither a scenario name"):
        load_scenario(str(tmp_path / "missing.json"))
