"""Does the condition prior see, between its depth nodes, what the model sees at the depth?

For depths every 13.7 mm from 0.36 m (where the nodes are 5 cm apart) on 2, 3 and 3.75 m
augers, LDV at 0.2 and 0.3 m: the prior's nominal κD × 1 row against
:func:`~augerviz.models.modes.observed_modes` solved at the exact depth. A mismatch is a pair
more than 2 % + 0.5 Hz off in either mode: the two disagree on which modes the laser sees (a
mode crosses the 0.3 threshold between the nodes), not merely on the interpolated frequency.

    .venv/bin/python benchmarks/bench_mode_prior_depth.py
"""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from augerviz.models.faults import Condition, DrillState, state_batch
from augerviz.models.modes import observed_modes
from augerviz.signals.prior import mode_prior

LENGTHS_M = (2.0, 3.0, 3.75)
SENSORS_M = (0.2, 0.3)
STEP_M = 0.0137


def main() -> None:
    cases = [
        (length, float(depth), sensor)
        for length in LENGTHS_M
        for depth in np.arange(0.36, min(0.8 * length, 2.8), STEP_M)
        for sensor in SENSORS_M
    ]
    mismatches = []
    for length, depth, sensor in tqdm(cases, desc="depths", unit="depth"):
        prior = mode_prior(length, depth, sensor)
        nominal = np.flatnonzero(np.array(prior.conditions) == "nominal")
        middle = nominal[nominal.size // 2]  # κD × 1.0
        got = np.array([prior.f1_hz[middle], prior.f2_hz[middle]])
        state = DrillState(length, depth)
        exact = observed_modes(state_batch(state, Condition()), sensor).observed_hz[0, :2]
        if not np.all(np.abs(got - exact) < 0.02 * exact + 0.5):
            mismatches.append((length, depth, sensor, got, exact))
    print(f"{len(mismatches)} of {len(cases)} depths: the prior sees another pair than the model")
    for length, depth, sensor, got, exact in mismatches:
        print(
            f"  {length:.2f} m auger, {depth:.4f} m deep, LDV at {sensor:.2f} m: "
            f"prior ({got[0]:.2f}, {got[1]:.2f}) Hz, model ({exact[0]:.2f}, {exact[1]:.2f}) Hz"
        )


if __name__ == "__main__":
    main()
