"""How a jam moves the first two natural frequencies, and which of them the LDV can see.

Run: ``.venv/bin/python examples/04_jam_sensitivity.py``. A 1 m auger 0.5 m deep, jammed at
three places on its embedded part with strength 0 → 1 (0: no springs, 1: fixed there): one
vectorised call solves the whole sweep, and ``observed_modes`` says which frequencies an LDV
0.2 m below the head would measure (the SHM system's f1, f2).
"""

from __future__ import annotations

import numpy as np

from augerviz.models.faults import batch_frequencies_hz, beam_batch
from augerviz.models.modes import observed_modes


def main() -> None:
    length_m, depth_m, sensor_m = 1.0, 0.5, 0.2
    strengths = np.linspace(0.0, 1.0, 6)
    for location_m in (0.6, 0.8, 1.0):
        batch = beam_batch(length_m, depth_m, "jamming", strengths, location_m)
        model = batch_frequencies_hz(batch, 3)
        seen = observed_modes(batch, sensor_m).frequencies_hz
        print(f"\njam at {location_m:.1f} m from the head (embedded part from 0.5 m)")
        print("  strength   f1 / f2 / f3 of the model (Hz)      f1 / f2 the LDV sees (Hz)")
        for s, f, o in zip(strengths, model, seen, strict=True):
            print(
                f"  {s:8.1f}   {f[0]:7.1f} / {f[1]:7.1f} / {f[2]:7.1f}"
                f"          {o[0]:7.1f} / {o[1]:7.1f}"
            )


if __name__ == "__main__":
    main()
