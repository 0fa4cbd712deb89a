"""The anomaly test: calibrated on nominal windows over the κD range, robust to pick errors,
quick on faults that move the modes, honest where two frequencies cannot tell faults apart."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from augerviz.diagnostics.anomaly import (
    AnomalyModel,
    assess_picks,
    assess_window,
    finite_picks,
    mesh_order_rules,
    nominal_shift,
)
from augerviz.diagnostics.database import observed_frequencies_hz
from augerviz.diagnostics.model_cloud import KD_FACTOR_RANGE, ConditionCloud, condition_cloud
from augerviz.diagnostics.persistence import PersistenceFilter
from augerviz.models.faults import CONDITIONS, beam_batch
from augerviz.models.tube import PAPER_KD_N_PER_M2

SENSOR_M = 0.25
STATES = ((1.0, 0.3), (2.0, 0.5), (2.5, 1.8))


def _nominal_hz(length: float, depth: float, kd_factor: np.ndarray) -> np.ndarray:
    n = kd_factor.size
    batch = beam_batch(
        np.full(n, length), np.full(n, depth), 0, kd_n_per_m2=PAPER_KD_N_PER_M2 * kd_factor
    )
    return observed_frequencies_hz(batch, np.full(n, SENSOR_M))


def _draw_kd(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.exp(rng.uniform(*np.log(KD_FACTOR_RANGE), n))


def _noisy(
    rng: np.random.Generator, f: np.ndarray, sigma: float, wrong: float, band: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Picks with relative noise ``sigma``; a share ``wrong`` of them anywhere in the band,
    flagged as the nearest-harmonic fallback (as the picker does) half of the time."""
    x = f * np.exp(sigma * rng.standard_normal(f.shape))
    bad = rng.uniform(size=f.shape) < wrong
    x[bad] = np.exp(rng.uniform(*np.log(band), bad.sum()))
    flagged = bad & (rng.uniform(size=f.shape) < 0.5)
    return x, flagged


def _rules(flagged: np.ndarray) -> tuple[str, ...]:
    return tuple(f"nearest_harmonic_f{i + 1}" for i in range(2) if flagged[i])


def _sample_cloud(rng: np.random.Generator, cloud: ConditionCloud, condition: int) -> np.ndarray:
    rows = np.flatnonzero((cloud.condition == condition) & (cloud.weight > 0))
    k = rng.choice(rows, p=cloud.weight[rows] / cloud.weight[rows].sum())
    return np.exp(cloud.log_f_hz[k])


def test_window_probability_is_calibrated_under_its_model() -> None:
    """Drawn from the generative model of (A1) — nominal with κD from its range or a fault
    of the model cloud, picks from the pick model — the fraction anomalous in each probability
    bin matches the mean probability."""
    rng = np.random.default_rng(3)
    model = AnomalyModel()
    noise = model.noise
    p, label = [], []
    for length, depth in STATES:
        cloud = condition_cloud(length, depth, SENSOR_M, PAPER_KD_N_PER_M2)
        finite = cloud.weight > 0
        band = (
            np.exp(cloud.log_f_hz[finite].min()) * noise.band_factor[0],
            np.exp(cloud.log_f_hz[finite].max()) * noise.band_factor[1],
        )
        for _ in range(700):
            anomalous = rng.uniform() < model.prior_anomalous
            if anomalous and rng.uniform() < model.unknown_share:
                f = np.exp(rng.uniform(*np.log(band), 2))
            else:
                f = _sample_cloud(rng, cloud, int(rng.integers(1, 7)) if anomalous else 0)
            if rng.uniform() < noise.split_probability:
                d = noise.split_width
                x = f[0] * np.exp(np.array([-rng.uniform(0, d), rng.uniform(0, d)]))
            else:
                sig = noise.sigma(np.log(f))
                x = f * np.exp(sig * rng.standard_normal(2))
                bad = rng.uniform(size=2) < noise.error_probability
                x[bad] = np.exp(rng.uniform(*np.log(band), bad.sum()))
            p.append(assess_picks(x[0], x[1], cloud, model).window_probability)
            label.append(anomalous)
    p_arr, y = np.array(p), np.array(label, float)
    edges = np.array([0.0, 0.1, 0.3, 0.7, 0.9, 1.0 + 1e-9])
    for lo, hi in itertools.pairwise(edges):
        sel = (p_arr >= lo) & (p_arr < hi)
        if sel.sum() >= 60:
            assert abs(y[sel].mean() - p_arr[sel].mean()) < 0.08, (lo, hi, sel.sum())
    brier = np.mean((p_arr - y) ** 2)
    assert brier < 0.5 * y.mean() * (1 - y.mean())  # far better than the prior alone


def _walk_kd(rng: np.random.Generator, n: int, step: float) -> np.ndarray:
    """A soil's κD over ``n`` windows: drawn from its range, then a random walk of ``step``
    (log) per window, reflected at the range's edges."""
    lo, hi = np.log(KD_FACTOR_RANGE)
    x = rng.uniform(lo, hi) + np.cumsum(np.r_[0.0, step * rng.standard_normal(n - 1)])
    x = np.abs((x - lo) % (2 * (hi - lo)) - (hi - lo))  # reflect into [0, hi - lo]
    return np.exp(lo + (hi - lo) - x)


@pytest.mark.parametrize(("sigma", "wrong"), [(0.015, 0.02), (0.03, 0.04)])
def test_false_alarms_on_nominal_windows_with_kd_drawn_from_its_range(
    sigma: float, wrong: float
) -> None:
    """Nominal windows with a continuous κD (not the model's grid) and a pick noise other than
    the model's, ≤ 5 % anomalous: each window alone and the band filter with κD drawn afresh
    every window; the whole filter (it tracks κD) on soils that walk 1.5 % per window."""
    rng = np.random.default_rng(11)
    alone = band = filtered = total = 0
    for length, depth in STATES:
        kd = _draw_kd(rng, 60)
        f = _nominal_hz(length, depth, kd)
        band_hz = (0.5 * f.min(), 3.0 * f.max())
        for run in range(3):
            hmm, tracked = PersistenceFilter(), PersistenceFilter()
            walk = _nominal_hz(length, depth, _walk_kd(rng, f.shape[0], 0.015))
            for row, soil in zip(f, walk, strict=True):
                a, b = (
                    assess_window(
                        x[0],
                        x[1],
                        depth_m=depth,
                        length_m=length,
                        sensor_position_m=SENSOR_M,
                        kd_n_per_m2=PAPER_KD_N_PER_M2,
                        rules=_rules(flagged),
                    )
                    for x, flagged in (
                        _noisy(rng, row, sigma, wrong, band_hz),
                        _noisy(rng, soil, sigma, wrong, band_hz),
                    )
                )
                assert a is not None and b is not None
                alone += a.window_probability >= 0.5
                hmm.observe(a)
                band += hmm.band_probability >= 0.5
                filtered += tracked.observe(b) >= 0.5
                total += 1
            del run
    assert alone / total <= 0.05
    assert band / total <= 0.05
    assert filtered / total <= 0.05


def test_a_new_soil_layer_costs_at_most_one_window() -> None:
    """κD stepping by ±25–35 % between two windows (a new layer) is nominal drilling: the κD
    track may flag the step's window, never the ones after it."""
    rng = np.random.default_rng(4)
    for length, depth in STATES:
        cloud = condition_cloud(length, depth, SENSOR_M, PAPER_KD_N_PER_M2)
        for before, after in ((0.75, 1.25), (1.25, 0.75), (0.65, 1.35)):
            f = _nominal_hz(length, depth, np.array([before] * 12 + [after] * 12))
            hmm = PersistenceFilter()
            flags = []
            for row in f:
                x = row * np.exp(0.015 * rng.standard_normal(2))
                flags.append(hmm.observe(assess_picks(x[0], x[1], cloud)) >= 0.5)
            assert not any(flags[:12]) and not any(flags[13:]), (length, depth, before, after)


def test_nominal_drift_within_the_kd_range_is_not_flagged() -> None:
    """κD drifting across its whole range over 30 windows moves f1 and f2 by several per cent;
    that is nominal drilling, never an anomaly."""
    length, depth = 2.5, 1.8
    f = _nominal_hz(length, depth, np.exp(np.linspace(*np.log(KD_FACTOR_RANGE), 30)))
    assert np.max(np.abs(np.log(f[-1] / f[0]))) > 0.05
    rng = np.random.default_rng(5)
    hmm = PersistenceFilter()
    for row in f:
        x = row * np.exp(0.01 * rng.standard_normal(2))
        a = assess_window(
            x[0],
            x[1],
            depth_m=depth,
            length_m=length,
            sensor_position_m=SENSOR_M,
            kd_n_per_m2=PAPER_KD_N_PER_M2,
        )
        assert a is not None
        assert hmm.observe(a) < 0.5


def test_a_fault_that_moves_the_modes_3_percent_is_flagged_within_two_windows() -> None:
    """Choking at s = 0.3 on a 2 m auger at 0.5 m moves the modes ≥ 3 % off the nominal band;
    after ten nominal windows the onset is flagged in the first or second window."""
    length, depth = 2.0, 0.5
    cloud = condition_cloud(length, depth, SENSOR_M, PAPER_KD_N_PER_M2)
    batch = beam_batch(length, depth, "choking", 0.3, kd_n_per_m2=PAPER_KD_N_PER_M2)
    fault = observed_frequencies_hz(batch, np.array([SENSOR_M]))[0]
    assert nominal_shift(np.log(fault), cloud) >= 0.03
    nominal = _nominal_hz(length, depth, np.array([1.0]))[0]
    rng = np.random.default_rng(8)
    delays = []
    for _ in range(20):
        hmm = PersistenceFilter()
        for _ in range(10):
            x = nominal * np.exp(0.01 * rng.standard_normal(2))
            assert hmm.observe(assess_picks(x[0], x[1], cloud)) < 0.5
        for k in range(1, 3):
            x = fault * np.exp(0.01 * rng.standard_normal(2))
            if hmm.observe(assess_picks(x[0], x[1], cloud)) >= 0.5:
                delays.append(k)
                break
    assert len(delays) == 20


def test_a_wrong_pick_flagged_as_fallback_is_not_an_anomaly() -> None:
    """f2 set to a far harmonic by the picker's own fallback (its rule says so): the window
    stays nominal."""
    length, depth = 1.5, 0.6
    f1, _ = _nominal_hz(length, depth, np.array([1.0]))[0]
    kwargs = {
        "depth_m": depth,
        "length_m": length,
        "sensor_position_m": SENSOR_M,
        "kd_n_per_m2": PAPER_KD_N_PER_M2,
    }
    a = assess_window(f1, 330.0, rules=("nearest_harmonic_f2",), **kwargs)
    assert a is not None and a.window_probability < 0.2


def test_a_pick_on_a_gear_mesh_order_is_named() -> None:
    """57 rpm and 90 teeth: mesh lines at 85.5, 171, 256.5 Hz … A pick within one pick σ of
    one (2.5 % + 0.4 Hz) is named, a pick between two orders is not."""
    assert mesh_order_rules(40.0, 171.8, 57.0, 90) == ("mesh_order_f2",)
    assert mesh_order_rules(86.0, 120.0, 57.0, 90) == ("mesh_order_f1",)
    assert mesh_order_rules(40.0, 128.0, 57.0, 90) == ()
    assert mesh_order_rules(40.0, 171.0, math.nan, 90) == ()
    assert mesh_order_rules(40.0, 171.0, 0.0, 90) == ()


def test_a_mode_on_a_gear_mesh_order_is_told_from_the_order_residue() -> None:
    """The same picks with their carrier locks measured: a pick on an order whose band keeps
    no phase of the carrier is a mode on the order (``mode_on_order``), and counts; a locked
    one, or one not measured, stays the possible residue."""
    assert mesh_order_rules(40.0, 171.8, 57.0, 90, carrier_lock=(math.nan, 0.1)) == (
        "mode_on_order_f2",
    )
    assert mesh_order_rules(40.0, 171.8, 57.0, 90, carrier_lock=(0.1, 0.9)) == ("mesh_order_f2",)
    assert mesh_order_rules(86.0, 171.8, 57.0, 90, carrier_lock=(0.7, 0.2)) == (
        "mesh_order_f1",
        "mode_on_order_f2",
    )


def test_an_anomaly_explained_only_by_a_pick_on_a_mesh_order_is_not_evidence() -> None:
    """The true f1 and, for f2, a residue of the gear mesh 30 % above the nominal mode: taken at
    face value the window is anomalous (a fault mode explains it); the rpm says the pick sits on
    the mesh's second order, so it says nothing and f1, nominal, decides. The same pick away from
    any mesh order stays anomalous (the rule is about where the mesh lines fall)."""
    length, depth = 1.5, 0.6
    f1, f2 = _nominal_hz(length, depth, np.array([1.0]))[0]
    f2_off = 1.3 * f2
    kwargs = {
        "depth_m": depth,
        "length_m": length,
        "sensor_position_m": SENSOR_M,
        "kd_n_per_m2": PAPER_KD_N_PER_M2,
    }
    face = assess_window(f1, f2_off, **kwargs)
    assert face is not None and face.window_probability > 0.5
    rpm_on = 60.0 * f2_off / (2 * 90)  # the mesh's second order on the pick
    rules = mesh_order_rules(f1, f2_off, rpm_on, 90)
    assert "mesh_order_f2" in rules
    on_mesh = assess_window(f1, f2_off, rules=rules, **kwargs)
    assert on_mesh is not None and on_mesh.window_probability < 0.5
    rpm_off = 60.0 * f2_off / (2.5 * 90)  # the pick half-way between two orders
    assert mesh_order_rules(f1, f2_off, rpm_off, 90) == ()


@pytest.mark.parametrize("picks", [(None, 80.0), (math.nan, 80.0), (50.0, None), (50.0, 0.0)])
def test_null_picks_give_no_assessment(picks: tuple[float | None, float | None]) -> None:
    assert not finite_picks(*picks)
    a = assess_window(
        *picks,
        depth_m=0.5,
        length_m=1.5,
        sensor_position_m=SENSOR_M,
        kd_n_per_m2=PAPER_KD_N_PER_M2,
    )
    assert a is None


def test_confidence_is_low_where_two_conditions_predict_the_same_frequencies() -> None:
    """Hard material and corkscrewing shifting the modes by well under 1 % (the issue's short
    augers): whichever is decided, the confidence is about 1/3 and the other two (with
    nominal) are named as alternatives."""
    base = np.log(np.array([60.0, 150.0]))
    points, conds, sev = [], [], []
    for k, _ in enumerate(CONDITIONS):
        shift = {0: 0.0, 5: -0.004, 6: 0.004}.get(k, 0.3 + 0.1 * k)
        for s in (0.6, 0.9):
            points.append(base + shift * s)
            conds.append(k)
            sev.append(0.0 if k == 0 else s)
    cond = np.array(conds)
    cloud = ConditionCloud(cond, np.array(sev), np.array(points), np.full(cond.size, 0.5))
    a = assess_picks(60.0, 150.0, cloud)
    for name in ("hard_material", "corkscrewing", "nominal"):
        confidence, alternatives = a.confidence_of(name)
        assert confidence < 0.4
        assert set(alternatives) == {"hard_material", "corkscrewing", "nominal"} - {name}
    # A jam that moves the modes far is told apart.
    jam = np.exp(base + 0.3 + 0.4 * 0.9)
    confidence, alternatives = assess_picks(*jam, cloud).confidence_of("jamming")
    assert confidence > 0.9 and alternatives == ()


def test_corkscrewing_on_a_short_auger_is_not_told_from_nominal() -> None:
    length, depth = 1.0, 0.3
    batch = beam_batch(length, depth, "corkscrewing", 1.0, kd_n_per_m2=PAPER_KD_N_PER_M2)
    f = observed_frequencies_hz(batch, np.array([SENSOR_M]))[0]
    a = assess_window(
        *f,
        depth_m=depth,
        length_m=length,
        sensor_position_m=SENSOR_M,
        kd_n_per_m2=PAPER_KD_N_PER_M2,
    )
    assert a is not None
    assert a.window_probability < 0.5
    confidence, alternatives = a.confidence_of("corkscrewing")
    assert confidence < 0.6 and "nominal" in alternatives


def test_model_noise_is_configurable() -> None:
    wide = AnomalyModel()
    narrow = replace(wide, noise=replace(wide.noise, relative_sigma=0.005))
    cloud = condition_cloud(2.0, 0.5, SENSOR_M, PAPER_KD_N_PER_M2)
    f = _nominal_hz(2.0, 0.5, np.array([1.0]))[0] * np.array([1.02, 0.98])
    assert (
        assess_picks(*f, cloud, narrow).likelihood_ratio
        > assess_picks(*f, cloud, wide).likelihood_ratio
    )
