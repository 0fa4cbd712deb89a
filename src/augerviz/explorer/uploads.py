"""Uploaded recordings of the explorer's Replay mode: the size limit and private storage.

An uploaded file is written to a private temporary directory of its session (never into
``recordings/``, never over another file), validated there by the Replay driver, and deleted
with the session. :func:`install_upload_guard` refuses a file above :data:`MAX_UPLOAD_BYTES`
as soon as the browser announces it, before viser buffers any of it in memory.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["MAX_UPLOAD_BYTES", "UPLOAD_PREFIX", "UploadStore", "install_upload_guard", "refusal"]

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


def install_upload_guard(
    gui: Any, button: Any, limit: int, refuse: Callable[[str, int], None]
) -> bool:
    """Refuse an upload above ``limit`` bytes when the browser announces it, before viser
    buffers its parts (``refuse(filename, size)`` is called). Uses viser internals; returns
    False (and the size is then only checked on arrival) if they are not there."""
    interface = getattr(gui, "_websock_interface", None)
    states = getattr(gui, "_current_file_upload_states", None)
    uuid = getattr(getattr(button, "_impl", None), "uuid", None)
    try:
        from viser._messages import FileTransferPartAck, FileTransferStartUpload
    except ImportError:
        return False
    if interface is None or not isinstance(states, dict) or uuid is None:
        return False

    def on_start(_client_id: Any, message: Any) -> None:
        if message.source_component_uuid != uuid or message.size_bytes <= limit:
            return
        states.pop(message.transfer_uuid, None)  # its parts are now dropped on arrival
        # End the browser's progress bar (nothing more is acknowledged).
        size = message.size_bytes
        interface.queue_message(
            FileTransferPartAck(
                source_component_uuid=uuid,
                transfer_uuid=message.transfer_uuid,
                transferred_bytes=size,
                total_bytes=size,
            )
        )
        refuse(message.filename, message.size_bytes)

    interface.register_handler(FileTransferStartUpload, on_start)
    return True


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
