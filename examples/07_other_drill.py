"""Another drill: a slow test rig from the independent telemetry model, with and without its
drill profile. Nothing about our own drill is assumed: its nominal drilling stays nominal, its
jam is found on the first telemetry sample.

Run: ``python examples/07_other_drill.py``
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from augerviz.diagnostics.pipeline import Pipeline
from augerviz.recording.source import RecordingSource
from augerviz.simulation.scenarios import FaultEpisode
from augerviz.simulation.telemetry_models import DrillModel, write_drill_recording

RIG = DrillModel(
    name="slow test rig",
    rotation_speed_rpm=15.0,
    auger_torque_nm=30.0,
    bit_torque_nm=12.0,
    downhole_force_n=450.0,
    rate_of_penetration_mm_s=0.5,
    period_s=2.3,
    noise_fraction=0.03,
    drift_fraction=0.05,
    drift_period_s=400.0,
)

with tempfile.TemporaryDirectory() as tmp:
    jam = (FaultEpisode("jamming", onset_s=60.0, duration_s=20.0, severity=0.9),)
    path = write_drill_recording(Path(tmp) / "rig.h5", RIG, jam, 100.0, seed=3)
    for label, kwargs in (("with its profile", {}), ("without a profile", {"drill_profile": None})):
        source = RecordingSource(path)
        events = Pipeline.for_source(source, **kwargs).run(source)
        fused = [e for e in events if e.source == "fused"]
        before = [e.condition for e in fused if e.time_s < 60.0]
        first = next(e for e in fused if e.condition == "jamming")
        telemetry = next(e for e in events if e.source == "telemetry")
        print(
            f"{RIG.name}, {label} (profile: {telemetry.profile}): "
            f"{before.count('nominal')} of {len(before)} decisions before the jam nominal; "
            f"jamming at {first.time_s:.1f} s (onset 60 s)"
        )
