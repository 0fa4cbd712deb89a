"""``augerviz frequencies``: the natural frequencies of the tube model from the command line.

The flags name the model's parameters (ranges checked, defaults resolved against the drill
state); an answer that is not finite, or a beam that buckles, is refused with one line.
``--batch`` (one parameter set per CSV row) is :mod:`augerviz.cli.models_batch`, ``augerviz
calibrate`` is :mod:`augerviz.cli.models_calibrate`.

Only numpy/scipy are imported here (never viser or torch): start-up time is part of the wait.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from augerviz.errors import InputError
from augerviz.json_values import json_number

__all__ = ["register"]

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


def _check_ranges(values: dict[str, Any]) -> None:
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


def _refuse_non_finite(
    freqs: Any, path: Path | None = None, lines: list[int] | None = None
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


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError("nan is not a value")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "frequencies",
        help="natural frequencies of the auger tube under any drilling condition",
        description="Natural frequencies (Hz) of the auger tube model. Locations are metres "
        "from the drill head (z = 0 at the head, z = L at the bit).",
    )
    p.add_argument(
        "--length", type=_number, default=1.0, help="auger length L, 0.1–100 m (default 1)"
    )
    p.add_argument("--depth", type=_number, default=0.0, help="drill depth, m (default 0)")
    p.add_argument("--kd", type=_number, help="Winkler foundation modulus κD, 0–1e12 N/m² (1333e3)")
    p.add_argument("--ks", type=_number, help="head translational spring κs, N/m (712e3)")
    p.add_argument("--bs", type=_number, help="head rotational spring βs, N·m/rad (4706)")
    p.add_argument(
        "--fault",
        default=None,
        help="nominal, binding, choking, bit_inclusion, "
        "jamming, hard_material or corkscrewing (default nominal; jamming with --kz)",
    )
    p.add_argument("--strength", type=_number, help="fault severity / jam strength s in [0, 1]")
    p.add_argument(
        "--location",
        type=_number,
        help="fault location L′, m from the head (binding, jamming; default mid-embedded)",
    )
    p.add_argument(
        "--kz",
        type=_number,
        help="translational spring at the fault, N/m (inf = "
        "fixed); jamming, binding, bit_inclusion",
    )
    p.add_argument("--bz", type=_number, help="rotational spring at the jam, N·m/rad (inf = fixed)")
    p.add_argument(
        "--load",
        type=_number,
        help="axial load, N: compression for hard_material, tension for corkscrewing",
    )
    p.add_argument("--modes", type=int, default=3, help="number of modes (default 3)")
    p.add_argument(
        "--batch",
        type=Path,
        help="CSV file, one parameter set per row; columns "
        + ", ".join(BATCH_COLUMNS)
        + " (empty cell = default)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(handler=_frequencies)


def _parameters(values: dict[str, Any]) -> tuple[Any, Any]:
    """``DrillState`` and ``Condition`` from flag-named values (``None`` = default)."""
    from augerviz.models.faults import LOCATED_CONDITIONS, Condition, DrillState

    _check_ranges(values)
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
        length_m=values.get("length") if values.get("length") is not None else 1.0,
        depth_m=values.get("depth") if values.get("depth") is not None else 0.0,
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


def _resolved_record(state: Any, condition: Any, batch: Any, row: int) -> dict[str, Any]:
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


def _frequencies(args: argparse.Namespace) -> int:
    import numpy as np

    from augerviz.models.faults import batch_frequencies_hz, beam_batch

    if args.modes < 1 or args.modes > 12:
        raise InputError(f"modes = {args.modes}: must be between 1 and 12")
    if args.batch is not None:
        from augerviz.cli.models_batch import _frequencies_batch

        return _frequencies_batch(args)
    state, condition = _parameters(vars(args))
    batch = _batch_of([(state, condition)], beam_batch)
    _refuse_buckled(batch)
    with np.errstate(all="ignore"):  # overflow → non-finite, refused just below
        freqs = batch_frequencies_hz(batch, args.modes)
    _refuse_non_finite(freqs)
    freqs = freqs[0]
    if args.json:
        record = {"frequencies_hz": [json_number(f) for f in freqs]}
        record.update(_resolved_record(state, condition, batch, 0))
        print(json.dumps(record))
    else:
        for i, f in enumerate(freqs, 1):
            print(f"mode {i}: {f:.3f} Hz")
    return 0


def _refuse_buckled(batch: Any, path: Path | None = None, lines: list[int] | None = None) -> None:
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


def _batch_of(pairs: list[tuple[Any, Any]], beam_batch: Any) -> Any:
    import numpy as np

    def col(get: Any) -> Any:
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
