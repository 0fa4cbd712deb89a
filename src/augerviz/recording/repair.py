"""Repair of a live recording whose writer died (:mod:`augerviz.recording.live`): rewritten as
an ordinary complete file that every HDF5 tool opens, atomically; and the directory ``fsync``
that makes such a rename durable (shared with the live writer).
"""

from __future__ import annotations

import os
import secrets
import time
from pathlib import Path

import h5py
import numpy as np

from augerviz.errors import InputError
from augerviz.recording.validation import COMPLETE, TABLES, common_rows

__all__ = ["fsync_directory", "repair_recording"]


def fsync_directory(directory: Path) -> None:
    """Make a rename in ``directory`` durable (``fsync`` of the directory, where possible)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - some platforms cannot open directories
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def repair_recording(path: str | os.PathLike[str], *, min_idle_s: float = 2.0) -> bool:
    """Make a live recording whose writer died a normal complete file; True if it was rewritten.

    The reader opens such a file as it is (SWMR reading), but HDF5 tools that open files the
    ordinary way refuse it while its superblock still says "open for write" (``h5clear -s``).
    The repair copies every object and attribute into a new ordinary file with
    ``complete = 1`` and renames it onto ``path`` (atomic). A complete file is left alone;
    a file modified less than ``min_idle_s`` ago is refused (its writer may still be alive).
    """
    from augerviz.recording.reader import Recording

    label = os.fspath(path)
    with Recording.open(path) as recording:
        complete = recording.info.complete
    target = Path(path)
    if complete and _opens_plainly(target):
        return False
    idle_s = time.time() - target.stat().st_mtime
    if idle_s < min_idle_s:
        raise InputError(
            f"{label}: modified {idle_s:.1f} s ago, its writer may still be running; "
            "stop it (or wait) before repairing"
        )
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
    try:
        with h5py.File(target, "r", swmr=True) as src, h5py.File(tmp, "x") as dst:
            for key, value in src.attrs.items():
                dst.attrs[key] = value
            for name in src:
                src.copy(src[name], dst, name=name)
            for group in TABLES:
                _cut_to_common_length(dst, group)
            dst.attrs[COMPLETE] = np.int64(1)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputError(f"{label}: cannot repair ({exc})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_directory(target.parent)
    return True


def _cut_to_common_length(f: h5py.File, group: str) -> None:
    """A live writer extends a table's columns one after the other, and one killed between two
    leaves them of unequal length; the reader takes their common length while the file is
    incomplete, a complete file must agree: the longer columns are cut to it."""
    rows = common_rows(f, group)
    if rows is None:
        return
    for name in TABLES[group]:
        ds = f.get(f"{group}/{name}")
        if isinstance(ds, h5py.Dataset) and ds.ndim == 1 and ds.shape[0] > rows:
            ds.resize((rows,))


def _opens_plainly(target: Path) -> bool:
    try:
        with h5py.File(target, "r"):
            return True
    except OSError:
        return False
