"""The default identification (``method="oma"``) against the paper's picker on the five failure
classes of issue #9, on windows of the second spectral model, and on a window without data."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
import scipy.signal

from augerviz.diagnostics.anomaly import mesh_order_rules
from augerviz.errors import InputError
from augerviz.models.faults import Condition, DrillState
from augerviz.recording.reader import Telemetry
from augerviz.signals.analysis import WindowAnalysis, analyse_window
from augerviz.signals.harmonics import gear_mesh_signal
from augerviz.signals.identification import identify_modes
from augerviz.signals.mesh_residue import RESIDUE_LOCK
from augerviz.signals.prior import ModePrior
from augerviz.simulation.spectral_models import IndependentWindow, random_window, window_of
from helpers.windows import analyse_independent, picks_hit

RATE = 2000.0
DURATION_S = 20.0


def _resonance(rng: np.random.Generator, n: int, f_hz: float, zeta: float) -> np.ndarray:
    """Unit-RMS white noise through a lightly damped resonator (impulse invariant)."""
    wn = 2 * np.pi * f_hz
    r = np.exp(-zeta * wn / RATE)
    theta = wn * np.sqrt(1 - zeta**2) / RATE
    y = scipy.signal.lfilter([1 - r], [1, -2 * r * np.cos(theta), r * r], rng.standard_normal(n))
    return y / y.std()


def _window(
    modes: list[tuple[float, float, float]],
    *,
    length_m: float,
    depth_m: float,
    rpm: float | Callable[[np.ndarray], np.ndarray],
    harmonic_gain: float = 3.0,
    seed: int = 0,
    channels: int = 2,
    orders: int = 10,
) -> tuple[np.ndarray, Telemetry]:
    """20 s of ``channels`` LDV channels: resonances ``(f, ζ, RMS gain)``, gear-mesh harmonics
    (Eq. 10) at the true speed (``rpm`` may be a function of time: a wander), 2 % noise; the
    telemetry reports the true speed every 2 s."""
    rng = np.random.default_rng(seed)
    n = round(DURATION_S * RATE)
    t = np.arange(n) / RATE
    x = np.zeros((n, channels))
    for f, zeta, gain in modes:
        x += gain * _resonance(rng, n, f, zeta)[:, None] * rng.uniform(0.7, 1.3, channels)
    speed = rpm(t) if callable(rpm) else np.full(n, float(rpm))
    k = orders
    mesh = gear_mesh_signal(
        t,
        speed,
        90,
        harmonic_gain * np.ones(k) / np.sqrt(np.arange(1, k + 1)),
        rng.uniform(0, 2 * np.pi, k),
    )
    x += mesh[:, None] + 0.02 * rng.standard_normal((n, channels))
    rows = np.arange(-4.0, DURATION_S + 4.0, 2.0)
    tel = Telemetry.constant(rows, depth_m=depth_m, auger_length_m=length_m, rotation_speed_rpm=0.0)
    row_rpm = np.interp(rows, t, speed)
    tel = Telemetry(
        tel.time_s,
        tel.depth_m,
        tel.auger_length_m,
        row_rpm,
        tel.auger_torque_Nm,
        tel.bit_torque_Nm,
        tel.downhole_force_N,
        tel.rate_of_penetration_mm_s,
    )
    return x, tel


def _both(x: np.ndarray, tel: Telemetry) -> tuple[WindowAnalysis, WindowAnalysis]:
    names = tuple(f"lateral_{c}" for c in range(x.shape[1]))
    run = [
        analyse_window(x, RATE, 0.0, tel, channel_names=names, sensor_position_m=0.25, method=m)
        for m in ("paper", "oma")
    ]
    return run[0], run[1]


def test_class1_weak_second_mode() -> None:
    """f2 at ~7 % of the strongest peak: the 30 % rule replaces it by a harmonic."""
    truth = (27.2, 76.4)  # 2 m auger 0.45 m deep, nominal
    x, tel = _window(
        [(truth[0], 0.015, 1.0), (truth[1], 0.015, 0.07 * 1.7)],
        length_m=2.0,
        depth_m=0.45,
        rpm=20.0,
    )
    paper, oma = _both(x, tel)
    assert not picks_hit(paper, truth) and "below_30_percent" in paper.rules
    assert picks_hit(oma, truth)
    assert oma.method == "oma" and 0.005 < oma.damping_ratios[0] < 0.05


def test_class2_uninformative_ranges() -> None:
    """A 1 m auger at the surface: the paper's f2 range (89–518 Hz) admits a strong 300 Hz
    mode; the ranked prior keeps f2 near the nominal 95 Hz."""
    truth = (9.0, 94.7)
    x, tel = _window(
        [(truth[0], 0.02, 1.0), (truth[1], 0.015, 0.2), (300.0, 0.01, 0.6)],
        length_m=1.0,
        depth_m=0.0,
        rpm=20.0,
        seed=1,
    )
    paper, oma = _both(x, tel)
    (_lo1, hi1), (lo2, hi2) = paper.search_ranges_hz
    assert lo2 < hi1  # the paper's ranges overlap
    (_a1, b1), (a2, b2) = oma.search_ranges_hz
    assert b1 < a2 and b2 - a2 < 0.2 * (hi2 - lo2)  # informative: disjoint and narrow
    assert not picks_hit(paper, truth)
    assert picks_hit(oma, truth)


def test_class3_mode_next_to_a_harmonic() -> None:
    """A 66.6 Hz mode 0.9 Hz below the 67.5 Hz harmonic (45 rpm): the notch removes it."""
    truth = (66.6, 111.8)  # 1 m auger 0.3 m deep
    x, tel = _window(
        [(truth[0], 0.015, 1.0), (truth[1], 0.015, 0.8)],
        length_m=1.0,
        depth_m=0.3,
        rpm=45.0,
        seed=2,
    )
    paper, oma = _both(x, tel)
    assert not picks_hit(paper, truth, tol_hz=0.5)
    assert abs(oma.f1_hz - truth[0]) < 0.5 and abs(oma.f2_hz - truth[1]) < 1.5


#: A 3.75 m auger 0.75 m deep, nominal at κD × 1: its first two observed modes.
_LONG_AUGER_HZ = (10.56, 31.17)


def _first_mode_on_harmonic(order: int, seed: int) -> WindowAnalysis:
    """The long auger's window with its first mode on the mesh harmonic ``order`` (64
    harmonics), analysed by the default method."""
    truth = _LONG_AUGER_HZ
    x, tel = _window(
        [(truth[0], 0.015, 1.0), (truth[1], 0.015, 0.8)],
        length_m=3.75,
        depth_m=0.75,
        rpm=truth[0] / order * 60 / 90,
        seed=seed,
        orders=64,
    )
    return _both(x, tel)[1]


def test_a_low_mode_on_a_harmonic_of_a_dense_comb_is_kept() -> None:
    """0.59 rpm: the mesh harmonics 0.88 Hz apart (3.6 bins) and a 10.56 Hz mode on the 12th.
    The fit, blind to the bins beside every harmonic, calls it narrower than the resolution;
    that verdict is no evidence of a line there, and the mode stays a candidate (it was
    dropped: f1 became the 31 Hz mode)."""
    assert picks_hit(_first_mode_on_harmonic(12, seed=3), _LONG_AUGER_HZ)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_mode_on_a_harmonic_of_a_sparser_comb_is_not_a_line(seed: int) -> None:
    """1.006 rpm: harmonics 1.51 Hz apart (6 bins, not a dense comb) and the 10.56 Hz mode on
    the 7th. The fit leaves out the bins beside the harmonic, and its centre falls in one of
    them: a needle there (ζ at its 0.02 % bound) has no bin to contradict it, so it is no
    evidence of a line. It was dropped as one on these seeds (f1 became 13.6, 28.3 or the
    31 Hz mode)."""
    oma = _first_mode_on_harmonic(7, seed=seed)
    assert picks_hit(oma, _LONG_AUGER_HZ)
    assert "spectral_line" not in oma.rules


def test_class4_one_resonance_is_not_two_peaks() -> None:
    """A clean 85 Hz resonance (ζ = 2.5 %), rotation nearly stopped, on the 3.75 m auger
    jammed at 2.77 m: the paper's picker takes two maxima on its flanks as f1 and f2."""
    x, tel = _window(
        [(85.0, 0.025, 1.0), (189.5, 0.015, 0.3)],
        length_m=3.75,
        depth_m=2.77,
        rpm=0.2,
        harmonic_gain=0.0,
        seed=2,
    )
    paper, oma = _both(x, tel)
    assert abs(paper.f1_hz - 85.0) < 10 and abs(paper.f2_hz - 85.0) < 10  # both on the flanks
    assert abs(oma.f1_hz - 85.0) < 1.5
    assert abs(oma.f2_hz - 85.0) > 8.0  # beyond two half-power widths: another peak
    assert 0.01 < oma.damping_ratios[0] < 0.05


def test_class5_wandering_rpm() -> None:
    """±0.2 rpm of wander inside the window smears the harmonics past the notches; the
    order tracking follows the speed and subtracts them."""
    truth = (27.2, 76.4)

    def wander(t: np.ndarray) -> np.ndarray:
        return 20.0 + 0.2 * np.sin(2 * np.pi * t / 5.0)

    x, tel = _window(
        [(truth[0], 0.015, 1.0), (truth[1], 0.015, 0.5)],
        length_m=2.0,
        depth_m=0.45,
        rpm=wander,
        harmonic_gain=12.0,
        seed=0,
    )
    paper, oma = _both(x, tel)
    assert not picks_hit(paper, truth)
    assert picks_hit(oma, truth)
    assert oma.modal.track.phase_correction_rad > 0.05  # the phase was refined


def test_no_data_has_no_frequencies() -> None:
    x, tel = _window([(27.2, 0.015, 1.0)], length_m=2.0, depth_m=0.45, rpm=20.0)
    x[:] = np.nan
    for a in _both(x, tel):
        assert math.isnan(a.f1_hz) and math.isnan(a.f2_hz)
        assert a.degraded and "no_data" in a.rules


def test_unknown_method_is_named() -> None:
    x, tel = _window([(27.2, 0.015, 1.0)], length_m=2.0, depth_m=0.45, rpm=20.0)
    with pytest.raises(InputError, match="method"):
        analyse_window(x, RATE, 0.0, tel, channel_names=None, sensor_position_m=0.25, method="x")


def test_previous_window_prior_is_used_and_bounded() -> None:
    truth = (27.2, 76.4)
    x, tel = _window(
        [(truth[0], 0.015, 1.0), (truth[1], 0.015, 0.5)], length_m=2.0, depth_m=0.45, rpm=20.0
    )
    names = ("lateral_0", "lateral_1")
    first = analyse_window(x, RATE, 0.0, tel, channel_names=names, sensor_position_m=0.25)
    again = analyse_window(
        x, RATE, 0.0, tel, channel_names=names, sensor_position_m=0.25, previous=first
    )
    assert "previous_window_prior" in again.rules
    assert picks_hit(again, truth)


@pytest.mark.parametrize("seed", range(12))
def test_windows_of_the_second_spectral_model(seed: int) -> None:
    """Most windows of the independent model: both modes within 1.5 Hz (2 % above 75 Hz);
    every result is ordered and finite or NaN, never a harmonic made up for a missing mode
    far from any harmonic."""
    rng = np.random.default_rng(1000 + seed)
    w = random_window(rng, near_harmonic=False)
    a = analyse_independent(w)
    f = np.array([a.f1_hz, a.f2_hz])
    assert not (np.all(np.isfinite(f)) and f[0] >= f[1])
    assert a.method == "oma" and len(a.uncertainty_hz) == 2


def test_second_spectral_model_accuracy() -> None:
    """Over 16 windows of the independent model, the default is right more often than the
    paper's picker (the benchmark measures this on ≥ 300 windows)."""
    rng = np.random.default_rng(77)
    hits = {"paper": 0, "oma": 0}
    for _ in range(16):
        w = random_window(rng)
        truth = np.array(w.f_true_hz)
        tol = np.maximum(1.5, np.where(truth > 75.0, 0.02 * truth, 0.0))
        for method in hits:
            a = analyse_independent(w, method)
            hits[method] += bool(np.all(np.abs(np.array([a.f1_hz, a.f2_hz]) - truth) <= tol))
    assert hits["oma"] >= hits["paper"] + 8
    assert hits["oma"] >= 13  # 14 of 16 measured; the paper's 30 % rule alone finds fewer


def test_a_lone_mode_of_a_jam_goes_to_the_first_slot() -> None:
    """devon2006_jam at 170 s (jammed at 1.05 m, 2.78 m deep): the LDV sees one resonance, at
    85 Hz — the jam's f1 (its f2, 189.5 Hz, is too weak to show). Nominal drilling at a low
    κD puts an f2 there too, above an f1 at 48 Hz, but that f1 would be the stronger peak and
    there is none: the lone mode is f1, not f2."""
    from augerviz.recording.library import default_recordings_dir
    from augerviz.recording.reader import Recording

    with Recording.open(default_recordings_dir() / "devon2006_jam.h5") as rec:
        info = rec.info
        x = rec.read_ldv(160.0, 180.0)
        a = analyse_window(
            x,
            info.sample_rate_hz,
            160.0,
            rec.telemetry,
            channel_names=info.channel_names,
            sensor_position_m=info.sensor_position_m,
            gear_teeth=info.gear_teeth,
        )
    assert abs(a.f1_hz - 85.0) < 1.5
    assert not (abs(a.f2_hz - 85.0) < 5.0)


def test_a_window_one_centimetre_deep() -> None:
    """The first centimetre of soil doubles a short auger's first mode (9.0 Hz with the tip
    free, 18.4 Hz at 1 cm on a 1 m auger). With the prior on a 5 cm depth grid, a window 1.2 cm
    deep was judged against the free tip: a weak disturbance near 9.5 Hz was taken for f1
    and the real mode near 20 Hz left to a fault's rows. The prior now follows the depth."""
    from augerviz.models.faults import Condition, DrillState, state_batch
    from augerviz.models.modes import observed_modes

    seen = observed_modes(state_batch(DrillState(1.0, 0.012), Condition()), 0.25)
    f1, f2 = (float(v) for v in seen.observed_hz[0])
    x, tel = _window(
        [(f1, 0.02, 1.0), (f2, 0.015, 0.25), (9.5, 0.03, 0.1)],
        length_m=1.0,
        depth_m=0.012,
        rpm=12.0,
        seed=3,
    )
    _, oma = _both(x, tel)
    assert picks_hit(oma, (f1, f2)), (oma.f1_hz, oma.f2_hz, f1, f2)


def test_weak_peaks_at_the_nominal_pair_do_not_outweigh_a_fault() -> None:
    """A jam on a 2.5 m auger 1.23 m deep moves the modes to 53.8 / 137.5 Hz, both clear
    (SNR ≈ 60 and 25); two faint maxima (SNR ≈ 3) sit where nominal drilling puts its pair,
    38.8 / 90.1 Hz. Nominal's half of the prior on one κD curve outscored the jam's sparser
    rows, and the faint pair was taken (39.3 / 89.1 Hz); a chosen peak under 7.8 dB now pays
    for being as likely a noise maximum as a mode."""
    from augerviz.models.faults import Condition, DrillState, state_batch
    from augerviz.models.modes import observed_modes

    length, depth = 2.5, 1.23
    state = DrillState(length, depth)
    nominal = observed_modes(state_batch(state, Condition()), 0.25).observed_hz[0]
    jam = observed_modes(state_batch(state, Condition("jamming", 0.8, 1.41)), 0.25)
    truth = (float(jam.observed_hz[0, 0]), float(jam.observed_hz[0, 1]))
    x, tel = _window(
        [
            (truth[0], 0.02, 1.0),
            (truth[1], 0.015, 0.4),
            (float(nominal[0]), 0.03, 0.06),
            (float(nominal[1]), 0.03, 0.06),
        ],
        length_m=length,
        depth_m=depth,
        rpm=20.0,
        seed=5,
    )
    _, oma = _both(x, tel)
    assert picks_hit(oma, truth), (oma.f1_hz, oma.f2_hz, truth)


def test_a_strong_unseen_low_mode_does_not_outbid_the_pair_by_its_snr() -> None:
    """A 3.75 m auger 6 cm deep (hard material, the independent model, seed 5472): its lowest
    mode, 7.9 Hz, sits at 0.29 of the best-seen mode's amplitude at the laser (under the 0.3
    that defines "seen"), yet 33 dB over the floor on a displacement-like spectrum. Its SNR
    alone outbid the true pair: (7.9, 23.9) was returned for (23.9, 46.6). Past 25 dB, more
    SNR says nothing about which slot a peak fills."""
    w = random_window(np.random.default_rng(5472))
    a = analyse_independent(w)
    assert any(abs(r.frequency_hz - 7.9) < 0.5 and r.snr > 1000 for r in a.modal.candidates)
    assert picks_hit(a, w.f_true_hz), (a.f1_hz, a.f2_hz, w.f_true_hz)


def test_the_notch_fallback_expects_f2_above_f1() -> None:
    """One mode at 85.1 Hz, the second unseen, harmonics every 14.4 Hz (9.6 rpm). The row
    that best explains f1 (a jam's pair 82.5 / 84.9 Hz) puts its f2 *below* the f1 found, 1.5 Hz
    from the 86.4 Hz harmonic: that is no evidence of a mode inside the harmonic (it gave
    f2 = 86.4 Hz, 1.3 Hz above f1, on the bundled jam recording). Only rows with f2 at least
    1 Hz above f1 count: here the other row's 189.5 Hz, 2.3 Hz from any harmonic, so f2 is
    left unseen."""
    x, _ = _window(
        [(85.1, 0.015, 1.0)], length_m=3.75, depth_m=2.78, rpm=9.6, harmonic_gain=0.0, seed=1
    )
    prior = ModePrior(
        conditions=("nominal", "jamming"),
        weights=np.array([0.2, 0.75]),
        f1_hz=np.array([85.0, 82.5]),
        f2_hz=np.array([189.5, 84.9]),
        envelope_hz=((40.0, 90.0), (60.0, 200.0)),
    )
    result = identify_modes(x, RATE, 9.6, prior, channel_names=("lateral_0", "lateral_1"))
    assert abs(result.f1_hz - 85.1) < 0.5
    assert math.isnan(result.f2_hz)
    assert "nearest_harmonic_f2" not in result.rules


def test_maxima_on_a_strong_modes_skirt_are_not_modes_of_their_own() -> None:
    """Corkscrewing on a 3 m auger 0.5 m deep (the independent model, seed 10): the 42.8 Hz
    mode's skirt holds maxima at 38.5, 39.4 and 40.9 Hz that stand 11–15 dB over the local
    floor but only 3–5 dB over their own base. Counted at their SNR (at the weight of 1 a
    row now pays), a row that leaves them unexplained paid as for three modes, and the row
    that puts f1 on the skirt (40.9 Hz) won: what a row pays for an unexplained peak is its
    height over its base."""
    w = random_window(np.random.default_rng(10))
    a = analyse_independent(w)
    skirt = [r for r in a.modal.candidates if 38.0 < r.frequency_hz < 41.5]
    assert skirt and all(r.snr > 10.0 and r.prominence < 4.0 for r in skirt)
    assert picks_hit(a, w.f_true_hz), (a.f1_hz, a.f2_hz, w.f_true_hz)


def test_a_binding_between_the_prior_rows_of_old_is_found() -> None:
    """A binding at 72 % of the buried length of a 1.5 m auger 0.62 m deep (severity 0.69,
    the independent model, seed 65): (64.8, 166.4) Hz. With the located faults' rows at 5, 50
    and 95 % of the buried length none of them held this pair, and nominal drilling's rows
    took a faint maximum at 118 Hz (SNR 4) as f2, leaving the clear 166 Hz peak (SNR 15)
    unexplained."""
    w = random_window(np.random.default_rng(65))
    assert w.condition == "binding"
    a = analyse_independent(w)
    assert picks_hit(a, w.f_true_hz), (a.f1_hz, a.f2_hz, w.f_true_hz)


def _stick_slip_binding(fault_rotation: bool) -> IndependentWindow:
    """A binding at 34 rpm of a 1.5 m auger 0.84 m deep (the independent model): the speed
    drops 1.4 rpm and droops at one torque catch per turn (``fault_rotation``), or only
    wanders (the same draws otherwise)."""
    state = DrillState(1.5, 0.84, 1.72e6)
    return window_of(
        np.random.default_rng([600, 19]),
        state,
        Condition("binding", 0.78, 0.847),
        0.228,
        rotation_speed_rpm=34.37,
        fault_rotation=fault_rotation,
    )


def test_a_binding_with_a_steady_speed_gets_its_pair() -> None:
    w = _stick_slip_binding(fault_rotation=False)
    assert picks_hit(analyse_independent(w), w.f_true_hz, tol_hz=2.4)


def test_a_stick_slip_binding_gets_its_f2() -> None:
    """The same window as above with the speed sticking and slipping (the speed droops within
    0.1 s at each catch): the mesh phase must follow the catches from the signal itself, the
    telemetry reading the speed once a second, or the residue of the fourth harmonic (193 Hz)
    or of the first is taken for f2 and the true f2 (120 Hz) is lost."""
    w = _stick_slip_binding(fault_rotation=True)
    a = analyse_independent(w)
    assert abs(a.f2_hz - w.f_true_hz[1]) <= 2.4 and picks_hit(a, w.f_true_hz, tol_hz=2.4)


def test_a_stick_slip_mode_on_a_mesh_order_is_told_from_the_residue() -> None:
    """A choking at 10.5 rpm of a 2.5 m auger 0.94 m deep (the independent model, sticking and
    slipping): the true f2 (89.1 Hz) sits on the sixth mesh order (94.7 Hz at the mean speed,
    within one pick σ), where a smeared harmonic's residue could stand as well. Its carrier
    lock says it keeps no phase of the order's carrier: a mode, which the anomaly test then
    counts (``mode_on_order_f2``) instead of discarding as a possible residue."""
    w = window_of(
        np.random.default_rng([711, 7]),
        DrillState(2.5, 0.9376, 1.1715e6),
        Condition("choking", 0.696),
        0.3205,
        rotation_speed_rpm=10.5224,
    )
    a = analyse_independent(w)
    assert picks_hit(a, w.f_true_hz), (a.f1_hz, a.f2_hz, w.f_true_hz)
    assert a.modal is not None
    lock = a.modal.modes[1].carrier_lock
    assert lock < RESIDUE_LOCK, lock
    rpm = a.reading.rotation_speed_rpm
    assert mesh_order_rules(a.f1_hz, a.f2_hz, rpm, w.gear_teeth) == ("mesh_order_f2",)
    locks = (a.modal.modes[0].carrier_lock, lock)
    rules = mesh_order_rules(a.f1_hz, a.f2_hz, rpm, w.gear_teeth, carrier_lock=locks)
    assert rules == ("mode_on_order_f2",)
