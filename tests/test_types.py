"""The shared types (``augerviz._types``): one definition of each, and the ``Literal`` names
spell exactly the strings the JSON, the command line and the recordings carry."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import get_args

from augerviz._types import ConditionName, DiagnosticSource, MethodName
from augerviz.diagnostics.diagnosis import SIGNAL_STATUSES, SOURCES, Diagnostic, SignalStatus
from augerviz.errors import InputError
from augerviz.models.faults import CONDITIONS, condition_name
from augerviz.recording.columns import TRUTH_CONDITIONS
from augerviz.signals.identification import DEFAULT_METHOD, METHODS

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "augerviz"


def test_the_literals_are_the_wire_strings() -> None:
    assert METHODS == get_args(MethodName) == ("oma", "paper")
    assert DEFAULT_METHOD == "oma"
    assert SOURCES == get_args(DiagnosticSource) == ("signal", "telemetry", "fused")
    assert SIGNAL_STATUSES == get_args(SignalStatus) == ("nominal", "anomalous", "no_data")
    assert CONDITIONS == get_args(ConditionName) == tuple(TRUTH_CONDITIONS)
    assert CONDITIONS[0] == "nominal" and len(CONDITIONS) == 7


def test_condition_name_narrows_or_names_the_choices() -> None:
    assert all(condition_name(c) == c for c in CONDITIONS)
    try:
        condition_name("jammed")
    except InputError as exc:
        assert "'jammed' is unknown" in str(exc) and "corkscrewing" in str(exc)
    else:  # pragma: no cover - the assertion above is the test
        raise AssertionError("an unknown condition passed")


def test_a_diagnostic_keeps_checking_its_source_at_run_time() -> None:
    """The ``Literal`` is for the checker; JSON read back or an untyped caller still meets the
    run-time check."""
    probabilities = dict.fromkeys(CONDITIONS, 0.0)
    event = Diagnostic(0.0, "telemetry", 0.1, None, None, probabilities, "nominal", (), False)
    assert event.to_dict()["source"] == "telemetry"
    try:
        Diagnostic(0.0, "bogus", 0.1, None, None, probabilities, "nominal", (), False)  # type: ignore[arg-type]
    except ValueError as exc:
        assert "bogus" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("an unknown source passed")


def test_array_aliases_are_defined_once() -> None:
    """``FloatArray`` and its kin live in ``augerviz._types`` only (no module redefines them)."""
    redefined = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "_types.py":
            continue
        for node in ast.parse(path.read_text()).body:
            targets = [node.target] if isinstance(node, ast.AnnAssign) else []
            targets += node.targets if isinstance(node, ast.Assign) else []
            value = getattr(node, "value", None)
            named = [t.id for t in targets if isinstance(t, ast.Name)]
            if value is not None and "NDArray[" in ast.unparse(value) and named:
                redefined += [f"{path.relative_to(PACKAGE)}: {n}" for n in named]
    assert redefined == []
