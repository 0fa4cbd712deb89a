"""Spectrogram of a 1-hour recording: time to the first image and bytes sent to the browser.

Run: ``.venv/bin/python benchmarks/bench_spectrogram.py`` (``--minutes N`` for a shorter
recording, ``--json`` for one JSON line). Pinned to one core (``_pin``).

The recording is 1 hour, 3 channels, 2 kHz (float32, gzip), written block by block into a
temporary directory by a generator independent of augerviz's simulator: two resonances that
drift (38 → 31 Hz and 85 → 97 Hz, as if the tube went deeper) driven by noise, the mesh of a
90-tooth gearbox at an rpm that ramps 12 → 40 → 18 over the hour, and sensor noise.

Rows:
- ``time to first image``: an explorer (``ExplorerApp(recording=…)``) and a headless viser
  client; from the client's connection to the first map picture sent to it (the Replay
  opens and validates the file — one streamed scan —, the map is computed in the
  background, drawn and encoded); measured first, on a file not yet validated;
- ``compute (cold)``: :func:`augerviz.explorer.spectrogram_maps.recording_map` alone on the file
  touched again (so the reader validates it again first), and its peak of traced memory
  (``tracemalloc``: numpy buffers included), beside the file's LDV as float64;
- ``compute (validated)``: the same once the file is validated (what the explorer's
  background job does: the Replay validated the file when it opened it);
- ``bytes``: the encoded JPEGs viser sends (time–frequency map and Campbell view) for the
  first picture and per marker move (10 seeks), and the websocket bytes the client received
  during those seeks (compressed frames, everything else included).

Goal: first image ≤ 10 s for an hour on one core, ≤ 200 kB per picture, peak memory
≤ 1/10 of the LDV as float64.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import _pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import numpy as np
from scipy.signal import lfilter
from tqdm import tqdm

from augerviz.explorer.app import ExplorerApp
from augerviz.explorer.replay import ReplayDriver
from augerviz.explorer.spectrogram_maps import recording_map
from augerviz.recording.telemetry import Telemetry
from augerviz.recording.writer import RecordingWriter
from helpers.explorer_client import HeadlessClient, wait_for

RATE_HZ = 2000.0
TEETH = 90
BLOCK_S = 20.0


def _rpm(t: np.ndarray, total_s: float) -> np.ndarray:
    u = t / total_s
    return np.where(u < 0.5, 12.0 + 56.0 * u, 40.0 - 44.0 * (u - 0.5))


def _resonance(noise: np.ndarray, f_hz: float, zeta: float = 0.01) -> np.ndarray:
    """Noise through a two-pole resonator at ``f_hz`` (impulse invariance)."""
    r = np.exp(-zeta * 2 * np.pi * f_hz / RATE_HZ)
    theta = 2 * np.pi * f_hz * np.sqrt(1 - zeta**2) / RATE_HZ
    return lfilter([1.0 - r], [1.0, -2 * r * np.cos(theta), r * r], noise, axis=0)


def write_hour(path: Path, total_s: float) -> Path:
    """The benchmark's recording (module docstring), written block by block."""
    rng = np.random.default_rng(2028)
    n_block = int(BLOCK_S * RATE_HZ)
    phase = 0.0
    with RecordingWriter(
        path,
        sample_rate_hz=RATE_HZ,
        channel_names=("lateral_x", "lateral_y", "axial"),
        sensor_position_m=0.2,
        title="bench: 1 hour, 3 channels, 2 kHz",
        site="bench",
        gear_teeth=TEETH,
    ) as writer:
        for k in tqdm(range(int(total_s / BLOCK_S)), desc="writing the recording", unit="block"):
            t = (k * n_block + np.arange(n_block)) / RATE_HZ
            u = k * BLOCK_S / total_s
            mesh_hz = _rpm(t, total_s) / 60.0 * TEETH
            phases = phase + 2 * np.pi * np.cumsum(mesh_hz) / RATE_HZ
            phase = float(phases[-1])
            noise = rng.normal(size=(n_block, 1))
            modes = 3e-5 * _resonance(noise, 38.0 - 7.0 * u) + 2e-5 * _resonance(
                rng.normal(size=(n_block, 1)), 85.0 + 12.0 * u
            )
            mesh = 4e-5 * np.sin(phases)[:, None] + 1.5e-5 * np.sin(2 * phases)[:, None]
            gains = np.array([[1.0, 0.6, 0.3]])
            block = (modes + mesh) * gains + rng.normal(scale=2e-6, size=(n_block, 3))
            writer.append_ldv(block)
            rows = np.arange(k * BLOCK_S, (k + 1) * BLOCK_S, 1.0)
            writer.append_telemetry(
                Telemetry(
                    time_s=rows,
                    depth_m=np.full(rows.size, 0.3 + 0.4 * u),
                    auger_length_m=np.full(rows.size, 1.0),
                    rotation_speed_rpm=_rpm(rows, total_s),
                    auger_torque_Nm=np.full(rows.size, 10.0),
                    bit_torque_Nm=np.full(rows.size, 5.0),
                    downhole_force_N=np.full(rows.size, 100.0),
                    rate_of_penetration_mm_s=np.full(rows.size, 0.1),
                )
            )
    return path


def measure_compute(path: Path) -> dict[str, float]:
    bar = tqdm(total=100, desc="spectrogram (cold)", unit="%")

    def progress(fraction: float) -> None:
        bar.update(round(100 * fraction) - bar.n)

    tracemalloc.start()
    t0 = time.perf_counter()
    m = recording_map(path, progress=progress)
    cold = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    bar.close()
    t0 = time.perf_counter()
    recording_map(path)
    warm = time.perf_counter() - t0
    s = m.spectrogram
    return {
        "cold_s": cold,
        "validated_s": warm,
        "peak_traced_mb": peak / 1e6,
        "columns": float(s.time_s.size),
        "bins": float(s.frequency_hz.size),
        "segments_per_column": float(s.segments_per_column),
        "map_mb": m.nbytes / 1e6,
    }


def measure_explorer(path: Path, seeks: int = 10) -> dict[str, float]:
    with ExplorerApp(port=0, recording=path, recordings_dir=path.parent) as app:
        t0 = time.perf_counter()
        client = HeadlessClient(app.port)
        try:
            (session,) = app.wait_for_sessions(1, timeout=60.0)
            wait_for(lambda: isinstance(session.driver, ReplayDriver), 300.0)
            replay = session.driver
            wait_for(lambda: replay.spectrogram is not None, 300.0)
            panel = replay.spectrogram
            wait_for(lambda: "computed in" in panel.status and panel.images_sent >= 1, 600.0)
            first_image_s = time.perf_counter() - t0
            assert panel.wait_idle(120.0)
            first_bytes = panel.bytes_sent
            first_images = panel.images_sent
            received0 = client.bytes
            info = replay.source.info
            for k in tqdm(range(seeks), desc="seeks", unit="seek"):
                target = info.start_time_s + (k + 0.5) / seeks * info.duration_s
                sent = panel.images_sent
                replay.seek(target)
                wait_for(lambda t=target: abs(replay.position_s - t) < 1.0)
                wait_for(lambda s=sent: panel.images_sent > s)
                assert panel.wait_idle(120.0)
            seek_bytes = panel.bytes_sent - first_bytes
            seek_images = panel.images_sent - first_images
            received = client.bytes - received0
        finally:
            client.close()
    return {
        "first_image_s": first_image_s,
        "first_picture_bytes": float(first_bytes),
        "first_pictures": float(first_images),
        "bytes_per_seek": seek_bytes / seeks,
        "pictures_per_seek": seek_images / seeks,
        "socket_bytes_per_seek": received / seeks,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    total_s = args.minutes * 60.0
    with tempfile.TemporaryDirectory(prefix="augerviz-bench-spectrogram-") as tmp:
        path = write_hour(Path(tmp) / "hour.h5", total_s)
        ldv_mb = total_s * RATE_HZ * 3 * 8 / 1e6
        explorer = measure_explorer(path)  # first: the file is not validated yet
        os.utime(path)  # a new modification time: validated (and mapped) again
        compute = measure_compute(path)
    row = {
        "machine": _pin.machine(),
        "minutes": args.minutes,
        "ldv_float64_mb": ldv_mb,
        **compute,
        **explorer,
    }
    if args.json:
        print(json.dumps(row))
        return
    print(f"\n{row['machine']}")
    print(f"recording: {args.minutes:.0f} min, 3 channels, 2 kHz ({ldv_mb:.0f} MB as float64)")
    print(
        f"compute (cold, with validation): {compute['cold_s']:.2f} s, peak traced memory "
        f"{compute['peak_traced_mb']:.1f} MB; validated: {compute['validated_s']:.2f} s; map "
        f"{compute['columns']:.0f} columns × {compute['bins']:.0f} bins "
        f"({compute['segments_per_column']:.0f} segments each, {compute['map_mb']:.1f} MB)"
    )
    print(
        f"time to first image (client connect → first map picture): "
        f"{explorer['first_image_s']:.2f} s"
    )
    print(
        f"bytes: first pictures {explorer['first_picture_bytes'] / 1e3:.1f} kB "
        f"({explorer['first_pictures']:.0f} JPEGs), per seek {explorer['bytes_per_seek'] / 1e3:.1f}"
        f" kB ({explorer['pictures_per_seek']:.1f} JPEGs), websocket per seek "
        f"{explorer['socket_bytes_per_seek'] / 1e3:.1f} kB"
    )


if __name__ == "__main__":
    main()
