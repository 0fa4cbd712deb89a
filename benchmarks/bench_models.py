# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Model speed: one parameter set, batched sweeps, and the exact solver vs finite elements.

Run: ``.venv/bin/python benchmarks/bench_models.py`` (pins itself to one core).
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from augerviz.faults import (
    CONDITIONS,
    Condition,
    DrillState,
    batch_frequencies_hz,
    beam_batch,
    natural_frequencies_hz,
)
from augerviz.tube import DEFAULT_TUBE
from fe_reference import FEBeam


def best_of(fn, repeat: int = 7, number: int = 20) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def main() -> None:
    print(f"machine: {_pin.machine()}")
    print("\n## One parameter set, first three frequencies")
    cases = [
        ("nominal 1 m, 0.3 m", DrillState(1.0, 0.3), Condition()),
        ("jam 1 m, 0.5 m, s=0.6", DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.8)),
        ("nominal 3.75 m, 2.77 m", DrillState(3.75, 2.77), Condition()),
    ]
    for name, state, cond in cases:
        t = best_of(lambda s=state, c=cond: natural_frequencies_hz(s, c, 3))
        print(f"  {name:26s} {t * 1e3:7.3f} ms")

    print("\n## Batched sweeps (random length 1–4 m, depth, severity, all conditions)")
    rng = np.random.default_rng(0)
    n = 5000
    length = rng.uniform(1.0, 4.0, n)
    depth = rng.uniform(0.0, 1.0, n) * length
    sev = rng.uniform(0.0, 1.0, n)
    for label, names in (("nominal only", ["nominal"]), ("all seven", list(CONDITIONS))):
        cond = rng.choice(names, n)
        batch = beam_batch(length, depth, cond, sev)
        t0 = time.perf_counter()
        batch_frequencies_hz(batch, 3)
        dt = time.perf_counter() - t0
        print(f"  {label:14s} {n} sets in {dt:6.2f} s  → {n / dt:8.0f} sets/s")

    print("\n## Exact solver vs finite elements at equal accuracy (nominal 2 m, 0.7 m)")
    state = DrillState(2.0, 0.7)
    exact = natural_frequencies_hz(state)
    ei, m = DEFAULT_TUBE.flexural_rigidity_nm2, DEFAULT_TUBE.mass_per_length_kg_per_m
    fe = FEBeam(
        2.0,
        ei,
        m,
        zones=[(1.3, 2.0 + 1e-12, state.kd_n_per_m2, 1.0, 0.0)],
        springs=[(0.0, state.ks_n_per_m, state.bs_nm_per_rad)],
    )
    t_exact = best_of(lambda: natural_frequencies_hz(state))
    for target in (1e-3, 1e-4, 1e-5):
        for n_el in (4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128):
            err = np.max(np.abs(fe.frequencies_hz(n_el, 3) / exact - 1))
            if err <= target:
                break
        t_fe = best_of(lambda k=n_el: fe.frequencies_hz(k, 3), repeat=5, number=5)
        print(
            f"  error ≤ {target:.0e}: FE needs {n_el:3d} elements, {t_fe * 1e3:7.2f} ms; "
            f"exact {t_exact * 1e3:.3f} ms → exact is {t_fe / t_exact:5.1f}× faster"
        )


if __name__ == "__main__":
    main()
