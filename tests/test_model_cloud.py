"""The model cloud: what each condition predicts for the picked pair, between depth nodes."""

from __future__ import annotations

import numpy as np

from augerviz.diagnostics.database import observed_frequencies_hz
from augerviz.diagnostics.model_cloud import KD_FACTOR_RANGE, NOMINAL_KD_POINTS, condition_cloud
from augerviz.models.depth_nodes import depth_bracket
from augerviz.models.faults import beam_batch
from augerviz.models.tube import PAPER_KD_N_PER_M2

KD = PAPER_KD_N_PER_M2


def _nominal_hz(length_m: float, depth_m: float, kd_factor: float) -> np.ndarray:
    batch = beam_batch(length_m, depth_m, 0, kd_n_per_m2=KD * kd_factor)
    return observed_frequencies_hz(batch, np.array([0.25]))[0]


def test_cloud_follows_the_model_near_the_surface() -> None:
    """A 1 m auger 1.2 cm deep: the cloud's middle nominal point (κD at the geometric middle of
    its range) is within 1 % of the model solved there (the 5 cm grid interpolated between the
    free tip and 5 cm: 30 % low)."""
    cloud = condition_cloud(1.0, 0.012, 0.25, KD)
    got = np.exp(cloud.log_f_hz[NOMINAL_KD_POINTS // 2])
    middle = float(np.sqrt(np.prod(KD_FACTOR_RANGE)))
    assert np.allclose(got, _nominal_hz(1.0, 0.012, middle), rtol=0.01)


def test_no_value_between_two_different_modes() -> None:
    """fault_tour's auger (1.5 m, LDV at 0.25 m) near 60 cm deep, κD × 1.4: the second seen
    mode switches from 97 Hz to 146 Hz between two depth nodes. Interpolating gave 99–121 Hz,
    no mode at all (a nominal window at 60.1 cm then looked 4 % off nominal and was flagged);
    the cloud holds one of the two modes: the one the laser sees at the interpolated
    observabilities."""
    lo, hi, _ = depth_bracket(0.61)
    below, above = (_nominal_hz(1.5, d / 1000, 1.4)[1] for d in (lo, hi))
    assert above > 1.3 * below  # the switch the test is about
    for depth in np.linspace(lo / 1000, hi / 1000, 7):
        f2 = np.exp(condition_cloud(1.5, float(depth), 0.25, KD).log_f_hz[NOMINAL_KD_POINTS - 1, 1])
        assert min(abs(f2 / below - 1), abs(f2 / above - 1)) < 0.01, (depth, f2)


def test_every_nominal_point_is_a_mode_of_the_model_at_its_kd() -> None:
    """Between two solved κD the fine nominal points were interpolated slot by slot: where the
    second seen mode switches between them (2 m auger 0.889 m deep, κD × 0.72–0.8; 3 m at
    2.393 m, κD × 0.8–0.9) the cloud held 90–99 Hz where the model sees 103 / 111 Hz, no mode
    at all. Now every mode and its observability are interpolated and what the laser sees is
    read off them: each point within 1 % of the model solved at its κD and depth."""
    fine = np.exp(np.linspace(*np.log(KD_FACTOR_RANGE), NOMINAL_KD_POINTS))
    for length, depth in ((2.0, 0.889), (3.0, 2.393)):
        cloud = condition_cloud(length, depth, 0.25, KD)
        got = np.exp(cloud.log_f_hz[:NOMINAL_KD_POINTS])
        batch = beam_batch(
            np.full(fine.size, length), np.full(fine.size, depth), 0, kd_n_per_m2=KD * fine
        )
        exact = observed_frequencies_hz(batch, np.full(fine.size, 0.25))
        assert np.allclose(got, exact, rtol=0.01), (length, depth)
