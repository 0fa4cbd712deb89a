"""Uploaded recordings of the explorer's Replay mode: the size limit and private storage.

An uploaded file is written to a private temporary directory of its session (never into
``recordings/``, never over another file), validated there by the Replay driver, and deleted
with the session. :func:`install_upload_guard` refuses a file above :data:`MAX_UPLOAD_BYTES`
as soon as the browser announces it, before viser buffers any of it in memory, and drops a
client that sends more bytes than it announced (or than the limit): the limit holds on the
bytes actually received. The check of an uploaded file runs in a separate process within a
budget (:mod:`augerviz.explorer.upload_check`).
"""

from __future__ import annotations

import asyncio
import re
import shutil
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "MAX_UPLOAD_BYTES",
    "UPLOAD_PREFIX",
    "UploadGuard",
    "UploadIntake",
    "UploadStore",
    "connection_closer",
    "install_upload_guard",
    "refusal",
]

#: Largest accepted upload (bytes): 200 MB, about 2 h of 1 kHz × 3-channel float32 LDV.
MAX_UPLOAD_BYTES = 200_000_000
#: How uploads are listed in the Replay dropdown.
UPLOAD_PREFIX = "uploaded: "


def refusal(name: str, size: int) -> str:
    """The notification text of a refused upload."""
    return (
        f"{name}: {size / 1e6:.1f} MB is above the upload limit of {MAX_UPLOAD_BYTES / 1e6:.0f} MB"
    )


def _safe_name(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", Path(name).name).strip("._") or "upload"
    return stem[:80]


class UploadGuard:
    """Byte limits of one upload button, on what is announced and on what actually arrives.

    viser buffers the parts of an upload in memory until the announced part count is
    reached, whatever their size. A transfer announced above the limit is refused when it
    is announced (its parts are then dropped on arrival); a transfer whose received bytes
    exceed what it announced, or the limit, is dropped and its client disconnected
    (``drop``), freeing what was buffered. Counters: ``received_bytes`` (all parts seen),
    ``buffered_bytes`` (parts of transfers still in flight), ``dropped`` (transfers
    dropped for sending too much).
    """

    def __init__(
        self,
        interface: Any,
        states: dict[str, Any],
        uuid: str,
        *,
        limit: int,
        refuse: Callable[[str, int], None],
        drop: Callable[[], None] | None = None,
    ) -> None:
        self._interface, self._states, self._uuid = interface, states, uuid
        self.limit = limit
        self._refuse, self._drop = refuse, drop
        self._lock = threading.Lock()
        self._received: dict[str, int] = {}
        self._announced: dict[str, tuple[str, int]] = {}
        self.received_bytes = 0
        self.dropped = 0
        self.last_transfer: str | None = None

    @property
    def buffered_bytes(self) -> int:
        """Bytes of this button's transfers that viser still holds in memory."""
        with self._lock:
            for transfer in [t for t in self._received if t not in self._states]:
                self._received.pop(transfer)
                self._announced.pop(transfer, None)
            return sum(self._received.values())

    def hide_toast(self, transfer: str | None = None) -> None:
        """Remove viser's own upload notification ("File uploaded successfully.") of
        ``transfer`` (default: the last one), for an upload that is refused."""
        from viser._messages import RemoveNotificationMessage

        transfer = transfer or self.last_transfer
        if transfer is not None:
            # The browser names it so (viser's UploadButton.tsx).
            self._interface.queue_message(RemoveNotificationMessage(uuid=f"upload-{transfer}"))

    def on_start(self, _client_id: Any, message: Any) -> None:
        if message.source_component_uuid != self._uuid:
            return
        self.last_transfer = message.transfer_uuid
        size = int(message.size_bytes)
        if size <= self.limit:
            with self._lock:
                self._received[message.transfer_uuid] = 0
                self._announced[message.transfer_uuid] = (message.filename, max(size, 0))
            return
        from viser._messages import FileTransferPartAck

        self._states.pop(message.transfer_uuid, None)  # its parts are now dropped on arrival
        # End the browser's progress bar (nothing more is acknowledged), without its toast.
        self._interface.queue_message(
            FileTransferPartAck(
                source_component_uuid=self._uuid,
                transfer_uuid=message.transfer_uuid,
                transferred_bytes=size,
                total_bytes=size,
            )
        )
        self.hide_toast(message.transfer_uuid)
        self._refuse(message.filename, size)

    def on_part(self, client_id: Any, message: Any) -> None:
        # Runs after viser's own handler has buffered the part (or ignored it).
        if message.source_component_uuid != self._uuid:
            return
        transfer = message.transfer_uuid
        with self._lock:
            if transfer not in self._received:
                return  # refused, finished or unknown: viser did not buffer it
            self.received_bytes += len(message.content)
            if transfer not in self._states:  # complete (or purged): nothing buffered
                self._received.pop(transfer)
                self._announced.pop(transfer, None)
                return
            self._received[transfer] += len(message.content)
            name, announced = self._announced[transfer]
            over = self._received[transfer] > min(announced, self.limit)
            over = over or sum(self._received.values()) > self.limit
            if not over:
                return
            self._states.pop(transfer, None)  # frees the buffered parts
            self._received.pop(transfer)
            self._announced.pop(transfer)
            self.dropped += 1
        print(
            f"augerviz explorer: client {client_id} sent more than the {_mb(announced)} it "
            f"announced for {name!r} (limit {_mb(self.limit)}); upload dropped, "
            "connection closed",
            file=sys.stderr,
            flush=True,
        )
        if self._drop is not None:
            self._drop()


def _mb(size: int) -> str:
    return f"{size / 1e6:.1f} MB"


def connection_closer(client: Any) -> Callable[[], None] | None:
    """A callable closing ``client``'s websocket (viser internals; None if absent)."""
    server = getattr(getattr(client, "_viser_server", None), "_websock_server", None)
    live = getattr(server, "_live_connections", None)
    loop = getattr(server, "_background_event_loop", None)
    if not isinstance(live, dict) or loop is None:
        return None

    def close() -> None:
        connection = live.get(client.client_id)
        if connection is not None and not loop.is_closed():
            asyncio.run_coroutine_threadsafe(
                connection.close(1009, "upload larger than announced"), loop
            )

    return close


def install_upload_guard(
    gui: Any,
    button: Any,
    limit: int,
    refuse: Callable[[str, int], None],
    drop: Callable[[], None] | None = None,
) -> UploadGuard | None:
    """Put an :class:`UploadGuard` on ``button``: an upload announced above ``limit`` bytes
    is refused when the browser announces it, before viser buffers its parts
    (``refuse(filename, size)`` is called); one sending more than it announced is dropped
    (``drop()`` then closes the connection). Uses viser internals; returns None (and the
    size is then only checked on arrival) if they are not there."""
    interface = getattr(gui, "_websock_interface", None)
    states = getattr(gui, "_current_file_upload_states", None)
    uuid = getattr(getattr(button, "_impl", None), "uuid", None)
    try:
        from viser._messages import FileTransferPart, FileTransferStartUpload
    except ImportError:
        return None
    if interface is None or not isinstance(states, dict) or uuid is None:
        return None
    guard = UploadGuard(interface, states, uuid, limit=limit, refuse=refuse, drop=drop)
    interface.register_handler(FileTransferStartUpload, guard.on_start)
    interface.register_handler(FileTransferPart, guard.on_part)
    return guard


class UploadStore:
    """One session's uploaded files (label → private temporary path)."""

    def __init__(self) -> None:
        self._dir: Path | None = None
        self._lock = threading.Lock()
        self.paths: dict[str, Path] = {}

    def store(self, name: str, content: bytes) -> tuple[str, Path]:
        """Write ``content`` under a safe, unique name; returns ``(label, path)``."""
        with self._lock:
            if self._dir is None:
                self._dir = Path(tempfile.mkdtemp(prefix="augerviz-upload-"))
            safe = _safe_name(name)
            path, label, n = self._dir / safe, UPLOAD_PREFIX + safe, 1
            while path.exists() or label in self.paths:
                n += 1
                path = self._dir / f"{Path(safe).stem}_{n}{Path(safe).suffix}"
                label = f"{UPLOAD_PREFIX}{safe} ({n})"
            path.write_bytes(content)
            self.paths[label] = path
        return label, path

    def discard(self, label: str) -> None:
        """Forget and delete one upload (it was not a valid recording)."""
        with self._lock:
            path = self.paths.pop(label, None)
        if path is not None:
            path.unlink(missing_ok=True)

    def close(self) -> None:
        """Delete every upload of the session."""
        with self._lock:
            folder, self._dir = self._dir, None
            self.paths.clear()
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)


class UploadIntake:
    """One session's path from an upload button to an opened recording: the byte limits
    (:class:`UploadGuard`), the private copy (:class:`UploadStore`), the budgeted check in a
    separate process (:class:`~augerviz.explorer.upload_check.UploadChecker`, off viser's
    threads; a new upload cancels the previous check), then ``accept(label, path, shown)``
    (False: not opened). Refusals go to ``notify(title, body)``, without viser's own
    "File uploaded successfully." toast."""

    def __init__(
        self,
        accept: Callable[[str, Path, str], bool],
        notify: Callable[[str, str], None],
    ) -> None:
        from augerviz.explorer.upload_check import UploadChecker

        self._accept, self._notify = accept, notify
        self.store = UploadStore()
        self.checker = UploadChecker()
        self.guard: UploadGuard | None = None
        self._pending: str | None = None  # label of the upload being checked
        self._lock = threading.Lock()

    def install(self, client: Any, button: Any) -> None:
        """Take the uploads of ``button`` (an upload button of ``client.gui``)."""
        self.guard = install_upload_guard(
            client.gui,
            button,
            MAX_UPLOAD_BYTES,
            lambda name, size: self._notify("Upload refused", refusal(name, size)),
            connection_closer(client),
        )

        impl = getattr(button, "_impl", None)
        empty = None if impl is None else impl.value  # viser's initial UploadedFile("", b"")

        def on_upload(_event: Any) -> None:
            uploaded = button.value
            if impl is not None:  # else viser keeps the last upload's bytes for the session
                impl.value = empty
            self.take(uploaded.name, uploaded.content)

        button.on_upload(on_upload)

    def take(self, name: str, content: bytes) -> threading.Thread | None:
        """Size check and private copy now; the check and ``accept`` in the returned thread
        (None: refused at once)."""
        if len(content) > MAX_UPLOAD_BYTES:
            self._refuse("Upload refused", refusal(name, len(content)))
            return None
        label, path = self.store.store(name, content)
        shown = Path(name).name or path.name
        transfer = None if self.guard is None else self.guard.last_transfer
        with self._lock:
            previous, self._pending = self._pending, label
        if previous is not None:  # its check is cancelled by the submit
            self.store.discard(previous)
        return self.checker.submit(
            path, lambda reason: self._checked(label, path, shown, transfer, reason)
        )

    def _checked(
        self, label: str, path: Path, shown: str, transfer: str | None, reason: str | None
    ) -> None:
        with self._lock:
            if self._pending == label:
                self._pending = None
        if reason is None and self._accept(label, path, shown):
            return
        self.store.discard(label)
        if self.guard is not None:
            self.guard.hide_toast(transfer)  # not viser's "File uploaded successfully."
        if reason is None:  # not opened: accept said why
            return
        budget = not reason.startswith(str(path))  # the checker's own limits, not the reader
        self._notify(
            "Upload refused" if budget else "Not a valid recording",
            f"{shown}: {reason}" if budget else reason.replace(str(path), shown),
        )

    def _refuse(self, title: str, body: str) -> None:
        if self.guard is not None:
            self.guard.hide_toast()  # not viser's "File uploaded successfully."
        self._notify(title, body)

    def close(self) -> None:
        """Cancel the running check and delete every upload of the session."""
        self.checker.cancel()
        self.store.close()
