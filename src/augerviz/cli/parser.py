"""The ``augerviz`` argument parser: the sub-command modules, in help order, each exposing
``register(subparsers)``. Apart from :mod:`augerviz.cli` so that the program installs its signal
handlers before importing argparse (:mod:`augerviz.cli.interrupts`)."""

from __future__ import annotations

import argparse
import importlib
from typing import NoReturn

from augerviz import __version__

__all__ = ["Parser", "build_parser"]

#: Sub-command modules, in help order.
_MODULES = (
    "augerviz.cli.models",
    "augerviz.cli.models_calibrate",
    "augerviz.cli.signals",
    "augerviz.cli.signals_io",
    "augerviz.cli.diagnostics",
    "augerviz.cli.diagnostics_train",
    "augerviz.cli.explorer",
)


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit code 2, as for every bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="augerviz",
        description="Structural health monitoring of a Mars drill auger tube.",
    )
    parser.add_argument("--version", action="version", version=f"augerviz {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in _MODULES:
        importlib.import_module(name).register(sub)
    return parser
