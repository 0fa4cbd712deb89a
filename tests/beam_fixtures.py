"""Random beams shared by the tests and the benchmarks (tests only)."""

from __future__ import annotations

import numpy as np

from augerviz.models.beam import BeamBatch
from augerviz.models.faults import CONDITIONS, beam_batch


def random_beams(
    n: int,
    seed: int,
    *,
    length_m: tuple[float, float] = (0.5, 4.0),
    kd_n_per_m2: tuple[float, float] | None = (0.2e6, 3e6),
    conditions: tuple[str, ...] = CONDITIONS,
) -> BeamBatch:
    """``n`` beams: uniform length, depth, condition, severity, location on the embedded part
    and (unless ``kd_n_per_m2`` is None, then the paper's) foundation modulus."""
    rng = np.random.default_rng(seed)
    length = rng.uniform(*length_m, n)
    depth = rng.uniform(0.0, 1.0, n) * length
    names = rng.choice(list(conditions), n)
    severity = rng.uniform(0.0, 1.0, n)
    location = length - rng.uniform(0.0, 1.0, n) * depth
    extra = {} if kd_n_per_m2 is None else {"kd_n_per_m2": rng.uniform(*kd_n_per_m2, n)}
    return beam_batch(length, depth, names, severity, location, **extra)
