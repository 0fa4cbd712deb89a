"""The animation of one browser session: a thread drawing the chosen mode shape.

At the session's frame rate it calls the mode's driver (``tick(dt)``) and, while *Animate*
is on, draws a frame of the scene (:meth:`~augerviz.explorer.scene.SessionScene.render_frame`):
the mode shape oscillating at the (slowed-down) display speed, the tube turning at the set rpm.
While the session is busy computing for the page (a seek's catch-up through the pipeline),
frames come at :data:`BUSY_FRAME_RATE_HZ`: the server's core goes to what the user waits for.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Protocol

from augerviz.explorer.settings import Settings

__all__ = ["BUSY_FRAME_RATE_HZ", "Animator", "FrameRenderer"]

#: Frames per second while the session is busy (``busy()`` true).
BUSY_FRAME_RATE_HZ = 8.0


class FrameRenderer(Protocol):
    """What the animation draws on (the session's scene,
    :class:`~augerviz.explorer.scene.SessionScene`)."""

    def render_frame(self, displacement_m: float, angle_rad: float) -> None: ...


class Animator:
    """A session's animation thread: at ``frame_rate_hz`` it calls ``tick(dt)`` (the mode's
    driver) and, while *Animate* is on, draws a frame of the chosen mode shape at
    ``amplitude × sin(phase)``, the phase advancing at the (slowed-down) display speed and
    the tube turning at the set rpm (*Animate* off: the drawing stands still).
    ``display()`` returns the current :class:`~augerviz.explorer.controls.Settings`; while
    ``busy()``, frames come at :data:`BUSY_FRAME_RATE_HZ` at most."""

    def __init__(
        self,
        scene: FrameRenderer,
        display: Callable[[], Settings],
        tick: Callable[[float], None],
        frame_rate_hz: float,
        name: str = "augerviz-anim",
        *,
        busy: Callable[[], bool] = lambda: False,
    ) -> None:
        self._scene = scene
        self._display = display
        self._tick = tick
        self._busy = busy
        self._period = 1.0 / frame_rate_hz
        self._busy_period = max(self._period, 1.0 / BUSY_FRAME_RATE_HZ)
        self._redraw = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def redraw(self) -> None:
        """Draw one frame even if nothing moves (after a model change)."""
        self._redraw.set()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    def _run(self) -> None:
        phase = angle = 0.0
        last = next_t = time.perf_counter()
        failures = 0
        while not self._stop.is_set():
            now = time.perf_counter()
            dt, last = now - last, now
            try:
                self._tick(dt)
                d = self._display()
                moving = d.animate and d.amplitude_m > 0
                turning = d.animate and d.rpm > 0
                if moving:
                    phase = (phase + 2.0 * math.pi * d.speed_hz * dt) % (2.0 * math.pi)
                if turning:
                    angle = (angle + 2.0 * math.pi * d.rpm / 60.0 * dt) % (2.0 * math.pi)
                if moving or turning or self._redraw.is_set():
                    self._redraw.clear()
                    amp = d.amplitude_m * math.sin(phase) if moving else 0.0
                    self._scene.render_frame(amp, angle)
                failures = 0
            except Exception:  # e.g. a disconnect racing the frame; give up after a few
                failures += 1
                if failures > 10:
                    return
            busy = self._busy()
            period = self._busy_period if busy else self._period
            next_t += period
            if busy:  # a cap, not a pace: a late frame is not made up by an early one
                next_t = max(next_t, now + period)
            delay = next_t - time.perf_counter()
            if delay < -period:  # fell behind: don't try to catch up
                next_t = time.perf_counter()
            self._stop.wait(max(delay, 0.0))
