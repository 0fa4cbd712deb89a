# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""Model speed: one parameter set, batched sweeps, the exact solver vs finite elements, how
often the root scan loses a mode, and the NumPy fallback of the root scan (an install without a
C compiler) beside the compiled scan.

Run: ``.venv/bin/python benchmarks/bench_models.py [--fallback-only]`` (pins itself to one
core).
"""

from __future__ import annotations

import _pin  # first: pins threads before numpy loads
from _pin import best_of

import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from augerviz.models import numpy_scan
from augerviz.models.roots import DEFAULT_SCAN, ROOT_SCAN_ENV, Scan, scan_roots
from augerviz.models.faults import (
    CONDITIONS,
    Condition,
    DrillState,
    batch_frequencies_hz,
    frequencies_from_alphas,
    natural_frequencies_hz,
    state_batch,
)
from helpers.beam_fixtures import random_beams
from helpers.fe_reference import fe_from_batch


def evaluations_per_set(batch) -> float:  # type: ignore[no-untyped-def]
    """Determinant evaluations per parameter set with the shipped scan settings."""
    return scan_roots(batch, 3).evaluations / batch.size


def sweep_command(n: int, root_scan: str = "compiled") -> None:
    """Time ``augerviz frequencies --batch`` on ``n`` random rows, start-up included."""
    rng = np.random.default_rng(0)
    faults = ["", *CONDITIONS[1:]]
    exe = Path(sys.executable).with_name("augerviz")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sweep.csv"
        with path.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["length", "depth", "fault", "strength"])
            for i in range(n):
                length = rng.uniform(1.0, 4.0)
                fault = faults[i % len(faults)]
                strength = f"{rng.uniform():.3f}" if fault else ""
                w.writerow([f"{length:.3f}", f"{rng.uniform() * length:.3f}", fault, strength])
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            out = subprocess.run(
                [str(exe), "frequencies", "--batch", str(path), "--json"],
                capture_output=True,
                check=True,
                text=True,
                env={**os.environ, ROOT_SCAN_ENV: root_scan},
            ).stdout
            best = min(best, time.perf_counter() - t0)
        assert out.count("\n") == n
    print(
        f"  {root_scan:8s} {n} rows in {best:.2f} s → {n / best:8.0f} rows/s "
        "(process start-up included)"
    )


def fallback_scan(batch, n_modes: int = 3) -> tuple[np.ndarray, int, int]:  # type: ignore[no-untyped-def]
    s = DEFAULT_SCAN
    return numpy_scan.natural_alphas(
        batch,
        n_modes,
        step=s.step,
        max_step=s.max_step,
        band_step=s.band_step,
        alpha_max=s.alpha_max,
        xtol=s.xtol,
    )


def fallback_section() -> None:
    print("\n## The NumPy fallback of the root scan (no C compiler) beside the compiled scan")
    for name, state, cond in (
        ("nominal 1 m, 0.3 m", DrillState(1.0, 0.3), Condition()),
        ("jam 1 m, 0.5 m, s=0.6", DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.8)),
    ):
        batch = state_batch(state, cond)
        t_c = best_of(lambda b=batch: scan_roots(b, 3))
        t_n = best_of(lambda b=batch: fallback_scan(b), repeat=3, number=5)
        print(
            f"  one set, {name:22s} compiled {t_c * 1e3:7.3f} ms   numpy {t_n * 1e3:7.2f} ms "
            f"({t_n / t_c:5.0f}×)"
        )
    for n in (200, 5000):
        batch = random_beams(n, 0, length_m=(1.0, 4.0), kd_n_per_m2=None)
        t0 = time.perf_counter()
        compiled = scan_roots(batch, 3)
        t_c = time.perf_counter() - t0
        t0 = time.perf_counter()
        alphas, evaluations, _ = fallback_scan(batch)
        t_n = time.perf_counter() - t0
        worst = float(np.nanmax(np.abs(alphas / compiled.alphas - 1.0)))
        print(
            f"  {n:5d} sets, all seven: compiled {n / t_c:8.0f} sets/s "
            f"({compiled.evaluations / n:.0f} evaluations per set), numpy {n / t_n:6.0f} sets/s "
            f"({evaluations / n:.0f} per set), {t_n / t_c:.0f}× slower; "
            f"largest root difference {worst:.1e}"
        )
    sweep_command(2000, "compiled")
    sweep_command(2000, "numpy")


def main() -> None:
    print(f"machine: {_pin.machine()}")
    if "--fallback-only" in sys.argv:
        fallback_section()
        return
    print("\n## One parameter set, first three frequencies (natural_frequencies_hz, end to end)")
    cases = [
        ("nominal 1 m, 0.3 m", DrillState(1.0, 0.3), Condition()),
        ("jam 1 m, 0.5 m, s=0.6", DrillState(1.0, 0.5), Condition("jamming", 0.6, 0.8)),
        ("nominal 3.75 m, 2.77 m", DrillState(3.75, 2.77), Condition()),
    ]
    for name, state, cond in cases:
        t = best_of(lambda s=state, c=cond: natural_frequencies_hz(s, c, 3))
        evals = evaluations_per_set(state_batch(state, cond))
        print(f"  {name:26s} {t * 1e3:7.3f} ms   ({evals:.0f} determinant evaluations)")

    print("\n## Batched sweeps (random length 1–4 m, depth, severity, location)")
    n = 20000
    for label, names in (("nominal only", ["nominal"]), ("all seven", list(CONDITIONS))):
        batch = random_beams(n, 0, length_m=(1.0, 4.0), kd_n_per_m2=None, conditions=tuple(names))
        t0 = time.perf_counter()
        batch_frequencies_hz(batch, 3)
        dt = time.perf_counter() - t0
        print(
            f"  {label:14s} {n} sets in {dt:5.2f} s → {n / dt:8.0f} sets/s "
            f"({evaluations_per_set(batch):.0f} evaluations per set)"
        )

    print("\n## The sweep command: augerviz frequencies --batch FILE.csv --json (a subprocess)")
    sweep_command(20000)

    print("\n## Exact solver vs the tests' finite elements at equal accuracy (nominal 2 m, 0.7 m)")
    print("   both on a prepared model: a BeamBatch for the exact solver, an FEBeam for FE")
    state = DrillState(2.0, 0.7)
    batch = state_batch(state, Condition())
    fe = fe_from_batch(batch)
    exact = batch_frequencies_hz(batch, 3)[0]
    t_exact = best_of(lambda: batch_frequencies_hz(batch, 3), number=200)
    t_end = best_of(lambda: natural_frequencies_hz(state), number=200)
    print(f"  exact solver {t_exact * 1e3:.4f} ms (from a DrillState: {t_end * 1e3:.4f} ms)")
    for target in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
        for n_el in (4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384):
            err = np.max(np.abs(fe.frequencies_hz(n_el, 3) / exact - 1))
            if err <= target:
                break
        t_fe = best_of(lambda k=n_el: fe.frequencies_hz(k, 3), repeat=5, number=5)
        print(
            f"  error ≤ {target:.0e}: FE needs {n_el:3d} elements, {t_fe * 1e3:7.2f} ms → exact is "
            f"{t_fe / t_exact:6.1f}× faster ({t_fe / t_end:5.1f}× end to end)"
        )

    print("\n## Lost modes: shipped scan vs a 16× finer one (random sets, all seven, 4 modes)")
    n = 50000
    wide = random_beams(n, seed=7)
    shipped = scan_roots(wide, 4).alphas
    fine = scan_roots(wide, 4, Scan(step=0.01, max_step=0.01, band_step=0.025)).alphas
    lost = int(np.count_nonzero(~np.isclose(shipped, fine, rtol=1e-8).all(axis=1)))
    print(f"  {n} sets (length 0.5–4 m, κD 0.2–3 MN/m²): {lost} differ")

    print("\n## Independent check: 300-element finite elements on 300 of those sets")
    exact = frequencies_from_alphas(wide, shipped)
    worst = 0.0
    for i in range(300):
        fe = fe_from_batch(wide, i).frequencies_hz(300, 4)
        worst = max(worst, float(np.max(np.abs(exact[i] / fe - 1.0))))
    print(f"  largest relative difference in the first four frequencies: {worst:.1e}")
    fallback_section()


if __name__ == "__main__":
    main()
