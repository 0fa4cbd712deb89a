"""The automation loop of Sec. III.D.4: sources in, diagnostic events out.

A source (:class:`~augerviz.recording.source.Source`) yields
:class:`~augerviz.recording.source.Chunk` s — a stretch of LDV samples and the telemetry rows in
it — from a recording being replayed (:class:`~augerviz.recording.source.RecordingSource`, at any
speed or as fast as possible), a growing file (:class:`~augerviz.recording.follower.FollowSource`)
or a live synthetic stream (:class:`~augerviz.simulation.synthetic_source.SyntheticSource`).
The :class:`Pipeline` buffers the LDV and every analysis window (default 20 s) runs the
signal-based system: harmonic filter, peak picking (:mod:`augerviz.signals.analysis`), the
anomaly test against nominal drilling and the fault models' likelihood
(:mod:`augerviz.diagnostics.anomaly`) with the persistence filter over windows
(:mod:`augerviz.diagnostics.persistence`), the per-condition networks and the joint classifier
(:mod:`augerviz.diagnostics.networks`), the heuristic filter
(:mod:`augerviz.diagnostics.heuristics`). The signal event decides a fault only where the window
is anomalous. Every telemetry sample (2 s) runs the telemetry system
(:mod:`augerviz.diagnostics.limits`) and the fused decision (:mod:`augerviz.diagnostics.diagnosis`).
Subscribers — the explorer, a drill-executive stand-in that logs JSON lines, the scorecard —
receive every event.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from augerviz._types import ConditionName, FloatArray, MethodName
from augerviz.diagnostics.anomaly import (
    AnomalyModel,
    assess_window,
    finite_picks,
    mesh_order_rules,
)
from augerviz.diagnostics.decision_hold import DecisionHold, HoldSettings
from augerviz.diagnostics.diagnosis import Diagnostic, SignalStatus, decide, fuse
from augerviz.diagnostics.heuristics import HeuristicRules, apply_heuristics
from augerviz.diagnostics.limits import (
    BASELINE_STATES,
    TelemetryDiagnosis,
    TelemetryLimits,
    limits_for,
)
from augerviz.diagnostics.persistence import PersistenceFilter
from augerviz.diagnostics.progress import ProgressReference, ProgressSettings
from augerviz.diagnostics.telemetry_monitor import TelemetryMonitor
from augerviz.models.faults import CONDITIONS, condition_name
from augerviz.models.tube import PAPER_KD_N_PER_M2
from augerviz.recording.drill_profile import DrillProfile
from augerviz.recording.source import Chunk, Source
from augerviz.recording.telemetry import Telemetry, TelemetrySample
from augerviz.signals.analysis import DEFAULT_WINDOW_S, WindowAnalysis, analyse_window
from augerviz.signals.identification import DEFAULT_METHOD

if TYPE_CHECKING:
    from augerviz.diagnostics.networks import JointClassifier, NetworkBank

__all__ = ["Pipeline"]

#: A signal result older than this many windows no longer enters the fused decision.
STALE_WINDOWS = 1.0
#: The start of a stream (s): while the telemetry's baseline is still learning this early, an
#: anomalous signal window speaks in full in the fused decision and makes the telemetry forget
#: what it learnt (a fault present from the first sample must not become the baseline). Later
#: the signal path's word alone no longer holds the baseline off: on a drill whose gear mesh
#: sits among its modes the signal path can be wrong for the whole run.
START_S = 60.0
#: A likelihood ratio is reported up to this (beyond, the window is simply anomalous).
MAX_LIKELIHOOD_RATIO = 1e12


def _uniform(probability: float = 1.0) -> dict[str, float]:
    return {c: (probability if c == "nominal" else 0.0) for c in CONDITIONS}


class Pipeline:
    """The diagnostic module: feed chunks in time order, subscribers get every event."""

    def __init__(
        self,
        *,
        sample_rate_hz: float,
        channel_names: tuple[str, ...],
        sensor_position_m: float,
        gear_teeth: int = 90,
        window_s: float = DEFAULT_WINDOW_S,
        networks: tuple[NetworkBank, JointClassifier] | None = None,
        limits: TelemetryLimits | None = None,
        heuristics: HeuristicRules | None = None,
        kd_n_per_m2: float = PAPER_KD_N_PER_M2,
        method: MethodName = DEFAULT_METHOD,
        anomaly: AnomalyModel | None = None,
        persistence: PersistenceFilter | None = None,
        drill_profile: DrillProfile | None = None,
        hold: HoldSettings | None = None,
        progress: ProgressSettings | None = None,
    ) -> None:
        if not (math.isfinite(window_s) and window_s > 0):
            raise ValueError(f"window_s = {window_s}: must be > 0")
        self.rate_hz = sample_rate_hz
        self.channel_names = channel_names
        self.sensor_position_m = sensor_position_m
        self.gear_teeth = gear_teeth
        self.window_samples = max(16, round(window_s * sample_rate_hz))
        self.window_s = self.window_samples / sample_rate_hz
        self.bank: NetworkBank | None = None
        self.joint: JointClassifier | None = None
        if networks is not None:
            self.bank, self.joint = networks
        # The profile's ratings are the absolute limits unless ``limits`` is given (``--limits``
        # is read on top of the profile, :func:`~augerviz.diagnostics.limits.load_limits`).
        self.drill_profile = drill_profile
        self.monitor = TelemetryMonitor(
            limits if limits is not None else limits_for(drill_profile),
            None if drill_profile is None else drill_profile.name,
        )
        self.hold = DecisionHold(hold)
        self.progress = ProgressReference(progress)
        self._first_row_s: float | None = None
        self._telemetry_fault_s = -math.inf
        self.heuristics = heuristics
        self.kd = kd_n_per_m2
        self.method = method
        self.anomaly = anomaly or AnomalyModel()
        self.persistence = persistence or PersistenceFilter()
        self._subscribers: list[Callable[[Diagnostic], None]] = []
        self._buffer: list[FloatArray] = []
        self._buffered = 0
        self._buffer_start: float | None = None
        self._rows: list[TelemetrySample] = []
        self.last_telemetry: TelemetryDiagnosis | None = None
        self.last_signal: Diagnostic | None = None
        self.last_analysis: WindowAnalysis | None = None

    @classmethod
    def for_source(cls, source: Source, **kwargs: Any) -> Pipeline:
        """A pipeline for ``source``, with the drill profile it carries: a recording's
        (``source.info.drill_profile``) or a synthetic stream's (``source.drill_profile``);
        ``drill_profile=None`` ignores it."""
        profile = getattr(source, "drill_profile", None)
        if profile is None:
            profile = getattr(getattr(source, "info", None), "drill_profile", None)
        kwargs.setdefault("drill_profile", profile)
        return cls(
            sample_rate_hz=source.sample_rate_hz,
            channel_names=source.channel_names,
            sensor_position_m=source.sensor_position_m,
            gear_teeth=source.gear_teeth,
            **kwargs,
        )

    def subscribe(self, callback: Callable[[Diagnostic], None]) -> None:
        self._subscribers.append(callback)

    def _emit(self, event: Diagnostic, out: list[Diagnostic]) -> None:
        out.append(event)
        for callback in self._subscribers:
            callback(event)

    def feed(self, chunk: Chunk) -> list[Diagnostic]:
        """Process one chunk; returns (and publishes) the events it produced."""
        out: list[Diagnostic] = []
        for row in chunk.telemetry:
            self._telemetry_event(row, out)
        if chunk.samples.size:
            if self._buffer_start is None:
                self._buffer_start = chunk.start_time_s
            self._buffer.append(np.asarray(chunk.samples, float))
            self._buffered += chunk.samples.shape[0]
        while self._buffered >= self.window_samples:
            data = np.concatenate(self._buffer)
            window, rest = data[: self.window_samples], data[self.window_samples :]
            if self._buffer_start is None:  # pragma: no cover - set with the first sample
                break
            start = float(self._buffer_start)
            self._buffer = [rest] if rest.size else []
            self._buffered = rest.shape[0]
            self._buffer_start = start + self.window_s
            self._signal_event(window, start, out)
        return out

    def _telemetry_table(self) -> Telemetry:
        return Telemetry.from_rows(self._rows)

    def _at_start(self, time_s: float) -> bool:
        """Whether ``time_s`` is in the stream's first :data:`START_S` with the telemetry
        baseline still learning."""
        first = self._first_row_s
        return first is not None and time_s - first <= START_S and not self.monitor.established

    def _signal_fresh(self, signal: Diagnostic, telemetry: TelemetryDiagnosis) -> bool:
        """Whether the latest signal result still enters the fused decision: not older than
        :data:`STALE_WINDOWS` windows, and not a window that saw a fault the telemetry has
        since seen end (a telemetry fault inside or after the window, nominal now). The window
        looks back 20 s; the telemetry says at once when the drilling turned nominal again —
        but only an established baseline says so: while it is still learning, a sample reads
        nominal because its ratios are not used yet, not because the fault has ended."""
        time_s = telemetry.time_s
        if time_s - signal.time_s > STALE_WINDOWS * self.window_s:
            return False
        if telemetry.baseline != BASELINE_STATES[1]:
            return True
        window_start_s = signal.time_s - 0.5 * self.window_s
        ended = telemetry.condition == "nominal" and self._telemetry_fault_s >= window_start_s
        return not ended

    def _telemetry_event(self, row: TelemetrySample, out: list[Diagnostic]) -> None:
        if self._first_row_s is None:
            self._first_row_s = row.time_s
        self._rows.append(row)
        keep = 4 * self.window_s
        while len(self._rows) > 2 and self._rows[0].time_s < row.time_s - keep:
            self._rows.pop(0)
        diag = self.monitor.update(row)
        self.last_telemetry = diag
        self._emit(
            Diagnostic(
                row.time_s,
                "telemetry",
                row.depth_m,
                None,
                None,
                diag.probabilities,
                condition_name(diag.condition),
                diag.rules,
                diag.degraded,
                profile=diag.profile,
                baseline=diag.baseline,
            ),
            out,
        )
        if diag.condition != "nominal":
            self._telemetry_fault_s = row.time_s
        signal = self.last_signal
        fresh = signal if signal is not None and self._signal_fresh(signal, diag) else None
        signal_probs = None
        in_full = False
        if fresh is not None:
            signal_probs = dict(fresh.probabilities["filtered"])
            if fresh.signal_status == "anomalous" and self._at_start(row.time_s):
                # No telemetry baseline yet: the model-based test, which needs none, speaks
                # for a fault present from the start.
                p = fresh.anomaly["probability"] if fresh.anomaly else 0.0
                signal_probs[fresh.condition] = max(
                    signal_probs.get(fresh.condition, 0.0), float(p)
                )
                in_full = True
        fused = fuse(signal_probs, diag.probabilities, diag.degraded, in_full)
        rules = tuple(f"telemetry:{r}" for r in diag.rules)
        if fresh:
            rules += (f"signal:{fresh.condition}",)
        else:
            rules += ("signal:none",)
        degraded = diag.degraded or not fresh or bool(signal and signal.degraded)
        raw = decide(fused)
        rop = row.rate_of_penetration_mm_s
        hindered = self.progress.hindered(rop, row.time_s)
        # While the baseline learns, a telemetry signature is judged on wide fixed bars: it
        # decides alone (a recording that starts inside a fault has no second sample to wait
        # for when its catches are sparse).
        decisive = raw != "nominal" and diag.condition == raw and "warming_up" in diag.rules
        held, held_s = self.hold.update(
            row.time_s, raw, fused.get(raw, 0.0), lasting=hindered, decisive=decisive
        )
        self.progress.observe(row.time_s, rop, held == "nominal")
        if hindered:
            rules += ("progress:hindered",)
        if held != raw:
            rules += (f"held:{held}",)
        self._emit(
            Diagnostic(
                row.time_s,
                "fused",
                row.depth_m,
                fresh.f1_hz if fresh else None,
                fresh.f2_hz if fresh else None,
                fused,
                condition_name(held),
                rules,
                degraded,
                held_s=held_s,
            ),
            out,
        )

    def _signal_event(self, window: FloatArray, start_s: float, out: list[Diagnostic]) -> None:
        if not self._rows:
            return
        analysis = analyse_window(
            window,
            self.rate_hz,
            start_s,
            self._telemetry_table(),
            channel_names=self.channel_names,
            sensor_position_m=self.sensor_position_m,
            gear_teeth=self.gear_teeth,
            kd_n_per_m2=self.kd,
            method=self.method,
            previous=self.last_analysis,
        )
        self.last_analysis = analysis
        r = analysis.reading
        f1, f2 = analysis.f1_hz, analysis.f2_hz
        state = (r.depth_m, r.auger_length_m)
        usable = finite_picks(f1, f2) and all(math.isfinite(v) for v in state)
        assessment = None
        mesh_rules: tuple[str, ...] = ()
        if usable:
            locks = (math.nan, math.nan)
            if analysis.modal is not None:
                locks = (analysis.modal.modes[0].carrier_lock, analysis.modal.modes[1].carrier_lock)
            mesh_rules = mesh_order_rules(
                float(f1),
                float(f2),
                r.rotation_speed_rpm,
                self.gear_teeth,
                self.anomaly.noise,
                carrier_lock=locks,
            )
            assessment = assess_window(
                f1,
                f2,
                depth_m=r.depth_m,
                length_m=r.auger_length_m,
                sensor_position_m=self.sensor_position_m,
                kd_n_per_m2=self.kd,
                rules=tuple(analysis.rules) + mesh_rules,
                model=self.anomaly,
            )
        if assessment is not None and self.bank is not None and self.joint is not None:
            network = self.bank.probabilities(f1, f2, r.depth_m, r.auger_length_m)
            joint = self.joint.predict(f1, f2, r.depth_m, r.auger_length_m).probabilities
        else:
            network, joint = _uniform(), _uniform()
        filtered, heuristic_rules = apply_heuristics(network, self.last_telemetry, self.heuristics)
        rules = (
            tuple(analysis.rules) + mesh_rules + tuple(f"heuristic:{h}" for h in heuristic_rules)
        )
        p_anomalous = self.persistence.observe(assessment)
        status: SignalStatus
        condition: ConditionName
        if assessment is None:
            rules += ("no_frequencies",)
            status, anomaly, likelihood, condition = "no_data", None, _uniform(), "nominal"
            confidence, alternatives = 0.0, tuple[str, ...]()
        else:
            anomalous = p_anomalous >= self.anomaly.threshold
            status = "anomalous" if anomalous else "nominal"
            likelihood = assessment.probabilities
            faults = assessment.fault_probabilities
            condition = (
                condition_name(max(faults, key=faults.__getitem__)) if anomalous else "nominal"
            )
            if anomalous and self._at_start(analysis.time_s):
                self.monitor.discard_learning()
            confidence, alternatives = assessment.confidence_of(condition)
            anomaly = {
                "probability": p_anomalous,
                "window_probability": assessment.window_probability,
                "likelihood_ratio": min(assessment.likelihood_ratio, MAX_LIKELIHOOD_RATIO),
                "nominal_shift": assessment.nominal_shift,
                "kd_factor": assessment.kd_factor,
                "band_probability": self.persistence.band_probability,
                "jump_probability": self.persistence.jump_probability,
            }
            if alternatives:
                rules += (f"ambiguous:{condition}~{'/'.join(alternatives)}",)
        event = Diagnostic(
            analysis.time_s,
            "signal",
            r.depth_m,
            f1,
            f2,
            {"network": network, "joint": joint, "filtered": filtered, "likelihood": likelihood},
            condition,
            rules,
            not usable or analysis.degraded,  # no picks first: a picker may give None
            signal_status=status,
            anomaly=anomaly,
            signal_confidence=confidence,
            signal_alternatives=alternatives,
        )
        self.last_signal = event
        self._emit(event, out)

    def run(
        self,
        source: Source,
        speed: float | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> list[Diagnostic]:
        """Consume a whole source. ``speed``: real-time factor (``None``: as fast as
        possible); ``progress`` gets each chunk's start time."""
        events: list[Diagnostic] = []
        wall0 = time.monotonic()
        t0: float | None = None
        for chunk in source.chunks():
            if speed is not None:
                t0 = chunk.start_time_s if t0 is None else t0
                lag = (chunk.start_time_s - t0) / speed - (time.monotonic() - wall0)
                if lag > 0:
                    time.sleep(lag)
            events.extend(self.feed(chunk))
            if progress is not None:
                progress(chunk.start_time_s)
        return events
