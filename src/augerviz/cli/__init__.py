"""The ``augerviz`` command line.

Each sub-command lives in a module of this package that exposes ``register(subparsers)``;
modules import their heavy dependencies (viser, torch, h5py) inside the handlers only, so
``augerviz frequencies`` starts without loading the explorer or the networks.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
from collections.abc import Sequence

from augerviz import __version__
from augerviz.errors import InputError

__all__ = ["main"]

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


def _say(command: str, message: str) -> None:
    """One line on stderr (which may itself be closed: then nothing)."""
    with contextlib.suppress(OSError, ValueError):
        print(f"augerviz {command}: {' '.join(message.split())}", file=sys.stderr, flush=True)


def _quiet_stdout() -> None:
    """Flush stdout; if it is closed or full, point it at /dev/null so that the interpreter's
    own flush at exit does not print a traceback."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError):
            pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. Bad input, a full disk or an unwritable output: one line, exit 2. A
    closed stdout (``| head``) is a consumer that has seen enough: exit 0, silently. SIGINT /
    SIGTERM: one line, exit 130 / 143, the old output file left as it was."""
    from augerviz.cli.interrupts import Interrupted, handled

    words = sys.argv[1:] if argv is None else list(argv)
    command = next((w for w in words if not w.startswith("-")), "")  # named before parsing
    try:
        with handled():
            args = build_parser().parse_args(argv)
            command = args.command
            rc = int(args.handler(args) or 0)
            sys.stdout.flush()
            return rc
    except InputError as exc:
        _say(command, f"error: {exc}")
        return 2
    except (Interrupted, KeyboardInterrupt) as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        _say(command, f"interrupted ({signal.Signals(signum).name})")
        _quiet_stdout()
        return 128 + signum
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        _say(command, f"error: {exc.strerror or exc}{where}")
        _quiet_stdout()
        return 2
    except MemoryError:
        _say(command, "error: out of memory (an input is too large for this machine)")
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
