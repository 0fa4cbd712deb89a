"""Where the bundled recording library is, wherever a command runs.

The four recordings of ``recordings/`` (``augerviz simulate --all`` rebuilds them) ship with
augerviz: a source checkout or an editable install finds them in the repository, a wheel
installs them as data files under ``<prefix>/share/augerviz/recordings`` (setup.py), and
``$AUGERVIZ_RECORDINGS`` overrides both. Sessions saved from the explorer go to a directory
of the user's own (:func:`default_sessions_dir`), never into an installed library.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["RECORDINGS_ENV", "SESSIONS_ENV", "default_recordings_dir", "default_sessions_dir"]

#: Environment variable naming the recordings directory (overrides the bundled library).
RECORDINGS_ENV = "AUGERVIZ_RECORDINGS"
#: Environment variable naming the directory saved sessions go to.
SESSIONS_ENV = "AUGERVIZ_SESSIONS"


def _has_recordings(directory: Path) -> bool:
    return directory.is_dir() and any(directory.glob("*.h5"))


def default_recordings_dir() -> Path:
    """``$AUGERVIZ_RECORDINGS``; else the repository's ``recordings/`` (a source checkout,
    an editable install); else ``<prefix>/share/augerviz/recordings`` (a wheel). Absolute."""
    env = os.environ.get(RECORDINGS_ENV)
    if env:
        return Path(env).expanduser().resolve()
    checkout = Path(__file__).resolve().parents[3] / "recordings"
    installed = Path(sys.prefix) / "share" / "augerviz" / "recordings"
    if not _has_recordings(checkout) and _has_recordings(installed):
        return installed.resolve()
    return checkout


def default_sessions_dir() -> Path:
    """``$AUGERVIZ_SESSIONS``; else ``$XDG_DATA_HOME/augerviz/sessions`` (by default
    ``~/.local/share/augerviz/sessions``). Absolute; created when the first session is
    saved."""
    env = os.environ.get(SESSIONS_ENV)
    if env:
        return Path(env).expanduser().resolve()
    data = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return (Path(data).expanduser() / "augerviz" / "sessions").resolve()
