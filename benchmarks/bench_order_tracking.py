# ruff: noqa: I001  (the thread pin must be imported before numpy)
"""How much of a wandering gearbox the order tracking leaves, on mesh-only windows.

Run: ``.venv/bin/python benchmarks/bench_order_tracking.py [N] [--seed S]`` (default 60
windows, seed 1; pins itself to one core and one BLAS thread).

Each window is 20 s of the independent spectral model's gearbox alone
(:class:`~augerviz.simulation.spectral_models.WanderingMesh`: 40 harmonics, a speed wandering
as a sinusoid of 4–12 s period plus a random walk in 0.1 s steps, ±0.2–0.5 rpm, shaft-rate
amplitude modulation) plus white noise, at 1–10 kHz and 0.5–60 rpm (log-uniform), with the
telemetry's speed once a second (0.05 rpm reading noise). It goes the identification's way:
decimated for a modal band with a top of 150–400 Hz, then
:func:`~augerviz.signals.order_tracking.subtract_orders` from the held and the interpolated
telemetry speed. The figure is the residual's power in the band (5 Hz to the top, Welch, 4 s
segments, the first and last second left out) over the noise's own: 0 dB is a perfect
subtraction; what is left above it is harmonic residue that the peak picker sees as peaks.
With ``--stick-slip`` the same windows' speed also sticks and slips
(:class:`~augerviz.simulation.fault_rotation.FaultRotation`, a binding at severity 0.8: a few
per cent lower, one catch per turn recovering in 1–2 s). Printed: median, mean, 75th and
90th percentile over the windows, the worst windows with their rpm, and the CPU of
``subtract_orders`` per window.
"""

from __future__ import annotations

import _pin

import argparse
import math
import time

import numpy as np
import scipy.signal

from augerviz.signals.order_tracking import subtract_orders
from augerviz.signals.rotation import rpm_per_sample
from augerviz.signals.spectrum import decimate_for_band, design_grid_hz
from augerviz.simulation.fault_rotation import FaultRotation
from augerviz.simulation.spectral_models import WanderingMesh

GEAR_TEETH = 90


def in_band_excess_db(residual: np.ndarray, noise: np.ndarray, rate: float, top: float) -> float:
    """The residual's power from 5 Hz to ``top`` over the noise's, in dB."""
    segment = int(4 * rate)
    f, p = scipy.signal.welch(residual, rate, nperseg=segment)
    _, q = scipy.signal.welch(noise, rate, nperseg=segment)
    band = (f > 5.0) & (f < top)
    return 10.0 * math.log10(float(p[band].sum() / q[band].sum()))


def one_window(
    rng: np.random.Generator, stick_slip: bool = False
) -> tuple[float, float, float, float]:
    """``(excess dB, rpm, sample rate, CPU s)`` of one drawn window (module doc)."""
    rate = float(rng.choice([1000.0, 2000.0, 2500.0, 5000.0, 10000.0]))
    rpm0 = float(np.exp(rng.uniform(math.log(0.5), math.log(60.0))))
    wander = float(rng.uniform(0.2, 0.5))
    n = round(20 * rate)
    t = np.arange(n) / rate
    mesh = WanderingMesh(rng, 1, GEAR_TEETH)
    rpm = mesh.rpm(t, rpm0, wander)
    if stick_slip:  # a spawned stream: the window's other draws stay the seed's
        rotation = FaultRotation(rng.spawn(1)[0])
        rotation.settle("binding", 0.8)
        rpm = rotation.speed_rpm(t, rpm, "binding", 0.8)
    x = mesh.signal(rpm, rate, 3.0 * float(rng.uniform(0.3, 1.0)))
    noise = float(rng.uniform(0.02, 0.1)) * rng.standard_normal(x.shape)
    rows = np.arange(-2.0, 22.0, 1.0)
    row_rpm = np.maximum(np.interp(rows, t, rpm) + rng.normal(0.0, 0.05, rows.size), 0.0)
    top = float(rng.uniform(150.0, 400.0))
    xd, rate_d, q = decimate_for_band(x + noise, rate, design_grid_hz(top))
    nd, _, _ = decimate_for_band(noise, rate, design_grid_hz(top))
    m = xd.shape[0]
    held = rpm_per_sample(rows, row_rpm, 0.0, n, rate)[::q][:m]
    between = rpm_per_sample(rows, row_rpm, 0.0, n, rate, interpolate=True)[::q][:m]
    t0 = time.process_time()
    track = subtract_orders(xd, rate_d, held, GEAR_TEETH, 1.1 * top, alternative_rpm=between)
    cpu = time.process_time() - t0
    inner = slice(round(rate_d), -round(rate_d))
    excess = in_band_excess_db(track.samples[inner, 0], nd[inner, 0], rate_d, top)
    return excess, rpm0, rate, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description="order-tracking residual, mesh-only windows")
    parser.add_argument("windows", nargs="?", type=int, default=60)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--stick-slip",
        action="store_true",
        help="the speed also sticks and slips (a binding at severity 0.8, fault_rotation)",
    )
    args = parser.parse_args()
    print(f"machine: {_pin.machine()}, seed {args.seed}, {args.windows} windows")
    rng = np.random.default_rng(args.seed)
    rows = [one_window(rng, args.stick_slip) for _ in range(args.windows)]
    db = np.array([r[0] for r in rows])
    cpu = np.mean([r[3] for r in rows])
    print(
        f"in-band residual over the noise: median {np.median(db):.1f} dB, mean {db.mean():.1f} dB,"
        f" 75th percentile {np.percentile(db, 75):.1f} dB, 90th {np.percentile(db, 90):.1f} dB;"
        f" subtract_orders CPU {cpu * 1e3:.1f} ms per window"
    )
    print("worst windows (dB, rpm, sample rate):")
    for excess, rpm0, rate, _ in sorted(rows, reverse=True)[:5]:
        print(f"  {excess:5.1f} dB  {rpm0:6.2f} rpm  {rate:7.0f} Hz")


if __name__ == "__main__":
    main()
