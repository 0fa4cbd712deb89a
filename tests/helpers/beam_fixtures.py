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


#: Beams where a scan lost modes: two roots inside one step, next to the foundation resonance
#: μα⁴ = D (nominal, choking) or split by a jam or a binding contact. The first five defeated
#: the first version's uniform 0.08 grid; the last two a resonance band coarsened for short
#: embedded parts (tried and reverted). (fault, L, depth, severity, location, κD)
HARD_CASES = [
    ("nominal", 3.96, 3.69, 0.0, None, 1333e3),
    ("choking", 3.59, 2.74, 0.5, None, 1333e3),
    ("binding", 2.97, 2.01, 0.49, 1.65, 1333e3),
    ("jamming", 1.51, 0.87, 0.99, 0.89, 1333e3),
    ("jamming", 2.45, 1.43, 0.57, 1.87, 1333e3),
    ("jamming", 2.68, 1.09, 0.4, 1.68, 1246e3),
    ("jamming", 2.2, 1.03, 0.54, 1.41, 2446e3),
]
