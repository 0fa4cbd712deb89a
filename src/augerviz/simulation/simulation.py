"""Write a scenario's synthetic recording (the I/O around :mod:`augerviz.simulation.synthesis`)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

from augerviz.recording.reader import Telemetry, Truth
from augerviz.recording.writer import RecordingWriter
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.synthesis import SignalSynthesizer, quantise_float32

__all__ = ["simulate", "truth_of"]


def truth_of(scenario: Scenario) -> Truth:
    """Truth rows: nominal from 0, each episode at its onset (its full severity), nominal
    again when it clears."""
    rows: list[tuple[float, str, float, float]] = [(0.0, "nominal", 0.0, math.nan)]
    for e in sorted(scenario.episodes, key=lambda e: e.onset_s):
        loc = math.nan if e.location_m is None else e.location_m
        if rows[-1][0] == e.onset_s:
            rows.pop()
        rows.append((e.onset_s, e.condition, e.severity, loc))
        rows.append((e.onset_s + e.duration_s, "nominal", 0.0, math.nan))
    rows = [r for r in rows if r[0] < scenario.duration_s] or rows[:1]
    return Truth.from_rows(rows)


def simulate(
    scenario: Scenario,
    path: str | os.PathLike[str],
    seed: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Synthesise ``scenario`` block by block into ``path`` (atomic: temp file, rename)."""
    synth = SignalSynthesizer(scenario, seed)
    total = synth.n_blocks()
    with RecordingWriter(
        path,
        sample_rate_hz=scenario.sample_rate_hz,
        channel_names=scenario.channel_names,
        sensor_position_m=scenario.sensor_position_m,
        title=scenario.title,
        site=scenario.site,
        gear_teeth=scenario.gear_teeth,
        drill_profile=scenario.drill_profile,
    ) as writer:
        rows = []
        n_samples = round(scenario.duration_s * scenario.sample_rate_hz)
        written = 0
        for i, block in enumerate(synth.blocks()):
            take = min(block.samples.shape[0], n_samples - written)
            writer.append_ldv(quantise_float32(block.samples[:take]))
            written += take
            rows.append(block.telemetry)
            if progress is not None:
                progress(i + 1, total)
        writer.append_telemetry(Telemetry.from_rows(rows))
        writer.append_truth(truth_of(scenario))
    return Path(path)
