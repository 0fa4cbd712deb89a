"""The model database on disk: one HDF5 file, a group per condition, with the sampling spec
and the model constants it was built with (so stale networks and databases are refused)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from augerviz.diagnostics.database import COLUMNS, Database, DatabaseSpec, model_constants
from augerviz.errors import InputError
from augerviz.models.faults import (
    CONDITIONS,
)

__all__ = ["read_database", "read_model_constants", "write_database"]


FORMAT = "augerviz-database-1"


def write_database(db: Database, path: str | os.PathLike[str]) -> Path:
    """Write ``db`` as HDF5: one group per condition with a dataset per column; the sampling
    spec, the model constants and each group's parameter ranges as attributes. Atomic: a
    temporary file in the same directory, then ``os.replace``."""
    import h5py

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    os.chmod(tmp, 0o644)
    try:
        with h5py.File(tmp, "w") as h5:
            h5.attrs["format"] = FORMAT
            h5.attrs["spec"] = json.dumps(db.spec.to_json())
            h5.attrs["model_constants"] = json.dumps(model_constants())
            h5.attrs["columns"] = json.dumps(list(COLUMNS))
            for name in db.spec.conditions:
                part = db.rows_of(name)
                group = h5.create_group(name)
                group.attrs["condition_index"] = CONDITIONS.index(name)
                group.attrs["rows"] = len(part)
                for key in COLUMNS:
                    group.create_dataset(key, data=part[key], compression="gzip", shuffle=True)
                    finite = part[key][np.isfinite(part[key])]
                    if finite.size:
                        group.attrs[f"{key}_range"] = [float(finite.min()), float(finite.max())]
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def read_database(path: str | os.PathLike[str]) -> Database:
    """Read a database written by :func:`write_database`."""
    import h5py

    source = Path(path)
    if not source.is_file():
        raise InputError(f"database {source}: no such file")
    try:
        with h5py.File(source, "r") as h5:
            if h5.attrs.get("format") != FORMAT:
                raise InputError(f"database {source}: not an {FORMAT} file")
            spec = DatabaseSpec.from_json(json.loads(h5.attrs["spec"]))
            conds: list[npt.NDArray[np.int64]] = []
            cols: dict[str, list[npt.NDArray[np.float64]]] = {k: [] for k in COLUMNS}
            for name in spec.conditions:
                group = h5[name]
                conds.append(np.full(int(group.attrs["rows"]), CONDITIONS.index(name), np.int64))
                for key in COLUMNS:
                    cols[key].append(np.asarray(group[key], dtype=float))
    except OSError as exc:
        raise InputError(f"database {source}: cannot be read as HDF5 ({exc})") from None
    return Database(
        spec,
        np.concatenate(conds).astype(np.int64),
        {k: np.concatenate(v) for k, v in cols.items()},
    )


def read_model_constants(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The model constants stored with a database file."""
    import h5py

    with h5py.File(Path(path), "r") as h5:
        return dict(json.loads(h5.attrs["model_constants"]))
