"""A fused decision that holds: hysteresis over the per-sample decisions.

A fault persists, and so does nominal drilling. Binding and bit inclusion show their
signature in catches, and a telemetry sample may fall between two catches: a per-sample
decision then blinks between the fault and nominal. :class:`DecisionHold` keeps a decided
fault through such gaps and clears it only when no sample has shown a fault for
``clear_after_s`` (nominal evidence that has lasted long enough); it takes a fault up at once
when the evidence is strong or the fault is immediate (jamming, corkscrewing), else once it
is seen on ``confirm_samples`` of the last ``confirm_window`` samples, so a lone noisy sample
is not held for seconds as an alarm. A fault with a sustained signature (:data:`SUSTAINED`: a
stopped auger, a pull on it, a harder formation's specific energy) has no gaps to bridge and
clears after ``sustained_clear_after_s``. It reports how long the present decision has held.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from augerviz.errors import InputError

__all__ = ["DecisionHold", "HoldSettings"]

#: Faults decided on their first sample whatever their probability.
IMMEDIATE = ("jamming", "corkscrewing")
#: Faults whose telemetry signature lasts as long as the fault (no catches between samples).
SUSTAINED = ("jamming", "corkscrewing", "hard_material")


@dataclass(frozen=True)
class HoldSettings:
    """How the held decision takes up and clears a fault."""

    #: A held fault clears once no sample has shown a fault for this long (s). With samples
    #: every 2 s, three nominal samples in a row keep it, a fourth clears it: within 10 s of
    #: the fault's end at telemetry periods up to 5 s.
    clear_after_s: float = 8.0
    #: … and a fault with a sustained signature (:data:`SUSTAINED`) after this long.
    sustained_clear_after_s: float = 4.0
    #: A per-sample fault at least this probable is taken up at once.
    strong_probability: float = 0.75
    #: Otherwise it must be seen on this many of the last ``confirm_window`` samples.
    confirm_samples: int = 2
    confirm_window: int = 3

    def __post_init__(self) -> None:
        for name in ("clear_after_s", "sustained_clear_after_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} = {value}: must be ≥ 0")
        if not 1 <= self.confirm_samples <= self.confirm_window:
            raise InputError("confirm_samples must be between 1 and confirm_window")


class DecisionHold:
    """Feed per-sample decisions in time order; get the held decision and its age."""

    def __init__(self, settings: HoldSettings | None = None) -> None:
        self.settings = settings or HoldSettings()
        self.condition = "nominal"
        self.since_s: float | None = None
        self._last_fault_s = -math.inf
        self._raw: deque[str] = deque(maxlen=self.settings.confirm_window)

    def reset(self) -> None:
        self.__init__(self.settings)  # type: ignore[misc]

    def _takes_up(self, raw: str, probability: float) -> bool:
        s = self.settings
        if raw in IMMEDIATE or probability >= s.strong_probability:
            return True
        return sum(r == raw for r in self._raw) >= s.confirm_samples

    def _clear_after_s(self) -> float:
        s = self.settings
        return s.sustained_clear_after_s if self.condition in SUSTAINED else s.clear_after_s

    def update(self, time_s: float, raw: str, probability: float) -> tuple[str, float]:
        """The held decision after the per-sample decision ``raw`` (its fault's
        ``probability``) at ``time_s``, and how long it has held (s)."""
        self._raw.append(raw)
        if self.since_s is None:
            self.since_s = time_s
        if raw != "nominal":
            self._last_fault_s = time_s
            if raw != self.condition and self._takes_up(raw, probability):
                self.condition, self.since_s = raw, time_s
        elif self.condition != "nominal" and time_s - self._last_fault_s >= self._clear_after_s():
            self.condition, self.since_s = "nominal", time_s
        return self.condition, time_s - self.since_s
