"""The array and name types every stage shares.

Arrays are typed by their element type (``FloatArray`` is an array of float64 of any shape; a
shape the code relies on is named in the docstring). The names that travel as strings — in the
JSON events, on the command line, in a recording — are ``Literal`` types, so that the checker
knows every spelling and the strings on the wire stay exactly as they are.
"""

from __future__ import annotations

from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BoolArray",
    "ComplexArray",
    "ConditionName",
    "DiagnosticSource",
    "FloatArray",
    "IntArray",
    "MethodName",
]

FloatArray: TypeAlias = NDArray[np.float64]
#: Complex of either precision: the gear-mesh carriers are complex64 (their products are the
#: memory traffic), their projections complex128.
ComplexArray: TypeAlias = NDArray[np.complexfloating]
IntArray: TypeAlias = NDArray[np.int64]
BoolArray: TypeAlias = NDArray[np.bool_]

#: The identification methods (``--method``; ``"method"`` of the JSON): the default mesh-phase
#: tracking and cross-spectral fit, and the paper's notch filter and 30 % rule.
MethodName: TypeAlias = Literal["oma", "paper"]
#: Which system a diagnostic event comes from (``"source"`` of the JSON events).
DiagnosticSource: TypeAlias = Literal["signal", "telemetry", "fused"]
#: The drilling conditions: nominal drilling and the six faults of the paper (Sec. III.A).
ConditionName: TypeAlias = Literal[
    "nominal",
    "binding",
    "choking",
    "bit_inclusion",
    "jamming",
    "hard_material",
    "corkscrewing",
]
