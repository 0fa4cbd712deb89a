"""The instructor's scores log (``augerviz serve --scores``): one JSON line per answered
Training case, from every session, never torn."""

from __future__ import annotations

import json
import threading
from pathlib import Path

import pytest

pytest.importorskip("viser")

from augerviz.errors import InputError
from augerviz.explorer.app import LABELS, ExplorerApp
from augerviz.explorer.quiz import QUIZ_LABELS, TrainingDriver
from augerviz.explorer.scores import ScoreEvent, ScoreLog, read_scores, summarise_scores
from helpers.explorer_client import HeadlessClient, wait_for

KEYS = ["time", "session", "name", "case", "guess", "truth", "correct", "score", "answered"]


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def test_two_sessions_answer_and_the_log_has_their_running_scores(tmp_path: Path) -> None:
    log = tmp_path / "scores.jsonl"
    with ExplorerApp(port=0, scores=log) as app:
        a, b = HeadlessClient(app.port), HeadlessClient(app.port)
        try:
            sessions = app.wait_for_sessions(2)
            by_client = {}
            for client in (a, b):
                client.set_value(LABELS["mode"], "Training")
            for s in sessions:
                wait_for(lambda s=s: isinstance(s.driver, TrainingDriver))
                assert s.driver.wait_ready(60.0)
            session_a = next(
                s for s in sessions if s.driver.gui["name"]._impl.uuid == a.gui[QUIZ_LABELS["name"]]
            )
            session_b = next(s for s in sessions if s is not session_a)
            by_client = {"a": session_a, "b": session_b}
            # Trainee A, through the browser's controls: a name, the right answer.
            a.set_value(QUIZ_LABELS["name"], "Ada")
            wait_for(lambda: session_a.driver.gui["name"].value == "Ada")
            truth_a = session_a.driver.run.case.condition
            a.set_value(QUIZ_LABELS["answer"], truth_a)
            wait_for(lambda: session_a.driver.gui["answer"].value == truth_a)
            a.click(QUIZ_LABELS["submit"])
            wait_for(lambda: session_a.driver.answered)
            # Trainee B (no name): wrong, then a new case, right.
            quiz_b = session_b.driver
            wrong = next(c for c in ("jamming", "choking") if c != quiz_b.run.case.condition)
            assert quiz_b.submit(wrong) is not None
            quiz_b.new_case(wait=True)
            assert quiz_b.wait_ready(60.0)
            assert quiz_b.submit(quiz_b.run.case.condition).correct
            assert quiz_b.submit("nominal") is None  # answered: not logged twice
        finally:
            a.close()
            b.close()
    lines = _lines(log)
    assert len(lines) == 3 and all(list(line) == KEYS for line in lines)
    mine = [x for x in lines if x["session"] == by_client["a"].client_id]
    theirs = [x for x in lines if x["session"] == by_client["b"].client_id]
    assert mine == [
        {**mine[0], "name": "Ada", "case": 1, "guess": truth_a, "truth": truth_a}
        | {"correct": True, "score": 1, "answered": 1}
    ]
    assert [(x["name"], x["case"], x["correct"], x["score"], x["answered"]) for x in theirs] == [
        ("", 1, False, 0, 1),
        ("", 2, True, 1, 2),
    ]
    assert theirs[0]["guess"] == wrong and theirs[0]["time"].endswith("+00:00")


def test_concurrent_appends_never_tear_a_line(tmp_path: Path) -> None:
    log = ScoreLog(tmp_path / "s.jsonl")
    name = "Ω" * 3000  # a long line: several kB per write

    def answer(session: int) -> None:
        for k in range(50):
            log.append(ScoreEvent("t", session, name, k, "jamming", "nominal", False, 0, k + 1))

    threads = [threading.Thread(target=answer, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    lines = _lines(log.path)
    assert len(lines) == 400
    for session in range(8):
        assert [x["case"] for x in lines if x["session"] == session] == list(range(50))


def test_a_scores_log_in_a_missing_directory_is_refused_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such directory"):
        ScoreLog(tmp_path / "nope" / "scores.jsonl")
    with pytest.raises(InputError, match="is a directory"):
        ExplorerApp(port=0, scores=tmp_path)


def test_the_scores_command_summarises_each_trainee(tmp_path: Path, capsys) -> None:
    from augerviz import cli

    log = ScoreLog(tmp_path / "scores.jsonl")
    for event in (
        ScoreEvent("t0", 3, "Ada", 1, "jamming", "jamming", True, 1, 1),
        ScoreEvent("t1", 5, "", 1, "nominal", "choking", False, 0, 1),
        ScoreEvent("t2", 3, "", 2, "nominal", "binding", False, 1, 2),
        ScoreEvent("t3", 3, "", 3, "binding", "binding", True, 2, 3),
    ):
        log.append(event)
    rows = summarise_scores(read_scores(log.path))
    assert [(r.session, r.name, r.answered, r.correct) for r in rows] == [
        (3, "Ada", 3, 2),
        (5, "", 1, 0),
    ]
    assert cli.main(["scores", str(log.path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].split() == ["3", "Ada", "3", "2", "67"]
    assert out[2].split() == ["5", "-", "1", "0", "0"]
    assert out[-1] == "2 trainee(s), 4 answer(s)"
    with log.path.open("a", encoding="utf-8") as fh:
        fh.write('{"time": "t4"}\n')
    with pytest.raises(InputError, match="line 5: not a score event"):
        read_scores(log.path)
    assert cli.main(["scores", str(tmp_path / "none.jsonl")]) == 2
