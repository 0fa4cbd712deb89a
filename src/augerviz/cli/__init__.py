"""The ``augerviz`` command line.

Each sub-command lives in a module of this package that exposes ``register(subparsers)``;
modules import their heavy dependencies (viser, torch, h5py) inside the handlers only, so
``augerviz frequencies`` starts without loading the explorer or the networks.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from augerviz import __version__
from augerviz.errors import InputError

__all__ = ["main"]

#: Sub-command modules, in help order.
_MODULES = (
    "augerviz.cli.models",
    "augerviz.cli.signals",
    "augerviz.cli.signals_io",
    "augerviz.cli.diagnostics",
    "augerviz.cli.diagnostics_train",
    "augerviz.cli.explorer",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, as for every bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="augerviz",
        description="Structural health monitoring of a Mars drill auger tube.",
    )
    parser.add_argument("--version", action="version", version=f"augerviz {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in _MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except InputError as exc:
        print(f"augerviz {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
