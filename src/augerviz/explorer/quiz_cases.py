"""Hidden training scenarios for the explorer's *Training* mode, and their explanations.

:func:`draw_case` draws a hidden scenario (nominal or one of the six faults, severity 0.5–1,
a random auger length and depth; :func:`quiz_case` builds a given one): 20 s of nominal
drilling, then the fault for 20 s. :func:`run_case` runs its 40 s through the synthetic
generator and the whole pipeline at once (two analysis windows, twenty telemetry samples).
:func:`explain` says which signature gave it away, in the run's own numbers;
:func:`telemetry_table` is the operator's view of the telemetry.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from augerviz._types import MethodName
from augerviz.diagnostics.diagnosis import Diagnostic
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS
from augerviz.signals.identification import DEFAULT_METHOD
from augerviz.simulation.scenarios import FaultEpisode, Scenario
from augerviz.simulation.synthesis import SignalSynthesizer, TelemetryRow
from augerviz.simulation.synthetic_source import SyntheticSource

if TYPE_CHECKING:
    from augerviz.diagnostics.networks import JointClassifier, NetworkBank

__all__ = [
    "ONSET_S",
    "QUIZ_DURATION_S",
    "QuizCase",
    "QuizRun",
    "draw_case",
    "explain",
    "quiz_case",
    "run_case",
    "table_rows",
    "telemetry_table",
]

QUIZ_DURATION_S = 40.0
#: The hidden fault starts here (after one window of nominal drilling).
ONSET_S = 20.0
QUIZ_LENGTHS_M = (1.0, 1.5, 2.0, 2.5, 3.0, 3.75)
_SENSOR_M = 0.25


@dataclass(frozen=True)
class QuizCase:
    """One hidden scenario (the answer is ``condition``)."""

    number: int
    scenario: Scenario
    condition: str
    severity: float
    location_m: float | None

    @property
    def length_m(self) -> float:
        return self.scenario.auger_length_m[0][1]


def quiz_case(
    number: int,
    condition: str,
    severity: float,
    length_m: float,
    depth_m: float,
    *,
    location_m: float | None = None,
    rpm: float = 20.0,
    seed: int = 0,
) -> QuizCase:
    """The case of ``condition`` (from :data:`ONSET_S`, after nominal drilling)."""
    episodes: tuple[FaultEpisode, ...] = ()
    if condition != "nominal":
        episodes = (
            FaultEpisode(
                condition, ONSET_S, QUIZ_DURATION_S - ONSET_S, severity, location_m=location_m
            ),
        )
    scenario = Scenario(
        name=f"quiz_{number}",
        title=f"Training scenario {number}",
        site="synthetic (training)",
        duration_s=QUIZ_DURATION_S,
        auger_length_m=((0.0, length_m),),
        depth_start_m=depth_m,
        rate_of_penetration_mm_s=0.4,
        rotation_speed_rpm=((0.0, rpm),),
        episodes=episodes,
        sensor_position_m=_SENSOR_M,
        seed=seed,
    )
    return QuizCase(number, scenario, condition, severity if episodes else 0.0, location_m)


def draw_case(rng: np.random.Generator, number: int = 1) -> QuizCase:
    """A random hidden case: nominal or one of the six faults (equally likely), severity
    0.5–1, auger length from :data:`QUIZ_LENGTHS_M`, depth 0.15 m … (LDV spot above ground),
    a random location on the embedded part (binding, jamming) and 15, 20 or 25 rpm."""
    condition = str(rng.choice(CONDITIONS))
    length = float(rng.choice(QUIZ_LENGTHS_M))
    depth = round(float(rng.uniform(0.15, length - _SENSOR_M - 0.1)), 2)
    severity = round(float(rng.uniform(0.5, 1.0)), 2)
    location = None
    if condition in LOCATED_CONDITIONS:
        location = round(length - depth + float(rng.uniform(0.2, 0.8)) * depth, 2)
    rpm = float(rng.choice((15.0, 20.0, 25.0)))
    seed = int(rng.integers(2**31))
    return quiz_case(
        number, condition, severity, length, depth, location_m=location, rpm=rpm, seed=seed
    )


@dataclass(frozen=True, eq=False)
class QuizRun:
    """A case run through the generator and the pipeline."""

    case: QuizCase
    telemetry: tuple[TelemetryRow, ...]
    events: tuple[Diagnostic, ...]
    windows: tuple[Any, ...]  # WindowAnalysis, in time order

    def last(self, source: str) -> Diagnostic | None:
        return next((e for e in reversed(self.events) if e.source == source), None)

    def verdict(self) -> Diagnostic | None:
        """The pipeline's answer: the fused decision taken most often once the hidden
        condition started (its most confident event; intermittent faults such as binding
        are not decided on every sample)."""
        fused = [e for e in self.events if e.source == "fused" and e.time_s >= ONSET_S]
        if not fused:
            return self.last("fused")
        decisions = Counter(e.condition for e in fused)
        top = max(decisions, key=lambda c: (decisions[c], c != "nominal"))
        return max(
            (e for e in fused if e.condition == top),
            key=lambda e: e.probabilities.get(top, 0.0),
        )


def run_case(
    case: QuizCase,
    networks: tuple[NetworkBank, JointClassifier] | None = None,
    method: MethodName = DEFAULT_METHOD,
) -> QuizRun:
    """All of the case's blocks through the pipeline, as fast as possible (~0.5 s);
    ``method`` is the identification method (``"paper"``: the paper's picker)."""
    synth = SignalSynthesizer(case.scenario)
    source = SyntheticSource(synth, n_blocks=synth.n_blocks())
    pipeline = Pipeline.for_source(source, networks=networks, method=method)
    events: list[Diagnostic] = []
    windows: list[Any] = []
    for chunk in source.chunks():
        events.extend(pipeline.feed(chunk))
        if pipeline.last_analysis is not None and (
            not windows or windows[-1] is not pipeline.last_analysis
        ):
            windows.append(pipeline.last_analysis)
    rows = tuple(b.telemetry for b in source.blocks)
    return QuizRun(case, rows, tuple(events), tuple(windows))


# --------------------------------------------------------------------------- explanation


def _median(rows: list[TelemetryRow], name: str) -> float:
    values = [getattr(r, name) for r in rows if math.isfinite(getattr(r, name))]
    return float(np.median(values)) if values else math.nan


def _change(name: str, a: float, b: float, unit: str) -> str:
    if not (math.isfinite(a) and math.isfinite(b)):
        return f"{name} could not be measured"
    if abs(b - a) < 1.0:
        return f"{name} stayed at about {a:.0f} {unit}"
    return f"{name} {'rose' if b > a else 'fell'} from {a:.0f} to {b:.0f} {unit}"


def _signature(condition: str, before: list[TelemetryRow], after: list[TelemetryRow]) -> str:
    """The condition's telemetry signature in the rows the trainee was shown (the table)."""

    def m(rows: list[TelemetryRow], name: str) -> float:
        return _median(rows, name)

    tq0, tq1 = m(before, "auger_torque_Nm"), m(after, "auger_torque_Nm")
    if condition == "jamming":
        first = after[0] if after else None
        rpm1 = first.rotation_speed_rpm if first else math.nan
        return (
            f"rotation speed dropped from {m(before, 'rotation_speed_rpm'):.0f} to "
            f"{rpm1:.0f} rpm in one telemetry sample (t = {ONSET_S:.0f} s), the auger torque "
            f"rose from {tq0:.0f} to {tq1:.0f} N·m"
        )
    if condition == "binding":
        peak = max((r.auger_torque_Nm for r in after), default=math.nan)
        spikes = sum(r.auger_torque_Nm > tq0 + 7.0 for r in after)
        return (
            f"auger torque spiked from {tq0:.1f} to {peak:.1f} N·m in {spikes} of the "
            f"{len(after)} rows from t = {ONSET_S:.0f} s (intermittent: the auger catches on "
            "the wall)"
        )
    if condition == "choking":
        rops = [r.rate_of_penetration_mm_s for r in after]
        return (
            f"auger torque rose from {tq0:.1f} to {tq1:.1f} N·m and stayed up, while the rate "
            f"of penetration fluctuated ({min(rops, default=0):.2f}–{max(rops, default=0):.2f} "
            f"mm/s; it was {m(before, 'rate_of_penetration_mm_s'):.2f} mm/s)"
        )
    if condition == "bit_inclusion":
        peak = max((r.bit_torque_Nm for r in after), default=math.nan)
        b0 = m(before, "bit_torque_Nm")
        spikes = sum(r.bit_torque_Nm > b0 + 5.0 for r in after)
        return (
            f"bit torque spiked from {b0:.1f} to {peak:.1f} N·m in {spikes} of the "
            f"{len(after)} rows from t = {ONSET_S:.0f} s while the auger torque stayed low"
        )
    if condition == "hard_material":
        return (
            f"rate of penetration fell from {m(before, 'rate_of_penetration_mm_s'):.2f} to "
            f"{m(after, 'rate_of_penetration_mm_s'):.2f} mm/s while the down-hole force rose "
            f"from {m(before, 'downhole_force_N'):.0f} to {m(after, 'downhole_force_N'):.0f} N "
            f"(torque {tq0:.0f} → {tq1:.0f} N·m)"
        )
    if condition == "corkscrewing":
        return (
            f"the down-hole force went from {m(before, 'downhole_force_N'):.0f} N "
            f"(compression) to {m(after, 'downhole_force_N'):.0f} N (tension): the flutes "
            "screw into the wall and pull the auger down"
        )
    return (
        "no telemetry signature: rotation "
        f"{m(before, 'rotation_speed_rpm'):.0f} → {m(after, 'rotation_speed_rpm'):.0f} rpm, "
        f"torque {tq0:.1f} → {tq1:.1f} N·m, bit torque {m(before, 'bit_torque_Nm'):.1f} → "
        f"{m(after, 'bit_torque_Nm'):.1f} N·m, force {m(before, 'downhole_force_N'):.0f} → "
        f"{m(after, 'downhole_force_N'):.0f} N all stayed at their baselines"
    )


def _window(w: Any) -> str:
    return f"{w.start_time_s:.0f}–{w.start_time_s + w.duration_s:.0f} s"


def _harmonic_fallback(windows: tuple[Any, ...], mode: int) -> str | None:
    """How to say that mode ``mode`` (0: f1) of some of ``windows`` is a gear-mesh harmonic
    the picker fell back to (its ``nearest_harmonic`` rule: no peak found), not a measured
    natural frequency; ``None`` if every window found a peak."""
    fell = [w for w in windows if w.pick.modes[mode].chosen_by == "nearest_harmonic"]
    if not fell:
        return None
    said = []
    for w in fell:
        f = w.pick.modes[mode].frequency_hz
        harmonics = np.asarray(w.harmonics_hz, float)
        spacing = float(harmonics[0]) if harmonics.size else math.nan
        order = round(f / spacing) if spacing > 0 else 0
        what = f"{f:.1f} Hz" + (f" ({order} × {spacing:.1f} Hz)" if order >= 1 else "")
        if what not in said:
            said.append(what)
    where = "in either window" if len(fell) == len(windows) else f"in the window {_window(fell[0])}"
    return (
        f"f{mode + 1} was not found {where}: the picker fell back to the gear-mesh "
        f"harmonic at {' and '.join(said)}, a gearbox line, not a natural frequency of the "
        "auger"
    )


def explain(run: QuizRun) -> str:
    """Which signature gave the case away, in the numbers the trainee was shown (the rows of
    :func:`telemetry_table`), e.g. *jamming: rotation speed dropped from 20 to 2 rpm in one
    telemetry sample …; f1 rose from 52 to 85 Hz*. A frequency the picker took from a
    gear-mesh harmonic (no peak found) is named as such, not quoted as a natural frequency."""
    case = run.case
    shown = table_rows(run)
    before = [r for r in shown if r.time_s < ONSET_S]
    after = [r for r in shown if r.time_s >= ONSET_S]
    text = f"{case.condition.replace('_', ' ')}: {_signature(case.condition, before, after)}"
    if len(run.windows) >= 2:
        w0, w1 = run.windows[0], run.windows[-1]
        parts = []
        for mode, name in enumerate(("f1", "f2")):
            fallback = _harmonic_fallback((w0, w1), mode)
            if fallback is not None:
                parts.append(fallback)
                continue
            a, b = (w0.f1_hz, w1.f1_hz) if mode == 0 else (w0.f2_hz, w1.f2_hz)
            parts.append(
                f"{_change(name, a, b, 'Hz')} between the windows {_window(w0)} and {_window(w1)}"
            )
        text += "; " + "; ".join(parts)
    return text + "."


#: The operator's table shows one telemetry row every this many seconds.
TABLE_EVERY_S = 4.0
#: Short headers (the units are under the table): all seven columns fit the GUI panel.
_TABLE_COLUMNS = ("t", "depth", "rpm", "torq", "bit", "force", "ROP")


def table_rows(run: QuizRun, every_s: float = TABLE_EVERY_S) -> tuple[TelemetryRow, ...]:
    """The telemetry rows the operator's table shows (one every ``every_s`` seconds)."""
    return run.telemetry[:: max(1, round(every_s / 2.0))]


def telemetry_table(run: QuizRun, every_s: float = TABLE_EVERY_S) -> str:
    """The operator's telemetry, one row every ``every_s`` seconds: a fixed-width table in a
    code block (a markdown table is drawn without cell padding, and its numbers ran
    together), each column as wide as its widest cell, so that all seven fit the GUI panel;
    the units are under it."""
    rows = [
        (
            f"{r.time_s:.0f}",
            f"{r.depth_m:.3f}",
            f"{r.rotation_speed_rpm:.0f}",
            f"{r.auger_torque_Nm:.1f}",
            f"{r.bit_torque_Nm:.1f}",
            f"{r.downhole_force_N:.0f}",
            f"{r.rate_of_penetration_mm_s:.2f}",
        )
        for r in table_rows(run, every_s)
    ]
    width = [max(len(c), *(len(row[k]) for row in rows)) for k, c in enumerate(_TABLE_COLUMNS)]

    def line(cells: tuple[str, ...]) -> str:
        return " | ".join(c.rjust(w) for c, w in zip(cells, width, strict=True))

    lines = [line(_TABLE_COLUMNS), "-+-".join("-" * w for w in width)]
    lines += [line(row) for row in rows]
    return (
        "```\n" + "\n".join(lines) + "\n```\n\nt: s · depth: m · rpm · torq, bit (auger and "
        "bit torque): N·m · force (downhole): N · ROP: mm/s"
    )
