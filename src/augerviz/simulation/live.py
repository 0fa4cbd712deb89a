"""The acquisition stand-in: a scenario written as a live recording at wall-clock pace.

The same samples, telemetry and truth as :func:`augerviz.simulation.simulation.simulate` (the
finished file reads exactly alike), appended through
:class:`~augerviz.recording.live.LiveRecordingWriter` in sub-blocks of :data:`PACE_S` of data,
each once its last sample "has been acquired": at ``speed`` × real time.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from augerviz.recording.live import DEFAULT_FLUSH_EVERY_S, LiveRecordingWriter, RecordingHeader
from augerviz.recording.reader import Telemetry, Truth
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.simulation import truth_of
from augerviz.simulation.synthesis import SignalSynthesizer, quantise_float32

__all__ = ["PACE_S", "simulate_live"]

#: Data seconds per append (a DAQ's transfer block): with the writer's 1 s flush interval a
#: killed writer loses at most 1.5 s of acquired data.
PACE_S = 0.5


def simulate_live(
    scenario: Scenario,
    path: str | os.PathLike[str],
    *,
    seed: int | None = None,
    speed: float = 1.0,
    flush_every_s: float = DEFAULT_FLUSH_EVERY_S,
    on_flush: Callable[[float, float], None] | None = None,
    sleep: Callable[[float], None] = time.sleep,
) -> Path:
    """Write ``scenario`` to ``path`` as it would be acquired, ``speed`` × faster than real
    time (``math.inf``: no pacing). ``on_flush(data_end_s, wall_s)`` after each flush point.

    Ctrl-C (KeyboardInterrupt) ends the acquisition: the file is closed cleanly, marked
    complete, and the interrupt propagates."""
    if not (speed > 0.0):
        raise ValueError(f"speed = {speed}: must be > 0")
    synth = SignalSynthesizer(scenario, seed)
    header = RecordingHeader(
        sample_rate_hz=scenario.sample_rate_hz,
        channel_names=tuple(scenario.channel_names),
        sensor_position_m=scenario.sensor_position_m,
        title=scenario.title,
        site=scenario.site,
        gear_teeth=scenario.gear_teeth,
        drill_profile=scenario.drill_profile,
    )
    truth = truth_of(scenario)
    rate = scenario.sample_rate_hz
    n_samples = round(scenario.duration_s * rate)
    pace = max(1, round(PACE_S * rate))
    writer = LiveRecordingWriter(path, header, truth=True, flush_every_s=flush_every_s)
    written = 0
    truth_done = 0
    flushed = 0
    wall0 = time.monotonic()
    with writer:  # an error closes it marked incomplete, keeping what was written
        try:
            for block in synth.blocks():
                samples = quantise_float32(block.samples[: n_samples - written])
                rows: Telemetry | None = Telemetry.from_rows([block.telemetry])
                for lo in range(0, samples.shape[0], pace):
                    part = samples[lo : lo + pace]
                    end_s = (written + part.shape[0]) / rate
                    if math.isfinite(speed):
                        lag = wall0 + end_s / speed - time.monotonic()
                        if lag > 0:
                            sleep(lag)
                    upto = int(np.searchsorted(truth.time_s, end_s))
                    writer.append(part, rows, _truth_rows(truth, truth_done, upto))
                    truth_done = upto
                    rows = None
                    written += part.shape[0]
                    if on_flush is not None and writer.flushed_samples != flushed:
                        flushed = writer.flushed_samples
                        on_flush(flushed / rate, time.time())
            writer.append(truth=_truth_rows(truth, truth_done, len(truth)))
            writer.close()
        except KeyboardInterrupt:
            writer.close()  # the acquisition was stopped, not lost: a clean close
            raise
        if on_flush is not None and writer.flushed_samples != flushed:
            on_flush(writer.flushed_samples / rate, time.time())
    return Path(path)


def _truth_rows(truth: Truth, start: int, stop: int) -> Truth | None:
    if stop <= start:
        return None
    return Truth(
        time_s=truth.time_s[start:stop],
        condition=truth.condition[start:stop],
        severity=truth.severity[start:stop],
        location_m=truth.location_m[start:stop],
    )
