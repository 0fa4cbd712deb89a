"""Geometry and material of the drill auger tube (paper, Table 2) and the calibrated constants.

Everything is SI. The paper's table gives centimetres; conversion happens here, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "DEFAULT_TUBE",
    "PAPER_BS_NM_PER_RAD",
    "PAPER_KD_N_PER_M2",
    "PAPER_KS_N_PER_M",
    "AugerTube",
]

#: Paper values fitted to the stationary 9 Hz / 95 Hz modes (Sec. III.C, Eq. 5).
PAPER_KS_N_PER_M: float = 712e3
PAPER_BS_NM_PER_RAD: float = 4706.0
#: Paper's mean Winkler foundation modulus fitted to Table 1 (Sec. III.C).
PAPER_KD_N_PER_M2: float = 1333e3


@dataclass(frozen=True)
class AugerTube:
    """The auger tube cross-section and material (Table 2).

    The flexural stiffness uses the hollow tube alone, ``I = π/64 (d_o⁴ − d_i⁴)``: the paper
    states (Sec. III.C) that a constant section with ``I = I_xx`` represents the fluted tube,
    and with this ``I`` the base model reproduces its 9 / 95 Hz stationary modes.
    """

    inner_diameter_m: float = 3.175e-2
    outer_diameter_m: float = 3.708e-2
    flange_length_m: float = 0.508e-2
    flange_height_m: float = 0.762e-2
    mass_per_length_kg_per_m: float = 3.856
    youngs_modulus_pa: float = 197e9

    @property
    def second_moment_m4(self) -> float:
        """Area moment of inertia of the hollow tube, ``π/64 (d_o⁴ − d_i⁴)``."""
        return math.pi / 64.0 * (self.outer_diameter_m**4 - self.inner_diameter_m**4)

    @property
    def flexural_rigidity_nm2(self) -> float:
        """``EI`` in N·m²."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def bore_diameter_m(self) -> float:
        """Diameter swept by the flute tips, the bore hole the auger cuts."""
        return self.outer_diameter_m + 2.0 * self.flange_height_m


DEFAULT_TUBE = AugerTube()
