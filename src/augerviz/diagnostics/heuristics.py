"""The heuristic filter of Sec. III.D.3: telemetry arbitrates between look-alike faults.

"Each structural dynamic model developed is unique, [but] overlaps in the possible natural
frequency values can occur. Therefore, to better isolate which drilling fault may be
occurring and to reduce false positives, a heuristic filter based on the current drilling
telemetry … has been developed. For example, if the neural network results show a similar
probability for bit inclusion and binding, the auger torque and bit torque values are used to
more accurately predict which fault mode is most probable."

Rules (documented thresholds in :class:`HeuristicRules`), applied to the network
probabilities with the telemetry system's excesses over its nominal baselines:

1. ``tie_bit_vs_binding``: bit inclusion and binding within ``tie_margin`` and both above
   ``tie_floor``: the larger of bit-torque and auger-torque excess keeps its fault, the
   other is scaled by ``loser_scale``.
2. ``jam_over_causes`` / ``tie_jam``: jamming "is an extreme condition of binding, choking,
   and/or bit inclusion where the auger tube completely stops rotating" (Sec. III.A): with
   the rotation speed dropped (below ``jam_rpm_ratio`` of its baseline) a plausible jam
   outranks its causes; at full speed a jam tied with one of them is demoted.
3. ``tie_hard_vs_bit``: hard material tied with bit inclusion: a low rate of penetration with
   a high down-hole force keeps hard material, otherwise bit inclusion.
4. ``quiet_telemetry``: no telemetry signature at all: every fault probability is scaled by
   ``quiet_scale`` (the paper's "reduce false positives").

Combining the two systems' probabilities is the fused decision's job
(:func:`augerviz.diagnostics.diagnosis.fuse`), not this filter's.
"""

from __future__ import annotations

from dataclasses import dataclass

from augerviz.diagnostics.limits import TelemetryDiagnosis
from augerviz.models.faults import CONDITIONS

__all__ = ["HeuristicRules", "apply_heuristics"]


@dataclass(frozen=True)
class HeuristicRules:
    """Thresholds of the heuristic filter."""

    tie_margin: float = 0.2
    tie_floor: float = 0.3
    loser_scale: float = 0.4
    quiet_scale: float = 0.6
    jam_rpm_ratio: float = 0.8


def _tied(p: dict[str, float], a: str, b: str, rules: HeuristicRules) -> bool:
    return min(p[a], p[b]) >= rules.tie_floor and abs(p[a] - p[b]) <= rules.tie_margin


def apply_heuristics(
    probabilities: dict[str, float],
    telemetry: TelemetryDiagnosis | None,
    rules: HeuristicRules | None = None,
) -> tuple[dict[str, float], tuple[str, ...]]:
    """Filtered probabilities (nominal re-derived as 1 − max fault) and the rules that fired."""
    r = rules or HeuristicRules()
    p = dict(probabilities)
    fired: list[str] = []
    if telemetry is None:
        return p, ("no_telemetry",)
    if _tied(p, "bit_inclusion", "binding", r):
        bit, auger = telemetry.bit_torque_excess_nm, telemetry.auger_torque_excess_nm
        loser = "binding" if bit >= auger else "bit_inclusion"
        p[loser] *= r.loser_scale
        fired.append(f"tie_bit_vs_binding:{'bit_torque' if loser == 'binding' else 'auger_torque'}")
    causes = [c for c in ("binding", "choking", "bit_inclusion") if p[c] >= r.tie_floor]
    if p["jamming"] >= r.tie_floor and causes:
        if telemetry.rpm_ratio < r.jam_rpm_ratio:
            for c in causes:
                p[c] *= r.loser_scale
            fired.append("jam_over_causes:rpm_drop")
        elif any(abs(p[c] - p["jamming"]) <= r.tie_margin for c in causes):
            p["jamming"] *= r.loser_scale
            fired.append("tie_jam:rotating")
    if _tied(p, "hard_material", "bit_inclusion", r):
        hard = telemetry.probabilities.get("hard_material", 0.0) > 0
        p["bit_inclusion" if hard else "hard_material"] *= r.loser_scale
        fired.append(f"tie_hard_vs_bit:{'rop_low_force_high' if hard else 'rop_normal'}")
    flagged = [c for c in CONDITIONS[1:] if telemetry.probabilities.get(c, 0.0) > 0]
    if not flagged and not telemetry.degraded:
        for c in CONDITIONS[1:]:
            p[c] *= r.quiet_scale
        fired.append("quiet_telemetry")
    p["nominal"] = 1.0 - max(p[c] for c in CONDITIONS[1:])
    return p, tuple(fired)
