"""The model parameters of ``augerviz frequencies``, as flags or as ``--batch`` CSV cells.

Both forms name the model's parameters alike (:data:`BATCH_COLUMNS`): the values are range
checked, resolved into a drill state and a condition, solved as one beam batch, and an answer
that is not finite, or a beam that buckles, is refused with one line naming the row.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from augerviz.errors import InputError
from augerviz.json_values import json_number

if TYPE_CHECKING:  # imported where used: the command's start-up loads numpy/scipy only then
    from augerviz._types import FloatArray
    from augerviz.models.beam import BeamBatch
    from augerviz.models.faults import Condition, DrillState

__all__ = [
    "BATCH_COLUMNS",
    "KD_RANGE_N_PER_M2",
    "LENGTH_RANGE_M",
    "beam_batch_of",
    "check_ranges",
    "drill_parameters",
    "parse_number",
    "refuse_buckled",
    "refuse_non_finite",
    "resolved_record",
]

#: CSV columns of ``--batch``, named like the long flags.
BATCH_COLUMNS = (
    "length",
    "depth",
    "kd",
    "ks",
    "bs",
    "fault",
    "strength",
    "location",
    "kz",
    "bz",
    "load",
)


#: Auger lengths the tube model answers for, m: the tube is ~5 cm across, so shorter is not a
#: beam, and the recordings' validation stops at 100 m (recording.validation).
LENGTH_RANGE_M = (0.1, 100.0)
#: Winkler moduli the root scan resolves, N/m²: at 1e12 the soil already clamps the tube (f1
#: within 1.2 % of 1e13), and beyond ~3e13 the scan loses the roots (1.7 Hz instead of 209).
KD_RANGE_N_PER_M2 = (0.0, 1e12)


def check_ranges(values: dict[str, Any]) -> None:
    """Refuse a length or κD outside what the model resolves (message names the range)."""
    length = values.get("length")
    if length is not None and not LENGTH_RANGE_M[0] <= length <= LENGTH_RANGE_M[1]:
        lo, hi = LENGTH_RANGE_M
        raise InputError(f"length = {length:g} m: must be between {lo:g} and {hi:g} m")
    kd = values.get("kd")
    if kd is not None and not KD_RANGE_N_PER_M2[0] <= kd <= KD_RANGE_N_PER_M2[1]:
        lo, hi = KD_RANGE_N_PER_M2
        raise InputError(
            f"kd = {kd:g} N/m²: must be between {lo:g} and {hi:g} N/m² (beyond it the soil "
            "clamps the tube and the model's root scan is unreliable)"
        )
    for name in ("depth", "strength", "location", "load"):
        value = values.get(name)
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} = {value:g}: must be finite")


def refuse_non_finite(
    freqs: FloatArray, path: Path | None = None, lines: list[int] | None = None
) -> None:
    """Never answer with a non-finite frequency: name the first row and mode that has one."""
    import numpy as np

    bad = np.argwhere(~np.isfinite(freqs))
    if not bad.size:
        return
    row, mode = (int(v) for v in bad[0])
    where = "" if path is None or lines is None else f"{path} line {lines[row]}: "
    raise InputError(
        f"{where}the model has no finite frequency for mode {mode + 1} with these parameters "
        "(outside the range it resolves)"
    )


def parse_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError("nan is not a value")
    return value


def drill_parameters(values: dict[str, Any]) -> tuple[DrillState, Condition]:
    """``DrillState`` and ``Condition`` from flag-named values (``None`` = default)."""
    from augerviz.models.faults import LOCATED_CONDITIONS, Condition, DrillState

    check_ranges(values)
    fault = values.get("fault")
    if fault is None:
        fault = (
            "jamming" if values.get("kz") is not None or values.get("bz") is not None else "nominal"
        )
    state_kwargs = {
        k: values[f]
        for k, f in (
            ("kd_n_per_m2", "kd"),
            ("ks_n_per_m", "ks"),
            ("bs_nm_per_rad", "bs"),
        )
        if values.get(f) is not None
    }
    state = DrillState(
        length_m=float(values["length"]) if values.get("length") is not None else 1.0,
        depth_m=float(values["depth"]) if values.get("depth") is not None else 0.0,
        **state_kwargs,
    )
    strength = values.get("strength")
    if fault == "nominal" and strength:
        raise InputError("strength applies to a fault; give --fault")
    spring_faults = {"jamming", "binding", "bit_inclusion"}
    if values.get("kz") is not None and fault not in spring_faults:
        raise InputError(f"kz applies to jamming, binding or bit_inclusion, not {fault}")
    if values.get("bz") is not None and fault != "jamming":
        raise InputError(f"bz applies to jamming, not {fault}")
    if values.get("load") is not None and fault not in {"hard_material", "corkscrewing"}:
        raise InputError(f"load applies to hard_material or corkscrewing, not {fault}")
    if values.get("location") is not None and fault not in LOCATED_CONDITIONS:
        raise InputError(f"location applies to binding or jamming, not {fault}")
    condition = Condition(
        name=fault,
        severity=strength if strength is not None else 0.0,
        location_m=values.get("location"),
        kz_n_per_m=values.get("kz"),
        bz_nm_per_rad=values.get("bz"),
        axial_load_n=values.get("load"),
    ).resolved(state)
    return state, condition


def resolved_record(
    state: DrillState, condition: Condition, batch: BeamBatch, row: int
) -> dict[str, Any]:
    """The parameters actually used, in SI, from the beam batch itself."""
    kz = max(batch.joint_translational_n_per_m[row, 1], batch.tip_translational_n_per_m[row])
    bz = max(batch.joint_rotational_nm_per_rad[row, 1], batch.tip_rotational_nm_per_rad[row])
    compression = float(batch.segment_compression_n[row, 0])
    strength = condition.severity
    if condition.kz_n_per_m is not None or condition.bz_nm_per_rad is not None:
        from augerviz.models.faults import REFERENCE_KAPPA_N_PER_M, severity_from_spring

        strength = float(severity_from_spring(kz, REFERENCE_KAPPA_N_PER_M))
    return {
        "length_m": state.length_m,
        "depth_m": state.depth_m,
        "kd_n_per_m2": state.kd_n_per_m2,
        "ks_n_per_m": json_number(state.ks_n_per_m),
        "bs_nm_per_rad": json_number(state.bs_nm_per_rad),
        "fault": condition.name,
        "strength": strength,
        "location_m": condition.location_m,
        "kz_n_per_m": json_number(kz),
        "bz_nm_per_rad": json_number(bz),
        "axial_compression_n": compression,
    }


def refuse_buckled(
    batch: BeamBatch, path: Path | None = None, lines: list[int] | None = None
) -> None:
    """One-line error if a beam buckles under its axial load (it has no natural frequencies)."""
    import numpy as np

    from augerviz.models.roots import unstable_modes

    unstable = unstable_modes(batch)
    if not unstable.any():
        return
    i = int(np.flatnonzero(unstable)[0])  # the first offending row
    load = float(batch.segment_compression_n[i].max())
    where = "" if path is None or lines is None else f"{path} line {lines[i]}: "
    raise InputError(
        f"{where}load = {load:g} N buckles the auger ({unstable[i]} unstable mode"
        f"{'s' if unstable[i] > 1 else ''}): it has no natural frequencies there"
    )


def beam_batch_of(pairs: list[tuple[DrillState, Condition]]) -> BeamBatch:
    """One beam batch of the ``(state, condition)`` pairs (``None`` values: the defaults)."""
    import numpy as np

    from augerviz.models.faults import beam_batch

    def col(get: Callable[[DrillState, Condition], float | None]) -> FloatArray:
        return np.array([np.nan if (v := get(s, c)) is None else v for s, c in pairs], float)

    return beam_batch(
        col(lambda s, c: s.length_m),
        col(lambda s, c: s.depth_m),
        [c.name for _, c in pairs],
        col(lambda s, c: c.severity),
        col(lambda s, c: c.location_m),
        kd_n_per_m2=col(lambda s, c: s.kd_n_per_m2),
        ks_n_per_m=col(lambda s, c: s.ks_n_per_m),
        bs_nm_per_rad=col(lambda s, c: s.bs_nm_per_rad),
        kz_n_per_m=col(lambda s, c: c.kz_n_per_m),
        bz_nm_per_rad=col(lambda s, c: c.bz_nm_per_rad),
        axial_load_n=col(lambda s, c: c.axial_load_n),
    )
