"""Columns of the ``augerviz.recording`` HDF5 format, version 1 (see
:mod:`augerviz.recording.reader`): the telemetry and truth names the file contract fixes, and
the checks every column passes (strictly increasing finite times, no ±Inf values).

Pure numpy, no h5py. Every array is float64 and read-only once wrapped.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.errors import InputError

__all__ = [
    "TELEMETRY_FIELDS",
    "TRUTH_CONDITIONS",
    "check_increasing",
    "check_no_inf",
    "frozen_vector",
]

#: Telemetry columns besides ``time_s``, in file order (names are the file contract).
TELEMETRY_FIELDS: tuple[str, ...] = (
    "depth_m",
    "auger_length_m",
    "rotation_speed_rpm",
    "auger_torque_Nm",
    "bit_torque_Nm",
    "downhole_force_N",
    "rate_of_penetration_mm_s",
)
#: Condition names allowed in ``/truth/condition`` (format contract, version 1).
TRUTH_CONDITIONS: tuple[str, ...] = (
    "nominal",
    "binding",
    "choking",
    "bit_inclusion",
    "jamming",
    "hard_material",
    "corkscrewing",
)


def frozen_vector(name: str, values: ArrayLike) -> FloatArray:
    try:
        array = np.array(values, dtype=np.float64, ndmin=1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} is not a numeric array ({exc})") from None
    if array.ndim != 1:
        raise InputError(f"{name} must be 1-D, got shape {array.shape}")
    array.flags.writeable = False
    return array


def check_increasing(name: str, time_s: FloatArray, offset: int = 0) -> None:
    """Raise :class:`InputError` unless ``time_s`` is free of NaN/Inf and strictly increasing.

    ``offset``: index of ``time_s[0]`` in the whole column (a block appended to a table is
    checked with its predecessor row in front, and reported at its index in the table)."""
    bad = np.flatnonzero(~np.isfinite(time_s))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{name} has a non-finite value at index {i + offset}: {time_s[i]!s}")
    steps = np.flatnonzero(np.diff(time_s) <= 0.0)
    if steps.size:
        i = int(steps[0]) + 1
        raise InputError(
            f"{name} is not strictly increasing "
            f"(index {i + offset}: {float(time_s[i])!r} after {float(time_s[i - 1])!r})"
        )


def check_no_inf(name: str, values: FloatArray, offset: int = 0) -> None:
    """Raise :class:`InputError` if ``values`` holds ±Inf (NaN is a missing sample, allowed);
    ``offset`` as in :func:`check_increasing`."""
    bad = np.flatnonzero(np.isinf(values))
    if bad.size:
        raise InputError(f"{name} contains Inf at index {int(bad[0]) + offset}")
