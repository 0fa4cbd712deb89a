"""Lazy public names for the stage subpackages (PEP 562).

Each stage's ``__init__`` names its public API in ``__all__`` but imports a module only when
one of its names is first used: ``import augerviz.models.tube`` must not load the solver, and
``augerviz.diagnostics`` must not load torch unless training is asked for.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for *package*, resolving ``name`` from
    ``package.exports[name]`` on first access."""

    def __getattr__(name: str) -> Any:  # noqa: N807
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(exports)

    return __getattr__, __dir__
