"""JSON-safe numbers: the one place where non-finite floats are mapped for JSON output.

JSON has no ``nan`` or ``inf``. A missing value (``nan``, ``None``) becomes ``null``; an
infinite spring (a fixed connection) becomes the string ``"inf"`` where a command's schema
says so (``augerviz frequencies``), ``null`` elsewhere.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["finite_or_none", "json_clean", "json_number"]


def finite_or_none(value: float | None) -> float | None:
    """``float(value)``, or ``None`` for ``None``, ``nan`` and ``±inf``."""
    if value is None or not math.isfinite(value):
        return None
    return float(value)


def json_number(value: float | None) -> float | str | None:
    """Like :func:`finite_or_none`, but ``+inf`` is ``"inf"`` (an infinite spring)."""
    if value is not None and math.isinf(value) and value > 0:
        return "inf"
    return finite_or_none(value)


def json_clean(value: Any) -> Any:
    """``value`` with every float inside lists and tuples made :func:`finite_or_none`."""
    if isinstance(value, float):
        return finite_or_none(value)
    if isinstance(value, (list, tuple)):
        return [json_clean(v) for v in value]
    return value
