"""``augerviz frequencies --batch``: one parameter set per row of a CSV file, one JSON line
per row out.

The columns are named like the long flags
(:data:`augerviz.cli.model_parameters.BATCH_COLUMNS`). Every row is read and solved before any
output, in chunks of :data:`BATCH_CHUNK` rows, with progress on a terminal's stderr; Ctrl-C
stops at the next chunk (:mod:`augerviz.cli.interrupts`).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from augerviz.cli.interrupts import checkpoint, deferred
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

__all__ = ["BATCH_CHUNK", "frequencies_batch"]

#: Rows solved per vectorised call of ``frequencies --batch``.
BATCH_CHUNK = 20_000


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


def frequencies_batch(args: argparse.Namespace) -> int:
    import numpy as np

    from augerviz.models.faults import batch_frequencies_hz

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
                    values[key] = parse_number(text)
                except argparse.ArgumentTypeError as exc:
                    raise InputError(f"{path} line {line}: {key}: {exc}") from None
            try:
                pairs.append(drill_parameters(values))
                lines.append(line)
            except InputError as exc:
                raise InputError(f"{path} line {line}: {exc}") from None
        if not pairs:
            return 0
        from tqdm import tqdm

        starts = range(0, len(pairs), BATCH_CHUNK)
        batches = [beam_batch_of(pairs[a : a + BATCH_CHUNK]) for a in starts]
        for a, batch in zip(starts, batches, strict=True):
            refuse_buckled(batch, path, lines[a : a + BATCH_CHUNK])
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
                refuse_non_finite(freqs, path, lines[a : a + BATCH_CHUNK])
                solved.append(freqs)
                bar.update(freqs.shape[0])
        out = sys.stdout
        for start, batch, freqs in zip(starts, batches, solved, strict=True):
            checkpoint()
            chunk = pairs[start : start + BATCH_CHUNK]
            for i, (state, condition) in enumerate(chunk):
                record = {"frequencies_hz": [json_number(f) for f in freqs[i]]}
                record.update(resolved_record(state, condition, batch, i))
                out.write(json.dumps(record) + "\n")
    return 0
