"""What the controls say, in SI (:class:`Settings`: the library's inputs, no physics), and the
model readout that shows it (``f1 = 66.59 Hz (+0.00 Hz, +0.0 %)``)."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, Condition, DrillState
from augerviz.models.tube import PAPER_BS_NM_PER_RAD, PAPER_KD_N_PER_M2, PAPER_KS_N_PER_M

__all__ = [
    "CONDITION_WORDS",
    "READOUT_LINE",
    "Settings",
    "condition_id",
    "format_frequency_line",
    "imposed_text",
    "parse_readout",
    "readout_markdown",
]

#: What the GUI shows for each condition identifier (JSON and the library keep the ids).
CONDITION_WORDS = {c: c.replace("_", " ") for c in CONDITIONS}
_IDS = {words: c for c, words in CONDITION_WORDS.items()}


def condition_id(shown: str) -> str:
    """The identifier of a condition as shown in the GUI (an identifier passes through)."""
    return _IDS.get(shown, shown)


@dataclass(frozen=True)
class Settings:
    """Everything the controls say, in SI (locations in metres from the drill head)."""

    length_m: float = 1.0
    depth_m: float = 0.3
    kd_n_per_m2: float = PAPER_KD_N_PER_M2
    ks_n_per_m: float = PAPER_KS_N_PER_M
    bs_nm_per_rad: float = PAPER_BS_NM_PER_RAD
    rpm: float = 10.0
    condition_name: str = "nominal"
    severity: float = 0.5
    location_m: float = 0.85
    jam_strength: float = 0.0
    jam_location_m: float = 0.85
    shape_mode: int = 1
    amplitude_m: float = 0.03
    speed_hz: float = 0.5
    animate: bool = True
    sensor_position_m: float = 0.2

    @property
    def surface_m(self) -> float:
        return self.length_m - self.depth_m

    def drill_state(self) -> DrillState:
        return DrillState(
            self.length_m, self.depth_m, self.kd_n_per_m2, self.ks_n_per_m, self.bs_nm_per_rad
        )

    def _on_embedded(self, location_m: float) -> float:
        return min(max(location_m, self.surface_m), self.length_m)

    @property
    def fault_location_m(self) -> float | None:
        """``L′`` of the imposed condition (jamming, binding), else ``None``."""
        if self.condition_name == "jamming":
            return self._on_embedded(self.jam_location_m)
        if self.condition_name in LOCATED_CONDITIONS:
            return self._on_embedded(self.location_m)
        return None

    @property
    def fault_severity(self) -> float:
        if self.condition_name == "nominal":
            return 0.0
        return self.jam_strength if self.condition_name == "jamming" else self.severity

    @property
    def imposes_fault(self) -> bool:
        """A fault is imposed (a condition other than nominal, at a strength above 0: a jam
        of strength 0 is a free tube, nominal drilling)."""
        return self.condition_name != "nominal" and self.fault_severity > 0.0

    def condition(self) -> Condition:
        """The imposed condition (library input)."""
        if self.condition_name == "nominal":
            return Condition()
        return Condition(self.condition_name, self.fault_severity, self.fault_location_m)


def imposed_text(settings: Settings) -> str:
    """What the settings impose, in words: ``nominal drilling`` (also for a fault at strength
    0), else e.g. ``jamming, s = 0.40 at L′ = 0.85 m``."""
    s = settings
    if not s.imposes_fault:
        if s.condition_name == "nominal":
            return "nominal drilling"
        return f"nominal drilling ({s.condition_name.replace('_', ' ')} at strength 0)"
    what = f"{s.condition_name.replace('_', ' ')}, s = {s.fault_severity:.2f}"
    if s.fault_location_m is not None:
        what += f" at L′ = {s.fault_location_m:.2f} m"
    return what


#: One readout line, e.g. ``f1 = 66.59 Hz (+0.00 Hz, +0.0 %)``.
READOUT_LINE = re.compile(
    r"f(?P<n>\d) = (?P<f>-?\d+\.\d{2}) Hz \((?P<d>[+-]\d+\.\d{2}) Hz, (?P<p>[+-]\d+\.\d) %\)"
)


def format_frequency_line(n: int, f_hz: float, nominal_hz: float) -> str:
    """``f{n} = 66.59 Hz (+0.00 Hz, +0.0 %)``: frequency and its change from nominal."""
    d = round(f_hz - nominal_hz, 2) + 0.0  # + 0.0: no "-0.00"
    p = round(100.0 * (f_hz - nominal_hz) / nominal_hz, 1) + 0.0 if nominal_hz else 0.0
    return f"f{n} = {f_hz:.2f} Hz ({d:+.2f} Hz, {p:+.1f} %)"


def parse_readout(text: str) -> dict[int, tuple[float, float, float]]:
    """``{n: (f Hz, Δ Hz, Δ %)}`` from readout text (inverse of the formatting)."""
    return {
        int(m["n"]): (float(m["f"]), float(m["d"]), float(m["p"]))
        for m in READOUT_LINE.finditer(text)
    }


def readout_markdown(
    settings: Settings,
    frequencies_hz: ArrayLike,
    nominal_hz: ArrayLike,
    observability: ArrayLike,
    subject: str | None = None,
) -> str:
    """The readout: what it describes (``subject``, e.g. *the nominal model at the
    recording's depth* in Replay, where the diagnosis is elsewhere; else the imposed
    condition), one :func:`format_frequency_line` per mode and the modes' relative amplitude
    at the LDV spot."""
    s = settings
    what = subject if subject is not None else imposed_text(s)
    f, f0 = np.asarray(frequencies_hz, float), np.asarray(nominal_hz, float)
    lines = "\n".join(
        format_frequency_line(n + 1, a, b) for n, (a, b) in enumerate(zip(f, f0, strict=True))
    )
    seen = " · ".join(f"mode {n + 1}: {o:.2f}" for n, o in enumerate(np.asarray(observability)))
    spot = min(s.sensor_position_m, s.surface_m)
    kept = (
        f" (the chosen {s.sensor_position_m:.2f} m is below ground: measured at the free length)"
        if s.sensor_position_m > s.surface_m + 1e-9
        else ""
    )
    return (
        f"**{what}** · L = {s.length_m:.2f} m, depth = {s.depth_m:.2f} m  \n"
        f"Change from nominal drilling at this depth:\n\n```\n{lines}\n```\n\n"
        f"LDV spot {spot:.2f} m from the head{kept}, relative amplitude: {seen}"
    )
