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

Raised anywhere, the exception may not reach the command line as itself: pybind11 turns one
raised while an extension module initialises (scipy's HiGHS, imported by ``simulate``) into
``ImportError: initialization failed``, a library may catch it, and raised in a finaliser
(importlib's too) it is printed and lost. So any exception leaving :func:`handled` after a
signal raised one there leaves as :class:`Interrupted` (the CLI says "interrupted", not a
traceback with exit 1); a signal raised but swallowed stops the command at the next
:func:`checkpoint`, before :func:`staged` publishes anything; and one lost in a finaliser is
not printed, and stops the command there or at its end.

A signal after the output was published (the last thing done) is too late, and dropped; in
the program itself (``handled(ends_process=True)``) so is one after the command ended. That
one is ignored by the system, not by a Python handler: Python restores the default action
before it tears down its modules (tens of milliseconds with numpy, scipy and h5py loaded),
and the program would die by the signal there, its file published and its command done.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from augerviz.errors import InputError

# The program imports this module before it can install its handlers, so as little as can be:
# not typing either (type checkers take any TYPE_CHECKING as typing's).
TYPE_CHECKING = False
if TYPE_CHECKING:  # annotations only
    from pathlib import Path
    from types import FrameType
    from typing import Any

    _Hook = Callable[[Any], object]
    _Handler = Callable[[int, FrameType | None], Any] | int | None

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
    #: The signal that raised :class:`Interrupted` inside :func:`handled`, if one did.
    raised: int | None = None
    #: The signal whose :class:`Interrupted` was raised in a finaliser (Python's
    #: "Exception ignored in …", and the run goes on), if one was.
    lost: int | None = None


_state = _State()


def _raise(signum: int) -> None:
    _state.raised = signum
    raise Interrupted(signum)


def _immediate(signum: int, frame: FrameType | None) -> None:
    if _state.committed:  # too late to undo the publication: dropped (a second one stops)
        _state.committed = False
        return
    _raise(signum)


def _deferring(signum: int, frame: FrameType | None) -> None:
    if _state.pending is not None:  # asked twice: stop now
        _raise(signum)
    _state.pending = signum


def _install(handlers: dict[int, _Handler]) -> dict[int, _Handler]:
    """Install ``handlers`` (by signal) with the signals blocked, so that no signal comes
    between two of them (one that came meanwhile goes to the new handler); return the old."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        return {s: signal.signal(s, h) for s, h in handlers.items()}
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _everywhere(handler: _Handler) -> dict[int, _Handler]:
    return dict.fromkeys(_SIGNALS, handler)


def _quiet(hook: _Hook) -> _Hook:
    """``sys.unraisablehook`` that keeps quiet about an :class:`Interrupted` lost in a
    finaliser (a weakref callback of importlib's, h5py closing an object) and notes it, to stop
    the command with one line at the next :func:`checkpoint` or at its end."""

    def unraisable(report: Any) -> object:
        exc = report.exc_value
        if not isinstance(exc, KeyboardInterrupt):
            return hook(report)
        _state.lost = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        return None

    return unraisable


def _signal_behind(exc: BaseException) -> int | None:
    """The signal behind ``exc``: it is, or was raised from or while handling, an
    :class:`Interrupted` or a ``KeyboardInterrupt`` (SIGINT); or it came after a signal raised
    one in :func:`handled` (a library replaced it, chain and all). None if none is."""
    seen: set[int] = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, Interrupted):
            return link.signum
        if isinstance(link, KeyboardInterrupt):
            return signal.SIGINT
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return _state.raised


@contextmanager
def handled(*, ends_process: bool = False) -> Iterator[None]:
    """Signals raise :class:`Interrupted` inside (main thread only; elsewhere a no-op), and
    an exception a signal is behind leaves as one. After it the previous handlers are back;
    with ``ends_process`` (the program: nothing but its exit follows) signals are ignored
    instead, the command's outcome being decided."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _state.pending, _state.deferring, _state.committed = None, False, False
    _state.raised = _state.lost = None
    hook, sys.unraisablehook = sys.unraisablehook, _quiet(sys.unraisablehook)
    previous = _install(_everywhere(_immediate))
    try:
        yield
        if _state.lost is not None and not _state.committed:
            _raise(_state.lost)  # lost on the way, and nothing came to stop at since: here
    except SystemExit:  # an exit asked for, with its code (argparse's --help and errors)
        raise
    except BaseException as exc:
        signum = _signal_behind(exc)
        if signum is None or isinstance(exc, Interrupted):
            raise
        raise Interrupted(signum) from exc
    finally:
        _install(_everywhere(signal.SIG_IGN) if ends_process else previous)
        sys.unraisablehook = hook
        _state.pending, _state.deferring, _state.raised, _state.lost = None, False, None, None


@contextmanager
def deferred() -> Iterator[None]:
    """Signals inside only set a flag, raised at the next :func:`checkpoint` (inside
    :func:`handled`; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread() or _state.deferring:
        yield
        return
    previous = _install(_everywhere(_deferring))
    _state.deferring, _state.committed = True, False
    try:
        yield
        if not _state.committed:
            checkpoint()  # a signal during the last stretch still stops the command
    finally:
        _install(previous)
        _state.deferring = False
        _state.pending = None


def checkpoint() -> None:
    """Raise :class:`Interrupted` if a signal arrived since the work began, or raised it
    earlier and was caught on the way (in a library, or lost in a finaliser)."""
    _state.committed = False
    if _state.pending is not None:
        signum, _state.pending = _state.pending, None
        _raise(signum)
    if _state.raised is not None:
        _raise(_state.raised)


@contextmanager
def staged(path: Path) -> Iterator[Path]:
    """A hidden path beside ``path`` to write to; moved onto ``path`` at the end unless a
    signal is pending (then :class:`Interrupted`, and ``path`` is left as it was). The staged
    file is removed in every case."""
    if not path.parent.is_dir():  # named here: the writer would name the hidden sibling
        raise InputError(f"{path}: the directory {path.parent} does not exist")
    if path.is_dir():
        raise InputError(f"{path}: is a directory")
    # os.urandom, not the secrets module: less to import before the handlers are installed.
    stage = path.with_name(f".{path.name}.{os.urandom(4).hex()}.staged")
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
