"""Measures of the work a call does, for tests that guard against runaway work: what it
allocates (tracemalloc, numpy's buffers included) and how many notch sections the gear-mesh
filter designs and runs. Counts, not wall-clock time: they hold on a loaded machine."""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import pytest

from augerviz.signals import harmonics


def peak_allocation_bytes(call: Callable[[], Any]) -> tuple[Any, int]:
    """``call()``'s result and the most memory it held allocated at once, in bytes."""
    already = tracemalloc.is_tracing()
    if not already:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        result = call()
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        if not already:
            tracemalloc.stop()
    return result, peak


@dataclass
class NotchWork:
    """Notches designed and second-order sections run over the samples (× samples filtered)."""

    designed: int = 0
    section_samples: int = 0
    passes: list[tuple[int, int]] = field(default_factory=list)


@contextmanager
def notch_work(monkeypatch: pytest.MonkeyPatch) -> Iterator[NotchWork]:
    """Count the gear-mesh filter's work inside the block."""
    work = NotchWork()
    design, run = harmonics.notch_sos, harmonics.zero_phase_filter

    def counted_design(*args: Any, **kwargs: Any) -> Any:
        work.designed += 1
        return design(*args, **kwargs)

    def counted_run(sos: Any, x: Any, *args: Any, **kwargs: Any) -> Any:
        work.passes.append((int(sos.shape[0]), int(x.shape[0])))
        work.section_samples += int(sos.shape[0]) * int(x.shape[0])
        return run(sos, x, *args, **kwargs)

    monkeypatch.setattr(harmonics, "notch_sos", counted_design)
    monkeypatch.setattr(harmonics, "zero_phase_filter", counted_run)
    yield work
