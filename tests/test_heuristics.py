"""The heuristic filter resolves look-alike faults the documented way."""

from __future__ import annotations

from augerviz.diagnostics.heuristics import apply_heuristics
from augerviz.diagnostics.limits import TelemetryDiagnosis

TIE = {
    "nominal": 0.3,
    "binding": 0.62,
    "choking": 0.0,
    "bit_inclusion": 0.6,
    "jamming": 0.0,
    "hard_material": 0.0,
    "corkscrewing": 0.0,
}


def telemetry(auger: float, bit: float, flagged: str | None = None) -> TelemetryDiagnosis:
    probs = dict.fromkeys(TIE, 0.0)
    if flagged:
        probs[flagged] = 0.6
    return TelemetryDiagnosis(0.0, 1.0, probs, flagged or "nominal", (), False, auger, bit, 1.0)


def test_bit_torque_breaks_a_bit_inclusion_vs_binding_tie() -> None:
    p, rules = apply_heuristics(TIE, telemetry(auger=1.0, bit=9.0, flagged="bit_inclusion"))
    assert p["bit_inclusion"] > p["binding"]
    assert any(r.startswith("tie_bit_vs_binding:bit_torque") for r in rules)


def test_auger_torque_breaks_it_the_other_way() -> None:
    p, rules = apply_heuristics(TIE, telemetry(auger=12.0, bit=0.5, flagged="binding"))
    assert p["binding"] > p["bit_inclusion"]
    assert any(r.startswith("tie_bit_vs_binding:auger_torque") for r in rules)


def test_quiet_telemetry_damps_fault_probabilities() -> None:
    p, rules = apply_heuristics({**TIE, "binding": 0.55, "bit_inclusion": 0.0}, telemetry(0.0, 0.0))
    assert "quiet_telemetry" in rules and p["binding"] < 0.55
    assert abs(p["nominal"] - (1 - max(v for k, v in p.items() if k != "nominal"))) < 1e-12


def test_stopped_rotation_makes_a_plausible_jam_outrank_its_causes() -> None:
    net = {
        "nominal": 0.0,
        "binding": 0.7,
        "choking": 1.0,
        "bit_inclusion": 0.0,
        "jamming": 0.77,
        "hard_material": 0.0,
        "corkscrewing": 0.0,
    }
    stopped = TelemetryDiagnosis(
        0.0,
        2.8,
        {**dict.fromkeys(net, 0.0), "jamming": 1.0},
        "jamming",
        ("rpm_drop",),
        False,
        30.0,
        0.0,
        0.12,
    )
    p, rules = apply_heuristics(net, stopped)
    assert max((c for c in p if c != "nominal"), key=p.get) == "jamming"
    assert "jam_over_causes:rpm_drop" in rules
    rotating = TelemetryDiagnosis(
        0.0, 2.8, dict.fromkeys(net, 0.0), "nominal", (), False, 0.0, 0.0, 1.0
    )
    p, rules = apply_heuristics({**net, "choking": 0.8}, rotating)
    assert p["jamming"] < 0.5 and "tie_jam:rotating" in rules
