"""Diagnostic events and the fused decision (Sec. III.D.4, IV.C).

Every event is one JSON object with a stable schema (other tools script against it):

``time_s``, ``source`` (``signal``, ``telemetry`` or ``fused``), ``depth_m``, ``f1_hz`` and
``f2_hz`` (null where the source has none), ``probabilities`` (condition → 0–1, one entry per
condition; for ``signal``, one such mapping per method: ``network`` — the paper's
per-condition networks, ``joint`` — the calibrated joint classifier, ``filtered`` — the
networks after the heuristic filter), ``condition`` (the decided one), ``rules`` (which fired)
and ``degraded`` (true when data gaps or LDV dropout weakened it).

A ``signal`` event adds (:mod:`augerviz.diagnostics.anomaly`,
:mod:`augerviz.diagnostics.persistence`): a fourth method in ``probabilities``,
``likelihood`` — the fault models' likelihood of the picks (beyond the paper);
``signal_status`` — ``nominal``, ``anomalous`` or ``no_data`` (no two frequencies: the signal
says nothing); ``anomaly`` — ``probability`` (over windows, the persistence filter: the larger
of ``band_probability``, against nominal anywhere in the κD range, and ``jump_probability``,
against the κD the previous windows have shown), ``window_probability`` (this window alone),
``likelihood_ratio``, ``nominal_shift`` (the picks' relative distance from the nominal band over
the κD range), ``kd_factor`` (the κD that fits best ÷ the calibrated one), or null without
data; ``signal_confidence`` — how well the two
frequencies single out the decided condition (0–1; about 1/3 where, say, hard material,
corkscrewing and nominal shift the modes alike) and ``signal_alternatives`` — the conditions
that explain the picks at least half as well. The signal event's ``condition`` is a fault
only when the window is anomalous (then the likelihood method's most probable fault).

A ``telemetry`` event (the paper's per-sample decision) adds ``profile`` (the drill
profile's name, or ``none``) and ``baseline`` (``learning`` or ``established``,
:mod:`augerviz.diagnostics.telemetry_monitor`).

Fusion (every telemetry sample, :func:`fuse`): with the signal system's latest filtered
probabilities (a result older than one window counts as absent, and so does one whose
fault the telemetry has seen end), a fault the telemetry also
sees is the noisy-OR of both, one it does not see counts at half weight — in full while the
telemetry's baseline is still learning and the signal path finds the window anomalous (the
model-based test needs no baseline: a fault present from the start). The ``fused`` event's
``condition`` is the held decision (:mod:`augerviz.diagnostics.decision_hold`): it keeps a
fault through the gaps between intermittent signatures and clears once nominal evidence has
lasted long enough; ``held_s`` says how long it has held, and ``probabilities`` are this
sample's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias

from augerviz._types import ConditionName, DiagnosticSource
from augerviz.json_values import finite_or_none
from augerviz.models.faults import CONDITIONS, condition_name

__all__ = [
    "DECISION_PROBABILITY",
    "SIGNAL_STATUSES",
    "SOURCES",
    "Diagnostic",
    "SignalStatus",
    "decide",
    "fuse",
]

#: A fault whose probability reaches this is the decided condition.
DECISION_PROBABILITY = 0.5
#: Weight of a signal-only fault while the telemetry is quiet (a certain signal diagnosis,
#: p = 1, still decides alone).
UNCONFIRMED_WEIGHT = 0.5
SOURCES: tuple[DiagnosticSource, ...] = ("signal", "telemetry", "fused")
#: What the signal system made of a window (``"signal_status"`` of a signal event).
SignalStatus: TypeAlias = Literal["nominal", "anomalous", "no_data"]
SIGNAL_STATUSES: tuple[SignalStatus, ...] = ("nominal", "anomalous", "no_data")


def decide(
    probabilities: dict[str, float], threshold: float = DECISION_PROBABILITY
) -> ConditionName:
    """The most probable fault if it reaches ``threshold``, else nominal."""
    fault = max(CONDITIONS[1:], key=lambda c: probabilities.get(c, 0.0))
    return condition_name(fault) if probabilities.get(fault, 0.0) >= threshold else "nominal"


def fuse(
    signal: dict[str, float] | None,
    telemetry: dict[str, float],
    telemetry_degraded: bool = False,
    signal_in_full: bool = False,
) -> dict[str, float]:
    """The fused fault probabilities (nominal is 1 − the largest).

    A fault the telemetry system sees is corroborated: noisy-OR of both systems (either may
    see it first; the telemetry one at once). A fault the telemetry does not see is the
    signal system's alone and, with the telemetry quiet, counts at :data:`UNCONFIRMED_WEIGHT`
    — the BC system as "an additional heuristic filter for the dynamics-based diagnostics"
    (Sec. IV.C). With the telemetry degraded (gaps), or ``signal_in_full`` (its baseline
    still learning while the signal finds an anomaly), the signal counts in full.
    """
    out = {}
    for c in CONDITIONS[1:]:
        s = 0.0 if signal is None else signal.get(c, 0.0)
        t = telemetry.get(c, 0.0)
        if t > 0.0:
            out[c] = 1.0 - (1.0 - s) * (1.0 - t)
        elif telemetry_degraded or signal_in_full:
            out[c] = s
        else:
            out[c] = UNCONFIRMED_WEIGHT * s
    return {"nominal": 1.0 - max(out.values()), **out}


@dataclass(frozen=True)
class Diagnostic:
    """One diagnostic event (see the module docstring for the JSON schema)."""

    time_s: float
    source: DiagnosticSource
    depth_m: float | None
    f1_hz: float | None
    f2_hz: float | None
    probabilities: dict[str, Any]
    condition: ConditionName
    rules: tuple[str, ...]
    degraded: bool
    #: Signal events only (module docstring).
    signal_status: SignalStatus | None = None
    anomaly: dict[str, float] | None = None
    signal_confidence: float | None = None
    signal_alternatives: tuple[str, ...] = ()
    #: Telemetry events only: the drill profile's name (``none``) and the baseline's state.
    profile: str | None = None
    baseline: str | None = None
    #: Fused events only: how long the present (held) decision has held, s.
    held_s: float | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"source {self.source!r} is not one of {SOURCES}")
        if self.signal_status is not None and self.signal_status not in SIGNAL_STATUSES:
            raise ValueError(
                f"signal status {self.signal_status!r} is not one of {SIGNAL_STATUSES}"
            )

    def method_probabilities(self, method: str | None = None) -> dict[str, float]:
        """The flat condition → probability mapping (a signal event's ``method``)."""
        if self.source == "signal":
            flat: dict[str, float] = self.probabilities[method or "filtered"]
            return flat
        return self.probabilities

    def to_dict(self) -> dict[str, Any]:
        def clean(p: dict[str, Any]) -> dict[str, Any]:
            return {
                k: clean(v) if isinstance(v, dict) else round(float(v), 6) for k, v in p.items()
            }

        out: dict[str, Any] = {
            "time_s": round(float(self.time_s), 6),
            "source": self.source,
            "depth_m": finite_or_none(self.depth_m),
            "f1_hz": finite_or_none(self.f1_hz),
            "f2_hz": finite_or_none(self.f2_hz),
            "probabilities": clean(self.probabilities),
            "condition": self.condition,
            "rules": list(self.rules),
            "degraded": bool(self.degraded),
        }
        if self.source == "signal":
            out["signal_status"] = self.signal_status
            out["anomaly"] = (
                None
                if self.anomaly is None
                else {k: finite_or_none(round(float(v), 6)) for k, v in self.anomaly.items()}
            )
            out["signal_confidence"] = finite_or_none(
                None if self.signal_confidence is None else round(float(self.signal_confidence), 6)
            )
            out["signal_alternatives"] = list(self.signal_alternatives)
        if self.source == "telemetry" and self.profile is not None:
            out["profile"] = self.profile
            out["baseline"] = self.baseline
        if self.source == "fused" and self.held_s is not None:
            out["held_s"] = round(float(self.held_s), 6)
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict())
