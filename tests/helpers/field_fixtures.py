"""Field exports written from arrays as acquisition and analysis software write them: NI TDMS
(``npTDMS``'s writer, NI waveform properties), MATLAB v5 (``scipy.io.savemat``) and MATLAB
v7.3 (HDF5 behind MATLAB's 512-byte header, column-major, ``MATLAB_class`` attributes).

Used by the import tests and ``benchmarks/bench_import.py``."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np

from augerviz.recording.importers import ImportOptions
from augerviz.recording.reader import TELEMETRY_FIELDS, Telemetry

#: Samples per TDMS segment and per MAT v7.3 chunk (as a logger writes: in blocks).
SEGMENT_ROWS = 1 << 16


NAMES = ("lateral_x", "lateral_y", "axial")
CONSTANTS = ImportOptions(
    sensor_position_m=0.3, depth_m=0.4, auger_length_m=1.8, rotation_speed_rpm=45.0
)


def samples(n: int = 150_000, channels: int = 3, seed: int = 1) -> np.ndarray:
    x = np.random.default_rng(seed).normal(scale=1e-3, size=(n, channels))
    x[n // 3, 1] = np.nan  # a dropout
    return x


def telemetry(t0: float, t1: float) -> Telemetry:
    t = np.linspace(t0, t1, 12)
    return Telemetry(
        time_s=t,
        depth_m=np.linspace(0.1, 0.3, 12),
        auger_length_m=np.full(12, 1.9),
        rotation_speed_rpm=np.full(12, 40.0),
        auger_torque_Nm=np.linspace(5, 6, 12),
        bit_torque_Nm=np.full(12, math.nan),
        downhole_force_N=np.linspace(100, -20, 12),
        rate_of_penetration_mm_s=np.full(12, 0.02),
    )


def telemetry_columns(telemetry: Telemetry) -> dict[str, np.ndarray]:
    return {name: np.asarray(getattr(telemetry, name)) for name in ("time_s", *TELEMETRY_FIELDS)}


def write_tdms(
    path: Path,
    samples: np.ndarray,
    rate_hz: float,
    names: tuple[str, ...],
    *,
    start_time_s: float = 0.0,
    telemetry: Telemetry | None = None,
    ldv_group: str = "ldv",
    unit: str = "m/s",
) -> Path:
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    props = {"wf_increment": 1.0 / rate_hz, "wf_start_offset": start_time_s, "unit_string": unit}
    with TdmsWriter(path) as writer:
        writer.write_segment([RootObject({"name": path.stem}), GroupObject(ldv_group)])
        for lo in range(0, samples.shape[0], SEGMENT_ROWS):
            block = samples[lo : lo + SEGMENT_ROWS]
            writer.write_segment(
                [
                    ChannelObject(ldv_group, name, np.ascontiguousarray(block[:, j]), props)
                    for j, name in enumerate(names)
                ]
            )
        if telemetry is not None:
            writer.write_segment(
                [ChannelObject("telemetry", k, v) for k, v in telemetry_columns(telemetry).items()]
            )
    return path


def write_mat_v5(
    path: Path,
    samples: np.ndarray,
    rate_hz: float,
    names: tuple[str, ...] | None,
    *,
    start_time_s: float = 0.0,
    telemetry: Telemetry | None = None,
    time_s: np.ndarray | None = None,
) -> Path:
    import scipy.io

    variables: dict[str, object] = {"velocity": samples}
    if time_s is None:
        variables["sample_rate_hz"] = float(rate_hz)
        variables["start_time_s"] = float(start_time_s)
    else:
        variables["time_s"] = time_s
    if names is not None:
        variables["channel_names"] = np.array(names, dtype=object)
    if telemetry is not None:
        variables["telemetry"] = telemetry_columns(telemetry)
    scipy.io.savemat(path, variables, format="5", do_compression=True)
    return path


def _matlab(ds: h5py.Dataset | h5py.Group, kind: str) -> None:
    ds.attrs["MATLAB_class"] = np.bytes_(kind)


def _char(f: h5py.File | h5py.Group, name: str, text: str) -> h5py.Dataset:
    ds = f.create_dataset(name, data=np.array([[ord(c)] for c in text], dtype=np.uint16))
    _matlab(ds, "char")
    return ds


def write_mat_v73(
    path: Path,
    samples: np.ndarray,
    rate_hz: float,
    names: tuple[str, ...] | None,
    *,
    start_time_s: float = 0.0,
    telemetry: Telemetry | None = None,
) -> Path:
    """As MATLAB's ``save -v7.3``: a samples × channels matrix is stored channels × samples."""
    with h5py.File(path, "w", userblock_size=512) as f:
        rows = samples.shape[0]
        velocity = f.create_dataset(
            "velocity",
            shape=(samples.shape[1], rows),
            dtype=samples.dtype,
            chunks=(samples.shape[1], min(rows, SEGMENT_ROWS)),
        )
        for lo in range(0, rows, SEGMENT_ROWS):
            velocity[:, lo : lo + SEGMENT_ROWS] = samples[lo : lo + SEGMENT_ROWS].T
        _matlab(velocity, "double")
        for name, value in (("sample_rate_hz", rate_hz), ("start_time_s", start_time_s)):
            _matlab(f.create_dataset(name, data=np.array([[float(value)]])), "double")
        if names is not None:
            refs = f.require_group("#refs#")
            cells = []
            for i, name in enumerate(names):
                cells.append(_char(refs, f"n{i}", name).ref)
            cell = f.create_dataset("channel_names", data=np.array([cells], dtype=h5py.ref_dtype).T)
            _matlab(cell, "cell")
        if telemetry is not None:
            group = f.create_group("telemetry")
            _matlab(group, "struct")
            for name, column in telemetry_columns(telemetry).items():
                _matlab(group.create_dataset(name, data=column[None, :]), "double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Dec 24 00:00:00 2026 HDF5"
    with open(path, "r+b") as handle:
        handle.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02IM")
    return path
