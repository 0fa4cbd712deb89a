"""Where the bundled recordings are: a checkout, a wheel's data files, or the environment."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from augerviz.recording import library

ROOT = Path(__file__).resolve().parents[1]


def test_a_checkout_serves_its_recordings(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(library.RECORDINGS_ENV, raising=False)
    assert library.default_recordings_dir() == ROOT / "recordings"


def test_a_wheel_serves_its_data_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Installed: the module is under site-packages, the recordings under
    ``<prefix>/share/augerviz/recordings`` (setup.py's data_files)."""
    monkeypatch.delenv(library.RECORDINGS_ENV, raising=False)
    site = tmp_path / "lib" / "python3.11" / "site-packages" / "augerviz" / "recording"
    site.mkdir(parents=True)
    monkeypatch.setattr(library, "__file__", str(site / "library.py"))
    monkeypatch.setattr(sys, "prefix", str(tmp_path))
    shipped = tmp_path / "share" / "augerviz" / "recordings"
    shipped.mkdir(parents=True)
    (shipped / "devon2006_jam.h5").write_bytes(b"")
    assert library.default_recordings_dir() == shipped
    monkeypatch.setenv(library.RECORDINGS_ENV, str(tmp_path / "mine"))
    assert library.default_recordings_dir() == tmp_path / "mine"


def test_sessions_go_to_the_users_data_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(library.SESSIONS_ENV, raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    assert library.default_sessions_dir() == tmp_path / "augerviz" / "sessions"
    monkeypatch.setenv(library.SESSIONS_ENV, str(tmp_path / "s"))
    assert library.default_sessions_dir() == tmp_path / "s"
    assert library.default_sessions_dir().is_absolute()


def test_setup_ships_the_recordings_as_data_files() -> None:
    setup = (ROOT / "setup.py").read_text(encoding="utf-8")
    assert '("share/augerviz/recordings", RECORDINGS)' in setup
    assert "include recordings/*.h5" in (ROOT / "MANIFEST.in").read_text(encoding="utf-8")
