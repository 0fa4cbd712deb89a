"""A live synthetic stream as a pipeline source: the generator's blocks as chunks.

:class:`SyntheticSource` is a :class:`~augerviz.recording.source.Source` over a block
generator (:class:`~augerviz.simulation.synthesis.SignalSynthesizer`, or anything with its
``scenario`` and ``block``, such as the explorer's steered generator), optionally steered by a
callback returning a :class:`~augerviz.simulation.synthesis.Steering` (the explorer's sliders)
for each block.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import fields
from typing import Protocol

import numpy as np

from augerviz.recording.source import Chunk
from augerviz.recording.telemetry import TelemetrySample
from augerviz.simulation.scenarios import Scenario
from augerviz.simulation.synthesis import Block, Steering

__all__ = ["LIVE_BLOCKS_KEPT", "BlockGenerator", "SyntheticSource"]

#: Blocks a live synthetic stream keeps (its truth and model frequencies, ~48 kB each).
LIVE_BLOCKS_KEPT = 64
_TELEMETRY_FIELDS = tuple(f.name for f in fields(TelemetrySample))


class BlockGenerator(Protocol):
    """What the stream draws its blocks from (the scenario, block by block in order)."""

    @property
    def scenario(self) -> Scenario: ...

    def block(self, index: int, steering: Steering | None = None) -> Block: ...


class SyntheticSource:
    """A live synthetic stream: the generator's blocks, optionally steered by a callback
    returning a :class:`~augerviz.simulation.synthesis.Steering` (the explorer's sliders) for
    each block."""

    def __init__(
        self,
        synthesizer: BlockGenerator,
        steer: Callable[[], Steering | None] | None = None,
        n_blocks: int | None = None,
        keep_blocks: int | None = None,
    ):
        sc = synthesizer.scenario
        self.synthesizer = synthesizer
        self.steer = steer
        self.n_blocks = n_blocks
        self.sample_rate_hz = sc.sample_rate_hz
        self.channel_names = tuple(sc.channel_names)
        self.sensor_position_m = sc.sensor_position_m
        self.gear_teeth = sc.gear_teeth
        #: The drill the scenario simulates (the pipeline takes its limits from it).
        self.drill_profile = sc.drill_profile
        # A finite stream keeps all its blocks; a live one (hours) only the latest.
        if keep_blocks is None and n_blocks is None:
            keep_blocks = LIVE_BLOCKS_KEPT
        self.blocks: deque[Block] = deque(maxlen=keep_blocks)

    def chunks(self) -> Iterator[Chunk]:
        i = 0
        while self.n_blocks is None or i < self.n_blocks:
            block = self.synthesizer.block(i, self.steer() if self.steer else None)
            self.blocks.append(block)
            row = TelemetrySample(*(getattr(block.telemetry, f) for f in _TELEMETRY_FIELDS))
            yield Chunk(block.start_time_s, np.asarray(block.samples, np.float64), (row,))
            i += 1
