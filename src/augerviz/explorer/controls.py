"""The explorer's control panel for one browser session: GUI elements and their values.

:class:`Controls` creates the elements on a client's own ``client.gui`` (so two people on
one server never move each other's sliders), reads them into a :class:`Settings` snapshot
in SI units and keeps dependent ranges consistent (the depth cannot exceed the auger, the
jam location stays on the embedded part). It holds no physics: :meth:`Settings.drill_state`
and :meth:`Settings.condition` only build the library's inputs.

Jamming semantics. One condition is imposed at a time (the models are single-fault). The
*Jam strength* / *Jam location* sliders are the parameters of ``jamming`` (paper Fig. 12–13);
moving one imposes jamming (the *Condition* dropdown switches to it). The *Severity* /
*Fault location* sliders belong to the other faults (location: binding only) and are
disabled while jamming is imposed.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from augerviz.explorer.clamping import clamp_sliders
from augerviz.explorer.colours import legend_markdown
from augerviz.explorer.settings import CONDITION_WORDS, Settings, condition_id

__all__ = [
    "LABELS",
    "MODE_HINTS",
    "Controls",
]

#: Stable labels of the GUI elements (tests and docs find them by these).
LABELS = {
    "mode": "Mode",
    "length": "Auger length (m)",
    "depth": "Drill depth (m)",
    "kd": "κD (kN/m²)",
    "rpm": "Rotation (rpm)",
    "jam_strength": "Jam strength",
    "jam_location": "Jam location (m)",
    "condition": "Condition",
    "severity": "Severity",
    "location": "Fault location (m)",
    "shape_mode": "Mode shape",
    "amplitude": "Amplitude (cm)",
    "speed": "Speed (cycles/s)",
    "animate": "Animate",
    "ks": "κs (kN/m)",
    "bs": "βs (N·m/rad)",
    "sensor": "LDV spot (m)",
}
_STEP_M = 0.01
#: One line per mode under the *Mode* dropdown, visible without hovering: what to do first.
MODE_HINTS = {
    "Explore": "Move *Drill depth* or impose a fault under *Imposed condition*: the readout "
    "and the tube follow; the plots on the left are the paper's Fig. 11 and Fig. 13.",
    "Synthetic": "A live sensor stream from these sliders runs through the monitoring "
    "pipeline: impose a fault and watch the *Diagnostics* tab and the tube's colours.",
    "Replay": "Pick a recording, press *Play* (try 50×) and follow the diagnosis in the "
    "*Diagnostics* tab; the *Time* slider seeks.",
    "Training": "A hidden case: study the *Spectrum* tab and the telemetry, choose *Your "
    "diagnosis* and submit to see what gave it away.",
}


class Controls:
    """The per-session GUI. ``on_change`` is called (with no argument) after any model or
    display setting changes; ``on_mode`` with the chosen driver name."""

    def __init__(
        self,
        gui: Any,
        modes: Sequence[str],
        on_change: Callable[[], None],
        on_mode: Callable[[str], None],
        initial: Settings | None = None,
        *,
        initial_mode: str | None = None,
    ) -> None:
        s = initial or Settings()
        self._gui = gui
        self._on_change = on_change
        self._quiet = threading.local()
        L = LABELS

        gui.add_markdown("**Mars drill auger tube**: structural dynamics explorer")
        self.mode = gui.add_dropdown(
            L["mode"],
            tuple(modes),
            initial_value=initial_mode if initial_mode in modes else modes[0],
            hint="Explore: set the drill and a fault by hand (models only). Synthetic: a live "
            "LDV + telemetry stream from these sliders through the whole monitoring pipeline. "
            "Replay: a recording through the pipeline. Training: diagnose a hidden scenario.",
        )
        self.mode_hint = gui.add_markdown("")
        self.show_mode_hint(str(self.mode.value))
        self.readout = gui.add_markdown("")
        #: GUI order just after the readout: where a mode's own folder goes.
        self.driver_order = float(self.readout.order) + 0.5
        with gui.add_folder("Drill") as self.drill_folder:
            self.length = gui.add_slider(L["length"], 1.0, 4.0, 0.05, s.length_m)
            self.depth = gui.add_slider(L["depth"], 0.0, s.length_m, _STEP_M, s.depth_m)
            self.kd = gui.add_slider(L["kd"], 0.0, 4000.0, 1.0, float(round(s.kd_n_per_m2 / 1e3)))
            self.rpm = gui.add_slider(
                L["rpm"],
                0.0,
                60.0,
                1.0,
                s.rpm,
                hint="Drawn only: rotation has a "
                "negligible effect on the frequencies (paper Sec. III.B).",
            )
        with gui.add_folder("Jamming (Fig. 12–13)") as self.jam_folder:
            self.jam_strength = gui.add_slider(
                L["jam_strength"],
                0.0,
                1.0,
                0.01,
                s.jam_strength,
                hint="0 = no jam, 1 = fixed connection at L′. Moving it imposes jamming.",
            )
            self.jam_location = gui.add_slider(
                L["jam_location"],
                s.surface_m,
                s.length_m,
                _STEP_M,
                s.jam_location_m,
                hint="L′, metres from the drill head, on the embedded auger.",
            )
        with gui.add_folder("Imposed condition") as self.condition_folder:
            self.condition = gui.add_dropdown(
                L["condition"],
                tuple(CONDITION_WORDS.values()),
                initial_value=CONDITION_WORDS[s.condition_name],
            )
            self.severity = gui.add_slider(L["severity"], 0.0, 1.0, 0.01, s.severity)
            self.location = gui.add_slider(
                L["location"],
                s.surface_m,
                s.length_m,
                _STEP_M,
                s.location_m,
                hint="L′ of binding, metres from the drill head (embedded part).",
            )
            self.condition_note = gui.add_markdown("")
        with gui.add_folder("Mode shape animation"):
            self.shape_mode = gui.add_dropdown(
                L["shape_mode"], ("1", "2", "3"), initial_value=str(s.shape_mode)
            )
            self.amplitude = gui.add_slider(
                L["amplitude"],
                0.0,
                10.0,
                0.1,
                100 * s.amplitude_m,
                hint="Largest lateral excursion drawn (exaggerated).",
            )
            self.speed = gui.add_slider(
                L["speed"],
                0.05,
                2.0,
                0.05,
                s.speed_hz,
                hint="Slowed down: the real mode vibrates at its natural frequency.",
            )
            self.animate = gui.add_checkbox(L["animate"], s.animate)
        with gui.add_folder("Fault colours"):
            self.legend = gui.add_markdown(legend_markdown())
        with gui.add_folder("Advanced", expand_by_default=False):
            self.ks = gui.add_slider(L["ks"], 50.0, 5000.0, 1.0, float(round(s.ks_n_per_m / 1e3)))
            self.bs = gui.add_slider(L["bs"], 500.0, 50000.0, 1.0, float(round(s.bs_nm_per_rad)))
            self.sensor = gui.add_slider(
                L["sensor"],
                0.0,
                s.surface_m,
                _STEP_M,
                s.sensor_position_m,
                hint="Laser spot of the three LDVs, metres from the drill head (above ground; "
                "kept while the free length is shorter, and used at the free length).",
            )
        #: The LDV spot the user chose: the slider shows (and the models use) it clamped to
        #: the free length, and it comes back when the free length does.
        self.sensor_choice_m = float(s.sensor_position_m)

        clamp_sliders(
            self.length,
            self.depth,
            self.kd,
            self.rpm,
            self.jam_strength,
            self.jam_location,
            self.severity,
            self.location,
            self.amplitude,
            self.speed,
            self.ks,
            self.bs,
            self.sensor,
        )
        for handle in (
            self.kd,
            self.rpm,
            self.severity,
            self.location,
            self.shape_mode,
            self.amplitude,
            self.speed,
            self.animate,
            self.ks,
            self.bs,
        ):
            handle.on_update(self._changed)
        self.sensor.on_update(self._sensor_changed)
        self.length.on_update(self._geometry_changed)
        self.depth.on_update(self._geometry_changed)
        self.condition.on_update(self._condition_changed)
        self.jam_strength.on_update(self._jam_changed)
        self.jam_location.on_update(self._jam_changed)
        self.mode.on_update(lambda _e: None if self._is_quiet() else on_mode(self.mode.value))
        with self.quiet():
            self._sync_ranges()
            self._sync_enabled()

    def show_mode_hint(self, mode: str, *, starting: bool = False) -> None:
        """The first-step line of ``mode`` (:data:`MODE_HINTS`; none for other modes);
        ``starting``: preceded by *Still working: starting <mode>…* (the mode is chosen, its
        start still under way)."""
        hint = MODE_HINTS.get(mode, "")
        note = f"*Still working: starting {mode}…* " if starting else ""
        text = (note + hint).strip()
        self.mode_hint.content = f"<small>{text}</small>" if text else ""
        self.mode_hint.visible = bool(text)

    # ------------------------------------------------------------------ reading

    def settings(self) -> Settings:
        """The current values in SI."""
        return Settings(
            length_m=float(self.length.value),
            depth_m=min(float(self.depth.value), float(self.length.value)),
            kd_n_per_m2=float(self.kd.value) * 1e3,
            ks_n_per_m=float(self.ks.value) * 1e3,
            bs_nm_per_rad=float(self.bs.value),
            rpm=float(self.rpm.value),
            condition_name=condition_id(str(self.condition.value)),
            severity=float(self.severity.value),
            location_m=float(self.location.value),
            jam_strength=float(self.jam_strength.value),
            jam_location_m=float(self.jam_location.value),
            shape_mode=int(self.shape_mode.value),
            amplitude_m=float(self.amplitude.value) / 100.0,
            speed_hz=float(self.speed.value),
            animate=bool(self.animate.value),
            sensor_position_m=self.sensor_choice_m,
        )

    # ------------------------------------------------------------------ driven modes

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
        """Set the drill sliders from a telemetry reading (Replay, Training) without
        calling ``on_change`` (the caller recomputes once). ``nominal`` also clears the
        imposed condition (the drawn model must not show a hidden one); ``sensor_m`` sets
        the LDV spot (a recording's own); ``soil``: take κD and the head springs from these
        settings (a Training case's own model, not what another mode left)."""
        with self.quiet():
            if soil is not None:
                self.kd.value = float(round(soil.kd_n_per_m2 / 1e3))
                self.ks.value = float(round(soil.ks_n_per_m / 1e3))
                self.bs.value = float(round(soil.bs_nm_per_rad))
            if sensor_m is not None and math.isfinite(sensor_m):
                self.sensor_choice_m = float(sensor_m)
            self.length.value = float(min(max(length_m, self.length.min), self.length.max))
            self.depth.max = float(self.length.value)
            self.depth.value = float(min(max(depth_m, 0.0), self.length.value))
            self.rpm.value = float(min(max(rpm, self.rpm.min), self.rpm.max))
            if nominal:
                self.condition.value = "nominal"
                self.jam_strength.value = 0.0
            self._sync_ranges()
            self._sync_enabled()

    def set_layout(self, *, follow_drill: bool, show_faults: bool) -> None:
        """A mode's use of the controls: ``follow_drill`` locks length, depth and rpm (they
        follow the stream); ``show_faults`` shows the imposed-condition folders."""
        for handle in (self.length, self.depth, self.rpm):
            handle.disabled = follow_drill
        self.jam_folder.visible = show_faults
        self.condition_folder.visible = show_faults

    # ------------------------------------------------------------------ callbacks

    @contextmanager
    def quiet(self) -> Iterator[None]:
        """Programmatic changes inside do not call ``on_change`` (this thread only)."""
        depth = getattr(self._quiet, "depth", 0)
        self._quiet.depth = depth + 1
        try:
            yield
        finally:
            self._quiet.depth = depth

    def _is_quiet(self) -> bool:
        return getattr(self._quiet, "depth", 0) > 0

    def _changed(self, _event: object = None) -> None:
        if not self._is_quiet():
            self._on_change()

    def _sensor_changed(self, _event: object) -> None:
        if self._is_quiet():
            return
        self.sensor_choice_m = float(self.sensor.value)
        self._on_change()

    def _geometry_changed(self, _event: object) -> None:
        if self._is_quiet():
            return
        with self.quiet():
            self._sync_ranges()
            self._sync_enabled()
        self._on_change()

    def _condition_changed(self, _event: object) -> None:
        if self._is_quiet():
            return
        with self.quiet():
            self._sync_enabled()
        self._on_change()

    def _jam_changed(self, _event: object) -> None:
        if self._is_quiet():
            return
        with self.quiet():
            if condition_id(str(self.condition.value)) != "jamming":
                self.condition.value = "jamming"
            self._sync_enabled()
        self._on_change()

    # ------------------------------------------------------------------ consistency

    def _sync_ranges(self) -> None:
        """Depth ≤ length; locations on the embedded part; LDV spot above ground."""
        length = float(self.length.value)
        self.depth.max = length
        self.depth.value = min(self.depth.value, length)
        depth = float(self.depth.value)
        surface = length - depth
        for slider in (self.jam_location, self.location):
            slider.min = round(surface, 2)
            # A zero-width slider does not render; the value is clamped in Settings.
            slider.max = max(round(length, 2), round(surface, 2) + _STEP_M)
            slider.value = min(max(float(slider.value), surface), length)
        self.sensor.max = max(round(surface, 2), _STEP_M)
        shown = min(self.sensor_choice_m, round(surface, 2))
        if self.sensor.value != shown:
            self.sensor.value = shown

    def _sync_enabled(self) -> None:
        name = condition_id(str(self.condition.value))
        depth = float(self.depth.value)
        self.severity.disabled = name in ("nominal", "jamming")
        self.location.disabled = name != "binding" or depth <= 0
        self.jam_location.disabled = depth <= 0
        notes = {
            "nominal": "Nominal drilling (Eq. 6–9).",
            "jamming": "Jamming uses the *Jam strength* / *Jam location* sliders.",
            "binding": "Binding: a lateral point contact at the fault location.",
        }
        self.condition_note.content = notes.get(
            name, f"{name.replace('_', ' ').capitalize()}: severity 0…1 (Sec. III.C)."
        )
