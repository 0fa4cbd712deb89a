"""``augerviz serve`` ends on Ctrl-C / SIGTERM while a spectrogram is being computed (a real
process, a real signal), and a closing Spectrogram tab stops the map nobody waits for at its
next block, its file closed: no thread is left inside HDF5 when the interpreter exits (a
daemon thread holding h5py's lock there hangs the process's exit)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

viser = pytest.importorskip("viser")

from augerviz.explorer.replay import REPLAY_LABELS as R  # noqa: E402
from augerviz.explorer.spectrogram import SpectrogramPanel  # noqa: E402
from augerviz.explorer.spectrogram_maps import MapCache  # noqa: E402
from augerviz.recording.reader import Recording  # noqa: E402
from augerviz.recording.telemetry import Telemetry  # noqa: E402
from augerviz.recording.writer import RecordingWriter  # noqa: E402
from helpers.explorer_client import WAIT_CEILING_S, HeadlessClient, wait_for  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
ENTRY = "import sys; from augerviz.cli import main; sys.exit(main())"
#: The longest a stopping server may take: far above the normal second or so (a loaded
#: machine), far below a hang.
EXIT_CEILING_S = 60.0


def _long_recording(path: Path, hours: float = 1.5, rate_hz: float = 1000.0) -> None:
    """Noise and a slow tone on two channels, long enough that its map takes seconds."""
    rng = np.random.default_rng(7)
    block_s = 300.0
    with RecordingWriter(
        path,
        sample_rate_hz=rate_hz,
        channel_names=("lateral_x", "lateral_y"),
        sensor_position_m=0.2,
        title="long",
        site="test",
        compression=False,
    ) as writer:
        n = int(block_s * rate_hz)
        for k in range(int(hours * 3600.0 / block_s)):
            t = (k * n + np.arange(n)) / rate_hz
            x = 1e-5 * np.sin(2 * np.pi * 37.0 * t)
            writer.append_ldv(np.stack([x, 0.5 * x], axis=1) + rng.normal(0, 1e-6, (n, 2)))
        rows = np.arange(0.0, hours * 3600.0, 1.0)
        writer.append_telemetry(
            Telemetry(
                time_s=rows,
                depth_m=np.full(rows.size, 0.3),
                auger_length_m=np.full(rows.size, 1.0),
                rotation_speed_rpm=np.full(rows.size, 20.0),
                auger_torque_Nm=np.zeros(rows.size),
                bit_torque_Nm=np.zeros(rows.size),
                downhole_force_N=np.zeros(rows.size),
                rate_of_penetration_mm_s=np.zeros(rows.size),
            )
        )


@pytest.fixture(scope="module")
def long_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("long") / "long.h5"
    _long_recording(path)
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _serve(recording: Path, port: int) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-c", ENTRY, "serve", "--recording", str(recording), "--port", str(port)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONFAULTHANDLER": "1"},  # SIGABRT: every thread's traceback
    )
    assert proc.stdout is not None
    for line in proc.stdout:  # the URL line comes once the server is up
        if "Ctrl-C to stop" in line:
            return proc
    raise AssertionError(f"serve ended before serving (exit {proc.wait()})")


@pytest.mark.parametrize(("signum", "seek"), [(signal.SIGINT, False), (signal.SIGTERM, True)])
def test_serve_ends_on_a_signal_while_the_spectrogram_computes(
    long_recording: Path, signum: int, seek: bool
) -> None:
    port = _free_port()
    proc = _serve(long_recording, port)
    client = None
    try:
        client = HeadlessClient(port)
        if seek:  # the pipeline computes its way to the seek time too
            client.set_value(R["time"], 2000.0)
        client.wait_for_text("Computing the spectrogram of")
        proc.send_signal(signum)
        try:
            out, _ = proc.communicate(timeout=EXIT_CEILING_S)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGABRT)
            pytest.fail(f"no exit {EXIT_CEILING_S:g} s after the signal:\n{proc.communicate()[0]}")
    finally:
        if client is not None:
            client.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out
    assert "augerviz explorer: stopping" in out
    assert "not waiting for" not in out  # every background thread ended, its files closed


def test_a_closed_tab_stops_the_map_at_its_next_block(
    long_recording: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    reading, release = threading.Event(), threading.Event()
    read = Recording.read_samples

    def held(rec: Recording, start: int, stop: int) -> np.ndarray:
        if threading.current_thread().name == "augerviz-spectrogram" and start > 0:
            reading.set()  # the map is being computed: its second block waits here
            assert release.wait(WAIT_CEILING_S), "the test never released the read"
        return read(rec, start, stop)

    monkeypatch.setattr(Recording, "read_samples", held)

    class Gui:  # the panel's GUI, enough to build its tab
        def add_tab(self, _name: str) -> Gui:
            return self

        def __enter__(self) -> Gui:
            return self

        def __exit__(self, *_exc: object) -> None:
            return None

        def add_markdown(self, *_a: object, **_kw: object) -> Element:
            return Element()

        def add_image(self, *_a: object, **_kw: object) -> Element:
            return Element()

    class Element:
        content = ""
        image = None
        visible = True

    cache = MapCache()
    panel = SpectrogramPanel(Gui(), Gui(), cache)
    panel.show_recording(long_recording, "long")
    wait_for(reading.is_set)
    (job,) = cache._jobs.values()
    assert job.users == 1 and not job.done.is_set()
    closed: list[bool] = []
    closer = threading.Thread(target=lambda: closed.append(panel.close()))
    closer.start()
    wait_for(job.cancel.is_set)  # nobody waits for the map any more
    release.set()
    closer.join(WAIT_CEILING_S)
    assert closed == [True]  # the painter and the map's thread have ended
    assert job.done.is_set() and job.error == "cancelled" and job.result is None
    assert job.thread is not None and not job.thread.is_alive()
    assert not cache._jobs  # a later request computes it again
    assert cache.computed == 0
