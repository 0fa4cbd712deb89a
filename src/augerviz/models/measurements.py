"""The paper's measured data: Table 1 and the stationary modal test (Sec. III.B)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["STATIONARY_MODES_HZ", "TABLE1", "Table1Row"]

#: First two natural frequencies of the stationary 1 m auger (impulse hammer, Sec. III.B).
STATIONARY_MODES_HZ: tuple[float, float] = (9.0, 95.0)


@dataclass(frozen=True)
class Table1Row:
    """One row of Table 1 (limestone column drilling tests)."""

    length_m: float
    depth_m: float
    mode1_hz: float
    mode2_hz: float

    @property
    def embedded_fraction(self) -> float:
        return self.depth_m / self.length_m


TABLE1: tuple[Table1Row, ...] = (
    Table1Row(1.0, 0.0, 9.0, 95.0),
    Table1Row(1.0, 0.1, 41.0, 111.0),
    Table1Row(1.0, 0.2, 58.0, 119.0),
    Table1Row(1.0, 0.3, 71.0, 131.0),
    Table1Row(2.0, 0.3, 17.0, 60.0),
    Table1Row(2.0, 0.4, 20.0, 61.0),
    Table1Row(2.0, 0.5, 23.0, 62.0),
    Table1Row(2.0, 0.6, 36.0, 81.0),
    Table1Row(2.0, 0.7, 42.0, 94.0),
)
