"""Ctrl-C and SIGTERM on the command line: stop, keep the old file, one line, exit 130 / 143.

Python turns SIGINT into ``KeyboardInterrupt`` wherever the main thread happens to be; raised
inside a finaliser (h5py closes objects from ``__del__``) it is printed and lost, and the run
goes on to replace the file. So the commands that write (``simulate``, ``import``,
``frequencies --batch``) run inside :func:`deferred`: a signal only sets a flag, and the work
stops at its next :func:`checkpoint` (between blocks), where nothing is half-done. A second
signal stops at once. Output goes to a hidden sibling (:func:`staged`) published with
``os.replace`` only if no signal is pending, with the signals blocked around the check and the
rename: a signal that comes after the rename is too late to undo it, and the command ends
normally. Everywhere else a signal raises :class:`Interrupted` (a ``KeyboardInterrupt``) at
once, SIGTERM too, so ``with`` blocks clean up their temporary files instead of dying with them.
"""

from __future__ import annotations

import os
import secrets
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

from augerviz.errors import InputError

__all__ = ["Interrupted", "checkpoint", "deferred", "handled", "staged"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The command was stopped by a signal; ``exit_code`` is 128 + its number. A
    ``KeyboardInterrupt``, so code that stops cleanly on Ctrl-C (``serve``) does on SIGTERM."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    deferring = False
    pending: int | None = None
    #: The last thing done was publishing a file: a signal now comes too late to undo it.
    committed = False


_state = _State()


def _immediate(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


def _deferring(signum: int, frame: FrameType | None) -> None:
    if _state.pending is not None:  # asked twice: stop now
        raise Interrupted(signum)
    _state.pending = signum


def _install(handler: Callable[[int, FrameType | None], Any]) -> dict[int, Any]:
    return {s: signal.signal(s, handler) for s in _SIGNALS}


@contextmanager
def handled() -> Iterator[None]:
    """Signals raise :class:`Interrupted` inside (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = _install(_immediate)
    _state.pending, _state.deferring = None, False
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _state.pending, _state.deferring = None, False


@contextmanager
def deferred() -> Iterator[None]:
    """Signals inside only set a flag, raised at the next :func:`checkpoint` (inside
    :func:`handled`; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread() or _state.deferring:
        yield
        return
    previous = _install(_deferring)
    _state.deferring, _state.committed = True, False
    try:
        yield
        if not _state.committed:
            checkpoint()  # a signal during the last stretch still stops the command
    finally:
        _state.deferring = False
        _state.pending = None
        for s, h in previous.items():
            signal.signal(s, h)


def checkpoint() -> None:
    """Raise :class:`Interrupted` if a signal arrived since the work began."""
    _state.committed = False
    if _state.pending is not None:
        signum, _state.pending = _state.pending, None
        raise Interrupted(signum)


@contextmanager
def staged(path: Path) -> Iterator[Path]:
    """A hidden path beside ``path`` to write to; moved onto ``path`` at the end unless a
    signal is pending (then :class:`Interrupted`, and ``path`` is left as it was). The staged
    file is removed in every case."""
    if not path.parent.is_dir():  # named here: the writer would name the hidden sibling
        raise InputError(f"{path}: the directory {path.parent} does not exist")
    if path.is_dir():
        raise InputError(f"{path}: is a directory")
    stage = path.with_name(f".{path.name}.{secrets.token_hex(4)}.staged")
    try:
        yield stage
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
        try:
            checkpoint()
            os.replace(stage, path)
            _state.committed = True
        finally:
            # A signal that came while blocked, at the rename, is too late to undo it: dropped.
            while signal.sigtimedwait(_SIGNALS, 0) is not None:
                pass
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    finally:
        stage.unlink(missing_ok=True)
