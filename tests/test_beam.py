"""The general exact solver against Eq. (5), a finite-element model and its own limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from augerviz.models.beam import BeamBatch
from augerviz.models.closedform import base_frequencies_hz
from augerviz.models.faults import (
    Condition,
    DrillState,
    batch_frequencies_hz,
    beam_batch,
    natural_frequencies_hz,
    state_batch,
)
from augerviz.models.roots import natural_alphas
from augerviz.models.tube import DEFAULT_TUBE
from helpers.fe_reference import FEBeam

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
    from augerviz.models.faults import (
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
