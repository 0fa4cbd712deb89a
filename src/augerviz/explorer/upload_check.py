"""Checking an uploaded recording within a budget, in a separate process, off the session.

A 43 KB HDF5 file can declare ``/ldv/velocity`` of shape (10¹², 3), chunked and never
written: the reader's validation would scan every declared sample, for hours. An upload is
therefore checked by a child process (``python -m augerviz.explorer.upload_check``) before
the server opens it:

1. :func:`check_declared_sizes` refuses absurd declarations from the metadata alone: a
   dataset declaring more than any compression can explain from the bytes it stores
   (:data:`MAX_COMPRESSION_RATIO`, i.e. chunks never written), or a file declaring more than
   :attr:`CheckBudget.declared_bytes` of data in all;
2. then the reader's full validation (:func:`~augerviz.recording.reader.validate_recording`).

The child limits itself (``RLIMIT_CPU``, ``RLIMIT_AS``) and the server kills it after
:attr:`CheckBudget.wall_s`, when the browser tab closes, or when a new upload replaces it.
Why a process rather than a ``should_stop`` flag in a thread: the limits are enforced by the
operating system whatever the file makes libhdf5 do inside one call (a thread cannot be
stopped in the middle of a C read, and holds h5py's global lock meanwhile), a file that
crashes libhdf5 takes down the child only, and the checker needs no change to the reader.
At most :data:`MAX_CONCURRENT_CHECKS` children run at once on the server; each session has
at most one (:class:`UploadChecker`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from augerviz.errors import InputError

__all__ = [
    "DEFAULT_BUDGET",
    "MAX_COMPRESSION_RATIO",
    "MAX_CONCURRENT_CHECKS",
    "CheckBudget",
    "UploadChecker",
    "check_declared_sizes",
    "checker_argv",
    "run_check",
]

#: Beyond the deflate format's limit (≈ 1032:1): a dataset declaring more than this many
#: times the bytes it stores (plus :data:`_SMALL_BYTES`) has chunks that were never written.
MAX_COMPRESSION_RATIO = 1100
_SMALL_BYTES = 1 << 20  # small datasets (attributes-only, tiny tables) are never refused
#: Checker processes running at once on the server (the machine has 2 cores).
MAX_CONCURRENT_CHECKS = 2


@dataclasses.dataclass(frozen=True)
class CheckBudget:
    """What checking one upload may cost: CPU seconds and address space of the checker
    process, wall seconds before it is killed, and the data the file may declare."""

    cpu_s: int = 20
    wall_s: float = 60.0
    memory_bytes: int = 2 << 30
    declared_bytes: int = 4 << 30

    def __str__(self) -> str:
        return (
            f"{self.cpu_s} s of CPU, {self.wall_s:g} s of wall time, "
            f"{self.memory_bytes / 2**30:g} GiB of memory, "
            f"{self.declared_bytes / 2**30:g} GiB of declared data"
        )


DEFAULT_BUDGET = CheckBudget()
_SLOTS = threading.BoundedSemaphore(MAX_CONCURRENT_CHECKS)


def _size(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} bytes"


def check_declared_sizes(file: Any, budget: CheckBudget = DEFAULT_BUDGET) -> None:
    """Refuse (:class:`InputError`) an open ``h5py.File`` whose datasets declare more data
    than they store (beyond any compression) or more than ``budget.declared_bytes`` in all.
    Reads metadata only."""
    import h5py

    datasets: list[h5py.Dataset] = []

    def collect(_name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Dataset):
            datasets.append(obj)

    file.visititems(collect)
    total = 0
    for ds in datasets:
        declared = int(ds.size or 0) * ds.dtype.itemsize
        stored = int(ds.id.get_storage_size())
        total += declared
        if declared > MAX_COMPRESSION_RATIO * stored + _SMALL_BYTES:
            raise InputError(
                f"{ds.name} declares shape {ds.shape} ({_size(declared)}) but stores only "
                f"{_size(stored)}: its data was never written"
            )
    if total > budget.declared_bytes:
        raise InputError(
            f"declares {_size(total)} of data, above the {_size(budget.declared_bytes)} "
            "an uploaded recording may hold"
        )


def checker_argv(path: Path, budget: CheckBudget) -> list[str]:
    """The command line of the checker process for ``path``."""
    limits = json.dumps(dataclasses.asdict(budget))
    return [sys.executable, "-m", "augerviz.explorer.upload_check", os.fspath(path), limits]


def _verdict(returncode: int, output: str, budget: CheckBudget) -> str | None:
    if returncode == 0:
        return None
    if returncode in (-signal.SIGXCPU, -signal.SIGKILL) or returncode == 128 + signal.SIGXCPU:
        return f"checking it needs more than {budget.cpu_s} s of CPU (the upload budget)"
    line = output.strip().splitlines()[-1] if output.strip() else ""
    return line or f"the checker failed (exit status {returncode})"


def run_check(
    path: Path,
    budget: CheckBudget = DEFAULT_BUDGET,
    cancelled: threading.Event | None = None,
    started: Callable[[subprocess.Popen[str]], None] | None = None,
) -> str | None:
    """Check ``path`` in a child process: None if it is a valid recording, else the one-line
    reason; raises nothing. ``cancelled`` stops it (the child is
    killed; the result is then ``"cancelled"``); ``started`` gets the child process."""
    cancelled = cancelled or threading.Event()
    while not _SLOTS.acquire(timeout=0.1):
        if cancelled.is_set():
            return "cancelled"
    try:
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        try:
            proc = subprocess.Popen(
                checker_argv(path, budget),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                env=env,
            )
        except OSError as exc:  # e.g. out of processes: refuse rather than check in-process
            return f"cannot start the upload checker ({exc.strerror or exc})"
        if started is not None:
            started(proc)
        waited = 0.0
        while True:
            try:
                output, _ = proc.communicate(timeout=0.1)
                break
            except subprocess.TimeoutExpired:
                waited += 0.1
                if cancelled.is_set() or waited >= budget.wall_s:
                    proc.kill()
                    proc.communicate()
                    if cancelled.is_set():
                        return "cancelled"
                    return f"checking it takes more than {budget.wall_s:g} s (the upload budget)"
        return _verdict(proc.returncode, output, budget)
    finally:
        _SLOTS.release()


class UploadChecker:
    """One session's upload checks: one at a time (a new one cancels the previous), each
    in a background thread running :func:`run_check`."""

    def __init__(self, budget: CheckBudget = DEFAULT_BUDGET) -> None:
        self.budget = budget
        self._lock = threading.Lock()
        self._cancel: threading.Event | None = None
        self.process: subprocess.Popen[str] | None = None  # the current child (tests)

    def submit(self, path: Path, done: Callable[[str | None], None]) -> threading.Thread:
        """Check ``path``; then ``done(None)`` (valid) or ``done(reason)``, in the check's
        thread. Not called if the check is cancelled (:meth:`cancel`, or a later submit)."""
        cancel = threading.Event()
        with self._lock:
            old, self._cancel = self._cancel, cancel
        if old is not None:
            old.set()

        def started(proc: subprocess.Popen[str]) -> None:
            self.process = proc

        def work() -> None:
            result = run_check(path, self.budget, cancel, started)
            if not cancel.is_set():
                done(result)

        thread = threading.Thread(target=work, name="augerviz-upload-check", daemon=True)
        thread.start()
        return thread

    def cancel(self) -> None:
        """Stop the running check, if any (never blocks: the child is killed by its thread)."""
        with self._lock:
            old, self._cancel = self._cancel, None
        if old is not None:
            old.set()


def _limit_self(budget: CheckBudget) -> None:
    import resource

    for limit, value in (
        (resource.RLIMIT_CPU, (budget.cpu_s, budget.cpu_s + 1)),
        (resource.RLIMIT_AS, (budget.memory_bytes, budget.memory_bytes)),
    ):
        # e.g. RLIMIT_AS on macOS: the wall time still holds.
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(limit, value)


def main(argv: list[str] | None = None) -> int:
    """The checker process: ``PATH LIMITS_JSON``; prints one line; exit 0 if valid."""
    path_text, limits = argv if argv is not None else sys.argv[1:3]
    budget = CheckBudget(**json.loads(limits))
    _limit_self(budget)
    import h5py

    from augerviz.recording.reader import validate_recording

    path = Path(path_text)
    try:
        try:
            file = h5py.File(path, "r")
        except OSError:
            file = None  # not HDF5, or corrupt: the reader says which
        if file is not None:
            with file:
                check_declared_sizes(file, budget)
        validate_recording(path)
    except InputError as exc:
        message = str(exc)
        print(message if message.startswith(path_text) else f"{path_text}: {message}")
        return 1
    except MemoryError:
        size = budget.memory_bytes / 2**30
        print(f"{path_text}: checking it needs more than {size:g} GiB of memory")
        return 1
    except Exception as exc:  # a hostile file may break the reader: one line still
        print(f"{path_text}: cannot read ({' '.join(str(exc).split()) or type(exc).__name__})")
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
