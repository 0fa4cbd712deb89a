"""The ``augerviz`` argument parser: the sub-command modules, in help order, each exposing
``register(subparsers)``. Apart from :mod:`augerviz.cli` so that the program installs its signal
handlers before importing argparse (:mod:`augerviz.cli.interrupts`)."""

from __future__ import annotations

import argparse
import importlib
from typing import NoReturn

from augerviz import __version__

__all__ = ["Parser", "build_parser", "describe_install"]

#: Sub-command modules, in help order.
_MODULES = (
    "augerviz.cli.models",
    "augerviz.cli.models_calibrate",
    "augerviz.cli.signals",
    "augerviz.cli.signals_io",
    "augerviz.cli.diagnostics",
    "augerviz.cli.diagnostics_train",
    "augerviz.cli.campaign",
    "augerviz.cli.explorer",
)


def describe_install() -> dict[str, object]:
    """What this installation runs: the version, the root scan (the compiled C extension or
    its NumPy fallback) and the optional packages some commands use."""
    import importlib.util

    from augerviz.models.roots import ROOT_SCAN

    optional = {
        name: importlib.util.find_spec(module) is not None
        for name, module in (("npTDMS", "nptdms"), ("dask.distributed", "distributed"))
    }
    return {"version": __version__, "root_scan": ROOT_SCAN, "optional": optional}


class _Version(argparse.Action):
    """``--version``, with the root scan in use (imported only when asked)."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help="show the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        scan = describe_install()["root_scan"]
        where = "C extension" if scan == "compiled" else "no C extension"
        print(f"augerviz {__version__} (root scan: {scan}, {where})")
        parser.exit(0)


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit code 2, as for every bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="augerviz",
        description="Structural health monitoring of a Mars drill auger tube.",
    )
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in _MODULES:
        importlib.import_module(name).register(sub)
    return parser
