"""Import of MATLAB ``.mat`` files (v5/v7 with ``scipy.io``; v7.3, which is HDF5, with
``h5py``) into an ``augerviz.recording`` file.

Variables
    ``velocity``: samples × channels (a vector is one channel), real, m/s (times
    ``velocity_scale``); NaN is a dropout, Inf is refused. ``sample_rate_hz`` (a scalar), or
    ``time_s`` (one uniform stamp per sample, inferred as for CSV: whole hertz where that fits);
    ``start_time_s`` (scalar, default 0, or the first ``time_s``). Optional
    ``channel_names`` (a cell array of names, or a char matrix, one name a row; default
    ``lateral_x``, ``lateral_y``, ``axial`` for three channels, else ``ch1`` …). Optional
    ``telemetry``: a struct whose fields carry the telemetry column names (``time_s``,
    ``depth_m``, …; other fields are ignored), used when no telemetry CSV is given; its
    absent fields take the constants.

A v7.3 file is streamed: ``velocity`` is read :data:`BLOCK_ROWS` samples at a time. No
variable may declare more bytes than the file could hold compressed
(:data:`~augerviz.recording.storage.MAX_COMPRESSION_RATIO` times its size), so no header can
make the import allocate or decompress without bound. MATLAB
writes HDF5 column-major, so a samples × channels matrix is stored as channels × samples.
A chunked ``velocity`` must store all its chunks (HDF5 reads a missing one as zeros: a file
that declares more than it stores) and a contiguous one must fit in the file. A v5/v7 file
is read whole by ``scipy.io.loadmat``, after its declared shapes were read from its headers
(``whosmat``) and checked against :data:`~augerviz.recording.storage.MAX_LDV_VALUES`.
Bad input raises :class:`~augerviz.errors.InputError` ``"<file>: <variable>: <problem>"``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.recording.importers import (
    DEFAULT_TIME_TOLERANCE,
    ImportOptions,
    LdvLayout,
    PathLike,
    check_scale,
    telemetry_from_columns,
    uniform_rate,
)
from augerviz.recording.reader import TELEMETRY_FIELDS, RecordingInfo, Telemetry
from augerviz.recording.storage import MAX_COMPRESSION_RATIO, MAX_LDV_VALUES

__all__ = ["BLOCK_ROWS", "import_mat", "mat_version"]

#: Samples read at a time from a v7.3 ``velocity``.
BLOCK_ROWS = 1 << 18
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_THREE = ("lateral_x", "lateral_y", "axial")
_MAX_CHANNELS = 64
_Found = Callable[[dict[str, float]], Telemetry] | None


def mat_version(path: PathLike) -> str:
    """``"7.3"`` (HDF5, MATLAB's 512-byte header first), ``"5"`` (v5/v7) or
    :class:`InputError`. v4 files are refused."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(528)
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if head[512:520] == _HDF5_SIGNATURE or head[:8] == _HDF5_SIGNATURE:
        return "7.3"
    if len(head) >= 128 and head[:6] == b"MATLAB" and head[126:128] in (b"IM", b"MI"):
        return "5"
    raise InputError(f"{path}: not a MATLAB v5, v7 or v7.3 file")


def _default_names(n: int) -> tuple[str, ...]:
    return _THREE if n == 3 else tuple(f"ch{i + 1}" for i in range(n))


def _check_names(path: PathLike, names: Sequence[str], n: int) -> tuple[str, ...]:
    out = tuple(str(x).strip() for x in names)
    if len(out) != n:
        raise InputError(f"{path}: channel_names: {len(out)} names for {n} channels")
    if len(set(out)) != n or not all(out):
        raise InputError(f"{path}: channel_names must be distinct and non-empty: {list(out)}")
    return out


def _orientation(path: PathLike, rows: int, cols: int) -> None:
    if cols > _MAX_CHANNELS:
        hint = " (transpose it)" if rows <= _MAX_CHANNELS else ""
        raise InputError(
            f"{path}: velocity is {rows} × {cols}: expected samples × channels, at most "
            f"{_MAX_CHANNELS} channels{hint}"
        )
    if rows * cols > MAX_LDV_VALUES:
        raise InputError(f"{path}: velocity holds {rows * cols} values, more than {MAX_LDV_VALUES}")
    if rows < 2:
        raise InputError(f"{path}: velocity has {rows} sample(s); at least 2 are needed")


def _check_declared(path: PathLike, name: str, declared_bytes: int) -> None:
    """Refuse a variable that declares more than the file could hold, compressed: reading
    it would decompress or allocate far beyond the file (a hostile or corrupt header)."""
    size = Path(path).stat().st_size
    if declared_bytes > MAX_COMPRESSION_RATIO * max(size, 1):
        raise InputError(
            f"{path}: {name} declares {declared_bytes} bytes, more than a {size}-byte file "
            f"can hold even compressed {MAX_COMPRESSION_RATIO:g}:1 (corrupt)"
        )


def _scalar(path: PathLike, name: str, value: Any) -> float:
    array = np.asarray(value)
    if array.size != 1 or array.dtype.kind not in "fiu":
        raise InputError(f"{path}: {name} must be a real scalar, got shape {array.shape}")
    out = float(array.ravel()[0])
    if not math.isfinite(out):
        raise InputError(f"{path}: {name} = {out!r} is not finite")
    return out


def _rate(
    path: PathLike, variables: dict[str, Any], n: int, tolerance: float
) -> tuple[float, float]:
    """Rate and start time from ``sample_rate_hz`` (+ ``start_time_s``) or ``time_s``."""
    if "sample_rate_hz" in variables:
        rate = _scalar(path, "sample_rate_hz", variables["sample_rate_hz"]())
        if rate <= 0.0:
            raise InputError(f"{path}: sample_rate_hz = {rate!r} must be positive")
        start = 0.0
        if "start_time_s" in variables:
            start = _scalar(path, "start_time_s", variables["start_time_s"]())
        return rate, start
    if "time_s" not in variables:
        raise InputError(f"{path}: no 'sample_rate_hz' and no 'time_s' variable")
    time_s = np.asarray(variables["time_s"](), dtype=np.float64).ravel()
    if time_s.size != n:
        raise InputError(f"{path}: time_s has {time_s.size} stamps for {n} velocity samples")
    if not np.isfinite(time_s).all():
        raise InputError(f"{path}: time_s holds a value that is not finite")
    return uniform_rate(f"{path}: time_s", time_s, None, tolerance), float(time_s[0])


def _checked_block(path: PathLike, block: NDArray[Any], lo: int) -> NDArray[np.float64]:
    if np.iscomplexobj(block):
        raise InputError(f"{path}: velocity is complex; a velocity must be real")
    out = np.asarray(block, dtype=np.float64)
    if np.isinf(out).any():
        row = lo + int(np.flatnonzero(np.isinf(out).any(axis=1))[0])
        raise InputError(f"{path}: velocity: sample {row} is Inf")
    return out


def _telemetry_reader(path: PathLike, fields: dict[str, Callable[[], Any]] | None) -> _Found:
    if fields is None:
        return None
    label = f"{path}: telemetry"
    if "time_s" not in fields:
        raise InputError(f"{label}: no 'time_s' field (fields: {', '.join(fields)})")

    def read(defaults: dict[str, float]) -> Telemetry:
        columns = {}
        for name in TELEMETRY_FIELDS:
            if name in fields:
                values = np.asarray(fields[name]())
                if values.dtype.kind not in "fiu":
                    raise InputError(f"{label}.{name}: holds {values.dtype}, not numbers")
                columns[name] = values.astype(np.float64).ravel()
        time_s = np.asarray(fields["time_s"](), dtype=np.float64).ravel()
        return telemetry_from_columns(label, time_s, columns, defaults)

    return read


# --- v5 / v7 (scipy.io) --------------------------------------------------------------------


def _read_v5(path: PathLike) -> dict[str, Any]:
    import scipy.io

    try:
        declared = {name: shape for name, shape, _ in scipy.io.whosmat(path)}
    except Exception as exc:  # scipy raises ValueError, TypeError, zlib.error on bad input
        raise InputError(f"{path}: cannot read as a MAT file ({exc})") from None
    if "velocity" not in declared:
        raise InputError(f"{path}: no 'velocity' variable (variables: {', '.join(declared)})")
    for name, dims in declared.items():
        _check_declared(path, name, 16 * math.prod(dims))  # up to complex double
    shape = declared["velocity"]
    if len(shape) > 2:
        raise InputError(f"{path}: velocity has {len(shape)} dimensions; 2 expected")
    _orientation(path, shape[0], shape[1] if len(shape) == 2 else 1)
    try:
        return dict(scipy.io.loadmat(path, simplify_cells=True, mat_dtype=False))
    except Exception as exc:  # a file cut short: ValueError, OSError, zlib.error
        raise InputError(
            f"{path}: cannot read as a MAT file, truncated or corrupt "
            f"({' '.join(str(exc).split())})"
        ) from None


def _constant(value: Any) -> Callable[[], Any]:
    """A variable already in memory, read as the v7.3 variables are: on demand."""
    return lambda: value


def _names_v5(path: PathLike, value: Any) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, list | tuple):
        return [str(v) for v in value]
    array = np.asarray(value)
    if array.dtype.kind == "U":
        return [str(v) for v in array.ravel()]
    if array.dtype == object:
        return [str(v) for v in array.ravel()]
    raise InputError(f"{path}: channel_names must be a cell array of names or a char matrix")


def _import_v5(
    path: PathLike,
    names: Sequence[str] | None,
    scale: float,
    tolerance: float,
) -> tuple[LdvLayout, Iterator[NDArray[np.float64]], _Found]:
    data = _read_v5(path)
    velocity = np.asarray(data["velocity"])
    if velocity.ndim == 1:
        velocity = velocity[:, None]
    if velocity.dtype.kind not in "fiuc":
        raise InputError(f"{path}: velocity holds {velocity.dtype}, not numbers")
    n, m = velocity.shape
    variables = {k: _constant(v) for k, v in data.items()}
    rate, start = _rate(path, variables, n, tolerance)
    if names is None and "channel_names" in data:
        names = _names_v5(path, data["channel_names"])
    channel_names = _default_names(m) if names is None else _check_names(path, names, m)
    found = None
    if "telemetry" in data:
        struct = data["telemetry"]
        if not isinstance(struct, dict):
            raise InputError(f"{path}: telemetry must be a struct (one element)")
        found = _telemetry_reader(path, {k: _constant(v) for k, v in struct.items()})

    def blocks() -> Iterator[NDArray[np.float64]]:
        for lo in range(0, n, BLOCK_ROWS):
            yield _checked_block(path, velocity[lo : lo + BLOCK_ROWS], lo) * scale

    return LdvLayout(n, rate, channel_names, start), blocks(), found


# --- v7.3 (HDF5) ---------------------------------------------------------------------------


def _h5_text(path: PathLike, f: Any, obj: Any) -> str:
    """A MATLAB char array (uint16 code units) as text."""
    import h5py

    if isinstance(obj, h5py.Reference):
        obj = f[obj]
    if obj.attrs.get("MATLAB_class", b"") not in (b"char", "char"):
        raise InputError(f"{path}: channel_names: a name is not a char array")
    codes = np.asarray(obj[()]).ravel()
    if codes.size > 256:
        raise InputError(f"{path}: channel_names: a name of {codes.size} characters")
    return "".join(chr(int(c)) for c in codes)


def _names_v73(path: PathLike, f: Any) -> list[str]:
    ds = f["channel_names"]
    kind = ds.attrs.get("MATLAB_class", b"")
    kind = kind.decode() if isinstance(kind, bytes) else str(kind)
    if ds.size > _MAX_CHANNELS * 256:
        raise InputError(f"{path}: channel_names holds {ds.size} elements")
    if kind == "cell":
        return [_h5_text(path, f, ref) for ref in np.asarray(ds[()]).T.ravel()]
    if kind == "char":  # a char matrix, names as rows; stored transposed
        codes = np.asarray(ds[()]).T
        codes = codes.reshape(1, -1) if codes.ndim == 1 else codes
        return ["".join(chr(int(c)) for c in row).rstrip() for row in codes]
    raise InputError(f"{path}: channel_names must be a cell array of names or a char matrix")


def _stored_fully(path: PathLike, ds: Any) -> None:
    """Refuse a dataset that declares more than the file stores."""
    size = Path(path).stat().st_size
    if ds.chunks is None:
        offset = ds.id.get_offset()
        if offset is None or offset + ds.size * ds.dtype.itemsize > size:
            raise InputError(
                f"{path}: velocity: {ds.size * ds.dtype.itemsize} bytes declared, "
                f"the file holds {size} (truncated)"
            )
        return
    expected = math.prod(math.ceil(a / c) for a, c in zip(ds.shape, ds.chunks, strict=True))
    stored = ds.id.get_num_chunks()
    if stored != expected:
        raise InputError(
            f"{path}: velocity: {stored} of its {expected} chunks are stored (truncated)"
        )


def _import_v73(
    path: PathLike, f: Any, names: Sequence[str] | None, scale: float, tolerance: float
) -> tuple[LdvLayout, Iterator[NDArray[np.float64]], _Found]:
    import h5py

    if "velocity" not in f:
        raise InputError(f"{path}: no 'velocity' variable (variables: {', '.join(f)})")
    ds = f["velocity"]
    if not isinstance(ds, h5py.Dataset) or ds.ndim > 2:
        raise InputError(f"{path}: velocity must be a numeric matrix")
    if ds.dtype.kind not in "fiu":
        raise InputError(f"{path}: velocity holds {ds.dtype}, not real numbers")
    # MATLAB's column-major layout: a samples × channels matrix is stored channels × samples.
    m, n = (1, ds.shape[0]) if ds.ndim == 1 else ds.shape
    _orientation(path, n, m)
    _check_declared(path, "velocity", ds.size * ds.dtype.itemsize)
    _stored_fully(path, ds)

    def scalar(name: str) -> Callable[[], Any]:
        def read() -> Any:
            item = f[name]
            if not isinstance(item, h5py.Dataset):
                raise InputError(f"{path}: {name} must be a numeric variable")
            _check_declared(path, name, item.size * item.dtype.itemsize)
            return item[()]

        return read

    variables = {k: scalar(k) for k in f if not k.startswith("#")}
    rate, start = _rate(path, variables, n, tolerance)
    if names is None and "channel_names" in f:
        names = _names_v73(path, f)
    channel_names = _default_names(m) if names is None else _check_names(path, names, m)
    found = None
    if "telemetry" in f:
        group = f["telemetry"]
        if not isinstance(group, h5py.Group):
            raise InputError(f"{path}: telemetry must be a struct")
        found = _telemetry_reader(path, {k: scalar(f"telemetry/{k}") for k in group})

    def blocks() -> Iterator[NDArray[np.float64]]:
        for lo in range(0, n, BLOCK_ROWS):
            try:
                raw = ds[lo : lo + BLOCK_ROWS] if ds.ndim == 1 else ds[:, lo : lo + BLOCK_ROWS].T
            except (OSError, ValueError) as exc:  # a chunk past the end, a bad filter
                raise InputError(
                    f"{path}: velocity: cannot read samples {lo}… ({' '.join(str(exc).split())})"
                ) from None
            raw = raw.reshape(-1, 1) if raw.ndim == 1 else raw
            yield _checked_block(path, raw, lo) * scale

    return LdvLayout(n, rate, channel_names, start), blocks(), found


def import_mat(
    mat_path: PathLike,
    output_path: PathLike,
    options: ImportOptions,
    *,
    channel_names: Sequence[str] | None = None,
    velocity_scale: float = 1.0,
    time_tolerance: float = DEFAULT_TIME_TOLERANCE,
    progress: Callable[[int, int], None] | None = None,
) -> RecordingInfo:
    """Convert a MAT file (variables in the module docstring) to a recording at
    ``output_path``; returns the written file's summary. ``progress(rows_done, rows)`` is
    called after each block (the command line stops there on Ctrl-C)."""
    if not Path(mat_path).is_file():
        raise InputError(f"{mat_path}: no such file")
    check_scale(mat_path, velocity_scale)
    with contextlib.ExitStack() as stack:
        if mat_version(mat_path) == "5":
            layout, blocks, found = _import_v5(
                mat_path, channel_names, velocity_scale, time_tolerance
            )
        else:
            layout, blocks, found = _open_v73(
                stack, mat_path, channel_names, velocity_scale, time_tolerance
            )
        telemetry = options.telemetry_for(
            layout.n_samples, layout.start_time_s, layout.sample_rate_hz, mat_path, found
        )
        return options.write_blocks(
            blocks, layout, telemetry, mat_path, output_path, progress=progress
        )


def _open_v73(
    stack: contextlib.ExitStack[Any],
    path: PathLike,
    names: Sequence[str] | None,
    scale: float,
    tolerance: float,
) -> tuple[LdvLayout, Iterator[NDArray[np.float64]], _Found]:
    import h5py

    try:
        f = stack.enter_context(h5py.File(path, "r"))
    except OSError as exc:  # a file cut short: its superblock points past the end
        raise InputError(f"{path}: cannot read as a MAT v7.3 (HDF5) file ({exc})") from None
    try:
        return _import_v73(path, f, names, scale, tolerance)
    except InputError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: cannot read ({' '.join(str(exc).split())})") from None
