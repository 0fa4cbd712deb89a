"""The second, independent spectral model and its library scenario."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.signal

from augerviz.errors import InputError
from augerviz.models.faults import Condition, DrillState
from augerviz.models.tube import PAPER_KD_N_PER_M2
from augerviz.signals.harmonics import mesh_frequency_hz
from augerviz.simulation.fault_rotation import FaultRotation
from augerviz.simulation.scenarios import LIBRARY, FaultEpisode
from augerviz.simulation.spectral_models import IndependentWindow, random_window, window_of
from augerviz.simulation.synthesis import SignalSynthesizer


@pytest.mark.parametrize("seed", range(6))
def test_windows_meet_the_specification(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w = random_window(rng, near_harmonic=True)
    assert 1000.0 <= w.sample_rate_hz <= 10000.0 and 1 <= len(w.channel_names) <= 3
    assert w.samples.shape == (round(20 * w.sample_rate_hz), len(w.channel_names))
    assert 0.5 <= w.rotation_speed_rpm <= 60.0 and w.wander_rpm >= 0.2
    assert all(0.01 <= z <= 0.03 for z in w.damping_ratios)
    mesh = mesh_frequency_hz(w.rotation_speed_rpm, w.gear_teeth)
    gaps = [abs(f - mesh * max(1, round(f / mesh))) for f in w.f_true_hz]
    assert min(gaps) <= 1.0 + 1e-9 or w.rotation_speed_rpm in (0.5, 60.0)
    assert w.f_true_hz[0] < w.f_true_hz[1]


def test_peaks_fall_with_frequency() -> None:
    """Displacement-like: the second mode's peak is well below the first's on average."""
    ratios = []
    for seed in range(8):
        w = random_window(np.random.default_rng(100 + seed), near_harmonic=False)
        x = w.samples[:, 0] - w.samples[:, 0].mean()
        spec = np.abs(np.fft.rfft(x)) ** 2
        f = np.fft.rfftfreq(x.size, 1 / w.sample_rate_hz)
        peak = [spec[np.abs(f - fk) < 1.0].max() for fk in w.f_true_hz]
        ratios.append(peak[1] / peak[0])
    assert np.median(ratios) < 0.5


def test_scenario_selects_the_model() -> None:
    sc = LIBRARY["independent_tour"]
    assert sc.spectral_model == "independent" and len(sc.episodes) == 6
    short = replace(sc, duration_s=4.0)
    a = [b.samples for b in SignalSynthesizer(short).blocks()]
    b = [b.samples for b in SignalSynthesizer(replace(short, spectral_model="generator")).blocks()]
    assert a[0].shape == b[0].shape and not np.allclose(a[0], b[0])
    again = [b.samples for b in SignalSynthesizer(short).blocks()]
    assert all(np.array_equal(x, y) for x, y in zip(a, again, strict=True))
    with pytest.raises(InputError, match="spectral_model"):
        replace(sc, spectral_model="fem")


def _binding(
    fault_rotation: bool, condition: str = "binding", severity: float = 0.8
) -> IndependentWindow:
    state = DrillState(2.0, 0.4, PAPER_KD_N_PER_M2)
    location = state.surface_m + 0.2 if condition == "binding" else None
    return window_of(
        np.random.default_rng(7),
        state,
        Condition(condition, severity, location),
        0.25,
        rotation_speed_rpm=25.0,
        sample_rate_hz=1000.0,
        fault_rotation=fault_rotation,
    )


@pytest.mark.parametrize("condition", ["binding", "choking"])
def test_stick_slip_droops_once_per_revolution(condition: str) -> None:
    """The speed drops a few per cent and droops at one catch per turn, recovering within
    about 2 s; the window's other draws are those of the steady speed."""
    steady, stick = _binding(False, condition), _binding(True, condition)
    assert steady.true_speed_rpm is not None and stick.true_speed_rpm is not None
    droop = steady.true_speed_rpm - stick.true_speed_rpm
    assert 0.8 * 0.04 * 25.0 - 0.3 <= float(droop.mean()) <= 0.8 * 0.12 * 25.0 + 0.3
    swing = droop - droop.mean()
    turns = float(np.sum(stick.true_speed_rpm) / 60.0 / stick.sample_rate_hz)
    catches, _ = scipy.signal.find_peaks(
        swing, prominence=0.5 * float(np.ptp(swing)), distance=1000
    )
    assert abs(len(catches) - turns) <= 2
    assert 0.3 <= float(np.ptp(swing)) <= 2.5  # ±0.2–1.2 rpm at 25 rpm, severity 0.8
    assert np.array_equal(steady.f_true_hz, stick.f_true_hz)
    nominal = [
        window_of(
            np.random.default_rng(7),
            DrillState(2.0, 0.4, PAPER_KD_N_PER_M2),
            Condition(),
            0.25,
            fault_rotation=flag,
        ).samples
        for flag in (False, True)
    ]
    assert np.array_equal(nominal[0], nominal[1])


def test_a_jam_stalls_the_rotation() -> None:
    w = _binding(True, "jamming", 0.9)
    assert w.true_speed_rpm is not None and float(w.true_speed_rpm.max()) < 0.5
    assert float(np.max(w.telemetry.rotation_speed_rpm)) < 0.7


def test_fault_rotation_is_reproducible_and_continuous_across_blocks() -> None:
    t = np.arange(0, 20000) / 1000.0
    base = np.full(t.size, 30.0)
    whole = FaultRotation(np.random.default_rng(3)).speed_rpm(t, base, "binding", 0.8)
    again = FaultRotation(np.random.default_rng(3)).speed_rpm(t, base, "binding", 0.8)
    assert np.array_equal(whole, again)
    rot = FaultRotation(np.random.default_rng(3))
    blocks = np.concatenate(
        [
            rot.speed_rpm(t[i : i + 2000], base[i : i + 2000], "binding", 0.8)
            for i in range(0, t.size, 2000)
        ]
    )
    # Block by block, the catches fall where they do in one call (within the grid's step).
    assert float(np.max(np.abs(blocks - whole))) < 0.1 * float(np.ptp(whole))
    assert float(np.max(np.abs(np.diff(blocks)))) < 0.2


def test_the_scenario_telemetry_reads_the_stick_slip_drop() -> None:
    sc = LIBRARY["independent_tour"]
    short = replace(
        sc,
        duration_s=12.0,
        episodes=(
            FaultEpisode("binding", onset_s=0.0, duration_s=12.0, severity=0.8, location_m=1.6),
        ),
    )
    rows = [b.telemetry.rotation_speed_rpm for b in SignalSynthesizer(short).blocks()]
    assert float(np.mean(rows)) < 24.0 - 0.3
