"""One browser tab of the explorer: its controls, scene, plots, model and animation thread,
and the :class:`Driver` extension point the *Mode* dropdown switches between (see
:mod:`augerviz.explorer.app` for the roles and the modes)."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from augerviz.errors import InputError
from augerviz.explorer.animation import Animator
from augerviz.explorer.camera import DEFAULT_FOV_RAD, camera_framing, needs_reframing
from augerviz.explorer.colours import imposed_probabilities, segment_colours
from augerviz.explorer.controls import Controls
from augerviz.explorer.mesh import TubeResolution
from augerviz.explorer.plots import PlotPanel
from augerviz.explorer.scene import SceneLayout, SessionScene
from augerviz.explorer.settings import Settings, readout_markdown
from augerviz.explorer.worker import LatestOnlyWorker
from augerviz.models.faults import Condition, DrillState, natural_frequencies_hz
from augerviz.models.modes import ModeSet, mode_set

__all__ = [
    "DEFAULT_FRAME_RATE_HZ",
    "Driver",
    "DriverFactory",
    "ExploreDriver",
    "ExplorerSession",
    "ModelView",
]


DEFAULT_FRAME_RATE_HZ = 40.0
#: The longest :meth:`ExplorerSession.set_driver` waits for a mode to start when asked to
#: wait (a ceiling against a hang, never reached in normal use).
MODE_START_WAIT_S = 120.0


@dataclass(frozen=True)
class ModelView:
    """What the library said about the current settings."""

    settings: Settings
    state: DrillState
    condition: Condition
    frequencies_hz: NDArray[np.float64]
    nominal_hz: NDArray[np.float64]
    modes: ModeSet
    observability: NDArray[np.float64]

    def readout_markdown(self, subject: str | None = None) -> str:
        return readout_markdown(
            self.settings, self.frequencies_hz, self.nominal_hz, self.observability, subject
        )


class Driver(Protocol):
    """What drives a session in one *Mode* (Explore, later Synthetic / Replay / Training).

    ``start`` is called when the mode is chosen (on the session's switcher thread, never on
    a GUI handler: it may wait for what it resumes), ``stop`` when another is (or the browser
    leaves; it returns at once: background work is told to stop and its later writes to the
    page are dropped, nothing waits for it), ``tick(dt)`` from the session's animation
    thread at the frame rate, and ``on_model_changed(view)`` from the GUI thread after every
    model recompute. ``computing`` is true while the mode computes what the page waits for
    (a seek's catch-up): the animation slows down meanwhile.
    """

    @property
    def computing(self) -> bool: ...

    def start(self, session: ExplorerSession) -> None: ...

    def stop(self) -> None: ...

    def tick(self, dt: float) -> None: ...

    def on_model_changed(self, view: ModelView) -> None: ...


class ExploreDriver:
    """Explore mode: the user sets everything; the tube is coloured where the *imposed*
    condition acts, at its severity (a picture of the input, not a diagnosis)."""

    computing = False

    def __init__(self) -> None:
        self._session: ExplorerSession | None = None

    def start(self, session: ExplorerSession) -> None:
        self._session = session
        session.controls.set_layout(follow_drill=False, show_faults=True)
        if session.view is not None:
            self.on_model_changed(session.view)

    def stop(self) -> None:
        self._session = None

    def tick(self, dt: float) -> None:
        return None

    def on_model_changed(self, view: ModelView) -> None:
        session = self._session
        if session is None:
            return
        s = view.settings
        session.set_fault_colours(
            imposed_probabilities(s.condition_name, s.fault_severity), s.fault_location_m
        )


DriverFactory = Callable[[], Driver]


class ExplorerSession:
    """One browser tab: its controls, scene, plots, model and animation thread."""

    def __init__(
        self,
        client: Any,
        drivers: Mapping[str, DriverFactory],
        resolution: TubeResolution | None = None,
        initial: Settings | None = None,
        frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
        *,
        initial_mode: str | None = None,
    ) -> None:
        self.client = client
        self.client_id: int = client.client_id
        self._drivers = dict(drivers)
        self._model_lock = threading.RLock()
        self._count_lock = threading.Lock()
        self._requested = self._done = 0
        self._physics_key: tuple[DrillState, Condition] | None = None
        self._plot_key: tuple[Any, ...] | None = None
        self.view: ModelView | None = None
        #: The ``(length, depth)`` the camera frames (``None``: not yet).
        self.framed: tuple[float, float] | None = None
        self._framing: tuple[float, float] | None = None
        self._camera_hooked = False
        #: What the readout's header says it shows (``None``: the imposed condition).
        self.readout_subject: str | None = None
        self.model_version = 0
        self.error: str | None = None
        self._driver: Driver | None = None
        self._instances: dict[str, Driver] = {}
        self._driver_lock = threading.Lock()
        self._switch_lock = threading.RLock()
        self._closed = threading.Event()
        #: Starts the chosen mode off the GUI handlers (the newest choice only).
        self._switcher = LatestOnlyWorker(name=f"augerviz-mode-{self.client_id}", delay_s=0.0)
        self._switches = 0  # the newest mode choice's number: an older start is undone
        #: The mode chosen whose start is still under way (``None``: none).
        self.starting: str | None = None
        mode = initial_mode if initial_mode in self._drivers else next(iter(self._drivers))

        self.controls = Controls(
            client.gui,
            tuple(self._drivers),
            self.request_update,
            partial(self.set_driver, wait=False),  # the dropdown's handler never waits
            initial,
            initial_mode=mode,
        )
        s = self.controls.settings()
        self._display = s
        self.scene = SessionScene(
            client.scene, client.atomic, self._layout(s), resolution=resolution
        )
        self.plots = PlotPanel(client.gui)
        self.animator = Animator(
            self.scene,
            lambda: self._display,
            self._tick,
            frame_rate_hz,
            name=f"augerviz-anim-{self.client_id}",
            busy=self._computing,
        )
        self.request_update()
        self.set_driver(mode)

    # ------------------------------------------------------------------ model

    @staticmethod
    def _layout(s: Settings) -> SceneLayout:
        return SceneLayout(s.length_m, s.depth_m, min(s.sensor_position_m, s.surface_m))

    def request_update(self) -> None:
        """Recompute from the controls (coalesced: concurrent requests run once, with the
        newest values)."""
        with self._count_lock:
            self._requested += 1
        with self._model_lock:
            with self._count_lock:
                if self._requested == self._done:
                    return
                target = self._requested
            self._recompute()
            with self._count_lock:
                self._done = target

    def _recompute(self) -> None:
        if self._closed.is_set():  # the browser has gone
            return
        s = self.controls.settings()
        try:
            state, condition = s.drill_state(), s.condition()
            key = (state, condition)
            if key != self._physics_key or self.view is None:
                freqs = natural_frequencies_hz(state, condition, 3)
                nominal = natural_frequencies_hz(state, None, 3)
                modes = mode_set(state, condition, 3)
            else:
                freqs, nominal, modes = (
                    self.view.frequencies_hz,
                    self.view.nominal_hz,
                    self.view.modes,
                )
            observed = modes.observability(min(s.sensor_position_m, s.surface_m))
        except InputError as exc:
            self.error = str(exc)
            self.controls.readout.content = f"**Input:** {exc}"
            return
        self.error = None
        self._physics_key = key
        view = ModelView(s, state, condition, freqs, nominal, modes, observed)
        self.scene.set_layout(self._layout(s))
        if needs_reframing(self.framed, s.length_m, s.depth_m):
            self.frame_camera(s.length_m, s.depth_m)
        self.scene.set_mode_shape(modes.z_m, modes.normalised[s.shape_mode - 1])
        self.scene.set_markers(s.condition_name, s.fault_location_m)
        # The readout first: whoever sees the new view sees its readout too.
        self.controls.readout.content = view.readout_markdown(self.readout_subject)
        self.view, self._display = view, s
        self.model_version += 1
        with self._driver_lock:
            driver = self._driver
        if driver is not None:
            driver.on_model_changed(view)
        plot_key = (
            s.length_m,
            s.depth_m,
            s.kd_n_per_m2,
            s.ks_n_per_m,
            s.bs_nm_per_rad,
            tuple(np.round(freqs, 6)),
        )
        if plot_key != self._plot_key:
            self._plot_key = plot_key
            self.plots.update(s, freqs)
        self.animator.redraw()

    def frame_camera(self, length_m: float, depth_m: float) -> None:
        """Point this browser's camera at the whole rig, bit to mast top (at start-up, after
        a length change, or a depth that moved the rig). Before the browser has reported its
        camera, the framing waits for it."""
        self.framed = (length_m, depth_m)
        with self._count_lock:
            hook, self._camera_hooked = not self._camera_hooked, True
            self._framing = (length_m, depth_m)
        if hook:
            self.client.camera.on_update(lambda _camera: self._apply_framing())
        self._apply_framing()

    def _apply_framing(self) -> None:
        with self._count_lock:
            framing, self._framing = self._framing, None
        if framing is None:
            return
        try:
            fov = float(self.client.camera.fov)
        except AssertionError:  # no camera from the browser yet
            fov = DEFAULT_FOV_RAD
        length_m, depth_m = framing
        position, look_at = camera_framing(length_m, depth_m, fov_rad=fov)
        try:
            self.client.camera.position = tuple(position)
            self.client.camera.look_at = tuple(look_at)
        except AssertionError:  # no camera from the browser yet: on its first update
            with self._count_lock:
                if self._framing is None:
                    self._framing = framing

    def set_readout_subject(self, subject: str | None) -> None:
        """Say what the readout describes (a driven mode's model is not its diagnosis)."""
        self.readout_subject = subject
        view = self.view
        if view is not None and self.error is None:
            self.controls.readout.content = view.readout_markdown(subject)

    @property
    def closed(self) -> bool:
        """The browser has gone (background threads stop writing to it)."""
        return self._closed.is_set()

    @property
    def readout_text(self) -> str:
        """The frequency readout as shown (markdown source)."""
        return str(self.controls.readout.content)

    # ------------------------------------------------------------------ colours & modes

    def set_fault_colours(
        self, probabilities: Mapping[str, float], location_m: float | None = None
    ) -> NDArray[np.uint8]:
        """Colour the tube segments by condition probabilities, localised where each fault
        acts (:func:`augerviz.explorer.colours.segment_colours`); ``location_m`` is ``L′`` (m from
        the head) for jamming / binding. Returns the segment colours."""
        view = self.view
        s = view.settings if view is not None else self.controls.settings()
        colours = segment_colours(
            self.scene.segment_centres_m,
            probabilities,
            length_m=s.length_m,
            depth_m=s.depth_m,
            location_m=location_m,
        )
        self.scene.set_segment_colours(colours)
        return colours

    def set_driver(self, name: str, *, wait: bool = True) -> None:
        """Switch the session's mode to the driver registered as ``name`` (created on first
        use, then kept: switching back resumes it).

        The old mode stops at once (its player told to stop and muted, nothing waits for
        it); the new one starts on the session's switcher thread while the line under *Mode*
        says *Still working: starting …*; the newest choice wins (an older start still under
        way is undone once it ends). ``wait``: return once the mode has started (the
        programmatic use); the *Mode* dropdown's handler does not wait."""
        if name not in self._drivers:
            raise InputError(f"mode {name!r} is unknown; choose one of {', '.join(self._drivers)}")
        with self._switch_lock:
            if self._closed.is_set():
                return
            self._switches += 1
            number, self.starting = self._switches, name
            with self._driver_lock:
                old, self._driver = self._driver, None
            if old is not None:
                old.stop()
            if self.controls.mode.value != name:
                with self.controls.quiet():
                    self.controls.mode.value = name
            self.controls.show_mode_hint(name, starting=True)
        self._switcher.submit(lambda: self._start_driver(number, name))
        if wait:
            self.wait_started()

    def wait_started(self, timeout: float = MODE_START_WAIT_S) -> bool:
        """Wait until no chosen mode is still starting."""
        return self._switcher.wait_idle(timeout)

    def _start_driver(self, number: int, name: str) -> None:
        """The switcher's job: start mode ``name`` if it is still the newest choice."""
        if number != self._switches or self._closed.is_set():
            return  # superseded before it started
        new = self._instances.get(name)
        if new is None:
            new = self._instances[name] = self._drivers[name]()
        try:
            new.start(self)
        except Exception as exc:  # a failing mode must not take the session down
            self.notify(f"{name} mode failed", f"{type(exc).__name__}: {exc}", error=True)
            new = None
        with self._switch_lock:
            newest = number == self._switches and not self._closed.is_set()
            if newest:  # the line first: whoever sees the mode started sees it too
                self.controls.show_mode_hint(name)
                self.starting = None
                with self._driver_lock:
                    self._driver = new
        if not newest and new is not None:
            new.stop()  # another mode was chosen while this one started: it starts next

    @property
    def driver(self) -> Driver | None:
        """The driver of the current mode."""
        with self._driver_lock:
            return self._driver

    def apply_reading(
        self,
        length_m: float,
        depth_m: float,
        rpm: float,
        *,
        nominal: bool = False,
        sensor_m: float | None = None,
        soil: Settings | None = None,
    ) -> None:
        """Set the drawn drill from a telemetry reading (length, depth, rotation speed) and
        recompute the model (modes of the drawn tube); ``nominal=True`` also clears the
        imposed condition; ``sensor_m``: the recording's LDV spot (m from the head); ``soil``:
        κD and the head springs of these settings."""
        self.controls.apply_reading(
            length_m, depth_m, rpm, nominal=nominal, sensor_m=sensor_m, soil=soil
        )
        self.request_update()

    def notify(self, title: str, body: str, *, error: bool = False) -> None:
        """A notification in this session's browser (errors stay until closed)."""
        with contextlib.suppress(Exception):  # the browser has gone
            self.client.add_notification(
                title,
                body,
                with_close_button=True,
                auto_close_seconds=None if error else 8.0,
                color="red" if error else "blue",
            )

    # ------------------------------------------------------------------ animation

    def _tick(self, dt: float) -> None:
        with self._driver_lock:
            driver = self._driver
        if driver is not None:
            driver.tick(dt)

    def _computing(self) -> bool:
        driver = self._driver
        return driver is not None and driver.computing

    def animation_stats(self) -> tuple[int, float]:
        """``(frames drawn, server CPU seconds spent drawing them)``."""
        return self.scene.frame_count, self.scene.frame_cpu_s

    def close(self) -> None:
        self._closed.set()
        self.animator.stop()
        self._switcher.close()  # a start under way ends first (then undoes itself)
        with self._switch_lock:
            with self._driver_lock:
                driver, self._driver = self._driver, None
            if driver is not None:
                driver.stop()
            for instance in self._instances.values():
                closer = getattr(instance, "close", None)
                if closer is not None:
                    closer()
        self.plots.close()
