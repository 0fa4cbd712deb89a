"""Direct inversion of the exact models (the slow, exact reference for Sec. III.D.3)."""

from __future__ import annotations

import pytest

from augerviz.diagnostics.inversion import invert, invert_condition
from augerviz.errors import InputError
from augerviz.models.faults import Condition, DrillState, natural_frequencies_hz

STATE = DrillState(1.0, 0.5)


def freqs(condition: Condition, state: DrillState = STATE) -> tuple[float, float]:
    f = natural_frequencies_hz(state, condition, 2)
    return float(f[0]), float(f[1])


@pytest.mark.parametrize(
    ("name", "severity"),
    [("choking", 0.4), ("corkscrewing", 0.7), ("hard_material", 0.5), ("bit_inclusion", 0.8)],
)
def test_one_parameter_faults_are_recovered(name: str, severity: float) -> None:
    fit = invert_condition(name, *freqs(Condition(name, severity)), 0.5, 1.0)
    assert fit.severity == pytest.approx(severity, abs=1e-3)
    assert fit.misfit < 1e-4
    assert fit.parameters == 1 and fit.location_m is None
    assert fit.evaluations > 25


def test_jam_strength_and_location_are_recovered() -> None:
    fit = invert_condition("jamming", *freqs(Condition("jamming", 0.6, 0.8)), 0.5, 1.0)
    assert fit.severity == pytest.approx(0.6, abs=2e-3)
    assert fit.location_m == pytest.approx(0.8, abs=2e-3)
    assert fit.parameters == 2


def test_infinite_spring_endpoint_is_exact() -> None:
    fit = invert_condition("bit_inclusion", *freqs(Condition("bit_inclusion", 1.0)), 0.5, 1.0)
    assert fit.severity == 1.0 and fit.misfit < 1e-12


def test_diagnosis_prefers_the_simplest_plausible_condition() -> None:
    res = invert(*freqs(Condition()), 0.5, 1.0, conditions=("nominal", "choking", "jamming"))
    assert res.best().condition == "nominal"
    assert res.probabilities()["nominal"] == pytest.approx(1.0)
    res = invert(*freqs(Condition("choking", 0.4)), 0.5, 1.0)
    # binding and jamming (two parameters) fit too; choking has one parameter
    assert {f.condition for f in res.plausible()} >= {"choking"}
    assert "nominal" not in {f.condition for f in res.plausible()}
    assert res.best().condition == "choking"
    assert res.probabilities()["choking"] == pytest.approx(0.4, abs=1e-3)


def test_foundation_modulus_can_be_fitted() -> None:
    state = DrillState(1.0, 0.5, kd_n_per_m2=1.2 * 1333e3)
    fit = invert_condition("nominal", *freqs(Condition(), state), 0.5, 1.0, fit_kd=True)
    assert fit.kd_n_per_m2 == pytest.approx(1.2 * 1333e3, rel=1e-3)
    assert fit.misfit < 1e-5
    fixed = invert_condition("nominal", *freqs(Condition(), state), 0.5, 1.0)
    assert fixed.misfit > 1e-2  # the calibrated κD does not explain the stiffer soil


def test_bad_input_is_refused() -> None:
    with pytest.raises(InputError, match="unknown"):
        invert_condition("melting", 80.0, 110.0, 0.5, 1.0)
    with pytest.raises(InputError, match="> 0"):
        invert_condition("nominal", -1.0, 110.0, 0.5, 1.0)
    with pytest.raises(InputError, match="depth"):
        invert_condition("nominal", 80.0, 110.0, 1.5, 1.0)
