"""``augerviz frequencies`` and ``augerviz calibrate``: the models from the command line.

Only numpy/scipy are imported here (never viser or torch): start-up time is part of the wait.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

from augerviz.cli.interrupts import checkpoint, deferred
from augerviz.errors import InputError
from augerviz.json_values import json_number

__all__ = ["register"]

#: Rows solved per vectorised call of ``frequencies --batch``.
BATCH_CHUNK = 20_000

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

    c = sub.add_parser(
        "calibrate",
        help="calibrate κs, βs and κD from the paper's data and compare with Table 1",
    )
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(handler=_calibrate)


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


def _read_batch_csv(path: Path) -> tuple[list[dict[str, str]], list[int]]:
    """Rows of a ``--batch`` CSV (non-empty cells by column) and each row's line number.

    UTF-8 with or without a BOM; blank lines skipped; every row must have the header's fields,
    and the header distinct known column names."""
    rows: list[dict[str, str]] = []
    lines: list[int] = []
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            header: list[str] | None = None
            for row in reader:
                if not row or not "".join(row).strip():
                    continue
                if header is None:
                    header = [h.strip() for h in row]
                    _check_batch_header(path, header)
                    continue
                if len(row) != len(header):
                    raise InputError(
                        f"{path} line {reader.line_num}: {len(row)} fields, the header has "
                        f"{len(header)}"
                    )
                rows.append({k: v.strip() for k, v in zip(header, row, strict=True) if k})
                lines.append(reader.line_num)
                if len(rows) % 4096 == 0:
                    checkpoint()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: not a CSV file ({exc})") from None
    if header is None:
        raise InputError(f"{path}: empty CSV, expected a header row")
    return rows, lines


def _check_batch_header(path: Path, header: list[str]) -> None:
    named = [h for h in header if h]
    unknown = sorted(set(named) - set(BATCH_COLUMNS))
    if unknown:
        raise InputError(
            f"{path}: unknown column(s) {', '.join(unknown)}; expected " + ", ".join(BATCH_COLUMNS)
        )
    repeated = sorted({h for h in named if named.count(h) > 1})
    if repeated:
        raise InputError(f"{path}: column(s) {', '.join(repeated)} appear more than once")
    if not named:
        raise InputError(f"{path}: empty CSV, expected a header row")


def _frequencies_batch(args: argparse.Namespace) -> int:
    import numpy as np

    from augerviz.models.faults import batch_frequencies_hz, beam_batch

    if not args.json:
        raise InputError("--batch prints JSON lines; add --json")
    path: Path = args.batch
    with deferred():  # Ctrl-C stops at the next chunk (cli.interrupts)
        rows, row_lines = _read_batch_csv(path)
        pairs, lines = [], []
        for line, row in zip(row_lines, rows, strict=True):
            values: dict[str, Any] = {}
            for key, text in row.items():
                if text == "":
                    continue
                if key == "fault":
                    values[key] = text
                    continue
                try:
                    values[key] = _number(text)
                except argparse.ArgumentTypeError as exc:
                    raise InputError(f"{path} line {line}: {key}: {exc}") from None
            try:
                pairs.append(_parameters(values))
                lines.append(line)
            except InputError as exc:
                raise InputError(f"{path} line {line}: {exc}") from None
        if not pairs:
            return 0
        from tqdm import tqdm

        starts = range(0, len(pairs), BATCH_CHUNK)
        batches = [_batch_of(pairs[a : a + BATCH_CHUNK], beam_batch) for a in starts]
        for a, batch in zip(starts, batches, strict=True):
            _refuse_buckled(batch, path, lines[a : a + BATCH_CHUNK])
        # Every row is solved and checked before any output (a non-finite answer is an error
        # naming its line); the solve goes in chunks, with progress on a terminal's stderr.
        solved = []
        with tqdm(
            total=len(pairs),
            unit="set",
            file=sys.stderr,
            disable=len(pairs) <= BATCH_CHUNK or not sys.stderr.isatty(),
        ) as bar:
            for a, batch in zip(starts, batches, strict=True):
                checkpoint()
                with np.errstate(all="ignore"):
                    freqs = batch_frequencies_hz(batch, args.modes)
                _refuse_non_finite(freqs, path, lines[a : a + BATCH_CHUNK])
                solved.append(freqs)
                bar.update(freqs.shape[0])
        out = sys.stdout
        for start, batch, freqs in zip(starts, batches, solved, strict=True):
            checkpoint()
            chunk = pairs[start : start + BATCH_CHUNK]
            for i, (state, condition) in enumerate(chunk):
                record = {"frequencies_hz": [json_number(f) for f in freqs[i]]}
                record.update(_resolved_record(state, condition, batch, i))
                out.write(json.dumps(record) + "\n")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from augerviz.models.calibration import calibrate
    from augerviz.models.tube import PAPER_BS_NM_PER_RAD, PAPER_KD_N_PER_M2, PAPER_KS_N_PER_M

    cal = calibrate()
    table = [
        {
            "length_m": t.row.length_m,
            "depth_m": t.row.depth_m,
            "measured_mode1_hz": t.row.mode1_hz,
            "measured_mode2_hz": t.row.mode2_hz,
            "model_mode1_hz": t.model_mode1_hz,
            "model_mode2_hz": t.model_mode2_hz,
            "kd_fit_n_per_m2": json_number(t.kd_fit_n_per_m2),
        }
        for t in cal.table1
    ]
    if args.json:
        print(
            json.dumps(
                {
                    "ks_n_per_m": cal.ks_n_per_m,
                    "bs_nm_per_rad": cal.bs_nm_per_rad,
                    "kd_n_per_m2": cal.kd_n_per_m2,
                    "paper": {
                        "ks_n_per_m": PAPER_KS_N_PER_M,
                        "bs_nm_per_rad": PAPER_BS_NM_PER_RAD,
                        "kd_n_per_m2": PAPER_KD_N_PER_M2,
                    },
                    "table1": table,
                }
            )
        )
        return 0
    rows = [
        ("κs", cal.ks_n_per_m / 1e3, PAPER_KS_N_PER_M / 1e3, "kN/m"),
        ("βs", cal.bs_nm_per_rad, PAPER_BS_NM_PER_RAD, "N·m/rad"),
        ("κD", cal.kd_n_per_m2 / 1e3, PAPER_KD_N_PER_M2 / 1e3, "kN/m²"),
    ]
    print(f"{'':4}{'calibrated':>12}{'paper':>10}  unit")
    for name, ours, paper, unit in rows:
        print(f"{name:4}{ours:12.1f}{paper:10.1f}  {unit}   ({(ours / paper - 1) * 100:+.1f} %)")
    print()
    print("Table 1 vs nominal model (calibrated constants)")
    print(
        f"{'L m':>5}{'depth m':>9}{'f1 meas':>9}{'f1 model':>10}{'f2 meas':>9}{'f2 model':>10}"
        f"{'κD fit kN/m²':>14}"
    )
    for t in table:
        kd = t["kd_fit_n_per_m2"]
        kd_text = f"{kd / 1e3:14.1f}" if isinstance(kd, float) else f"{'—':>14}"
        print(
            f"{t['length_m']:5.1f}{t['depth_m']:9.2f}{t['measured_mode1_hz']:9.1f}"
            f"{t['model_mode1_hz']:10.1f}{t['measured_mode2_hz']:9.1f}"
            f"{t['model_mode2_hz']:10.1f}{kd_text}"
        )
    return 0
