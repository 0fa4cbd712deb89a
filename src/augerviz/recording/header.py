"""The header of a recording: what it says about itself before any sample
(:class:`RecordingHeader`, the v1 root and LDV attributes), laid out in a new file and checked
as the reader would check it.

A header is checked on a one-sample in-memory probe file read back by
:func:`~augerviz.recording.validation.load_header`, so a bad one raises the reader's own
:class:`~augerviz.errors.InputError` before any file is created (see
:class:`~augerviz.recording.live.LiveRecordingWriter`).
"""

from __future__ import annotations

import math
import secrets
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from augerviz.errors import InputError
from augerviz.recording.bounds import MAX_AUGER_LENGTH_M
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.layout import create_layout
from augerviz.recording.types import DEFAULT_GEAR_TEETH, TELEMETRY_FIELDS
from augerviz.recording.validation import load_header

__all__ = ["RecordingHeader", "check_header", "create_header_layout"]


@dataclass(frozen=True)
class RecordingHeader:
    """What a recording says about itself before any sample: the v1 root and LDV attributes."""

    sample_rate_hz: float
    channel_names: tuple[str, ...]
    sensor_position_m: float
    title: str
    site: str
    gear_teeth: int = DEFAULT_GEAR_TEETH
    start_time_s: float = 0.0
    #: The drill the recording comes from (the optional ``/drill_profile`` group).
    drill_profile: DrillProfile | None = None


def create_header_layout(
    f: h5py.File, header: RecordingHeader, dtype: np.dtype[Any], filters: dict[str, Any]
) -> None:
    """The v1 layout of a new file (:func:`~augerviz.recording.layout.create_layout`) with
    ``header``'s attributes."""
    create_layout(
        f,
        names=tuple(header.channel_names),
        rate_hz=header.sample_rate_hz,
        position_m=header.sensor_position_m,
        title=header.title,
        site=header.site,
        teeth=header.gear_teeth,
        start_s=header.start_time_s,
        dtype=dtype,
        filters=filters,
        drill_profile=header.drill_profile,
    )


def check_header(header: RecordingHeader, dtype: np.dtype[Any]) -> None:
    """Raise the reader's error for a bad header: write it with one sample and one telemetry
    row to an in-memory file and validate that file as the reader would."""
    name = f"augerviz-header-probe-{secrets.token_hex(4)}"
    try:
        probe = h5py.File(name, "w", driver="core", backing_store=False)
    except (OSError, ValueError) as exc:  # pragma: no cover - in-memory files always open
        raise InputError(f"cannot check the header ({exc})") from None
    with probe:
        try:
            create_header_layout(probe, header, dtype, {})
        except (TypeError, ValueError, UnicodeEncodeError) as exc:
            raise InputError(f"the header cannot be stored ({exc})") from None
        start_s = float(header.start_time_s)
        probe["ldv/velocity"].resize(1, axis=0)
        probe["ldv/velocity"][0] = 0.0  # written: the reader refuses unwritten chunks
        for column in ("time_s", *TELEMETRY_FIELDS):
            ds = probe[f"telemetry/{column}"]
            ds.resize(1, axis=0)
            # A drill the reader accepts whatever the header says (the longest auger).
            if column == "time_s":
                ds[0] = start_s if math.isfinite(start_s) else 0.0
            else:
                ds[0] = MAX_AUGER_LENGTH_M if column == "auger_length_m" else 0.0
        load_header(probe, name)
