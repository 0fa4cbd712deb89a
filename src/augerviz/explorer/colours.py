"""Fault probabilities → colours along the auger tube (pure numpy, no viser).

Each condition has a hue and a *profile* along the tube, the part of the auger where the
fault acts (paper Sec. III.C, as modelled in :mod:`augerviz.models.faults`):

- jamming, binding: around the fault location ``L′`` (a Gaussian a few cm wide);
- bit inclusion, hard material: at the bit, fading over the last few cm;
- choking: the whole embedded length (cuttings packed in the embedded flutes);
- corkscrewing: along the flutes, full on the embedded part, fainter above ground
  (the tension runs from the head to the bit);
- nominal: nowhere (the tube stays neutral grey).

A segment's colour blends grey towards the probability-weighted hue of the faults acting
there, by the probability that any of them does (``1 − ∏(1 − p_c · profile_c)``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS

__all__ = [
    "FAULT_COLOURS",
    "NEUTRAL_GREY",
    "fault_profile",
    "imposed_probabilities",
    "legend_markdown",
    "segment_colours",
]

RGB = tuple[int, int, int]

NEUTRAL_GREY: RGB = (170, 172, 178)
FAULT_COLOURS: dict[str, RGB] = {
    "nominal": NEUTRAL_GREY,
    "binding": (230, 140, 20),
    "choking": (140, 80, 40),
    "bit_inclusion": (200, 30, 160),
    "jamming": (220, 30, 30),
    "hard_material": (120, 60, 220),
    "corkscrewing": (20, 150, 200),
}
_WHERE = {
    "nominal": "nowhere (neutral grey)",
    "binding": "around L′",
    "choking": "embedded flutes",
    "bit_inclusion": "at the bit",
    "jamming": "around L′",
    "hard_material": "at the bit",
    "corkscrewing": "along the flutes",
}


def _width(length_m: float) -> float:
    return max(0.03, 0.05 * length_m)


def fault_profile(
    name: str,
    z_m: ArrayLike,
    *,
    length_m: float,
    depth_m: float,
    location_m: float | None = None,
) -> NDArray[np.float64]:
    """Where condition ``name`` acts, ``0…1`` at model coordinates ``z_m`` (m from the head).

    ``location_m`` is ``L′`` for jamming and binding (default mid-embedded, as the models).
    """
    if name not in CONDITIONS:
        raise InputError(f"fault {name!r} is unknown; choose one of {', '.join(CONDITIONS)}")
    z = np.asarray(z_m, dtype=float)
    surface = length_m - depth_m
    w = _width(length_m)
    embedded = 1.0 / (1.0 + np.exp(-(z - surface) / 0.005))  # smooth step at the surface
    if depth_m <= 0:
        embedded = np.zeros_like(z)
    if name in ("jamming", "binding"):
        loc = length_m - 0.5 * depth_m if location_m is None else float(location_m)
        around: NDArray[np.float64] = np.exp(-0.5 * ((z - loc) / w) ** 2)
        return around
    if name in ("bit_inclusion", "hard_material"):
        at_bit: NDArray[np.float64] = np.exp(-np.clip(length_m - z, 0.0, None) / w)
        return at_bit
    if name == "choking":
        along: NDArray[np.float64] = embedded
        return along
    if name == "corkscrewing":
        spread: NDArray[np.float64] = 0.35 + 0.65 * embedded
        return spread
    return np.zeros_like(z)


def _checked(probabilities: Mapping[str, float]) -> dict[str, float]:
    out = {}
    for name, p in probabilities.items():
        if name not in CONDITIONS:
            raise InputError(f"fault {name!r} is unknown; choose one of {', '.join(CONDITIONS)}")
        value = float(p)
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise InputError(f"probability of {name} = {p}: must be between 0 and 1")
        out[name] = value
    return out


def segment_colours(
    z_m: ArrayLike,
    probabilities: Mapping[str, float],
    *,
    length_m: float,
    depth_m: float,
    location_m: float | None = None,
) -> NDArray[np.uint8]:
    """RGB ``(N, 3)`` uint8 colours of tube segments centred at ``z_m`` (m from the head)
    for condition probabilities (names of :data:`~augerviz.models.faults.CONDITIONS`, each in
    ``[0, 1]``; missing names count as 0)."""
    probs = _checked(probabilities)
    z = np.atleast_1d(np.asarray(z_m, dtype=float))
    grey = np.asarray(NEUTRAL_GREY, float)
    weighted = np.zeros((z.size, 3))
    weight_sum = np.zeros(z.size)
    clear = np.ones(z.size)
    for name, p in probs.items():
        if name == "nominal" or p == 0.0:
            continue
        w = p * fault_profile(name, z, length_m=length_m, depth_m=depth_m, location_m=location_m)
        weighted += w[:, None] * np.asarray(FAULT_COLOURS[name], float)
        weight_sum += w
        clear *= 1.0 - w
    hue = np.where(weight_sum[:, None] > 0, weighted / np.maximum(weight_sum, 1e-12)[:, None], grey)
    amount = (1.0 - clear)[:, None]
    rgb: NDArray[np.uint8] = np.clip(np.rint(grey + amount * (hue - grey)), 0, 255).astype(np.uint8)
    return rgb


def imposed_probabilities(name: str, severity: float) -> dict[str, float]:
    """The colouring of an imposed condition in Explore mode: the fault at its severity
    (nominal, or severity 0, leaves the tube grey). Not a diagnosis."""
    if name not in CONDITIONS:
        raise InputError(f"fault {name!r} is unknown; choose one of {', '.join(CONDITIONS)}")
    if name == "nominal":
        return {"nominal": 1.0}
    s = float(np.clip(severity, 0.0, 1.0))
    return {name: s, "nominal": 1.0 - s}


def legend_markdown() -> str:
    """A markdown legend of the fault colours and where each acts."""
    rows = [
        f'<span style="color:rgb{FAULT_COLOURS[name]}">■</span> {name.replace("_", " ")}: '
        f"{_WHERE[name]}"
        for name in CONDITIONS
    ]
    return "  \n".join(rows)
