"""The general exact solver against Eq. (5), a finite-element model and its own limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz import _roots
from augerviz.beam import (
    BeamBatch,
    characteristic_determinant,
    compiled_determinant,
    fundamental_matrix,
    natural_alphas,
)
from augerviz.closedform import base_frequencies_hz
from augerviz.faults import (
    CONDITIONS,
    Condition,
    DrillState,
    batch_frequencies_hz,
    beam_batch,
    natural_frequencies_hz,
    state_batch,
)
from augerviz.tube import DEFAULT_TUBE
from fe_reference import FEBeam, fe_from_batch

EI = DEFAULT_TUBE.flexural_rigidity_nm2
M = DEFAULT_TUBE.mass_per_length_kg_per_m


def test_hollow_tube_base_model_gives_paper_frequencies() -> None:
    f = natural_frequencies_hz(DrillState(1.0, 0.0), n_modes=2)
    assert f == pytest.approx([9.0, 94.7], abs=0.05)


@settings(max_examples=40, deadline=None)
@given(
    ks=st.floats(1e3, 1e8),
    bs=st.floats(10.0, 1e6),
    length=st.floats(0.5, 4.0),
)
def test_general_solver_matches_closed_form_eq5(ks: float, bs: float, length: float) -> None:
    closed = base_frequencies_hz(ks, bs, length, n_modes=2)
    general = natural_frequencies_hz(
        DrillState(length, 0.0, ks_n_per_m=ks, bs_nm_per_rad=bs), n_modes=2
    )
    np.testing.assert_allclose(general, closed, rtol=1e-6)


@pytest.mark.parametrize("p", [0.0, 1.3, -2.0])
@pytest.mark.parametrize("q", [-400.0, -1.0, 0.0, 1e-9, 0.4225, 50.0])
def test_fundamental_matrix_solves_the_ode(p: float, q: float) -> None:
    """Φ(0) = I and Φ' = AΦ with the companion matrix of U'''' + pU'' + qU = 0,
    including the coincident-root case q = p²/4 (0.4225 for p = 1.3)."""
    x = np.linspace(0.0, 1.0, 41)
    phi = fundamental_matrix(p, q, x)
    np.testing.assert_allclose(phi[0], np.eye(4), atol=1e-14)
    A = np.zeros((4, 4))
    A[0, 1] = A[1, 2] = A[2, 3] = 1.0
    A[3, 0], A[3, 2] = -q, -p
    h = 1e-6
    dphi = (fundamental_matrix(p, q, x[1:-1] + h) - fundamental_matrix(p, q, x[1:-1] - h)) / (2 * h)
    scale = np.max(np.abs(phi)) + 1.0
    np.testing.assert_allclose(dphi, A @ phi[1:-1], atol=2e-6 * scale)


def test_alpha4_equal_d_boundary_is_continuous() -> None:
    """Across μα⁴ = D the impulse solution switches branch; Φ must not jump or blow up."""
    qs = np.array([-1e-7, -1e-12, 0.0, 1e-12, 1e-7])
    phi = fundamental_matrix(0.0, qs, 0.7)
    assert np.all(np.isfinite(phi))
    np.testing.assert_allclose(phi, np.broadcast_to(phi[2], phi.shape), rtol=0, atol=1e-6)


def _fe(state: DrillState, zones=(), springs=()) -> FEBeam:
    return FEBeam(
        state.length_m,
        EI,
        M,
        zones=[(state.surface_m, state.length_m + 1e-12, state.kd_n_per_m2, 1.0, 0.0), *zones],
        springs=[(0.0, state.ks_n_per_m, state.bs_nm_per_rad), *springs],
    )


@pytest.mark.parametrize(
    ("length", "depth"), [(1.0, 0.0), (1.0, 0.1), (1.0, 0.3), (2.0, 0.5), (3.75, 2.77), (4.0, 1.0)]
)
def test_nominal_model_matches_finite_elements(length: float, depth: float) -> None:
    state = DrillState(length, depth)
    exact = natural_frequencies_hz(state, n_modes=3)
    fe = _fe(state).frequencies_hz(n_elements=48, n_modes=3)
    np.testing.assert_allclose(exact, fe, rtol=5e-3)


@pytest.mark.parametrize(
    ("length", "depth", "strength", "location"),
    [(1.0, 0.5, 0.3, 0.8), (1.0, 0.5, 0.9, 0.6), (2.0, 0.7, 0.6, 1.5), (2.0, 0.5, 1.0, 1.7)],
)
def test_jammed_model_matches_finite_elements(
    length: float, depth: float, strength: float, location: float
) -> None:
    from augerviz.faults import (
        REFERENCE_BETA_NM_PER_RAD,
        REFERENCE_KAPPA_N_PER_M,
        spring_from_severity,
    )

    state = DrillState(length, depth)
    exact = natural_frequencies_hz(state, Condition("jamming", strength, location), n_modes=3)
    kz = float(spring_from_severity(strength, REFERENCE_KAPPA_N_PER_M))
    bz = float(spring_from_severity(strength, REFERENCE_BETA_NM_PER_RAD))
    fe = _fe(state, springs=[(location, kz, bz)]).frequencies_hz(n_elements=60, n_modes=3)
    np.testing.assert_allclose(exact, fe, rtol=5e-3)


def test_axially_loaded_segments_match_finite_elements() -> None:
    """Compression with a tip support, and tension, through the geometric stiffness."""
    state = DrillState(2.0, 0.6)
    for condition in (
        Condition("hard_material", axial_load_n=400.0, severity=0.5),
        Condition("corkscrewing", severity=0.8),
    ):
        b = state_batch(state, condition)
        zones = [
            (0.0, state.surface_m, 0.0, 1.0, b.segment_compression_n[0, 0]),
            (state.surface_m, 2.0 + 1e-12, state.kd_n_per_m2, 1.0, b.segment_compression_n[0, 1]),
        ]
        springs = [
            (0.0, state.ks_n_per_m, state.bs_nm_per_rad),
            (2.0, b.tip_translational_n_per_m[0], b.tip_rotational_nm_per_rad[0]),
        ]
        fe = FEBeam(2.0, EI, M, zones=zones, springs=springs).frequencies_hz(60, 3)
        exact = natural_frequencies_hz(state, condition)
        np.testing.assert_allclose(exact, fe, rtol=5e-3)


def test_batch_equals_one_by_one() -> None:
    rng = np.random.default_rng(3)
    lengths = rng.uniform(1.0, 4.0, 12)
    depths = rng.uniform(0.0, 1.0, 12) * lengths
    from augerviz.faults import batch_frequencies_hz, beam_batch

    batch = beam_batch(lengths, depths, "nominal")
    together = batch_frequencies_hz(batch, 3)
    for i in range(12):
        alone = natural_frequencies_hz(DrillState(lengths[i], depths[i]))
        np.testing.assert_allclose(together[i], alone, rtol=1e-9)


def test_infinite_spring_is_the_limit_of_finite_ones() -> None:
    state = DrillState(1.0, 0.5)
    fixed = natural_frequencies_hz(state, Condition("jamming", 1.0, 0.75))
    near = natural_frequencies_hz(state, Condition("jamming", 1.0 - 1e-7, 0.75))
    np.testing.assert_allclose(near, fixed, rtol=1e-4)


def test_zero_length_segments_change_nothing() -> None:
    kw = dict(
        length_m=1.5,
        flexural_rigidity_nm2=EI,
        mass_per_length_kg_per_m=M,
        segment_foundation_n_per_m2=[[0.0, 1e6, 1e6]],
        segment_mass_ratio=1.0,
        segment_compression_n=0.0,
        head_translational_n_per_m=712e3,
        head_rotational_nm_per_rad=4706.0,
        tip_translational_n_per_m=0.0,
        tip_rotational_nm_per_rad=0.0,
        joint_translational_n_per_m=0.0,
        joint_rotational_nm_per_rad=0.0,
    )
    a = natural_alphas(BeamBatch.from_arrays(segment_fraction=[[0.6, 0.4, 0.0]], **kw))
    b = natural_alphas(BeamBatch.from_arrays(segment_fraction=[[0.6, 0.0, 0.4]], **kw))
    np.testing.assert_allclose(a, b, rtol=1e-10)


# The compiled root scan (_roots.c): the same determinant, and no lost roots.


@settings(max_examples=80, deadline=None)
@given(
    condition=st.sampled_from(CONDITIONS),
    length=st.floats(0.5, 4.0),
    depth_fraction=st.floats(0.0, 1.0),
    severity=st.floats(0.0, 1.0),
    location_fraction=st.floats(0.0, 1.0),
    alpha=st.floats(0.05, 30.0),
)
def test_compiled_determinant_is_the_numpy_one(
    *,
    condition: str,
    length: float,
    depth_fraction: float,
    severity: float,
    location_fraction: float,
    alpha: float,
) -> None:
    depth = depth_fraction * length
    location = length - location_fraction * depth
    batch = beam_batch(length, depth, condition, severity, location)
    compiled = compiled_determinant(batch, [alpha])
    numpy = characteristic_determinant(batch, [alpha])[0]
    # Columns are scaled to unit norm, so |det| ≤ 1 (Hadamard) and 1e-9 is rounding.
    np.testing.assert_allclose(compiled, numpy, rtol=1e-7, atol=1e-9)


#: Beams where a uniform scan of det G in steps of 0.08 (the solver before the compiled one)
#: lost modes: two roots inside one step, next to the foundation resonance μα⁴ = D (nominal,
#: choking) or split by a jam or a binding contact.
HARD_CASES = [
    ("nominal", 3.96, 3.69, 0.0, None),
    ("choking", 3.59, 2.74, 0.5, None),
    ("binding", 2.97, 2.01, 0.49, 1.65),
    ("jamming", 1.51, 0.87, 0.99, 0.89),
    ("jamming", 2.45, 1.43, 0.57, 1.87),
]


@pytest.mark.parametrize(("fault", "length", "depth", "severity", "location"), HARD_CASES)
def test_close_pairs_of_modes_are_all_found(
    fault: str, length: float, depth: float, severity: float, location: float | None
) -> None:
    state, condition = DrillState(length, depth), Condition(fault, severity, location)
    exact = natural_frequencies_hz(state, condition)
    fe = fe_from_batch(state_batch(state, condition)).frequencies_hz(300, 3)
    np.testing.assert_allclose(exact, fe, rtol=1e-5)


def test_a_pair_inside_one_scan_step_is_found_by_the_dip_search() -> None:
    """Roots 0.035 apart in α, scanned in steps of 1: no grid point falls between them, so
    only the search of the dip in |det G| can find both."""
    batch = state_batch(DrillState(1.51, 0.87), Condition("jamming", 0.99, 0.89))
    fine = natural_alphas(batch, 3, step=0.01, max_step=0.01, band_step=0.05)
    coarse = natural_alphas(batch, 3, step=1.0, max_step=1.0)
    assert fine[0, 1] - fine[0, 0] < 0.04
    np.testing.assert_allclose(coarse, fine, rtol=1e-9)


def test_random_sets_of_every_condition_match_finite_elements() -> None:
    rng = np.random.default_rng(2026)
    n = 4 * len(CONDITIONS)
    length = rng.uniform(0.5, 4.0, n)
    depth = rng.uniform(0.0, 1.0, n) * length
    location = length - rng.uniform(0.0, 1.0, n) * depth
    condition = np.repeat(CONDITIONS, 4)
    batch = beam_batch(length, depth, condition, rng.uniform(0.0, 1.0, n), location)
    exact = batch_frequencies_hz(batch, 3)
    for i in range(n):
        fe = fe_from_batch(batch, i).frequencies_hz(300, 3)
        np.testing.assert_allclose(exact[i], fe, rtol=2e-4, err_msg=f"{condition[i]} row {i}")


def test_root_finder_rejects_malformed_input() -> None:
    batch = state_batch(DrillState(1.0, 0.3), Condition())
    rows = batch.nondimensional()
    with pytest.raises(ValueError, match="n_modes"):
        natural_alphas(batch, 0)
    with pytest.raises(ValueError, match="out"):
        _roots.natural_alphas(rows, 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, np.empty((1, 2)))
    with pytest.raises(ValueError, match="whole number of rows"):
        _roots.natural_alphas(rows[:, :-1], 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, np.empty(3))
    with pytest.raises(ValueError, match="positive"):
        _roots.natural_alphas(rows, 3, 3, -0.16, 0.32, 0.4, 40.0, 1e-10, np.empty((1, 3)))
    bad = rows.copy()
    bad[0, 1] = np.nan
    out = np.zeros((1, 3))
    _roots.natural_alphas(bad, 3, 3, 0.16, 0.32, 0.4, 40.0, 1e-10, out)
    assert np.isnan(out).all()


def test_roots_past_alpha_max_are_nan() -> None:
    batch = state_batch(DrillState(1.0, 0.3), Condition())
    alphas = natural_alphas(batch, 3, alpha_max=3.5)
    assert np.isfinite(alphas[0, 0]) and np.isnan(alphas[0, 1:]).all()
