"""The browser explorer: a viser app showing the auger tube, its modes and its frequencies.

Every browser tab is its own :class:`ExplorerSession` with its own GUI (``client.gui``) and
scene (``client.scene``): two people on one server never move each other's sliders. A
session's callbacks only read the controls, call the library
(:func:`~augerviz.models.faults.natural_frequencies_hz`, :func:`~augerviz.models.modes.mode_set`)
and set
handle properties; a background thread per session animates the chosen mode shape.

Roles (viser-like split):

- :mod:`augerviz.explorer.controls` — the GUI elements and their values (:class:`Settings`);
- :mod:`augerviz.explorer.scene` — the 3D scene; :mod:`~augerviz.explorer.animation` its
  animation thread, :mod:`~augerviz.explorer.poses` the frame's fast path,
  :mod:`~augerviz.explorer.camera` the view that frames the tube;
- :mod:`augerviz.explorer.plots` — the uPlot charts and the spectrum / diagnostics hooks;
  :mod:`~augerviz.explorer.sweeps` the model sweeps they show, run off the GUI thread by
  :mod:`~augerviz.explorer.worker`;
- :mod:`augerviz.explorer.session` — one tab (:class:`ExplorerSession`) and the
  :class:`Driver` extension point;
- this module — the app (:class:`ExplorerApp`) and the default modes.

Modes. The *Mode* dropdown lists the registered drivers (:func:`default_drivers`), one at a
time driving the session:

- ``Explore`` (:class:`ExploreDriver`): sliders → models only;
- ``Synthetic`` (:class:`~augerviz.explorer.synthetic.SyntheticDriver`): a live synthetic
  LDV + telemetry stream from the sliders through the whole pipeline, savable as a recording;
- ``Replay`` (:class:`~augerviz.explorer.replay.ReplayDriver`): a recording from
  ``recordings/`` or uploaded (:mod:`~augerviz.explorer.recordings`), played through the
  pipeline (play, pause, speed, seek);
- ``Training`` (:class:`~augerviz.explorer.quiz.TrainingDriver`): diagnose a hidden scenario.

A driver implements :class:`Driver`; it gets the session
(:meth:`ExplorerSession.set_fault_colours`, :meth:`ExplorerSession.apply_reading`,
:meth:`ExplorerSession.notify`, ``session.plots``, ``session.controls``) and a ``tick(dt)``
from the animation thread. A session creates each driver once, on first use, and keeps it
(its state — a loaded recording, a quiz score — survives switching modes).
"""

from __future__ import annotations

import contextlib
import threading
import time
import warnings
from collections.abc import Mapping
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.explorer.access import AccessGuard, guarding
from augerviz.explorer.binding import check_bindable
from augerviz.explorer.camera import camera_framing
from augerviz.explorer.controls import LABELS
from augerviz.explorer.mesh import TubeResolution
from augerviz.explorer.quiz import TrainingDriver
from augerviz.explorer.replay import ReplayDriver, list_recordings
from augerviz.explorer.scores import ScoreLog
from augerviz.explorer.session import (
    DEFAULT_FRAME_RATE_HZ,
    Driver,
    DriverFactory,
    ExploreDriver,
    ExplorerSession,
    ModelView,
)
from augerviz.explorer.settings import READOUT_LINE, Settings, format_frequency_line, parse_readout
from augerviz.explorer.stream import StreamContext
from augerviz.explorer.synthetic import SyntheticDriver
from augerviz.models.faults import natural_frequencies_hz
from augerviz.models.modes import mode_set
from augerviz.recording.library import (
    RECORDINGS_ENV,
    default_recordings_dir,
    default_sessions_dir,
)
from augerviz.recording.source import RecordingSource

__all__ = [
    "LABELS",
    "READOUT_LINE",
    "Driver",
    "ExploreDriver",
    "ExplorerApp",
    "ExplorerSession",
    "ModelView",
    "ReplayDriver",
    "Settings",
    "StreamContext",
    "SyntheticDriver",
    "TrainingDriver",
    "default_drivers",
    "format_frequency_line",
    "parse_readout",
]

#: The longest :meth:`ExplorerApp.wait_threads` waits by default (after :meth:`stop`, the
#: threads have ended or are ending).
THREADS_WAIT_S = 5.0


def default_drivers(
    context: StreamContext | None = None, scores: ScoreLog | None = None
) -> dict[str, DriverFactory]:
    """The four modes, sharing ``context`` (recordings directory, networks) and the Training
    answers' ``scores`` log."""
    ctx = context or StreamContext()
    return {
        "Explore": ExploreDriver,
        "Synthetic": partial(SyntheticDriver, ctx),
        "Replay": partial(ReplayDriver, ctx),
        "Training": partial(TrainingDriver, ctx, scores=scores),
    }


class ExplorerApp:
    """The explorer server. ``start()`` / ``stop()``, or ``serve_forever()`` (Ctrl-C stops).

    ``drivers`` maps *Mode* names to driver factories (default: :func:`default_drivers`,
    Explore, Synthetic, Replay and Training). ``recordings_dir`` is listed by the Replay mode
    (default: the bundled library, :func:`~augerviz.recording.library.default_recordings_dir`,
    wherever the server runs); saved synthetic sessions go to ``sessions_dir`` (default:
    ``recordings_dir`` when one is given, else
    :func:`~augerviz.recording.library.default_sessions_dir`), which Replay lists too;
    ``recording`` (``augerviz serve --recording``) is
    preselected there and makes Replay the mode a new tab starts in (unless
    ``initial_mode`` says otherwise). ``use_networks=False`` runs the pipeline without the
    trained networks (they load once, on first use, from ``assets/``). ``access`` is the
    websocket's Origin / token check (default: the server's own origin, no token; see
    :mod:`augerviz.explorer.access`). ``scores``
    (``augerviz serve --scores``) appends every answered Training case to a JSON-lines file.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        *,
        recording: str | Path | None = None,
        drivers: Mapping[str, DriverFactory] | None = None,
        resolution: TubeResolution | None = None,
        initial: Settings | None = None,
        frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
        verbose: bool = False,
        recordings_dir: str | Path | None = None,
        initial_mode: str | None = None,
        use_networks: bool = True,
        access: AccessGuard | None = None,
        sessions_dir: str | Path | None = None,
        scores: str | Path | None = None,
        follow: bool = False,
    ) -> None:
        if recording is not None and not follow and not Path(recording).is_file():
            raise InputError(f"recording {str(recording)!r}: no such file")
        self.host, self._port = host, port
        self.recording = None if recording is None else Path(recording)
        if recordings_dir is None:
            library = default_recordings_dir()
            saved = default_sessions_dir() if sessions_dir is None else Path(sessions_dir)
        else:
            library = Path(recordings_dir)
            saved = library if sessions_dir is None else Path(sessions_dir)
        self.context = StreamContext(
            library.absolute(),
            self.recording,
            use_networks,
            sessions_dir=saved.absolute(),
            follow=follow,
        )
        self.scores = None if scores is None else ScoreLog(scores)
        self.drivers: dict[str, DriverFactory] = (
            default_drivers(self.context, self.scores) if drivers is None else dict(drivers)
        )
        if not self.drivers:
            raise InputError("drivers: at least one mode is needed")
        if initial_mode is None and self.recording is not None and "Replay" in self.drivers:
            initial_mode = "Replay"
        if initial_mode is not None and initial_mode not in self.drivers:
            raise InputError(
                f"mode {initial_mode!r} is unknown; choose one of {', '.join(self.drivers)}"
            )
        self.initial_mode = initial_mode
        self.resolution = resolution
        self.initial = initial
        self.frame_rate_hz = frame_rate_hz
        self.verbose = verbose
        self.server: Any = None
        self.access = access if access is not None else AccessGuard(host, port)
        self._sessions: dict[int, ExplorerSession] = {}
        self._lock = threading.Lock()

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> ExplorerApp:
        import viser

        if self.server is not None:
            return self
        # A session's animation / plot thread may finish one last update while its browser
        # disconnects; viser warns about each such write, which here is expected.
        warnings.filterwarnings(
            "ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning
        )
        check_bindable(self.host, self._port)  # one line, not viser's retries on a bad host
        with guarding(self.access):
            server = viser.ViserServer(host=self.host, port=self._port, verbose=self.verbose)
        self.access.port = int(server.get_port())
        if not self.access.installed:  # fail closed if viser stops using websockets' serve
            server.stop()
            raise InputError("viser: cannot install the origin check on this viser version")
        default = Settings()
        position, look_at = camera_framing(default.length_m, default.depth_m)
        server.initial_camera.position = tuple(position)
        server.initial_camera.look_at = tuple(look_at)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self.server = server
        return self

    def stop(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for session in sessions:
            session.close()
        if self.server is not None:
            self.server.stop()
            self.server = None

    def wait_threads(self, timeout: float = THREADS_WAIT_S) -> list[str]:
        """Wait (at most ``timeout`` in all) for the explorer's background threads
        (``augerviz-…``) to end; the names of those still running. None after :meth:`stop`
        unless one is stuck inside a step past every bounded wait: then the process should
        not wait for it at exit (a daemon thread left inside HDF5 holds h5py's lock, and the
        interpreter's finalisers would wait for it forever)."""
        end = time.monotonic() + timeout
        mine = threading.current_thread()
        for thread in threading.enumerate():
            if thread.name.startswith("augerviz-") and thread is not mine:
                thread.join(max(end - time.monotonic(), 0.0))
        return sorted(
            t.name for t in threading.enumerate() if t.name.startswith("augerviz-") and t.is_alive()
        )

    def __enter__(self) -> ExplorerApp:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def serve_forever(self) -> None:
        """Start, print the URL and serve until Ctrl-C (then stop cleanly and return)."""
        try:
            self.start()
            self.prewarm()
            if self._port not in (0, self.port):
                print(f"augerviz explorer: port {self._port} was taken, serving on {self.port}")
            for line in self.directories_note():
                print(f"augerviz explorer: {line}", flush=True)
            print(f"augerviz explorer: {self.url}  (Ctrl-C to stop)", flush=True)
            if self.host in ("0.0.0.0", "", "::"):  # e.g. a class: say what students open
                rest = self.url.rsplit(":", 1)[1]
                print(f"augerviz explorer: other machines: http://<this machine's address>:{rest}")
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("augerviz explorer: stopping", flush=True)
        finally:
            self.stop()

    def prewarm(self) -> None:
        """Do once, before the URL is printed, what a first browser tab would otherwise wait
        for: load the networks, solve the initial model (the model functions cache their
        matrices) and read the preselected recording's header."""
        self.context.networks()
        s = self.initial or Settings()
        with contextlib.suppress(InputError):  # a bad setting is reported in the tab
            state = s.drill_state()
            natural_frequencies_hz(state, s.condition(), 3)
            mode_set(state, s.condition(), 3)
        given = self.recording
        if given is not None and given.is_file():
            with contextlib.suppress(InputError):  # the tab says what is wrong with it
                RecordingSource(given)

    def directories_note(self) -> list[str]:
        """What the terminal says about the files served: the recordings directory (with
        how many recordings it holds, or how to get some) and where sessions are saved."""
        ctx = self.context
        found = list_recordings(ctx.recordings_dir)
        if found:
            lines = [f"serving {len(found)} recording(s) from {ctx.recordings_dir}"]
        else:
            lines = [
                f"no recordings in {ctx.recordings_dir}: pass --recordings DIR, set "
                f"{RECORDINGS_ENV}, or rebuild the library with `augerviz simulate --all`"
            ]
        if self.recording is not None and ctx.follow and not self.recording.exists():
            lines.append(f"waiting for {self.recording.absolute()} to appear (live)")
        elif self.recording is not None:
            lines.append(f"preselected recording {self.recording.absolute()}")
        lines.append(f"saved sessions go to {ctx.save_dir}")
        return lines

    @property
    def port(self) -> int:
        return int(self.server.get_port()) if self.server is not None else self._port

    @property
    def url(self) -> str:
        host = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "::1"}.get(self.host, self.host)
        host = f"[{host}]" if ":" in host and not host.startswith("[") else host
        token = self.access.token
        return f"http://{host}:{self.port}" + ("" if token is None else f"/?token={token}")

    # ------------------------------------------------------------------ sessions

    def _connect(self, client: Any) -> None:
        client.gui.configure_theme(control_width="large", show_share_button=False)
        session = ExplorerSession(
            client,
            self.drivers,
            self.resolution,
            self.initial,
            self.frame_rate_hz,
            initial_mode=self.initial_mode,
        )
        with self._lock:
            self._sessions[client.client_id] = session

    def _disconnect(self, client: Any) -> None:
        with self._lock:
            session = self._sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    @property
    def sessions(self) -> dict[int, ExplorerSession]:
        """Live sessions by viser client id (a copy)."""
        with self._lock:
            return dict(self._sessions)

    def session(self, client_id: int) -> ExplorerSession:
        try:
            return self.sessions[client_id]
        except KeyError:
            raise InputError(f"client {client_id}: no such session") from None

    def wait_for_sessions(self, n: int, timeout: float = 120.0) -> list[ExplorerSession]:
        """Block until at least ``n`` sessions exist (for tests and benchmarks)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            sessions = self.sessions
            if len(sessions) >= n:
                return [sessions[k] for k in sorted(sessions)]
            time.sleep(0.02)
        raise TimeoutError(f"{len(self.sessions)} of {n} sessions after {timeout} s")

    def set_fault_colours(
        self,
        client_id: int | ExplorerSession,
        probabilities: Mapping[str, float],
        location_m: float | None = None,
    ) -> NDArray[np.uint8]:
        """Pipeline entry point: colour one session's tube by condition probabilities."""
        session = client_id if isinstance(client_id, ExplorerSession) else self.session(client_id)
        return session.set_fault_colours(probabilities, location_m)
