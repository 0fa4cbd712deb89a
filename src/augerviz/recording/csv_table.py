"""Numeric CSV tables of the importers, parsed in chunks (layout in
:mod:`augerviz.recording.importers`).

:func:`csv_chunks` yields ``(values, lines)`` blocks of at most ``rows`` rows, so a one-hour
export is never held as Python floats (32 bytes a value): memory is one chunk plus what the
caller keeps. :func:`read_csv_table` joins the chunks for the small tables (telemetry).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError

__all__ = ["CHUNK_ROWS", "CsvChunk", "csv_chunks", "csv_header", "read_csv_table"]

PathLike = str | os.PathLike[str]
#: Rows per parsed chunk (65536 rows × 4 columns: 2 MB as float64).
CHUNK_ROWS = 1 << 16


@dataclass(frozen=True, eq=False)
class CsvChunk:
    """``values`` ``(rows, columns)`` float64 (empty/``nan`` → NaN) and each row's line."""

    values: NDArray[np.float64]
    lines: NDArray[np.int64]


def _cell(path: PathLike, line: int, column: str, text: str) -> float:
    text = text.strip()
    if not text or text.lower() == "nan":
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise InputError(
            f"{path}: line {line}, column {column!r}: {text!r} is not a number"
        ) from None
    if math.isinf(value):
        raise InputError(f"{path}: line {line}, column {column!r}: {text!r} is not finite")
    return value


def _skipped(row: list[str]) -> bool:
    return not row or not "".join(row).strip() or row[0].lstrip().startswith("#")


def _delimiter(first: str) -> str:
    if "," in first:
        return ","
    return ";" if ";" in first else ("\t" if "\t" in first else ",")


def _rows(path: PathLike) -> Iterator[tuple[int, list[str]]]:
    """``(line, cells)`` of every non-blank, non-comment row, the header first."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as handle:
            first = handle.readline()
            while first and (not first.strip() or first.lstrip().startswith("#")):
                first = handle.readline()
            handle.seek(0)
            reader = csv.reader(handle, delimiter=_delimiter(first))
            for row in reader:
                if not _skipped(row):
                    yield reader.line_num, row
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: cannot read CSV ({' '.join(str(exc).split())})") from None


def _checked_header(path: PathLike, row: list[str] | None) -> list[str]:
    if row is None:
        raise InputError(f"{path}: no header line")
    header = [cell.strip() for cell in row]
    odd = next((cell for cell in header if not cell.isprintable()), None)
    if odd is not None:
        raise InputError(f"{path}: header column {odd!r} holds a control character")
    if len(set(header)) != len(header) or not all(header):
        raise InputError(f"{path}: header columns must be distinct and non-empty: {header}")
    return header


def csv_header(path: PathLike) -> list[str]:
    """The checked header row of ``path``."""
    for _, row in _rows(path):
        return _checked_header(path, row)
    return _checked_header(path, None)


def csv_chunks(path: PathLike, rows: int = CHUNK_ROWS) -> Iterator[CsvChunk]:
    """The data rows of ``path`` in chunks of at most ``rows`` (at least one chunk, or
    :class:`InputError` "no data rows")."""
    header: list[str] | None = None
    values: list[list[float]] = []
    lines: list[int] = []
    emitted = False
    for line, row in _rows(path):
        if header is None:
            header = _checked_header(path, row)
            continue
        if len(row) != len(header):
            raise InputError(
                f"{path}: line {line} has {len(row)} fields, the header has {len(header)}"
            )
        values.append([_cell(path, line, header[i], c) for i, c in enumerate(row)])
        lines.append(line)
        if len(values) == rows:
            yield CsvChunk(np.array(values, dtype=np.float64), np.array(lines, dtype=np.int64))
            values, lines, emitted = [], [], True
    if header is None:
        _checked_header(path, None)
    if values:
        yield CsvChunk(np.array(values, dtype=np.float64), np.array(lines, dtype=np.int64))
    elif not emitted:
        raise InputError(f"{path}: no data rows")


def read_csv_table(path: PathLike) -> tuple[list[str], NDArray[np.float64], list[int]]:
    """Header names, ``(rows, columns)`` values and each row's line, all in memory."""
    chunks = list(csv_chunks(path))
    values = np.concatenate([c.values for c in chunks])
    lines = np.concatenate([c.lines for c in chunks]).tolist()
    return csv_header(path), values, lines
