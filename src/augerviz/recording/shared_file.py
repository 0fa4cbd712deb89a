"""One read handle per growing file in this process, shared by its followers.

HDF5 shares one open file per process, and refreshing (SWMR) a dataset that is open more than
once there leaves the other opens' chunk geometry stale: their reads fail with "can't insert
duplicate key" or return another chunk's samples (see
:class:`~augerviz.recording.reader.FileGuard`). So the followers of a file
(:class:`augerviz.recording.follower.FollowSource`) share one :class:`SharedFile` per file
(device and inode), each dataset opened once, reference-counted (:func:`attach`,
:func:`release`), and use it under the file's lock.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import h5py

from augerviz.recording.reader import FileGuard, file_guard

__all__ = [
    "ReplacedError",
    "SharedFile",
    "attach",
    "file_identity",
    "guarded",
    "release",
    "shared_handles",
]


def file_identity(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


class ReplacedError(OSError):
    """The path names another file than the one a handle was being opened for."""


class SharedFile:
    """The followers' one read handle of a file (by device and inode) in this process, each
    dataset opened once, used under the file's lock. Reference-counted: :func:`attach`,
    :func:`release`."""

    def __init__(self, identity: tuple[int, int]) -> None:
        self.identity = identity
        self.guard = file_guard(identity)
        self.lock = self.guard.lock
        self.users = 0
        self._path: Path | None = None
        self._file: h5py.File | None = None
        self._datasets: dict[str, h5py.Dataset] = {}

    def file(self, path: Path | None = None) -> h5py.File:
        """The handle, opened (SWMR) from ``path`` the first time; raises :class:`ReplacedError`
        if ``path`` then names another file. Call with :attr:`lock` held."""
        if self._file is None:
            path = path or self._path
            if path is None:
                raise ReplacedError("the file is no longer open")
            f = h5py.File(path, "r", swmr=True)
            try:
                st = os.fstat(f.id.get_vfd_handle())
                opened: tuple[int, int] | None = (st.st_dev, st.st_ino)
            except (OSError, TypeError, ValueError):
                opened = file_identity(path)
            if opened != self.identity:
                f.close()
                raise ReplacedError("replaced while it was being opened")
            self._path, self._file = path, f
        return self._file

    def dataset(self, name: str) -> h5py.Dataset:
        """The dataset ``name``, opened once (KeyError if missing or not a dataset)."""
        ds = self._datasets.get(name)
        if ds is None:
            obj = self.file()[name]
            if not isinstance(obj, h5py.Dataset):
                raise KeyError(f"{name} is not a dataset")
            ds = self._datasets[name] = obj
        return ds

    def reopen(self) -> h5py.File:
        """Close the handle and open it again: HDF5 shows a changed root attribute only on a
        fresh open (and not even then while something else in this process holds the file
        open). Call with :attr:`lock` held."""
        self.close()
        return self.file()

    def close(self) -> None:
        self._datasets.clear()
        if self._file is not None:
            self._file.close()
            self._file = None


_SHARED: dict[tuple[int, int], SharedFile] = {}
#: Guards :data:`_SHARED` and the reference counts; taken after a file's lock, never before
#: (reentrant: a follower collected without closing it releases its handle
#: from the garbage collector, which may run anywhere).
_SHARED_LOCK = threading.RLock()
_ATTACH_TRIES = 3


def _entry(identity: tuple[int, int]) -> SharedFile:
    with _SHARED_LOCK:
        shared = _SHARED.get(identity)
        if shared is None:
            shared = _SHARED[identity] = SharedFile(identity)
        shared.users += 1
        return shared


def release(shared: SharedFile) -> None:
    """Drop one reference; the last one closes the handle (under the file's lock: no new
    handle of the file refreshes a dataset before this one's are closed)."""
    with shared.lock:
        with _SHARED_LOCK:
            shared.users -= 1
            if shared.users > 0:
                return
            if _SHARED.get(shared.identity) is shared:
                del _SHARED[shared.identity]
        shared.close()


def attach(path: Path) -> SharedFile:
    """A reference to the shared handle of the file now at ``path``, opened (OSError)."""
    for _ in range(_ATTACH_TRIES):
        identity = file_identity(path)
        if identity is None:
            raise FileNotFoundError(f"cannot stat {path}")
        shared = _entry(identity)
        try:
            with shared.lock:
                shared.file(path)
        except ReplacedError:
            release(shared)
            continue
        except BaseException:
            release(shared)
            raise
        return shared
    raise OSError("the file keeps being replaced")


@contextmanager
def guarded(path: Path) -> Iterator[None]:
    """Hold the lock of the file now at ``path`` (its guard is kept meanwhile)."""
    identity = file_identity(path)
    guard = FileGuard() if identity is None else file_guard(identity)
    with guard.lock:
        yield


def shared_handles() -> int:
    """How many files have a shared handle now (0 once every follower has closed)."""
    with _SHARED_LOCK:
        return len(_SHARED)
