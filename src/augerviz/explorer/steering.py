"""Steering the synthetic generator from the explorer's sliders, and keeping the session.

Glue, not physics: :class:`SteeredSynthesizer` hands the generator the sliders as a
:class:`~augerviz.simulation.synthesis.Steering` for each block (drill, condition, rpm, LDV spot:
the
block's LDV modes and its telemetry signature follow them). :class:`SessionRecorder` keeps
the streamed blocks and writes them as a recording (LDV, telemetry, and truth rows of what
was imposed).
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from augerviz.errors import InputError
from augerviz.explorer.settings import Settings
from augerviz.recording.reader import Telemetry
from augerviz.recording.writer import RecordingWriter
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.synthesis import (
    BLOCK_S,
    Block,
    SignalSynthesizer,
    Steering,
    quantise_float32,
)

__all__ = [
    "MAX_SAVED_S",
    "SessionRecorder",
    "SteeredSynthesizer",
    "session_scenario",
]

#: The saved recording keeps at most the last this many seconds of the stream.
MAX_SAVED_S = 1800.0
SAMPLE_RATE_HZ = 1000.0
_SESSION_S = 86400.0


def session_scenario(settings: Settings, seed: int | None = None) -> Scenario:
    """The base scenario of a session: 1 kHz, three LDV channels, the sliders' auger, depth,
    κD, LDV spot and rotation speed (commanded), no fault episodes (they come from the
    sliders block by block)."""
    s = settings
    return Scenario(
        name="explorer_session",
        title="Explorer synthetic session",
        site="synthetic (augerviz explorer)",
        duration_s=_SESSION_S,
        auger_length_m=((0.0, s.length_m),),
        depth_start_m=s.depth_m,
        rate_of_penetration_mm_s=0.4,
        rotation_speed_rpm=((0.0, s.rpm),),
        sensor_position_m=min(s.sensor_position_m, s.surface_m),
        sample_rate_hz=SAMPLE_RATE_HZ,
        kd_n_per_m2=s.kd_n_per_m2,
        seed=int(np.random.default_rng(seed).integers(2**31)),
    )


class SteeredSynthesizer:
    """A :class:`~augerviz.simulation.synthesis.SignalSynthesizer` steered by ``settings()`` (the
    session's sliders): pass :meth:`steer` to
    :class:`~augerviz.simulation.synthetic_source.SyntheticSource`.
    ``on_block`` gets every block produced."""

    def __init__(
        self,
        base: Scenario,
        settings: Callable[[], Settings],
        on_block: Callable[[Block], None] | None = None,
    ) -> None:
        self._inner = SignalSynthesizer(base)
        self._settings = settings
        self._on_block = on_block

    @property
    def scenario(self) -> Scenario:
        return self._inner.scenario

    def steer(self) -> Steering:
        """The sliders now, as the generator's steering (read once per block)."""
        s = self._settings()
        return Steering(
            s.drill_state(), s.condition(), s.rpm, min(s.sensor_position_m, s.surface_m)
        )

    def block(self, index: int, steering: Steering | None = None) -> Block:
        block = self._inner.block(index, steering)
        if self._on_block is not None:
            self._on_block(block)
        return block


def _truth_key(block: Block) -> tuple[str, float, float | None]:
    loc = None if math.isnan(block.location_m) else round(block.location_m, 6)
    return block.condition, round(block.severity, 6), loc


class SessionRecorder:
    """The blocks of a synthetic session (the last ``max_s`` seconds), for saving."""

    def __init__(self, scenario: Scenario, max_s: float = MAX_SAVED_S) -> None:
        self.scenario = scenario
        self._blocks: deque[Block] = deque(maxlen=max(1, math.ceil(max_s / BLOCK_S)))
        self._lock = threading.Lock()

    def add(self, block: Block) -> None:
        stored = replace(block, samples=quantise_float32(block.samples))
        with self._lock:
            self._blocks.append(stored)

    @property
    def duration_s(self) -> float:
        with self._lock:
            return len(self._blocks) * BLOCK_S

    def truth_at(self, time_s: float) -> tuple[str, float] | None:
        """What was imposed at ``time_s`` (``None`` outside the kept blocks)."""
        with self._lock:
            for block in reversed(self._blocks):
                if block.start_time_s <= time_s:
                    return block.condition, block.severity
        return None

    def save(self, directory: Path, lock: threading.Lock | None = None) -> Path:
        """Write a recording ``session_YYYYmmdd_HHMMSS.h5`` into ``directory`` (never
        overwriting a file); raises :class:`InputError` if there is nothing to save."""
        with self._lock:
            blocks = list(self._blocks)
        if not blocks:
            raise InputError("nothing streamed yet: no session to save")
        directory.mkdir(parents=True, exist_ok=True)
        with lock or threading.Lock():
            stamp = time.strftime("%Y%m%d_%H%M%S")
            path, n = directory / f"session_{stamp}.h5", 1
            while path.exists():
                n += 1
                path = directory / f"session_{stamp}_{n}.h5"
            self._write(path, blocks, stamp)
        return path

    def _write(self, path: Path, blocks: list[Block], stamp: str) -> None:
        sc = self.scenario
        with RecordingWriter(
            path,
            sample_rate_hz=sc.sample_rate_hz,
            channel_names=sc.channel_names,
            sensor_position_m=sc.sensor_position_m,
            title=f"Explorer synthetic session {stamp}",
            site=sc.site,
            gear_teeth=sc.gear_teeth,
            start_time_s=blocks[0].start_time_s,
        ) as writer:
            for b in blocks:
                writer.append_ldv(b.samples)
            writer.append_telemetry(Telemetry.from_rows(b.telemetry for b in blocks))
            last = None
            for b in blocks:
                if _truth_key(b) != last:
                    last = _truth_key(b)
                    writer.append_truth_row(b.start_time_s, b.condition, b.severity, b.location_m)
