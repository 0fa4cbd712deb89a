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
from pathlib import Path

from augerviz.cli.model_parameters import (
    BATCH_COLUMNS,
    beam_batch_of,
    drill_parameters,
    parse_number,
    refuse_buckled,
    refuse_non_finite,
    resolved_record,
)
from augerviz.errors import InputError
from augerviz.json_values import json_number

__all__ = ["register"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    num = parse_number
    p = sub.add_parser(
        "frequencies",
        help="natural frequencies of the auger tube under any drilling condition",
        description="Natural frequencies (Hz) of the auger tube model. Locations are metres "
        "from the drill head (z = 0 at the head, z = L at the bit).",
    )
    p.add_argument("--length", type=num, default=1.0, help="auger length L, 0.1–100 m (default 1)")
    p.add_argument("--depth", type=num, default=0.0, help="drill depth, m (default 0)")
    p.add_argument("--kd", type=num, help="Winkler foundation modulus κD, 0–1e12 N/m² (1333e3)")
    p.add_argument("--ks", type=num, help="head translational spring κs, N/m (712e3)")
    p.add_argument("--bs", type=num, help="head rotational spring βs, N·m/rad (4706)")
    p.add_argument(
        "--fault",
        default=None,
        help="nominal, binding, choking, bit_inclusion, "
        "jamming, hard_material or corkscrewing (default nominal; jamming with --kz)",
    )
    p.add_argument("--strength", type=num, help="fault severity / jam strength s in [0, 1]")
    p.add_argument(
        "--location",
        type=num,
        help="fault location L′, m from the head (binding, jamming; default mid-embedded)",
    )
    p.add_argument(
        "--kz",
        type=num,
        help="translational spring at the fault, N/m (inf = "
        "fixed); jamming, binding, bit_inclusion",
    )
    p.add_argument("--bz", type=num, help="rotational spring at the jam, N·m/rad (inf = fixed)")
    p.add_argument(
        "--load",
        type=num,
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


def _frequencies(args: argparse.Namespace) -> int:
    import numpy as np

    from augerviz.models.faults import batch_frequencies_hz

    if args.modes < 1 or args.modes > 12:
        raise InputError(f"modes = {args.modes}: must be between 1 and 12")
    if args.batch is not None:
        from augerviz.cli.models_batch import frequencies_batch

        return frequencies_batch(args)
    state, condition = drill_parameters(vars(args))
    batch = beam_batch_of([(state, condition)])
    refuse_buckled(batch)
    with np.errstate(all="ignore"):  # overflow → non-finite, refused just below
        freqs = batch_frequencies_hz(batch, args.modes)
    refuse_non_finite(freqs)
    freqs = freqs[0]
    if args.json:
        record = {"frequencies_hz": [json_number(f) for f in freqs]}
        record.update(resolved_record(state, condition, batch, 0))
        print(json.dumps(record))
    else:
        for i, f in enumerate(freqs, 1):
            print(f"mode {i}: {f:.3f} Hz")
    return 0
