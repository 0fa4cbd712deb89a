"""Import of Universal File Format dataset 58 (ASCII or binary, read with ``pyuff``) into an
``augerviz.recording`` file; the format's rules are in :mod:`augerviz.recording.importers`."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.recording.importers import (
    DEFAULT_TIME_TOLERANCE,
    ImportOptions,
    LdvSignals,
    PathLike,
    check_scale,
    uniform_rate,
)
from augerviz.recording.reader import (
    RecordingInfo,
)

__all__ = ["import_uff58", "read_uff58"]


_DIRECTION_NAMES = {1: "lateral_x", 2: "lateral_y", 3: "axial"}


_VELOCITY_TYPES = {0, 1, 11}  # UFF specific data types: unknown, general, velocity


_UFF_TYPE_NAMES = {
    2: "stress",
    3: "strain",
    8: "displacement",
    9: "reaction force",
    12: "acceleration",
    13: "excitation force",
    15: "pressure",
}


_UFF_RATE_DIGITS = 1e-5  # abscissa_inc is written with 6 significant digits


def _uff_channel_name(dataset: dict[str, Any]) -> tuple[str, float]:
    """Channel name and sign (−1 to turn a −axis measurement into the + axis)."""
    direction = int(dataset.get("rsp_dir", 0))
    if abs(direction) in _DIRECTION_NAMES:
        return _DIRECTION_NAMES[abs(direction)], math.copysign(1.0, direction)
    return f"node{int(dataset.get('rsp_node', 0))}_dir{direction}", 1.0


def _unique(names: list[str]) -> tuple[str, ...]:
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return tuple(out)


_TAG = b"    -1"  # opens and closes every universal-file dataset


def _tags(data: bytes) -> list[int]:
    """Offsets of the dataset delimiters, found as ``pyuff`` finds them (a ``    -1`` tag
    ending its line, or padded with blanks to column 80)."""
    found, at = [], data.find(_TAG)
    while at != -1:
        end = at + len(_TAG)
        if end == len(data) or data[end] in (10, 13) or data[end : at + 80] == b" " * (80 - 6):
            found.append(at)
        at = data.find(_TAG, at + 1)
    return found


def _check_complete(path: PathLike, data: bytes) -> None:
    """Refuse a truncated file: ``pyuff`` silently drops a dataset without its closing tag,
    so a file cut short would import with its last channels missing."""
    tags = _tags(data)
    complete = len(tags) // 2
    tail_start = tags[-1] + len(_TAG) if tags else 0
    if len(tags) % 2 == 1:
        header = data[tags[-1] : tags[-1] + 400].splitlines()
        kind = header[1][:6].decode("ascii", "replace").strip() if len(header) > 1 else "?"
        raise InputError(
            f"{path}: truncated: dataset {complete + 1} (type {kind}, at byte {tags[-1]}) ends "
            f"without its closing '-1' line after {len(data) - tags[-1]} bytes; its channel "
            f"and any after it are lost ({complete} complete dataset(s) before it)"
        )
    if tags and data[tail_start:].strip():
        raise InputError(
            f"{path}: {len(data) - tail_start} bytes after the last complete dataset are not "
            "a dataset (truncated or corrupt)"
        )


def read_uff58(
    path: PathLike,
    *,
    channel_names: Sequence[str] | None = None,
    velocity_scale: float = 1.0,
    time_tolerance: float = DEFAULT_TIME_TOLERANCE,
) -> LdvSignals:
    """Read the time-response functions of a UFF dataset-58 file (rules in the docstring)."""
    if not Path(path).is_file():
        raise InputError(f"{path}: no such file")
    check_scale(path, velocity_scale)
    try:
        import pyuff  # a dependency of augerviz, imported for this format only
    except ImportError:
        raise InputError(
            f"{path}: reading UFF files needs the 'pyuff' package (pip install pyuff)"
        ) from None
    try:
        _check_complete(path, Path(path).read_bytes())
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        datasets = pyuff.UFF(os.fspath(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exception and others on bad input
        raise InputError(f"{path}: cannot read as a universal file ({exc})") from None
    if isinstance(datasets, dict):
        datasets = [datasets]
    functions = [d for d in datasets if d.get("type") == 58]
    responses = [d for d in functions if int(d.get("func_type", -1)) == 1]
    if not responses:
        kinds = sorted({int(d.get("func_type", -1)) for d in functions})
        found = f"dataset-58 function types {kinds}" if functions else "no dataset 58"
        raise InputError(f"{path}: no time-response (type 1) function in dataset 58 ({found})")
    time_s = np.asarray(responses[0]["x"], dtype=np.float64)
    rate = _uff_rate(path, responses[0], time_s, time_tolerance)
    columns: list[NDArray[np.float64]] = []
    names: list[str] = []
    for k, d in enumerate(responses, start=1):
        label = f"{path}: time response {k} (node {d.get('rsp_node')}, dir {d.get('rsp_dir')})"
        data = np.asarray(d["data"])
        ordinate = int(d.get("ordinate_spec_data_type", 0))
        x = np.asarray(d["x"], dtype=np.float64)
        if np.iscomplexobj(data):
            raise InputError(f"{label} is complex; a time response must be real")
        if ordinate not in _VELOCITY_TYPES:
            kind = _UFF_TYPE_NAMES.get(ordinate, f"type {ordinate}")
            raise InputError(f"{label} is {kind} (data type {ordinate}), not velocity (11)")
        if x.shape != time_s.shape or np.abs(x - time_s).max() * rate > time_tolerance:
            raise InputError(f"{label} has another abscissa ({x.size} points) than the first")
        if np.isinf(data).any():
            raise InputError(f"{label} contains Inf")
        name, sign = _uff_channel_name(d)
        names.append(name)
        columns.append(sign * velocity_scale * data.astype(np.float64))
    if channel_names is not None:
        if len(channel_names) != len(columns):
            raise InputError(f"{path}: {len(channel_names)} channel names for {len(columns)}")
        names = [str(n) for n in channel_names]
    return LdvSignals(np.column_stack(columns), rate, _unique(names), float(time_s[0]))


def _uff_rate(
    path: PathLike, first: dict[str, Any], time_s: NDArray[np.float64], tolerance: float
) -> float:
    """``1 / abscissa_inc`` for even spacing (whole hertz if within the format's precision),
    else inferred from the abscissa values."""
    if int(first.get("abscissa_spacing", 0)) != 1 or float(first.get("abscissa_inc", 0)) <= 0:
        return uniform_rate(path, time_s, None, tolerance)
    rate = 1.0 / float(first["abscissa_inc"])
    return float(round(rate)) if abs(rate - round(rate)) <= _UFF_RATE_DIGITS * rate else rate


def import_uff58(
    uff_path: PathLike,
    output_path: PathLike,
    options: ImportOptions,
    *,
    channel_names: Sequence[str] | None = None,
    velocity_scale: float = 1.0,
    time_tolerance: float = DEFAULT_TIME_TOLERANCE,
) -> RecordingInfo:
    """Convert a UFF dataset-58 file (and ``options.telemetry_csv``) to a recording."""
    signals = read_uff58(
        uff_path,
        channel_names=channel_names,
        velocity_scale=velocity_scale,
        time_tolerance=time_tolerance,
    )
    return options.write(signals, uff_path, output_path)
