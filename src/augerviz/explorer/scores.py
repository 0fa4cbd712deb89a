"""The instructor's record of a class: every answered Training case as one JSON line
(``augerviz serve --scores scores.jsonl``), and the per-trainee summary of such a file
(``augerviz scores scores.jsonl``). Light: no viser, no numpy."""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from augerviz.errors import InputError

__all__ = ["ScoreEvent", "ScoreLog", "TraineeScore", "read_scores", "summarise_scores"]


@dataclass(frozen=True)
class ScoreEvent:
    """One answered case, as a line of the scores log: when (UTC, ISO 8601), which browser
    (``session``: the server's client id, unique while it runs) and trainee (``name`` as
    typed, may be empty), the case number in that session, the guess and the truth, and the
    session's running score after it (``score`` correct of ``answered``)."""

    time: str
    session: int
    name: str
    case: int
    guess: str
    truth: str
    correct: bool
    score: int
    answered: int

    def to_json(self) -> str:
        return json.dumps(asdict(self), ensure_ascii=False)


class ScoreLog:
    """Appends :class:`ScoreEvent` s to a JSON-lines file, one line per answer, from any
    number of sessions: each line is one ``write`` on a file opened with ``O_APPEND`` (the
    kernel places it whole at the end), under a lock, then ``fsync`` ed; never rewritten."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise InputError(f"scores log {str(self.path)!r}: no such directory")
        if self.path.is_dir():
            raise InputError(f"scores log {str(self.path)!r}: is a directory")
        self._lock = threading.Lock()

    def append(self, event: ScoreEvent) -> None:
        line = (event.to_json() + "\n").encode("utf-8")
        with self._lock:
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            try:
                written = os.write(fd, line)
                if written != len(line):  # a full disk: say so rather than tear the line
                    raise OSError(f"scores log {self.path}: wrote {written} of {len(line)} bytes")
                os.fsync(fd)
            finally:
                os.close(fd)


@dataclass(frozen=True)
class TraineeScore:
    """One session's standing: its trainee's name (the last one typed), answers, correct."""

    session: int
    name: str
    answered: int
    correct: int

    @property
    def percent(self) -> float:
        return 100.0 * self.correct / self.answered if self.answered else 0.0


def read_scores(path: str | Path) -> list[ScoreEvent]:
    """The events of a scores log; a line that is not one names its number."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"scores log {str(p)!r}: no such file") from None
    keys = [f.name for f in fields(ScoreEvent)]
    events = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            events.append(ScoreEvent(**{k: record[k] for k in keys}))
        except (json.JSONDecodeError, KeyError, TypeError):
            raise InputError(f"scores log {str(p)!r}, line {number}: not a score event") from None
    return events


def summarise_scores(events: Iterable[ScoreEvent]) -> list[TraineeScore]:
    """Each session's latest running score (sessions in order of first answer)."""
    latest: dict[int, TraineeScore] = {}
    for e in events:
        name = e.name or (latest[e.session].name if e.session in latest else "")
        latest[e.session] = TraineeScore(e.session, name, e.answered, e.score)
    return list(latest.values())
