"""Import of NI TDMS files (LabVIEW, DIAdem, FlexLogger; read with ``npTDMS``) into an
``augerviz.recording`` file.

Layout
    The LDV channels are the channels of one group (default ``ldv``), one per direction,
    named by it (``lateral_x``, ``lateral_y``, ``axial``; or renamed with ``channel_names``),
    velocity in m/s (a ``unit_string`` of ``mm/s`` or ``um/s``/``µm/s`` is converted; another
    unit is refused), times ``velocity_scale``. They share their length and the NI waveform
    properties: the rate is ``1 / wf_increment`` (snapped to whole hertz within 1e-9), the
    recording's ``start_time_s`` is ``wf_start_offset`` (default 0). NaN is a dropout; Inf
    is refused.

    Telemetry, when no telemetry CSV is given, is a group (default ``telemetry``) whose
    channels carry the telemetry column names (``time_s``, ``depth_m``, …; other channels
    are ignored); its absent columns take the constants. Without that group the constants
    alone give it, as for CSV (:mod:`augerviz.recording.importers`).

The file is streamed (:meth:`nptdms.TdmsFile.open`: only its metadata is held, the samples
are read :data:`BLOCK_ROWS` at a time). Before anything is read, every segment's lead-in is
walked: a segment that says it runs past the end of the file (a file cut short, or one
that declares more than it stores) or that its writer never finished is refused, where
``npTDMS`` would read what is there and only log a warning.
Bad input raises :class:`~augerviz.errors.InputError` ``"<file>: <group>: <problem>"``.
"""

from __future__ import annotations

import logging
import math
import struct
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.recording.importers import (
    ImportOptions,
    LdvLayout,
    PathLike,
    check_scale,
    telemetry_from_columns,
)
from augerviz.recording.reader import TELEMETRY_FIELDS, RecordingInfo, Telemetry
from augerviz.recording.storage import MAX_CHANNELS

__all__ = [
    "BLOCK_ROWS",
    "DEFAULT_LDV_GROUP",
    "DEFAULT_TELEMETRY_GROUP",
    "VELOCITY_UNITS",
    "check_segments",
    "import_tdms",
]

DEFAULT_LDV_GROUP = "ldv"
DEFAULT_TELEMETRY_GROUP = "telemetry"
#: LDV samples per channel read at a time (3 channels: 6 MB as float64).
BLOCK_ROWS = 1 << 18
#: Velocity units a channel's ``unit_string`` may give, and their factor to m/s.
VELOCITY_UNITS = {"m/s": 1.0, "mm/s": 1e-3, "um/s": 1e-6, "µm/s": 1e-6, "μm/s": 1e-6}
_LEAD_IN = struct.Struct("<4sII")  # tag, table of contents, version
_LEAD_IN_BYTES = 28
_TOC_BIG_ENDIAN = 1 << 6
_INCOMPLETE = 0xFFFFFFFFFFFFFFFF
_RATE_DIGITS = 1e-9  # wf_increment is a double: 1 / increment is whole hertz to rounding


def check_segments(path: PathLike) -> int:
    """The number of segments of a TDMS file, each lead-in checked (tag, and a next-segment
    offset inside the file); :class:`InputError` on a file cut short or corrupt."""
    try:
        with open(path, "rb") as handle:
            size = handle.seek(0, 2)
            at, count = 0, 0
            while at < size:
                handle.seek(at)
                lead = handle.read(_LEAD_IN_BYTES)
                if len(lead) < _LEAD_IN_BYTES:
                    raise InputError(
                        f"{path}: truncated: segment {count + 1} at byte {at} has "
                        f"{len(lead)} of the {_LEAD_IN_BYTES} bytes of its lead-in"
                    )
                tag, toc, _ = _LEAD_IN.unpack_from(lead)
                if tag != b"TDSm":
                    raise InputError(
                        f"{path}: not a TDMS file, or corrupt: segment {count + 1} at byte "
                        f"{at} starts with {tag!r}, not b'TDSm'"
                    )
                order = ">" if toc & _TOC_BIG_ENDIAN else "<"
                next_offset, raw_offset = struct.unpack_from(f"{order}QQ", lead, 12)
                end = at + _LEAD_IN_BYTES + next_offset
                if next_offset == _INCOMPLETE:
                    raise InputError(
                        f"{path}: segment {count + 1} at byte {at} was never finished by its "
                        "writer (the acquisition stopped while writing it)"
                    )
                if end > size or raw_offset > next_offset:
                    raise InputError(
                        f"{path}: truncated: segment {count + 1} at byte {at} declares "
                        f"{next_offset} bytes, the file holds {size - at - _LEAD_IN_BYTES} more"
                    )
                at, count = end, count + 1
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if count == 0:
        raise InputError(f"{path}: empty file, not a TDMS file")
    return count


def _group(path: PathLike, tdms: Any, name: str) -> Any:
    names = [g.name for g in tdms.groups()]
    if name not in names:
        raise InputError(
            f"{path}: no group {name!r} (groups: {', '.join(map(repr, names)) or 'none'})"
        )
    return tdms[name]


def _unit_factor(where: str, channel: Any) -> float:
    unit = str(channel.properties.get("unit_string", "")).strip()
    if not unit:
        return 1.0
    if unit not in VELOCITY_UNITS:
        raise InputError(
            f"{where}: unit {unit!r} is not a velocity (expected one of "
            f"{', '.join(VELOCITY_UNITS)})"
        )
    return VELOCITY_UNITS[unit]


def _numeric(where: str, channel: Any) -> None:
    kind = np.dtype(channel.dtype).kind if channel.dtype is not None else "?"
    if kind == "c":
        raise InputError(f"{where}: complex data; a velocity must be real")
    if kind not in "fiu":
        raise InputError(f"{where}: holds {channel.dtype} data, not numbers")


def _waveform(where: str, channel: Any) -> tuple[float, float]:
    """Rate (Hz) and start time (s) from the NI waveform properties."""
    props = channel.properties
    if "wf_increment" not in props:
        raise InputError(f"{where}: no 'wf_increment' property, so no sample rate")
    increment = float(props["wf_increment"])
    start = float(props.get("wf_start_offset", 0.0))
    if not (math.isfinite(increment) and increment > 0.0):
        raise InputError(f"{where}: wf_increment = {increment!r} s is not a sample period")
    if not math.isfinite(start):
        raise InputError(f"{where}: wf_start_offset = {start!r} s is not finite")
    rate = 1.0 / increment
    whole = float(round(rate))
    return (whole if abs(rate - whole) <= _RATE_DIGITS * rate else rate), start


def _layout(
    path: PathLike, group: Any, names: Sequence[str] | None
) -> tuple[LdvLayout, list[Any], list[float]]:
    channels = list(group.channels())
    label = f"{path}: group {group.name!r}"
    if not channels:
        raise InputError(f"{label}: no channel")
    if len(channels) > MAX_CHANNELS:
        raise InputError(f"{label}: {len(channels)} channels, at most {MAX_CHANNELS} LDV channels")
    if names is not None and len(names) != len(channels):
        raise InputError(f"{label}: {len(names)} channel names for {len(channels)} channels")
    first = f"{label}, channel {channels[0].name!r}"
    rate, start = _waveform(first, channels[0])
    factors = []
    for channel in channels:
        where = f"{label}, channel {channel.name!r}"
        _numeric(where, channel)
        if _waveform(where, channel) != (rate, start):
            raise InputError(f"{where}: another wf_increment or wf_start_offset than {first}")
        if len(channel) != len(channels[0]):
            raise InputError(
                f"{where}: {len(channel)} samples, channel {channels[0].name!r} has "
                f"{len(channels[0])}"
            )
        factors.append(_unit_factor(where, channel))
    if len(channels[0]) < 2:
        raise InputError(f"{label}: {len(channels[0])} sample(s); at least 2 are needed")
    given = (
        tuple(str(n) for n in names)
        if names is not None
        else (tuple(str(c.name) for c in channels))
    )
    layout = LdvLayout(len(channels[0]), rate, given, start)
    return layout, channels, factors


def _blocks(
    path: PathLike, channels: list[Any], factors: list[float], n: int, scale: float
) -> Iterator[NDArray[np.float64]]:
    for lo in range(0, n, BLOCK_ROWS):
        length = min(BLOCK_ROWS, n - lo)
        block = np.empty((length, len(channels)))
        for j, (channel, factor) in enumerate(zip(channels, factors, strict=True)):
            try:
                column = np.asarray(channel.read_data(lo, length), dtype=np.float64)
            except (OSError, ValueError, KeyError, IndexError, struct.error, EOFError) as exc:
                raise InputError(
                    f"{path}: channel {channel.name!r}: cannot read samples {lo}… ({exc})"
                ) from None
            if column.size != length:
                raise InputError(
                    f"{path}: channel {channel.name!r}: {column.size} samples at {lo}, "
                    f"{length} declared (truncated or corrupt)"
                )
            if np.isinf(column).any():
                row = lo + int(np.flatnonzero(np.isinf(column))[0])
                raise InputError(f"{path}: channel {channel.name!r}: sample {row} is Inf")
            block[:, j] = column * (factor * scale)
        yield block


def _telemetry(path: PathLike, tdms: Any, group_name: str) -> Any:
    """A reader of the telemetry group (``None`` if the file has no such group)."""
    if group_name not in [g.name for g in tdms.groups()]:
        return None
    group = tdms[group_name]
    label = f"{path}: group {group_name!r}"
    present = {c.name: c for c in group.channels()}
    if "time_s" not in present:
        raise InputError(f"{label}: no 'time_s' channel (channels: {', '.join(present)})")

    def read(defaults: dict[str, float]) -> Telemetry:
        columns = {}
        for name in ("time_s", *TELEMETRY_FIELDS):
            if name in present:
                _numeric(f"{label}, channel {name!r}", present[name])
                columns[name] = np.asarray(present[name][:], dtype=np.float64)
        time_s = columns.pop("time_s")
        return telemetry_from_columns(label, time_s, columns, defaults)

    return read


def import_tdms(
    tdms_path: PathLike,
    output_path: PathLike,
    options: ImportOptions,
    *,
    ldv_group: str = DEFAULT_LDV_GROUP,
    telemetry_group: str = DEFAULT_TELEMETRY_GROUP,
    channel_names: Sequence[str] | None = None,
    velocity_scale: float = 1.0,
    progress: Any = None,
) -> RecordingInfo:
    """Convert a TDMS file (layout in the module docstring) to a recording at
    ``output_path``; returns the written file's summary. ``progress(rows_done, rows)`` is
    called after each block (the command line stops there on Ctrl-C)."""
    if not Path(tdms_path).is_file():
        raise InputError(f"{tdms_path}: no such file")
    check_scale(tdms_path, velocity_scale)
    check_segments(tdms_path)
    try:
        from nptdms import TdmsFile  # a dependency of augerviz, imported for this format only
    except ImportError:
        raise InputError(
            f"{tdms_path}: reading TDMS files needs the 'npTDMS' package (pip install npTDMS)"
        ) from None
    # npTDMS logs a warning and reads on where a file is damaged; the segment walk above
    # refuses those files, so its log adds nothing for a user.
    logging.getLogger("nptdms").setLevel(logging.ERROR)
    try:
        tdms_cm = TdmsFile.open(tdms_path)
    except Exception as exc:  # npTDMS raises ValueError, KeyError, struct.error on bad input
        raise InputError(f"{tdms_path}: cannot read as TDMS ({exc})") from None
    with tdms_cm as tdms:
        layout, channels, factors = _layout(
            tdms_path, _group(tdms_path, tdms, ldv_group), channel_names
        )
        found = _telemetry(tdms_path, tdms, telemetry_group)
        telemetry = options.telemetry_for(
            layout.n_samples, layout.start_time_s, layout.sample_rate_hz, tdms_path, found
        )
        blocks = _blocks(tdms_path, channels, factors, layout.n_samples, velocity_scale)
        return options.write_blocks(
            blocks, layout, telemetry, tdms_path, output_path, progress=progress
        )
