"""The explorer's plots (viser uPlot, numeric x axes) in a panel docked on the left.

- *f vs depth* (paper Fig. 11): nominal f1, f2 over a depth sweep ``0…L`` for the current
  auger length, κD and head springs, Table 1's measured points for that length and the
  current state (with the imposed condition) as a dot;
- *Jam sensitivity* (Fig. 13): f1 and f2 under jamming, normalised by nominal, against jam
  strength ``0…1`` for four jam locations spread over the embedded part, at the current
  length, depth and supports (the paper's figure is the 1 m auger at 0.5 m depth).

The sweeps are library calls (:func:`~augerviz.models.faults.batch_frequencies_hz` on a
:func:`~augerviz.models.faults.beam_batch`, :mod:`augerviz.explorer.sweeps`), run off the GUI
thread by a :class:`~augerviz.explorer.worker.LatestOnlyWorker` so a slider drag never waits
for a plot.

Pipeline hooks (called by the Synthetic / Replay / Training drivers, never with made-up
data): :meth:`PlotPanel.set_spectrum` / :meth:`PlotPanel.show_analysis` (the current
window's raw and filtered LDV spectrum with gear harmonics, peak picks and the rule that
chose them) and :meth:`PlotPanel.push_diagnosis` (the diagnostics timeline of Fig. 21). Each
creates its tab on first use (:mod:`augerviz.explorer.timeline`).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.explorer.settings import Settings
from augerviz.explorer.sweeps import (
    DepthSweep,
    JamSensitivity,
    depth_sweep,
    foundation_cutoff_hz,
    jam_sensitivity,
)
from augerviz.explorer.timeline import PLOT_PADDING, DiagnosisTimeline, SpectrumView
from augerviz.explorer.worker import LatestOnlyWorker

__all__ = [
    "DepthSweep",
    "JamSensitivity",
    "LatestOnlyWorker",
    "PlotPanel",
    "depth_sweep",
    "foundation_cutoff_hz",
    "jam_sensitivity",
]

_BLUE, _ORANGE = "#1f77b4", "#ff7f0e"
_LOCATION_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a")
_TRANSPARENT = "rgba(0,0,0,0)"


# --------------------------------------------------------------------------- panel


def _nice_top(value: float, step: float = 20.0) -> float:
    """``value`` plus 10 %, rounded up to a multiple of ``step``."""
    v = float(value) if np.isfinite(value) else step
    return step * max(1.0, float(np.ceil(1.1 * v / step)))


def _line(label: str, colour: str, dash: tuple[float, ...] | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"label": label, "stroke": colour, "width": 2}
    if dash:
        out["dash"] = dash
    return out


def _dots(label: str, colour: str, size: float = 8.0) -> dict[str, Any]:
    return {
        "label": label,
        "stroke": _TRANSPARENT,
        "width": 0,
        "points": {"show": True, "size": size, "fill": colour, "stroke": colour, "width": 1},
    }


class PlotPanel:
    """The plots of one session, in a dockable panel of ``gui`` (a client's GUI API)."""

    def __init__(self, gui: Any, worker: LatestOnlyWorker | None = None) -> None:
        self._gui = gui
        self._worker = worker or LatestOnlyWorker()
        self._owns_worker = worker is None
        self._lock = threading.Lock()
        self.panel = gui.add_panel()
        empty = (np.zeros(2), np.zeros(2))
        with self.panel.add_tab("f vs depth"):
            self.depth_plot = gui.add_uplot(
                data=empty + (np.zeros(2),) * 6,
                series=(
                    {"label": "depth (m)"},
                    _line("f1 model", _BLUE),
                    _line("f2 model", _ORANGE),
                    _dots("f1 Table 1", _BLUE),
                    _dots("f2 Table 1", _ORANGE),
                    _dots("f1 now", "#000000", 10.0),
                    _dots("f2 now", "#555555", 10.0),
                    {**_line("foundation cut-off √(κD/m)/2π", "#7f7f7f", (6.0, 4.0)), "width": 1},
                ),
                title="Natural frequency vs drill depth (nominal, Fig. 11)",
                scales={"x": {"time": False}},
                axes=({"label": "drill depth (m)"}, {"label": "frequency (Hz)"}),
                legend={"show": True},
                aspect=1.2,
                padding=PLOT_PADDING,
            )
            self.depth_note = gui.add_markdown("")
        with self.panel.add_tab("Jam sensitivity"):
            self.jam_plots = []
            for m in (1, 2):
                series = (
                    {"label": "jam strength"},
                    *(_line(f"L′ {k + 1}", c) for k, c in enumerate(_LOCATION_COLOURS)),
                )
                self.jam_plots.append(
                    gui.add_uplot(
                        data=(np.zeros(2),) * 5,
                        series=series,
                        title=f"Jamming: f{m} / nominal f{m} (Fig. 13)",
                        scales={"x": {"time": False, "range": (0.0, 1.0)}},
                        axes=({"label": "jam strength"}, {"label": f"f{m} / f{m} nominal"}),
                        legend={"show": True},
                        aspect=1.6,
                        padding=PLOT_PADDING,
                    )
                )
            self.jam_note = gui.add_markdown("")
        self.panel.dock_left()
        self.panel.set_width(420)
        self.spectrum: SpectrumView | None = None
        self.timeline: DiagnosisTimeline | None = None

    # ------------------------------------------------------------------ model plots

    def update(self, settings: Settings, current_hz: ArrayLike | None = None) -> None:
        """Recompute both plots for ``settings`` in the background (latest wins)."""
        current = None if current_hz is None else np.asarray(current_hz, float).copy()
        self._worker.submit(lambda: self._compute(settings, current))

    def wait_idle(self, timeout: float = 10.0) -> bool:
        return self._worker.wait_idle(timeout)

    def _compute(self, settings: Settings, current_hz: FloatArray | None) -> None:
        sweep = depth_sweep(settings, current_hz)
        jam = jam_sensitivity(settings)
        with self._lock:
            # uPlot's auto-range breaks on the nan gaps of the point series: fix the y range
            # (rounded up, so it changes rarely: a new range rebuilds the chart).
            cutoff = foundation_cutoff_hz(settings.kd_n_per_m2)
            top = _nice_top(
                np.nanmax(
                    np.concatenate(
                        [
                            sweep.model_hz.ravel(),
                            sweep.measured_hz.ravel(),
                            sweep.current_hz.ravel(),
                            [cutoff],
                        ]
                    )
                )
            )
            scales = {
                "x": {"time": False, "range": (0.0, float(settings.length_m))},
                "y": {"range": (0.0, top)},
            }
            if self.depth_plot.scales != scales:
                self.depth_plot.scales = scales
            self.depth_plot.data = (
                sweep.depth_m,
                sweep.model_hz[:, 0],
                sweep.model_hz[:, 1],
                sweep.measured_hz[:, 0],
                sweep.measured_hz[:, 1],
                sweep.current_hz[:, 0],
                sweep.current_hz[:, 1],
                np.full(sweep.depth_m.size, cutoff),
            )
            n_meas = int(np.isfinite(sweep.measured_hz[:, 0]).sum())
            self.depth_note.content = (
                f"L = {settings.length_m:.2f} m, κD = {settings.kd_n_per_m2 / 1e3:.0f} kN/m². "
                f"Dashed: the foundation cut-off √(κD/m)/2π = {cutoff:.1f} Hz, where the "
                "curves level off deep in the ground (the buried tube rings on the soil "
                "alone; not a clipped plot). "
                + (
                    f"{n_meas} Table 1 rows for this length."
                    if n_meas
                    else "Table 1 has measurements for the 1 m and 2 m augers only."
                )
            )
            for m, plot in enumerate(self.jam_plots):
                plot.data = (jam.strength, *(jam.ratio[k, :, m] for k in range(4)))
            where = ", ".join(f"L′ {k + 1} = {loc:.2f} m" for k, loc in enumerate(jam.locations_m))
            self.jam_note.content = (
                f"L = {settings.length_m:.2f} m, depth = {settings.depth_m:.2f} m; {where} "
                "(m from the head; embedded part)."
            )

    # ------------------------------------------------------------------ hooks

    def _spectrum_view(self) -> SpectrumView:
        with self._lock:
            if self.spectrum is None:
                self.spectrum = SpectrumView(self._gui, self.panel)
            return self.spectrum

    def _timeline(self) -> DiagnosisTimeline:
        with self._lock:
            if self.timeline is None:
                self.timeline = DiagnosisTimeline(self._gui, self.panel)
            return self.timeline

    def set_spectrum(
        self,
        frequency_hz: ArrayLike,
        raw: ArrayLike,
        filtered: ArrayLike | None = None,
        harmonics_hz: Sequence[float] = (),
        picks_hz: Sequence[float] = (),
        *,
        note: str = "",
    ) -> None:
        """Hook (Synthetic / Replay / Training drivers): show an LDV amplitude spectrum, raw
        and harmonic-filtered, with the gear-mesh harmonics marked on the raw curve, the
        picked natural frequencies on the filtered one and ``note`` (markdown) under it.
        Creates the *Spectrum* tab on first call."""
        self._spectrum_view().set(frequency_hz, raw, filtered, harmonics_hz, picks_hz, note=note)

    def clear_spectrum(self, note: str = "") -> None:
        """Empty the *Spectrum* tab (if shown), with ``note`` under it."""
        if self.spectrum is not None:
            self.spectrum.clear(note)

    def show_analysis(self, analysis: Any, previous: Any | None = None) -> None:
        """:meth:`set_spectrum` of a pipeline window
        (:class:`~augerviz.signals.analysis.WindowAnalysis`), with the picks, their rules and
        the search ranges in the note."""
        self._spectrum_view().show_analysis(analysis, previous)

    def push_diagnosis(
        self,
        time_s: float,
        probabilities: Mapping[str, float],
        source: str = "signal",
        truth: tuple[str, float] | None = None,
        *,
        send: bool = True,
        extras: Sequence[float] = (),
    ) -> None:
        """Hook (the diagnosis pipeline): append one set of condition probabilities of
        ``source`` (``signal``, ``telemetry`` or ``fused``) to the diagnostics timeline,
        with the truth ``(condition, severity)`` when known. ``send=False`` only stores it
        (then :meth:`flush_diagnosis`); ``extras``: a signal point's other classifiers
        (:func:`~augerviz.explorer.timeline.signal_extras`). Creates the *Diagnostics* tab on
        first call."""
        timeline = self._timeline()
        timeline.push(time_s, probabilities, source, truth, extras)
        if send:
            timeline.send()

    def flush_diagnosis(self) -> None:
        """Draw the timeline points stored with ``send=False``."""
        if self.timeline is not None:
            self.timeline.send()

    def set_time_end(self, end_s: float | None) -> None:
        """End the timeline's x axes at ``end_s`` (a recording's end; ``None``: open)."""
        self._timeline().end_s = end_s

    def retruth_diagnosis(self, truth: Any) -> None:
        """Redraw the timeline's truth dots from ``truth(t)`` (a live file's, completed)."""
        if self.timeline is not None:
            self.timeline.retruth(truth)

    def clear_diagnosis(self, after_s: float | None = None) -> None:
        """Empty the timeline (``after_s``: drop only the points from then on)."""
        if self.timeline is not None:
            self.timeline.clear(after_s)

    def close(self) -> None:
        if self._owns_worker:
            self._worker.close()
