"""The v1 layout of a recording on disk: the datasets a new file starts with, empty and
resizable (rows are appended by resizing), their chunking and their compression.

The batch writer (:class:`~augerviz.recording.writer.RecordingWriter`), the live writer
(:class:`~augerviz.recording.live.LiveRecordingWriter`) and the header check
(:mod:`augerviz.recording.header`) all lay a file out through here, so every file the package
writes has the same layout (read by :mod:`augerviz.recording.reader`).
"""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np
from numpy.typing import DTypeLike

from augerviz.recording.drill_profile import DrillProfile, write_profile
from augerviz.recording.types import FORMAT_NAME, FORMAT_VERSION, TELEMETRY_FIELDS

__all__ = [
    "COMPRESSION",
    "LDV_CHUNK_ROWS",
    "TABLE_CHUNK_ROWS",
    "TRUTH_COLUMNS",
    "create_layout",
    "create_table",
    "create_truth_tables",
]

#: Rows per HDF5 chunk of ``/ldv/velocity`` (the unit of compression and of streamed reads).
LDV_CHUNK_ROWS = 16384
TABLE_CHUNK_ROWS = 1024
TRUTH_COLUMNS = ("time_s", "condition", "severity", "location_m")
#: HDF5 filters of every dataset when compressing (gzip level 4 after byte shuffling).
COMPRESSION: dict[str, Any] = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def create_layout(
    f: h5py.File,
    *,
    names: tuple[str, ...],
    rate_hz: float,
    position_m: float,
    title: str,
    site: str,
    teeth: int,
    start_s: float,
    dtype: np.dtype[Any],
    filters: dict[str, Any],
    drill_profile: DrillProfile | None = None,
) -> None:
    """Root attributes, an empty resizable ``/ldv/velocity`` with its attributes, the empty
    ``/telemetry`` columns (the v1 layout; rows are appended by resizing) and the optional
    ``/drill_profile``."""
    f.attrs["format"] = FORMAT_NAME
    f.attrs["format_version"] = np.int64(FORMAT_VERSION)
    f.attrs["title"] = str(title)
    f.attrs["site"] = str(site)
    f.attrs["gear_teeth"] = np.int64(teeth)
    velocity = f.create_dataset(
        "ldv/velocity",
        shape=(0, len(names)),
        maxshape=(None, len(names)),
        chunks=(LDV_CHUNK_ROWS, len(names)),
        dtype=dtype,
        **filters,
    )
    velocity.attrs["sample_rate_hz"] = float(rate_hz)
    velocity.attrs["channel_names"] = np.array(names, dtype=h5py.string_dtype())
    velocity.attrs["sensor_position_m"] = float(position_m)
    velocity.attrs["start_time_s"] = float(start_s)
    velocity.attrs["units"] = "m/s"
    for name in ("time_s", *TELEMETRY_FIELDS):
        create_table(f, "telemetry", name, np.float64, filters)
    if drill_profile is not None:
        write_profile(f, drill_profile)


def create_table(
    f: h5py.File, group: str, name: str, dtype: DTypeLike, filters: dict[str, Any]
) -> h5py.Dataset:
    """An empty resizable 1-D column ``group/name``."""
    return f.create_dataset(
        f"{group}/{name}",
        shape=(0,),
        maxshape=(None,),
        chunks=(TABLE_CHUNK_ROWS,),
        dtype=dtype,
        **filters,
    )


def create_truth_tables(f: h5py.File, filters: dict[str, Any]) -> None:
    """The empty ``/truth`` columns."""
    for name in TRUTH_COLUMNS:
        dtype = h5py.string_dtype() if name == "condition" else np.float64
        create_table(f, "truth", name, dtype, filters)
