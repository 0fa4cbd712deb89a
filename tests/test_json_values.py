"""JSON-safe numbers: nan and inf never reach a JSON document as bare tokens."""

from __future__ import annotations

import json
import math

from hypothesis import given
from hypothesis import strategies as st

from augerviz.json_values import finite_or_none, json_clean, json_number


def test_non_finite_values_become_null_or_the_infinite_spring_string() -> None:
    assert finite_or_none(1.5) == 1.5
    assert finite_or_none(math.nan) is None
    assert finite_or_none(math.inf) is None
    assert finite_or_none(None) is None
    assert json_number(math.inf) == "inf"
    assert json_number(-math.inf) is None
    assert json_number(math.nan) is None
    assert json_number(2.0) == 2.0


@given(st.recursive(st.floats() | st.integers() | st.text(), lambda c: st.lists(c, max_size=4)))
def test_cleaned_values_are_strict_json(value: object) -> None:
    json.dumps(json_clean(value), allow_nan=False)
