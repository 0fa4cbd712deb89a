"""Written recordings validate, carry truth, and rebuild bit for bit from their seed."""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

from augerviz.recording.reader import Recording
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.simulation import simulate

SHORT = replace(
    LIBRARY["fault_tour"],
    duration_s=30.0,
    episodes=(FaultEpisode("jamming", onset_s=10.0, duration_s=10.0, severity=0.8),),
)


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_recording_validates_and_has_truth(tmp_path: Path) -> None:
    out = simulate(SHORT, tmp_path / "a.h5")
    with Recording.open(out) as rec:
        assert rec.info.n_samples == 30_000
        assert len(rec.telemetry) == 15
        assert rec.truth is not None
        assert rec.truth.at(15.0).condition == "jamming"
        assert rec.truth.at(25.0).condition == "nominal"


def test_rebuild_is_bit_for_bit(tmp_path: Path) -> None:
    a = simulate(SHORT, tmp_path / "a.h5")
    b = simulate(SHORT, tmp_path / "b.h5")
    assert digest(a) == digest(b)
    c = simulate(SHORT, tmp_path / "c.h5", seed=99)
    assert digest(a) != digest(c)


def test_shipped_library_matches_its_seeds(tmp_path: Path) -> None:
    name = "devon2006_jam"
    shipped = Path(__file__).parents[1] / "recordings" / f"{name}.h5"
    rebuilt = simulate(LIBRARY[name], tmp_path / f"{name}.h5")
    assert digest(shipped) == digest(rebuilt)
