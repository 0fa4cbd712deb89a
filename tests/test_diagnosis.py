"""Fusion: corroborated faults add up, signal-only ones count at half weight."""

from __future__ import annotations

import pytest

from augerviz.diagnostics.diagnosis import UNCONFIRMED_WEIGHT, Diagnostic, decide, fuse
from augerviz.models.faults import CONDITIONS

ZERO = dict.fromkeys(CONDITIONS, 0.0)


def test_corroborated_fault_is_noisy_or() -> None:
    p = fuse({**ZERO, "jamming": 0.6}, {**ZERO, "jamming": 0.5})
    assert p["jamming"] == pytest.approx(1 - 0.4 * 0.5)
    assert p["nominal"] == pytest.approx(1 - p["jamming"])


def test_signal_only_fault_needs_confidence_or_degraded_telemetry() -> None:
    signal = {**ZERO, "choking": 0.8}
    assert fuse(signal, ZERO)["choking"] == pytest.approx(UNCONFIRMED_WEIGHT * 0.8)
    assert decide(fuse(signal, ZERO)) == "nominal"
    assert decide(fuse(signal, ZERO, telemetry_degraded=True)) == "choking"


def test_unknown_source_is_refused() -> None:
    with pytest.raises(ValueError, match="source"):
        Diagnostic(0.0, "oracle", None, None, None, ZERO, "nominal", (), False)
