"""The explorer's *Training* mode: diagnose a hidden scenario, then see what gave it away.

The app draws a hidden scenario (:func:`~augerviz.explorer.quiz_cases.draw_case`), runs its
40 s through the synthetic generator and the pipeline at once, and shows what an operator
would see: the latest window's spectrum (with the previous window's picks), the telemetry
values and the drill animated at the telemetry's depth and rotation — not the answer, the
diagnosis or the fault colours. The trainee picks a condition and submits; the app reveals
the truth, explains the signature that gave it away
(:func:`~augerviz.explorer.quiz_cases.explain`), shows the pipeline's diagnostics and colours,
and keeps a running score per session (:class:`QuizScore`). With a :class:`ScoreLog`
(``augerviz serve --scores scores.jsonl``) every answer is also appended to a JSON-lines file
the instructor reads (:mod:`augerviz.explorer.scores`).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

import numpy as np

from augerviz.explorer.quiz_cases import (
    ONSET_S,
    QUIZ_DURATION_S,
    QuizCase,
    QuizRun,
    draw_case,
    explain,
    quiz_case,
    run_case,
    telemetry_table,
)
from augerviz.explorer.scores import ScoreEvent, ScoreLog
from augerviz.explorer.settings import CONDITION_WORDS, Settings, condition_id
from augerviz.explorer.stream import StreamContext
from augerviz.explorer.timeline import signal_extras
from augerviz.models.faults import CONDITIONS

if TYPE_CHECKING:
    from augerviz.explorer.session import ExplorerSession, ModelView

__all__ = [
    "QUIZ_LABELS",
    "QuizCase",
    "QuizOutcome",
    "QuizRun",
    "QuizScore",
    "TrainingDriver",
    "draw_case",
    "explain",
    "quiz_case",
    "run_case",
]

QUIZ_LABELS = {
    "name": "Your name",
    "answer": "Your diagnosis",
    "submit": "Submit answer",
    "new": "New scenario",
}
#: The answer dropdown before the trainee chooses (each new case starts from it).
NO_ANSWER = "(choose a condition)"
ANSWER_OPTIONS = (NO_ANSWER, *CONDITION_WORDS.values())


@dataclass
class QuizScore:
    """Correct / attempted answers of one session."""

    correct: int = 0
    attempted: int = 0

    def record(self, right: bool) -> None:
        self.attempted += 1
        self.correct += int(right)

    def __str__(self) -> str:
        return f"Score: {self.correct} / {self.attempted} correct"


@dataclass(frozen=True)
class QuizOutcome:
    answer: str
    correct: bool
    explanation: str


# --------------------------------------------------------------------------- driver


class TrainingDriver:
    """Training mode of one session (see the module docstring)."""

    computing = False

    def __init__(
        self, context: StreamContext, seed: int | None = None, scores: ScoreLog | None = None
    ) -> None:
        self.context = context
        self.scores = scores
        self.rng = np.random.default_rng(seed)
        self.score = QuizScore()
        self.run: QuizRun | None = None
        self.answered = False
        self._session: ExplorerSession | None = None
        self._ready = threading.Event()
        self._lock = threading.Lock()
        self._cases = 0
        self._active = False  # shown: a case prepared meanwhile draws only then
        self.gui: dict[str, Any] = {}

    # ------------------------------------------------------------------ Driver

    def start(self, session: ExplorerSession) -> None:
        self._session = session
        session.controls.set_layout(follow_drill=True, show_faults=False)
        session.set_readout_subject("Nominal model at the scenario's depth (the answer is hidden)")
        if not self.gui:
            self._build(session)
        self.gui["folder"].visible = True
        self._active = True
        if self.run is None:
            self.new_case()
        else:
            self._show_case()

    def stop(self) -> None:
        self._active = False
        if self.gui:
            self.gui["folder"].visible = False
        if self._session is not None:
            self._session.set_readout_subject(None)

    def tick(self, dt: float) -> None:
        return None

    def on_model_changed(self, view: ModelView) -> None:
        self._colour()

    def _build(self, session: ExplorerSession) -> None:
        gui, L = session.client.gui, QUIZ_LABELS
        with gui.add_folder("Training", order=session.controls.driver_order) as folder:
            self.gui["folder"] = folder
            self.gui["name"] = gui.add_text(L["name"], initial_value="")
            self.gui["question"] = gui.add_markdown("")
            self.gui["answer"] = gui.add_dropdown(
                L["answer"], ANSWER_OPTIONS, initial_value=NO_ANSWER
            )
            self.gui["submit"] = gui.add_button(L["submit"], icon="check", disabled=True)
            self.gui["result"] = gui.add_markdown("")
            self.gui["score"] = gui.add_markdown(str(self.score))
            self.gui["new"] = gui.add_button(L["new"], icon="refresh")
            self.gui["telemetry"] = gui.add_markdown("")
        self.gui["submit"].on_click(lambda _e: self.submit(str(self.gui["answer"].value)))
        self.gui["new"].on_click(lambda _e: self.new_case())

    # ------------------------------------------------------------------ cases

    def new_case(self, case: QuizCase | None = None, *, wait: bool = False) -> None:
        """Draw (or take) a hidden case and run it in the background."""
        with self._lock:
            self._cases += 1
            number = self._cases
            self._ready.clear()
            self.run, self.answered = None, False
        if self.gui:
            self.gui["submit"].disabled = True
            self.gui["answer"].value = NO_ANSWER  # a new case: no guess carried over
            self.gui["question"].content = f"**Scenario {number}**: preparing…"
            self.gui["result"].content = self.gui["telemetry"].content = ""
        chosen = case or draw_case(self.rng, number)
        worker = threading.Thread(target=self._prepare, args=(chosen, number), daemon=True)
        worker.start()
        if wait:
            worker.join()

    def _prepare(self, case: QuizCase, number: int) -> None:
        try:
            run = run_case(case, self.context.networks())
        except Exception as exc:  # shown, never fatal
            if self._session is not None:
                self._session.notify("Training scenario failed", str(exc), error=True)
            return
        with self._lock:
            if number != self._cases:
                return  # a newer case was asked for meanwhile
            self.run = run
        self._show_case()
        self._ready.set()

    def wait_ready(self, timeout: float = 30.0) -> bool:
        return self._ready.wait(timeout)

    def _show_case(self) -> None:
        """The operator's view: spectrum, telemetry, animation — not the answer."""
        run, session = self.run, self._session
        if run is None or session is None or session.closed or not self._active:
            return  # not shown now: drawn when the mode starts again
        last = run.telemetry[-1]
        session.apply_reading(
            last.auger_length_m,
            last.depth_m,
            last.rotation_speed_rpm,
            nominal=True,
            sensor_m=run.case.scenario.sensor_position_m,
            soil=Settings(kd_n_per_m2=run.case.scenario.kd_n_per_m2),
        )
        session.plots.clear_diagnosis()
        if run.windows:
            previous = run.windows[-2] if len(run.windows) > 1 else None
            session.plots.show_analysis(run.windows[-1], previous)
        if self.answered:
            self._reveal_plots()
        self._colour()
        if self.gui:
            self.gui["question"].content = (
                f"**Scenario {run.case.number}**: {QUIZ_DURATION_S:.0f} s of drilling on a "
                f"{run.case.length_m:.2f} m auger. Study the *Spectrum* tab, the telemetry "
                "below and the animation, then choose a condition and submit."
            )
            self.gui["telemetry"].content = "Telemetry (every 4 s):\n\n" + telemetry_table(run)
            self.gui["submit"].disabled = self.answered

    def _colour(self) -> None:
        session, run = self._session, self.run
        if session is None:
            return
        fused = run.verdict() if run is not None and self.answered else None
        session.set_fault_colours(fused.probabilities if fused else {"nominal": 1.0})

    def _truth(self, time_s: float) -> tuple[str, float]:
        run = self.run
        assert run is not None
        if time_s >= ONSET_S:
            return run.case.condition, run.case.severity
        return "nominal", 0.0

    def _reveal_plots(self) -> None:
        run, session = self.run, self._session
        assert run is not None and session is not None
        for e in run.events:
            session.plots.push_diagnosis(
                e.time_s,
                e.method_probabilities(),
                e.source,
                self._truth(e.time_s),
                send=False,
                extras=signal_extras(e) if e.source == "signal" else (),
            )
        session.plots.flush_diagnosis()

    def submit(self, answer: str) -> QuizOutcome | None:
        """Score ``answer`` against the hidden case and reveal it (None: nothing to answer)."""
        answer = condition_id(answer)
        with self._lock:
            run = self.run
            if run is None or self.answered or answer not in CONDITIONS:
                if answer == NO_ANSWER and self.gui and run is not None and not self.answered:
                    self.gui["result"].content = "Choose a condition first."
                return None
            self.answered = True
        right = answer == run.case.condition
        self.score.record(right)
        self._log(run, answer, right)
        outcome = QuizOutcome(answer, right, explain(run))
        if self._session is not None:
            self._reveal_plots()
            self._colour()
        if self.gui:
            self.gui["submit"].disabled = True
            self.gui["result"].content = self._result_markdown(outcome)
            self.gui["score"].content = str(self.score)
        return outcome

    def _log(self, run: QuizRun, answer: str, right: bool) -> None:
        if self.scores is None:
            return
        event = ScoreEvent(
            time=datetime.now(UTC).isoformat(timespec="seconds"),
            session=-1 if self._session is None else int(self._session.client_id),
            name=str(self.gui["name"].value).strip() if self.gui else "",
            case=run.case.number,
            guess=answer,
            truth=run.case.condition,
            correct=right,
            score=self.score.correct,
            answered=self.score.attempted,
        )
        try:
            self.scores.append(event)
        except OSError as exc:  # the trainee's answer still counts; the instructor is told
            if self._session is not None:
                self._session.notify("Score not logged", str(exc), error=True)

    def _result_markdown(self, outcome: QuizOutcome) -> str:
        run = self.run
        assert run is not None
        case = run.case
        verdict = (
            "✔ **Correct.**"
            if outcome.correct
            else f"✘ **Not quite** (you said {outcome.answer.replace('_', ' ')})."
        )
        what = case.condition.replace("_", " ")
        if case.condition != "nominal":
            what += f", severity {case.severity:.2f}"
            if case.location_m is not None:
                what += f", at L′ = {case.location_m:.2f} m"
            what += f", from t = {ONSET_S:.0f} s"
        fused = run.verdict()
        said = (
            f"  \nThe pipeline said: **{fused.condition.replace('_', ' ')}** "
            f"(fused p = {fused.probabilities.get(fused.condition, 0.0):.2f})."
            if fused is not None
            else ""
        )
        return (
            f"{verdict} It was **{what}** (depth {case.scenario.depth_start_m:.2f} m).  \n"
            f"What gave it away — {outcome.explanation}{said}"
        )
