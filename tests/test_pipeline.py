"""The automation loop: event schema, cadence, degraded data, the scorecard."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from augerviz.diagnostics.diagnosis import Diagnostic
from augerviz.diagnostics.pipeline import Pipeline
from augerviz.diagnostics.scorecard import score_timeline
from augerviz.models.faults import CONDITIONS
from augerviz.recording.source import Chunk, RecordingSource
from augerviz.recording.telemetry import TelemetrySample
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.simulation import simulate
from augerviz.simulation.synthesis import SignalSynthesizer
from augerviz.simulation.synthetic_source import SyntheticSource

KEYS = {
    "time_s",
    "source",
    "depth_m",
    "f1_hz",
    "f2_hz",
    "probabilities",
    "condition",
    "rules",
    "degraded",
}
#: Keys a signal event adds (never in place of the ones above).
SIGNAL_KEYS = {"signal_status", "anomaly", "signal_confidence", "signal_alternatives"}
#: … a telemetry event adds (what it knows: its drill profile, its baseline) …
TELEMETRY_KEYS = {"profile", "baseline"}
#: … and a fused event (how long its held decision has held).
FUSED_KEYS = {"held_s"}
ADDED = {"signal": SIGNAL_KEYS, "telemetry": TELEMETRY_KEYS, "fused": FUSED_KEYS}
SHORT = replace(
    LIBRARY["fault_tour"],
    duration_s=100.0,
    episodes=(
        FaultEpisode("jamming", onset_s=50.0, duration_s=30.0, severity=0.8, location_m=1.1),
    ),
)


@pytest.fixture(scope="module")
def events(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Diagnostic], RecordingSource]:
    path = simulate(SHORT, tmp_path_factory.mktemp("rec") / "short.h5")
    source = RecordingSource(path)
    return Pipeline.for_source(source).run(source), source


def test_event_schema_is_stable(events) -> None:
    evs, _ = events
    for e in evs:
        rec = json.loads(e.to_json())
        assert set(rec) == KEYS | ADDED[e.source]
        if e.source == "telemetry":
            assert rec["profile"] == "augerviz synthetic DAME drill"
            assert rec["baseline"] in ("learning", "established")
        if e.source == "fused":
            assert rec["held_s"] >= 0
        probs = rec["probabilities"]
        flat = (
            [probs[m] for m in ("network", "joint", "filtered", "likelihood")]
            if e.source == "signal"
            else [probs]
        )
        for p in flat:
            assert set(p) == set(CONDITIONS)
            assert all(0.0 <= v <= 1.0 for v in p.values())
        if e.source != "signal":
            assert rec["f1_hz"] is None or e.source == "fused"
        else:
            assert rec["signal_status"] in ("nominal", "anomalous", "no_data")
            assert (rec["anomaly"] is None) == (rec["signal_status"] == "no_data")
            assert 0.0 <= rec["signal_confidence"] <= 1.0


def test_cadence(events) -> None:
    evs, _ = events
    tel = [e.time_s for e in evs if e.source == "telemetry"]
    sig = [e.time_s for e in evs if e.source == "signal"]
    assert np.allclose(np.diff(tel), 2.0)
    assert np.allclose(np.diff(sig), 20.0)
    assert len([e for e in evs if e.source == "fused"]) == len(tel)


def test_jam_flagged_by_telemetry_within_one_sample(events) -> None:
    evs, source = events
    scores = score_timeline(evs, source.truth, 100.0, 20.0)
    assert scores["telemetry"].detected["jamming"]
    assert scores["telemetry"].delay_s["jamming"] <= 2.0
    assert scores["fused"].false_positive_rate <= 0.05


def test_gaps_and_dropout_are_degraded_not_a_crash(tmp_path: Path) -> None:
    sc = replace(SHORT, telemetry_gaps_s=((20.0, 30.0),), ldv_dropouts_s=((60.0, 66.0),))
    source = RecordingSource(simulate(sc, tmp_path / "gaps.h5"))
    evs = Pipeline.for_source(source).run(source)
    tel_gap = [e for e in evs if e.source == "telemetry" and 20.0 <= e.time_s < 30.0]
    assert tel_gap and all(e.degraded for e in tel_gap)
    signal = {round(e.time_s): e for e in evs if e.source == "signal"}
    assert signal[70].degraded  # the 60–80 s window lost 6 s of LDV
    assert not signal[10].degraded


def test_live_synthetic_stream() -> None:
    source = SyntheticSource(SignalSynthesizer(SHORT), n_blocks=12)
    evs = Pipeline.for_source(source).run(source)
    assert [e.source for e in evs].count("signal") == 1


def test_a_window_without_frequencies_gives_no_signal_fault(monkeypatch, events) -> None:
    """No picks (NaN: all-NaN LDV, no peak): the signal source says "no data" — no fault, no
    anomaly, zero confidence — and the persistence filter carries its state."""
    import augerviz.diagnostics.pipeline as pipeline_module

    real = pipeline_module.analyse_window

    def no_peaks(*args, **kwargs):
        analysis = real(*args, **kwargs)
        pick = replace(analysis.pick, f1_hz=float("nan"), f2_hz=float("nan"))
        return replace(analysis, pick=pick)

    monkeypatch.setattr(pipeline_module, "analyse_window", no_peaks)
    _, source = events
    signal = [e for e in Pipeline.for_source(source).run(source) if e.source == "signal"]
    assert signal
    for e in signal:
        rec = json.loads(e.to_json())
        assert rec["signal_status"] == "no_data" and rec["anomaly"] is None
        assert rec["condition"] == "nominal" and "no_frequencies" in rec["rules"]
        assert rec["signal_confidence"] == 0.0 and rec["degraded"]


def test_signal_source_flags_the_jam_and_not_the_nominal_windows(events) -> None:
    evs, source = events
    scores = score_timeline(evs, source.truth, 100.0, 20.0)
    assert scores["anomaly"].detected["jamming"]
    assert scores["anomaly"].delay_s["jamming"] <= 40.0
    assert scores["signal"].false_positive_rate <= 0.05


def test_the_anomaly_probability_is_the_larger_of_band_and_kd_track(events) -> None:
    evs, _ = events
    records = [json.loads(e.to_json()) for e in evs if e.source == "signal"]
    assert any(r["anomaly"] for r in records)
    for r in records:
        a = r["anomaly"]
        if a is None:
            continue
        assert 0.0 <= a["band_probability"] <= 1.0 and 0.0 <= a["jump_probability"] <= 1.0
        assert a["probability"] == max(a["band_probability"], a["jump_probability"])
        assert (r["signal_status"] == "anomalous") == (a["probability"] >= 0.5)


def _row(t: float, rpm: float = 30.0, torque: float = 10.0) -> TelemetrySample:
    return TelemetrySample(t, 1.0, 2.0, rpm, torque, 4.0, 200.0, 1.0)


def _fused_after_signal(
    fault_rows: tuple[float, ...], signal_end_s: float = 100.0
) -> list[Diagnostic]:
    """A pipeline fed nominal telemetry every 2 s, a certain signal-only hard material whose
    20 s window ends at ``signal_end_s``, and the telemetry's jam on ``fault_rows``; the fused
    events from the window's end on."""
    pipeline = Pipeline(sample_rate_hz=1000.0, channel_names=("ldv",), sensor_position_m=0.25)
    rng = np.random.default_rng(3)
    out: list[Diagnostic] = []
    for t in np.arange(0.0, signal_end_s + 20.0, 2.0):
        if t == signal_end_s:
            pipeline.last_signal = _signal_only_fault(signal_end_s - 10.0)
        jam = t in fault_rows
        rpm = 3.0 if jam else 30.0 + 0.1 * rng.standard_normal()
        row = _row(float(t), rpm, 14.0 if jam else 10.0)
        events = pipeline.feed(Chunk(float(t), np.empty((0, 1)), (row,)))
        out += [e for e in events if e.source == "fused" and t >= signal_end_s]
    return out


def _signal_only_fault(time_s: float) -> Diagnostic:
    probs = {c: (1.0 if c == "hard_material" else 0.0) for c in CONDITIONS}
    return Diagnostic(
        time_s,
        "signal",
        1.0,
        50.0,
        90.0,
        {"network": probs, "joint": probs, "filtered": probs, "likelihood": probs},
        "hard_material",
        (),
        False,
        signal_status="anomalous",
        anomaly={"probability": 1.0},
    )


def test_a_signal_window_whose_fault_the_telemetry_saw_end_is_stale() -> None:
    """The signal window looks back 20 s; the telemetry says at once that drilling is nominal
    again. A signal-only fault on quiet telemetry still speaks (hard material the telemetry
    cannot see); a window that saw the fault the telemetry has since seen end does not."""
    quiet = _fused_after_signal(())
    assert "signal:hard_material" in quiet[0].rules
    assert quiet[0].probabilities["hard_material"] >= 0.5  # decides alone, at half weight
    assert quiet[1].condition == "hard_material"  # confirmed on the second sample
    ended = _fused_after_signal((94.0, 96.0))
    assert all("signal:hard_material" not in e.rules for e in ended)
    assert all(e.probabilities["hard_material"] == 0.0 for e in ended)


def test_a_learning_baseline_does_not_say_a_fault_ended() -> None:
    """While the baseline is still learning, a telemetry sample reads nominal because its
    ratios are not used yet, not because the fault it saw has ended: a recording that starts
    inside a fault keeps the signal window that saw it."""
    events = _fused_after_signal((6.0, 8.0), signal_end_s=20.0)
    assert any("telemetry:warming_up" in e.rules for e in events)
    assert "signal:hard_material" in events[0].rules
    assert events[0].probabilities["hard_material"] >= 0.5


def _pebble_fused(hindered: bool) -> list[Diagnostic]:
    """A pipeline fed 2 s telemetry: 100 s of nominal drilling, then a pebble under the bit
    from 100 s to 180 s whose catches land on one sample in ten (a bit-torque spike) and
    that slows the drilling by a quarter on every sample (``hindered``), then nominal."""
    pipeline = Pipeline(sample_rate_hz=1000.0, channel_names=("ldv",), sensor_position_m=0.25)
    rng = np.random.default_rng(5)
    out: list[Diagnostic] = []
    for t in np.arange(0.0, 240.0, 2.0):
        inside = 100.0 <= t < 180.0
        catch = inside and round(t - 100.0) % 20 == 0
        noise = 1.0 + 0.01 * rng.standard_normal(3)
        rop = (0.75 if inside and hindered else 1.0) * noise[0]
        row = TelemetrySample(
            float(t),
            1.0,
            2.0,
            30.0 * noise[1],
            10.0,
            (12.0 if catch else 4.0) * noise[2],
            200.0,
            rop,
        )
        out += [
            e
            for e in pipeline.feed(Chunk(float(t), np.empty((0, 1)), (row,)))
            if e.source == "fused"
        ]
    return out


def test_hindered_progress_holds_a_sparse_bit_inclusion_and_clears_after_its_end() -> None:
    """The fused decision keeps the pebble through the 18 s between its catches, because every
    sample between them drills slower than before the fault (rule ``progress:hindered``), and
    clears within 10 s of the end, when the rate is back. Without the slower drilling the gaps
    read nominal."""
    fused = _pebble_fused(hindered=True)
    inside = [e for e in fused if 100.0 <= e.time_s < 180.0]
    assert all(e.condition == "bit_inclusion" for e in inside), [e.condition for e in inside]
    assert any("progress:hindered" in e.rules for e in inside)
    cleared = next(e.time_s for e in fused if e.time_s >= 180.0 and e.condition == "nominal")
    assert cleared - 180.0 <= 10.0
    assert all(e.condition == "nominal" for e in fused if e.time_s < 100.0)
    unhindered = [e for e in _pebble_fused(hindered=False) if 100.0 <= e.time_s < 180.0]
    assert any(e.condition == "nominal" for e in unhindered)


def test_a_recording_that_starts_inside_a_sparse_pebble_is_called_on_its_first_catch() -> None:
    """No baseline yet and the pebble's catches one sample in ten: the first catch over the
    learning bar (30 % over the recent floor, here 40 %) decides the fused decision alone."""
    pipeline = Pipeline(sample_rate_hz=1000.0, channel_names=("ldv",), sensor_position_m=0.25)
    rng = np.random.default_rng(2)
    fused = []
    for t in np.arange(0.0, 40.0, 3.0):
        noise = 1.0 + 0.01 * rng.standard_normal(2)
        bit = (5.6 if t == 12.0 else 4.0) * noise[0]
        row = TelemetrySample(float(t), 1.0, 2.0, 30.0 * noise[1], 10.0, bit, 200.0, 0.8)
        events = pipeline.feed(Chunk(float(t), np.empty((0, 1)), (row,)))
        fused += [e for e in events if e.source == "fused"]
    at = {e.time_s: e for e in fused}
    assert "telemetry:warming_up" in at[12.0].rules
    assert at[12.0].probabilities["bit_inclusion"] < 0.75  # no strong sample
    assert at[12.0].condition == "bit_inclusion"
    assert all(e.condition == "nominal" for e in fused if e.time_s < 12.0)
