"""Scoring a diagnostics timeline against a recording's truth.

Per method — the paper's per-condition networks (``network``), the same after the heuristic
filter (``filtered``), the joint classifier (``joint``), the telemetry system (``telemetry``),
the fused decision (``fused``), the fault models' likelihood (``likelihood``), the signal
source's own decision (``signal``: a fault only where the window is anomalous) and the
anomaly test itself (``anomaly``: a window flagged anomalous detects whichever fault holds;
its confusion matrix has the columns ``nominal`` and ``anomalous``):

- detection of each fault episode: some event of the method, timed between the onset and
  the episode's end plus one analysis window, decides that fault; the delay is from the
  onset to the first such event;
- false positives: the fraction of events on nominal windows that decide a fault (a signal
  event's own window; for telemetry and fused events the window before them — a fault that
  cleared less than a window ago is not yet nominal drilling);
- the confusion matrix of truth (at the event time) against the decision.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from augerviz.diagnostics.diagnosis import Diagnostic, decide
from augerviz.models.faults import CONDITIONS
from augerviz.recording.reader import Truth

__all__ = ["METHODS", "MethodScore", "score_timeline"]

METHODS = ("network", "filtered", "joint", "telemetry", "fused", "likelihood", "signal", "anomaly")
_SIGNAL_METHODS = ("network", "filtered", "joint", "likelihood", "signal", "anomaly")


@dataclass(frozen=True)
class MethodScore:
    method: str
    detected: dict[str, bool]
    delay_s: dict[str, float | None]
    false_positive_rate: float
    nominal_events: int
    confusion: dict[str, dict[str, int]]

    def to_dict(self) -> dict[str, object]:
        return {
            "detected": self.detected,
            "delay_s": self.delay_s,
            "false_positive_rate": self.false_positive_rate,
            "nominal_events": self.nominal_events,
            "confusion": self.confusion,
        }


def _decisions(events: Sequence[Diagnostic], method: str) -> list[tuple[float, str]]:
    out = []
    for e in events:
        if e.source == "signal" and method == "anomaly":
            out.append((e.time_s, "anomalous" if e.signal_status == "anomalous" else "nominal"))
        elif e.source == "signal" and method == "signal":
            out.append((e.time_s, e.condition))
        elif e.source == "signal" and method in _SIGNAL_METHODS:
            if method in e.probabilities:
                out.append((e.time_s, decide(e.probabilities[method])))
        elif method == e.source:
            out.append((e.time_s, e.condition))
    return out


def score_timeline(
    events: Sequence[Diagnostic], truth: Truth, end_time_s: float, window_s: float
) -> dict[str, MethodScore]:
    """Scores of every method (see the module docstring)."""
    episodes = [(a, b, s) for a, b, s in truth.episodes(end_time_s) if s.condition != "nominal"]
    scores = {}
    for method in METHODS:
        decisions = _decisions(events, method)
        # The span an event speaks for: a signal event its window; a telemetry or fused event
        # the last window (a fault cleared less than a window ago is not nominal drilling).
        if method in _SIGNAL_METHODS:
            before, after = 0.5 * window_s, 0.5 * window_s
        else:
            before, after = window_s, 0.0
        detected: dict[str, bool] = {}
        delay: dict[str, float | None] = {}
        for start, stop, state in episodes:
            wanted = "anomalous" if method == "anomaly" else state.condition
            hits = [t for t, c in decisions if start <= t <= stop + window_s and c == wanted]
            key = state.condition
            first = min(hits) - start if hits else None
            if key in detected:  # a fault that occurs twice: detected if every time
                detected[key] = detected[key] and bool(hits)
                prev = delay[key]
                delay[key] = None if first is None or prev is None else max(prev, first)
            else:
                detected[key] = bool(hits)
                delay[key] = first
        columns = ("nominal", "anomalous") if method == "anomaly" else CONDITIONS
        confusion = {c: dict.fromkeys(columns, 0) for c in CONDITIONS}
        nominal = false = 0
        for t, decided in decisions:
            held = truth.at(t)
            label = held.condition if held else "nominal"
            confusion[label][decided] += 1
            clean = not any(a <= t + after and b > t - before for a, b, _ in episodes)
            if clean:
                nominal += 1
                false += decided != "nominal"
        rate = false / nominal if nominal else math.nan
        scores[method] = MethodScore(method, detected, delay, rate, nominal, confusion)
    return scores
