"""The ``augerviz`` command line.

Each sub-command lives in a module of this package that exposes ``register(subparsers)``
(listed in :mod:`augerviz.cli.parser`); modules import their heavy dependencies (viser, torch,
h5py) inside the handlers only, so ``augerviz frequencies`` starts without loading the explorer
or the networks.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Sequence

# Only what main needs to install its signal handlers: the parser, the commands and their
# dependencies are imported after, inside them (a signal during the imports is one line).
from augerviz.cli.interrupts import Interrupted, handled
from augerviz.errors import InputError

__all__ = ["main"]


def _say(command: str, message: str) -> None:
    """One line on stderr (which may itself be closed: then nothing)."""
    who = f"augerviz {command}" if command else "augerviz"
    with contextlib.suppress(OSError, ValueError):
        print(f"{who}: {' '.join(message.split())}", file=sys.stderr, flush=True)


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
    SIGTERM: one line, exit 130 / 143, the old output file left as it was.

    Without ``argv`` it is the program (``sys.exit(main())``): a signal after the command
    ended is too late to change its outcome and is ignored.
    In-process callers pass ``argv`` and get their own signal handlers back."""
    command = ""
    try:
        # Signals are handled from the first line; one that comes before the handlers are
        # in raises Python's own KeyboardInterrupt, caught below as well.
        with handled(ends_process=argv is None):
            words = sys.argv[1:] if argv is None else list(argv)
            command = next((w for w in words if not w.startswith("-")), "")  # before parsing
            from augerviz.cli.parser import build_parser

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
