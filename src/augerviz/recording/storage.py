"""What a recording may declare, checked against what it stores, before any sample is read.

An HDF5 file can declare a dataset of any shape and store nothing: a chunked dataset whose
chunks were never written reads back as its fill value, so a 43 KB file can declare 10¹²
samples and cost hours to scan. Validation therefore trusts only what is *stored*
(:func:`check_stored`):

- at most :data:`MAX_LDV_VALUES` LDV values (samples × channels) and :data:`MAX_TABLE_ROWS`
  telemetry or truth rows, whatever is stored;
- every chunk of a chunked dataset allocated (``get_num_chunks``), all the bytes of a
  contiguous one (``get_storage_size``);
- the declared bytes at most :data:`MAX_COMPRESSION_RATIO` times the stored bytes (gzip, the
  writer's filter, tops out near 1032:1; all-zero float32 with shuffle + gzip gives ~920:1);
- no external raw-data files, virtual datasets or external links: a recording is one file,
  and reading it never opens another.

So the work of a validation scan is bounded by the file's size: it decompresses at most
:data:`MAX_COMPRESSION_RATIO` bytes per stored byte and never more than :data:`MAX_LDV_VALUES`
values, one block (2²¹ values, 16 MB as float64) in memory at a time.
"""

from __future__ import annotations

import math

import h5py

from augerviz.errors import InputError

__all__ = [
    "MAX_ATTRIBUTE_VALUES",
    "MAX_CHANNELS",
    "MAX_COMPRESSION_RATIO",
    "MAX_LDV_VALUES",
    "MAX_TABLE_ROWS",
    "ValidationCancelled",
    "check_attribute_size",
    "check_link",
    "check_stored",
]

#: Most LDV values (samples × channels) a recording may declare: 2³³ ≈ 8.6e9, i.e. 33 days of
#: 3 channels at 1 kHz (32 GiB as float32).
MAX_LDV_VALUES = 1 << 33
#: Most LDV channels (the paper's sensor has 3).
MAX_CHANNELS = 64
#: Most rows of a telemetry or truth column (held in memory: 10⁷ rows × 8 columns = 640 MB).
MAX_TABLE_ROWS = 10_000_000
#: Most declared bytes per stored byte (gzip's ceiling is ~1032:1).
MAX_COMPRESSION_RATIO = 1100
#: Most values in one attribute (channel names, text): a large attribute is not a header.
MAX_ATTRIBUTE_VALUES = 4096


class ValidationCancelled(InputError):  # noqa: N818 (a stop, not an error)
    """Validation was stopped by the caller's ``should_stop`` (e.g. the upload was closed)."""


def check_link(group: h5py.Group, name: str) -> None:
    """Refuse ``name`` (a path from ``group``) if any link on the way leads to another file."""
    where = group
    parts = [p for p in name.split("/") if p]
    for i, part in enumerate(parts):
        link = where.get(part, getlink=True)
        if link is None:
            return
        if isinstance(link, h5py.ExternalLink):
            shown = "/" + "/".join(parts[: i + 1])
            raise InputError(
                f"{shown} is an external link to {link.filename!r}: a recording is one file"
            )
        if i < len(parts) - 1:
            where = where.get(part)
            if not isinstance(where, h5py.Group):
                return


def check_stored(ds: h5py.Dataset, max_values: int) -> None:
    """Refuse ``ds`` if it declares more than ``max_values`` values or more than it stores."""
    declared_values = math.prod(int(n) for n in ds.shape)
    if declared_values > max_values:
        raise InputError(
            f"{ds.name} declares shape {ds.shape} ({declared_values:.3g} values), more than "
            f"the {max_values:.3g} a recording may hold"
        )
    if ds.is_virtual:
        raise InputError(f"{ds.name} is a virtual dataset: a recording stores its own data")
    if ds.external:
        raise InputError(f"{ds.name} keeps its data in external files: a recording is one file")
    declared = declared_values * ds.dtype.itemsize
    if declared == 0:
        return
    stored = int(ds.id.get_storage_size())
    if ds.chunks:
        expected = math.prod(math.ceil(n / c) for n, c in zip(ds.shape, ds.chunks, strict=True))
        allocated = int(ds.id.get_num_chunks())
        if allocated < expected:
            raise InputError(
                f"{ds.name} declares shape {ds.shape} but stores only {allocated} of its "
                f"{expected} chunks (the rest was never written)"
            )
    elif stored < declared:
        raise InputError(
            f"{ds.name} declares shape {ds.shape} ({declared} bytes) but stores {stored} bytes"
        )
    if declared > MAX_COMPRESSION_RATIO * stored:
        raise InputError(
            f"{ds.name} declares {declared} bytes in {stored} stored: a compression ratio above "
            f"{MAX_COMPRESSION_RATIO}:1 is refused"
        )


def check_attribute_size(obj: h5py.HLObject, name: str, where: str) -> None:
    """Refuse an attribute holding more than :data:`MAX_ATTRIBUTE_VALUES` values."""
    size = math.prod(int(n) for n in (obj.attrs.get_id(name).shape or ()))
    if size > MAX_ATTRIBUTE_VALUES:
        raise InputError(
            f"attribute '{name}' on {where} holds {size} values (at most {MAX_ATTRIBUTE_VALUES})"
        )
