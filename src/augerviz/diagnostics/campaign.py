"""One summary row per recording of a field campaign: what the SHM loop found in it.

:func:`diagnose_recording` runs a recording through the loop exactly as ``augerviz
diagnose`` does (:class:`~augerviz.recording.source.RecordingSource` into
:meth:`Pipeline.for_source <augerviz.diagnostics.pipeline.Pipeline.for_source>`, the same
window, networks, limits and identification method); :func:`summarise` turns its events into
a :class:`CampaignRow`, a pure function of the events, the truth and the recording's span.
:func:`campaign_row` does both from a file path and returns a row with ``error`` set where the
file could not be diagnosed — it is what the campaign runners (local processes, Dask
workers) call, so it takes only a path and picklable :class:`CampaignSettings`, and each
process loads the networks and limits once.

The row:

- ``recording`` (the path), ``duration_s``, ``windows`` (signal analysis windows run);
- ``conditions``: each fault the fused decision found, with the time of its first fused event
  and its total duration (each fused event speaks for the time to the next one; the last for
  the median spacing);
- ``first_fault_s``: the first fused event deciding a fault (recording clock), or none;
- with truth, the scorecard of the fused decision (:func:`~augerviz.diagnostics.scorecard.
  score_timeline`): ``faults`` (the faults the truth holds), ``detected`` and ``delay_s`` per
  fault, ``false_alarm_rate`` (fused events on nominal drilling that decide a fault) and
  ``nominal_events``;
- ``error``: the message, for a file that could not be diagnosed (every other field empty).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from augerviz.diagnostics.diagnosis import Diagnostic
from augerviz.errors import InputError
from augerviz.recording.reader import Truth
from augerviz.signals.identification import DEFAULT_METHOD

__all__ = [
    "CSV_COLUMNS",
    "CampaignRow",
    "CampaignSettings",
    "ConditionSpan",
    "campaign_row",
    "diagnose_recording",
    "load_inputs",
    "summarise",
]

#: Columns of the campaign CSV, in order.
CSV_COLUMNS = (
    "recording",
    "duration_s",
    "windows",
    "conditions",
    "first_fault_s",
    "faults",
    "detected",
    "delay_s",
    "false_alarm_rate",
    "nominal_events",
    "error",
)


@dataclass(frozen=True)
class CampaignSettings:
    """The ``augerviz diagnose`` settings a campaign runs every recording with. Paths, not
    loaded objects: a worker loads them itself (once per process)."""

    window_s: float = 20.0
    method: str = DEFAULT_METHOD
    limits_path: str | None = None
    networks_dir: str | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.window_s) and 1.0 <= self.window_s <= 600.0):
            raise InputError(f"window = {self.window_s}: must be between 1 and 600 s")


@dataclass(frozen=True)
class ConditionSpan:
    """A fault the fused decision found: its first fused event and its total duration."""

    condition: str
    first_s: float
    duration_s: float


@dataclass(frozen=True)
class CampaignRow:
    """What one recording of a campaign showed (module docstring)."""

    recording: str
    duration_s: float | None = None
    windows: int | None = None
    conditions: tuple[ConditionSpan, ...] = ()
    first_fault_s: float | None = None
    faults: tuple[str, ...] | None = None
    detected: dict[str, bool] | None = None
    delay_s: dict[str, float | None] | None = None
    false_alarm_rate: float | None = None
    nominal_events: int | None = None
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (non-finite numbers as null), conditions as objects."""
        out = asdict(self)
        out["conditions"] = [asdict(c) for c in self.conditions]
        out["faults"] = None if self.faults is None else list(self.faults)
        if self.false_alarm_rate is not None and not math.isfinite(self.false_alarm_rate):
            out["false_alarm_rate"] = None
        return out

    def to_csv(self) -> dict[str, str]:
        """One CSV row (:data:`CSV_COLUMNS`): conditions as ``name@first_s/duration_s``
        joined by ``;``, per-fault fields as ``fault=value`` joined by ``;``."""

        def number(v: float | None) -> str:
            return "" if v is None or not math.isfinite(v) else f"{v:.6g}"

        def per_fault(values: dict[str, Any] | None) -> str:
            if values is None:
                return ""
            text = {True: "yes", False: "no", None: ""}
            return ";".join(
                f"{k}={text[v] if v is None or isinstance(v, bool) else number(v)}"
                for k, v in values.items()
            )

        return {
            "recording": self.recording,
            "duration_s": number(self.duration_s),
            "windows": "" if self.windows is None else str(self.windows),
            "conditions": ";".join(
                f"{c.condition}@{number(c.first_s)}/{number(c.duration_s)}" for c in self.conditions
            ),
            "first_fault_s": number(self.first_fault_s),
            "faults": "" if self.faults is None else ";".join(self.faults),
            "detected": per_fault(self.detected),
            "delay_s": per_fault(self.delay_s),
            "false_alarm_rate": number(self.false_alarm_rate),
            "nominal_events": "" if self.nominal_events is None else str(self.nominal_events),
            "error": self.error or "",
        }


def _spans(fused: Sequence[Diagnostic]) -> tuple[ConditionSpan, ...]:
    if not fused:
        return ()
    times = np.array([e.time_s for e in fused])
    steps = np.diff(times)
    last = float(np.median(steps)) if steps.size else 0.0
    speaks_for = np.append(steps, last)
    first: dict[str, float] = {}
    total: dict[str, float] = {}
    for event, span in zip(fused, speaks_for, strict=True):
        if event.condition == "nominal":
            continue
        first.setdefault(event.condition, event.time_s)
        total[event.condition] = total.get(event.condition, 0.0) + float(span)
    return tuple(ConditionSpan(c, first[c], total[c]) for c in first)


def summarise(
    recording: str,
    events: Sequence[Diagnostic],
    *,
    duration_s: float,
    truth: Truth | None,
    end_time_s: float,
    window_s: float,
) -> CampaignRow:
    """The row of a recording's events (module docstring); ``end_time_s`` ends the last
    truth episode, ``window_s`` is the pipeline's analysis window."""
    fused = [e for e in events if e.source == "fused"]
    conditions = _spans(fused)
    first_fault = min((c.first_s for c in conditions), default=None)
    row: dict[str, Any] = {
        "recording": recording,
        "duration_s": duration_s,
        "windows": sum(e.source == "signal" for e in events),
        "conditions": conditions,
        "first_fault_s": first_fault,
    }
    if truth is not None:
        from augerviz.diagnostics.scorecard import score_timeline

        scores = score_timeline(events, truth, end_time_s, window_s)
        score = scores["fused"]
        row |= {
            "faults": tuple(score.detected),
            "detected": dict(score.detected),
            "delay_s": dict(score.delay_s),
            "false_alarm_rate": score.false_positive_rate,
            "nominal_events": score.nominal_events,
        }
    return CampaignRow(**row)


@functools.lru_cache(maxsize=4)
def load_inputs(settings: CampaignSettings) -> tuple[Any, Any]:
    """The networks and limits ``settings`` name, loaded once per process (a bad file is an
    :class:`InputError`: the command line checks them before the campaign starts)."""
    from augerviz.diagnostics.limits import load_limits
    from augerviz.diagnostics.networks import load_networks

    return load_networks(settings.networks_dir), load_limits(settings.limits_path)


def diagnose_recording(
    path: str | Path,
    settings: CampaignSettings,
    progress: Callable[[float], None] | None = None,
) -> tuple[list[Diagnostic], Any, Any]:
    """Run the SHM loop over the recording at ``path`` as ``augerviz diagnose`` does; returns
    its events, the source and the pipeline."""
    from augerviz.diagnostics.pipeline import Pipeline
    from augerviz.recording.source import RecordingSource

    networks, limits = load_inputs(settings)
    source = RecordingSource(path)
    pipeline = Pipeline.for_source(
        source,
        window_s=settings.window_s,
        networks=networks,
        limits=limits,
        method=settings.method,
    )
    return pipeline.run(source, progress=progress), source, pipeline


def campaign_row(
    path: str, settings: CampaignSettings, progress: Callable[[float], None] | None = None
) -> CampaignRow:
    """The row of one recording; a file that cannot be diagnosed gives a row with ``error``
    (the message) instead of an exception, so the rest of the campaign is unaffected."""
    try:
        events, source, pipeline = diagnose_recording(path, settings, progress)
    except (InputError, OSError) as exc:
        return CampaignRow(path, error=" ".join(str(exc).split()))
    except Exception as exc:  # a file the loop cannot handle must not stop the campaign
        return CampaignRow(path, error=f"{type(exc).__name__}: {' '.join(str(exc).split())}")
    end = source.info.start_time_s + source.duration_s
    return summarise(
        path,
        events,
        duration_s=source.duration_s,
        truth=source.truth,
        end_time_s=end,
        window_s=pipeline.window_s,
    )
