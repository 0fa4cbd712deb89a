"""The explorer's pipeline plots: the current window's spectrum and the diagnostics timeline.

- :class:`SpectrumView` (tab *Spectrum*): the LDV spectrum of the latest analysis window,
  raw and harmonic-filtered (the pipeline's channel-pooled ``combined`` spectra, each
  normalised to its band maximum), the gear-mesh harmonics marked on the raw curve and the
  picked f1, f2 on the filtered one; the note under it names the rule that chose each pick.
- :class:`DiagnosisTimeline` (tab *Diagnostics*, paper Fig. 21): each fault's probability
  over time from the signal-based system (every window), the telemetry-based (BC) system
  (every 2 s) and their fusion (what colours the tube), with the truth of a synthetic
  recording as dots at its severity (one series per fault; NaN where another holds).

Both are created by :class:`~augerviz.explorer.plots.PlotPanel` on first use and only show
what the pipeline produced (:mod:`augerviz.signals.analysis`,
:mod:`augerviz.diagnostics.diagnosis`).

Every plot here has an explicit x range (:func:`axis_range`), sent with its data. viser's
client keeps an *auto* x scale at the same relative position across data updates, computed
from the scale it last drew; a chart mounted in a hidden tab (zero width) or first fed a
degenerate span (one point, padded by 1 ms) keeps a wrong scale, and that error is carried
into every later update: the timeline froze at 0–4 s, or showed −6 … −4.5 s. A fixed range
(``auto: false`` in the client) is drawn as sent, whichever tab was open when the data came.
The range grows in 1-1.5-2-3-5-7 steps, so that the chart (rebuilt by the client when its
scales change) is rebuilt a handful of times per replay, not at every update.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.explorer.colours import FAULT_COLOURS
from augerviz.models.faults import CONDITIONS

__all__ = [
    "CLASSIFIER_NAMES",
    "PLOTTED_SOURCES",
    "SIGNAL_EXTRAS",
    "TIMELINE_POINTS",
    "DiagnosisTimeline",
    "SpectrumView",
    "axis_range",
    "signal_extras",
    "spectrum_note",
]

FAULTS = CONDITIONS[1:]
#: Points each timeline plot keeps (the latest).
TIMELINE_POINTS = 2000
#: Timeline plots, one per diagnostic source, top to bottom.
PLOTTED_SOURCES = ("signal", "telemetry", "fused")
#: The signal system's classifiers, as the legend and the Replay / Synthetic status name them
#: (the probabilities of a signal event, :mod:`augerviz.diagnostics.diagnosis`).
CLASSIFIER_NAMES = {
    "filtered": "per-condition networks",
    "joint": "joint classifier",
    "anomaly": "anomaly test",
}
#: The signal plot's two curves beyond the networks' faults: the anomaly test's probability
#: that the window is not nominal drilling (what decides the signal event's condition) and
#: the joint classifier's probability of any fault.
SIGNAL_EXTRAS = (
    f"{CLASSIFIER_NAMES['anomaly']}: P(anomalous)",
    f"{CLASSIFIER_NAMES['joint']}: P(fault)",
)
_TITLES = {
    "signal": "Signal-based system (LDV, every window)",
    "telemetry": "Telemetry-based (BC) system (every 2 s)",
    "fused": "Fused decision (colours the tube)",
}
_TRANSPARENT = "rgba(0,0,0,0)"
_PROBABILITY = (0.0, 1.05)
_RULES = {
    "peak": "peak",
    "nearest_harmonic": "nearest harmonic",
    "best_candidate": "best candidate",
    "none": "not found",
}


def signal_extras(event: Any) -> tuple[float, float]:
    """A signal event's :data:`SIGNAL_EXTRAS`: the anomaly test's probability (NaN without
    data) and the joint classifier's 1 − P(nominal) (a
    :class:`~augerviz.diagnostics.diagnosis.Diagnostic`)."""
    anomaly = event.anomaly or {}
    joint = event.probabilities.get("joint", {})
    return (
        float(anomaly.get("probability", math.nan)),
        1.0 - float(joint.get("nominal", math.nan)),
    )


def _rgb(name: str, alpha: float = 1.0) -> str:
    r, g, b = FAULT_COLOURS[name]
    return f"rgba({r},{g},{b},{alpha})"


def _line(label: str, colour: str, width: float = 2.0) -> dict[str, Any]:
    return {"label": label, "stroke": colour, "width": width}


def _dots(label: str, colour: str, size: float = 6.0) -> dict[str, Any]:
    return {
        "label": label,
        "stroke": _TRANSPARENT,
        "width": 0,
        "points": {"show": True, "size": size, "fill": colour, "stroke": colour, "width": 1},
    }


def _at_least_two(x: FloatArray, columns: list[FloatArray]) -> tuple[FloatArray, ...]:
    """uPlot needs two x values: a single point is drawn as a tiny segment."""
    if x.size >= 2:
        return (x, *columns)
    if x.size == 0:
        return (np.zeros(2), *(np.full(2, np.nan) for _ in columns))
    return (np.array([x[0], x[0] + 1e-3]), *(np.repeat(c, 2) for c in columns))


_NICE_STEPS = (1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0)
#: Room left above the labels of the top y tick (uPlot's default padding cuts them off).
PLOT_PADDING = (12, 24, 0, 0)


def _nice_ceiling(value: float) -> float:
    """The smallest ``n · 10^k`` ≥ ``value`` with ``n`` in 1, 1.5, 2, 3, 5, 7."""
    exponent = 10.0 ** math.floor(math.log10(value))
    return next(n * exponent for n in _NICE_STEPS if n * exponent >= value * (1 - 1e-12))


def axis_range(
    x: ArrayLike, *, grid: float = 10.0, minimum_span: float = 10.0
) -> tuple[float, float]:
    """A stable x range holding ``x``: from its first value rounded down to ``grid`` to that
    plus a nice span (:func:`_nice_ceiling`) at least ``minimum_span``; ``(0, minimum_span)``
    for no finite value."""
    values = np.asarray(x, float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return (0.0, float(minimum_span))
    lo = math.floor(float(values.min()) / grid) * grid
    span = _nice_ceiling(max(float(values.max()) - lo, minimum_span))
    return (float(lo), float(lo + span))


def _set_x_range(plot: Any, x_range: tuple[float, float], y_range: tuple[float, float]) -> None:
    scales = {"x": {"time": False, "range": x_range}, "y": {"range": y_range}}
    if plot.scales != scales:
        plot.scales = scales


# --------------------------------------------------------------------------- spectrum


def spectrum_note(analysis: Any, previous: Any | None = None) -> str:
    """Markdown under the spectrum: the window, the picks and the rule that chose each,
    the search ranges and the gear-mesh harmonic spacing (a
    :class:`~augerviz.signals.analysis.WindowAnalysis`; ``previous`` adds the last window's
    picks)."""
    a, pick = analysis, analysis.pick
    parts = []
    for n, mode in enumerate(pick.modes, start=1):
        f = mode.frequency_hz
        how = _RULES.get(mode.chosen_by, mode.chosen_by.replace("_", " "))
        if mode.trigger:
            how += f" ({mode.trigger.replace('_', ' ')})"
        value = f"{f:.2f} Hz" if math.isfinite(f) else "—"
        parts.append(f"**f{n} = {value}** by {how}")
    (lo1, hi1), (lo2, hi2) = a.search_ranges_hz
    harmonics = np.asarray(a.harmonics_hz, float)
    spacing = (
        f"gear-mesh harmonics every {harmonics[0]:.1f} Hz at {a.reading.rotation_speed_rpm:.1f} "
        "rpm (red, removed by the filter)"
        if harmonics.size
        else "no gear-mesh harmonics (not rotating)"
    )
    rules = ", ".join(r.replace("_", " ") for r in pick.rules) or "—"
    text = (
        f"Window {a.start_time_s:.0f}–{a.start_time_s + a.duration_s:.0f} s · "
        + " · ".join(parts)
        + f"  \nrules: {rules} · search f1 {lo1:.0f}–{hi1:.0f} Hz, "
        f"f2 {lo2:.0f}–{hi2:.0f} Hz  \n{spacing}"
    )
    if previous is not None:
        text += (
            f"  \nprevious window ({previous.start_time_s:.0f}–"
            f"{previous.start_time_s + previous.duration_s:.0f} s): "
            f"f1 = {previous.f1_hz:.2f} Hz, f2 = {previous.f2_hz:.2f} Hz"
        )
    return text


def _marks(f: FloatArray, curve: FloatArray, targets: Sequence[float]) -> FloatArray:
    """``curve`` at the bins nearest ``targets`` (inside the plotted range), NaN elsewhere."""
    col = np.full_like(curve, np.nan)
    if f.size == 0:
        return col
    for t in targets:
        if math.isfinite(t) and f[0] <= t <= f[-1]:
            i = int(np.argmin(np.abs(f - t)))
            col[i] = curve[i]
    return col


class SpectrumView:
    """The *Spectrum* tab of a session's plot panel."""

    def __init__(self, gui: Any, panel: Any) -> None:
        self._gui = gui
        self._lock = threading.Lock()
        empty = (np.zeros(2),) * 5
        with panel.add_tab("Spectrum"):
            self.plot = gui.add_uplot(
                data=empty,
                series=(
                    {"label": "frequency (Hz)"},
                    _line("raw", "#888888", 1.5),
                    _line("filtered", "#1f77b4"),
                    _dots("harmonics", "#d62728", 6.0),
                    _dots("f1, f2 picks", "#2ca02c", 11.0),
                ),
                title="LDV spectrum of the current window",
                scales={"x": {"time": False, "range": (0.0, 10.0)}, "y": {"range": (0.0, 1.05)}},
                axes=({"label": "frequency (Hz)"}, {"label": "amplitude (normalised)"}),
                legend={"show": True},
                aspect=1.3,
                padding=PLOT_PADDING,
            )
            self.note = gui.add_markdown("")
        self.points = 0

    def set(
        self,
        frequency_hz: ArrayLike,
        raw: ArrayLike,
        filtered: ArrayLike | None = None,
        harmonics_hz: Sequence[float] = (),
        picks_hz: Sequence[float] = (),
        *,
        note: str = "",
    ) -> None:
        """Show one spectrum; harmonics are marked on ``raw``, picks on ``filtered``."""
        f = np.asarray(frequency_hz, float)
        raw_a = np.asarray(raw, float)
        filt = np.full_like(raw_a, np.nan) if filtered is None else np.asarray(filtered, float)
        picks_on = raw_a if filtered is None else filt
        data = (f, raw_a, filt, _marks(f, raw_a, harmonics_hz), _marks(f, picks_on, picks_hz))
        finite = np.concatenate([raw_a[np.isfinite(raw_a)], filt[np.isfinite(filt)], [1.0]])
        top = float(np.ceil(1.05 * finite.max() * 10.0) / 10.0)
        band = (
            (math.floor(f[0] / 5.0) * 5.0, math.ceil(f[-1] / 5.0) * 5.0)
            if f.size and f[-1] > f[0]
            else (0.0, 10.0)
        )
        with self._lock:
            _set_x_range(self.plot, (float(band[0]), float(band[1])), (0.0, top))
            self.plot.data = data
            self.note.content = note
            self.points = int(f.size)

    def clear(self, note: str = "") -> None:
        """No spectrum (a new stream, before its first window): empty plot, ``note``."""
        self.set(np.zeros(0), np.zeros(0), note=note)

    def show_analysis(self, analysis: Any, previous: Any | None = None) -> None:
        """Show a :class:`~augerviz.signals.analysis.WindowAnalysis` (cropped to its band)."""
        f = np.asarray(analysis.raw.frequency_hz, float)
        lo, hi = analysis.raw.band_hz
        keep = (f >= lo) & (f <= hi)
        filtered_f = np.asarray(analysis.filtered.frequency_hz, float)
        filtered = np.interp(f[keep], filtered_f, np.asarray(analysis.filtered.combined, float))
        self.set(
            f[keep],
            np.asarray(analysis.raw.combined, float)[keep],
            filtered,
            tuple(np.asarray(analysis.harmonics_hz, float)),
            (analysis.f1_hz, analysis.f2_hz),
            note=spectrum_note(analysis, previous),
        )


# --------------------------------------------------------------------------- timeline


class DiagnosisTimeline:
    """The *Diagnostics* tab: one uPlot per source in :data:`PLOTTED_SOURCES`.

    :meth:`push` only stores a point; :meth:`send` draws what changed (callers batch a
    fast replay's events into one update). Each source keeps its last ``maxlen`` points.
    """

    def __init__(self, gui: Any, panel: Any, maxlen: int = TIMELINE_POINTS) -> None:
        self._lock = threading.Lock()
        self._points: dict[
            str, deque[tuple[float, tuple[float, ...], tuple[float, ...], tuple[float, ...]]]
        ] = {s: deque(maxlen=maxlen) for s in PLOTTED_SOURCES}
        self._dirty: set[str] = set()
        self.plots: dict[str, Any] = {}
        #: The recording's end: no x axis runs past it (``None``: a stream without one).
        self.end_s: float | None = None
        truth = tuple(_dots(f"truth {c.replace('_', ' ')}", _rgb(c, 0.45), 4.0) for c in FAULTS)
        networks = CLASSIFIER_NAMES["filtered"]
        signal_series = (
            {"label": "time (s)"},
            *(_line(f"{networks}: {c.replace('_', ' ')}", _rgb(c)) for c in FAULTS),
            *truth,
            {**_line(SIGNAL_EXTRAS[0], "#000000", 2.0), "dash": (6.0, 3.0)},
            {**_line(SIGNAL_EXTRAS[1], "#777777", 1.5), "dash": (2.0, 3.0)},
        )
        plain_series = (
            {"label": "time (s)"},
            *(_line(c.replace("_", " "), _rgb(c)) for c in FAULTS),
            *truth,
        )
        with panel.add_tab("Diagnostics"):
            for k, source in enumerate(PLOTTED_SOURCES):
                series = signal_series if source == "signal" else plain_series
                self.plots[source] = gui.add_uplot(
                    data=_at_least_two(np.zeros(0), [np.zeros(0)] * (len(series) - 1)),
                    series=series,
                    title=_TITLES[source],
                    scales={
                        "x": {"time": False, "range": axis_range(())},
                        "y": {"range": _PROBABILITY},
                    },
                    axes=({"label": "time (s)"}, {"label": "probability"}),
                    legend={"show": k != 1},
                    aspect=1.9 if k else 1.5,
                    padding=PLOT_PADDING,
                )
            self.note = gui.add_markdown(
                "Lines: probability of each fault; dots: the recording's truth (severity of "
                "the imposed fault), where it has one. Nominal = no fault line high. Signal "
                f"plot: the fault lines are the paper's {networks} (after the heuristic "
                f"filter); dashed black, the {CLASSIFIER_NAMES['anomaly']} (the window is "
                f"not nominal drilling: it decides the signal status); dotted grey, the "
                f"{CLASSIFIER_NAMES['joint']}. The status names the same three."
            )

    def push(
        self,
        time_s: float,
        probabilities: Mapping[str, float],
        source: str = "signal",
        truth: tuple[str, float] | None = None,
        extras: Sequence[float] = (),
    ) -> None:
        """Store one point of ``source`` (``signal``, ``telemetry`` or ``fused``); ``truth``
        is ``(condition, severity)`` holding at ``time_s``; ``extras``: a signal point's
        :data:`SIGNAL_EXTRAS` (NaN where missing)."""
        if source not in self._points:
            raise ValueError(f"source {source!r} is not one of {PLOTTED_SOURCES}")
        probs = tuple(float(probabilities.get(c, 0.0)) for c in FAULTS)
        true = tuple(
            float(truth[1]) if truth is not None and truth[0] == c else math.nan for c in FAULTS
        )
        more = tuple(float(v) for v in extras)
        if source == "signal":
            more = (more + (math.nan,) * len(SIGNAL_EXTRAS))[: len(SIGNAL_EXTRAS)]
        with self._lock:
            self._points[source].append((float(time_s), probs, true, more))
            self._dirty.add(source)

    def retruth(self, truth: Any) -> None:
        """Redraw the truth dots from ``truth(t)`` → ``(condition, severity)`` or ``None``
        (a live file's truth, complete once its writer has finished)."""
        with self._lock:
            for source, rows in self._points.items():
                new = []
                for t, probs, _true, more in rows:
                    state = truth(t)
                    new.append(
                        (
                            t,
                            probs,
                            tuple(
                                float(state[1]) if state is not None and state[0] == c else math.nan
                                for c in FAULTS
                            ),
                            more,
                        )
                    )
                rows.clear()
                rows.extend(new)
                self._dirty.add(source)
        self.send()

    def send(self) -> None:
        """Draw the sources that received points since the last call."""
        with self._lock:
            dirty, self._dirty = self._dirty, set()
            for source in dirty:
                columns = self._columns(source)
                rows = self._points[source]
                times = [rows[0][0], rows[-1][0]] if rows else []
                lo, hi = axis_range(times)
                if self.end_s is not None and self.end_s > lo:
                    hi = min(hi, math.ceil(self.end_s))
                _set_x_range(self.plots[source], (lo, hi), _PROBABILITY)
                self.plots[source].data = columns

    def _columns(self, source: str) -> tuple[FloatArray, ...]:
        rows = self._points[source]
        x = np.array([r[0] for r in rows], float)
        probs = np.array([r[1] for r in rows], float).reshape(len(rows), len(FAULTS))
        true = np.array([r[2] for r in rows], float).reshape(len(rows), len(FAULTS))
        columns = [*probs.T, *true.T]
        if source == "signal":
            more = np.array([r[3] for r in rows], float).reshape(len(rows), len(SIGNAL_EXTRAS))
            columns += list(more.T)
        return _at_least_two(x, columns)

    def clear(self, after_s: float | None = None) -> None:
        """Forget every point (``after_s``: only those at or after it, e.g. on a seek)."""
        with self._lock:
            for source, rows in self._points.items():
                kept = [] if after_s is None else [r for r in rows if r[0] < after_s]
                rows.clear()
                rows.extend(kept)
                self._dirty.add(source)
        self.send()

    def count(self, source: str) -> int:
        """Points held for ``source``."""
        with self._lock:
            return len(self._points[source])

    def data(self, source: str) -> tuple[FloatArray, ...]:
        """The columns last built for ``source`` (x, six faults, six truths)."""
        with self._lock:
            return self._columns(source)
