"""The explorer's plots (viser uPlot, numeric x axes) in a panel docked on the left.

- *f vs depth* (paper Fig. 11): nominal f1, f2 over a depth sweep ``0…L`` for the current
  auger length, κD and head springs, Table 1's measured points for that length and the
  current state (with the imposed condition) as a dot;
- *Jam sensitivity* (Fig. 13): f1 and f2 under jamming, normalised by nominal, against jam
  strength ``0…1`` for four jam locations spread over the embedded part, at the current
  length, depth and supports (the paper's figure is the 1 m auger at 0.5 m depth).

The sweeps are library calls (:func:`~augerviz.models.faults.batch_frequencies_hz` on a
:func:`~augerviz.models.faults.beam_batch`), run off the GUI thread by a :class:`LatestOnlyWorker`
so a slider drag never waits for a plot.

Pipeline hooks (called by the Synthetic / Replay / Training drivers, never with made-up
data): :meth:`PlotPanel.set_spectrum` / :meth:`PlotPanel.show_analysis` (the current
window's raw and filtered LDV spectrum with gear harmonics, peak picks and the rule that
chose them) and :meth:`PlotPanel.push_diagnosis` (the diagnostics timeline of Fig. 21). Each
creates its tab on first use (:mod:`augerviz.explorer.timeline`).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.explorer.settings import Settings
from augerviz.explorer.timeline import PLOT_PADDING, DiagnosisTimeline, SpectrumView
from augerviz.models.faults import batch_frequencies_hz, beam_batch
from augerviz.models.measurements import TABLE1
from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = [
    "DepthSweep",
    "JamSensitivity",
    "LatestOnlyWorker",
    "PlotPanel",
    "depth_sweep",
    "foundation_cutoff_hz",
    "jam_sensitivity",
]

FloatArray = NDArray[np.float64]
_BLUE, _ORANGE = "#1f77b4", "#ff7f0e"
_LOCATION_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a")
_TRANSPARENT = "rgba(0,0,0,0)"


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class DepthSweep:
    """Nominal f1, f2 against depth; measured and current points are nan elsewhere."""

    depth_m: FloatArray
    model_hz: FloatArray  # (n, 2)
    measured_hz: FloatArray  # (n, 2)
    current_hz: FloatArray  # (n, 2)


def depth_sweep(settings: Settings, current_hz: ArrayLike | None = None, n: int = 81) -> DepthSweep:
    """The depth sweep of the current settings (one batched solve)."""
    L = settings.length_m
    rows = [r for r in TABLE1 if abs(r.length_m - L) < 1e-9]
    grid = np.unique(
        np.round(
            np.concatenate([np.linspace(0.0, L, n), [r.depth_m for r in rows], [settings.depth_m]]),
            9,
        )
    )
    grid = grid[(grid >= 0) & (grid <= L)]
    batch = beam_batch(
        L,
        grid,
        "nominal",
        kd_n_per_m2=settings.kd_n_per_m2,
        ks_n_per_m=settings.ks_n_per_m,
        bs_nm_per_rad=settings.bs_nm_per_rad,
    )
    model = batch_frequencies_hz(batch, 2)
    measured = np.full_like(model, np.nan)
    for r in rows:
        i = int(np.argmin(np.abs(grid - r.depth_m)))
        measured[i] = (r.mode1_hz, r.mode2_hz)
    current = np.full_like(model, np.nan)
    if current_hz is not None:
        i = int(np.argmin(np.abs(grid - settings.depth_m)))
        current[i] = np.asarray(current_hz, float)[:2]
    return DepthSweep(grid, model, measured, current)


def foundation_cutoff_hz(kd_n_per_m2: float, tube: AugerTube = DEFAULT_TUBE) -> float:
    """``√(κD/m) / 2π``: the frequency of a rigid slice of tube on the Winkler foundation
    alone. Deep in the ground the buried part of every mode rings near it, so the f vs depth
    curves level off there (93.6 Hz for the paper's κD = 1333 kN/m²)."""
    return math.sqrt(max(kd_n_per_m2, 0.0) / tube.mass_per_length_kg_per_m) / (2.0 * math.pi)


@dataclass(frozen=True)
class JamSensitivity:
    """``ratio[k, j, m]``: mode ``m`` at jam strength ``strength[j]``, location
    ``locations_m[k]``, over nominal."""

    strength: FloatArray
    locations_m: FloatArray
    ratio: FloatArray


def jam_sensitivity(
    settings: Settings, n_strength: int = 26, n_locations: int = 4
) -> JamSensitivity:
    """Fig. 13 for the current length, depth and supports (one batched solve)."""
    L, depth = settings.length_m, settings.depth_m
    strength = np.linspace(0.0, 1.0, n_strength)
    locations = np.linspace(L - depth, L, n_locations)
    s_grid, loc_grid = np.meshgrid(strength, locations)
    common = {
        "kd_n_per_m2": settings.kd_n_per_m2,
        "ks_n_per_m": settings.ks_n_per_m,
        "bs_nm_per_rad": settings.bs_nm_per_rad,
    }
    jam = batch_frequencies_hz(
        beam_batch(L, depth, "jamming", s_grid.ravel(), loc_grid.ravel(), **common), 2
    )
    nominal = batch_frequencies_hz(beam_batch(L, depth, "nominal", **common), 2)[0]
    ratio = (jam / nominal).reshape(n_locations, n_strength, 2)
    return JamSensitivity(strength, locations, ratio)


# --------------------------------------------------------------------------- worker


class LatestOnlyWorker:
    """One background thread running the most recently submitted job, ``delay`` seconds
    after the last submission (older pending jobs are dropped): plots follow a slider drag
    once it settles, without queueing up or competing with the drag for the interpreter."""

    def __init__(self, name: str = "augerviz-plots", delay_s: float = 0.12) -> None:
        self._cv = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._due = 0.0
        self._delay = delay_s
        self._busy = False
        self._closed = False
        self.errors: list[BaseException] = []
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        with self._cv:
            self._job = job
            self._due = time.monotonic() + self._delay
            self._cv.notify_all()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Wait until no job is pending or running."""
        with self._cv:
            return self._cv.wait_for(lambda: self._job is None and not self._busy, timeout)

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._job = None
            self._cv.notify_all()
        self._thread.join(timeout=5.0)

    def _take(self) -> Callable[[], None] | None:
        """The next job once it is due (``None``: closed)."""
        with self._cv:
            while True:
                self._cv.wait_for(lambda: self._job is not None or self._closed)
                if self._closed:
                    return None
                wait = self._due - time.monotonic()
                if wait <= 0:
                    job, self._job, self._busy = self._job, None, True
                    return job
                self._cv.wait(wait)  # a newer submission pushes the due time

    def _run(self) -> None:
        while (job := self._take()) is not None:
            try:
                job()
            except Exception as exc:  # keep the worker alive; surfaced to tests via .errors
                self.errors.append(exc)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()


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

    def show_analysis(self, analysis: Any, previous: Any | None = None) -> None:
        """:meth:`set_spectrum` of a pipeline window (:class:`~augerviz.signals.analysis.
        WindowAnalysis`), with the picks, their rules and the search ranges in the note."""
        self._spectrum_view().show_analysis(analysis, previous)

    def push_diagnosis(
        self,
        time_s: float,
        probabilities: Mapping[str, float],
        source: str = "signal",
        truth: tuple[str, float] | None = None,
        *,
        send: bool = True,
    ) -> None:
        """Hook (the diagnosis pipeline): append one set of condition probabilities of
        ``source`` (``signal``, ``telemetry`` or ``fused``) to the diagnostics timeline,
        with the truth ``(condition, severity)`` when known. ``send=False`` only stores it
        (then :meth:`flush_diagnosis`). Creates the *Diagnostics* tab on first call."""
        timeline = self._timeline()
        timeline.push(time_s, probabilities, source, truth)
        if send:
            timeline.send()

    def flush_diagnosis(self) -> None:
        """Draw the timeline points stored with ``send=False``."""
        if self.timeline is not None:
            self.timeline.send()

    def clear_diagnosis(self, after_s: float | None = None) -> None:
        """Empty the timeline (``after_s``: drop only the points from then on)."""
        if self.timeline is not None:
            self.timeline.clear(after_s)

    def close(self) -> None:
        if self._owns_worker:
            self._worker.close()
