"""The seven conditions: nominal limits, distinct signatures, validation."""

from __future__ import annotations

import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.models.faults import (
    CONDITIONS,
    REFERENCE_KAPPA_N_PER_M,
    Condition,
    DrillState,
    batch_frequencies_hz,
    beam_batch,
    natural_frequencies_hz,
    severity_from_spring,
    spring_from_severity,
)
from augerviz.models.tube import PAPER_KD_N_PER_M2

FAULTS = CONDITIONS[1:]


@pytest.mark.parametrize("fault", FAULTS)
@pytest.mark.parametrize(("length", "depth"), [(1.0, 0.3), (2.0, 0.7), (3.75, 2.77)])
def test_severity_zero_is_exactly_nominal(fault: str, length: float, depth: float) -> None:
    state = DrillState(length, depth)
    nominal = natural_frequencies_hz(state)
    # Identical up to the root solver's tolerance (xtol 1e-10 in α).
    np.testing.assert_allclose(
        natural_frequencies_hz(state, Condition(fault, 0.0)), nominal, rtol=1e-9
    )


def test_jam_strength_one_is_fixed_at_location() -> None:
    """s → 1 approaches the beam fixed at L′ (FE with the DOFs removed is in test_beam)."""
    state = DrillState(1.0, 0.5)
    fixed = natural_frequencies_hz(
        state, Condition("jamming", kz_n_per_m=np.inf, bz_nm_per_rad=np.inf, location_m=0.8)
    )
    by_strength = [
        natural_frequencies_hz(state, Condition("jamming", s, 0.8)) for s in (0.9, 0.99, 0.999, 1.0)
    ]
    gaps = [np.max(np.abs(f / fixed - 1)) for f in by_strength]
    assert gaps[-1] < 1e-12
    assert gaps[0] > gaps[1] > gaps[2] > gaps[3]


def test_frequencies_rise_with_severity_for_stiffening_faults() -> None:
    state = DrillState(2.0, 0.6)
    for fault in ("binding", "jamming", "bit_inclusion", "choking", "corkscrewing"):
        f1 = [natural_frequencies_hz(state, Condition(fault, s))[0] for s in (0, 0.3, 0.6, 0.9)]
        assert np.all(np.diff(f1) > 0), fault


def test_each_fault_has_its_own_signature() -> None:
    """The (Δf1, Δf2) shift vectors at full severity point in distinct directions."""
    state = DrillState(1.0, 0.5)
    nominal = natural_frequencies_hz(state, n_modes=2)
    shifts = {}
    for fault in FAULTS:
        f = natural_frequencies_hz(state, Condition(fault, 0.8), n_modes=2)
        shifts[fault] = np.log(f / nominal)
    names = list(shifts)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            va, vb = shifts[a], shifts[b]
            distinct_direction = abs(np.arctan2(va[1], va[0]) - np.arctan2(vb[1], vb[0])) > 0.05
            distinct_size = abs(np.linalg.norm(va) / np.linalg.norm(vb) - 1) > 0.2
            assert distinct_direction or distinct_size, (a, b, va, vb)


def test_spring_mapping_roundtrip() -> None:
    s = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    k = spring_from_severity(s, REFERENCE_KAPPA_N_PER_M)
    assert k[0] == 0 and np.isinf(k[-1])
    assert k[2] == pytest.approx(REFERENCE_KAPPA_N_PER_M)
    np.testing.assert_allclose(severity_from_spring(k, REFERENCE_KAPPA_N_PER_M), s)


def test_mixed_batch_keeps_row_order() -> None:
    names = [*list(FAULTS), "nominal"]
    batch = beam_batch(np.full(7, 1.5), np.full(7, 0.6), names, np.full(7, 0.7))
    together = batch_frequencies_hz(batch, 3)
    for i, name in enumerate(names):
        alone = natural_frequencies_hz(DrillState(1.5, 0.6), Condition(name, 0.7 * (i < 6)))
        np.testing.assert_allclose(together[i], alone, rtol=1e-9)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: DrillState(-1.0), "length"),
        (lambda: DrillState(1.0, 2.0), "greater than the auger length"),
        (lambda: DrillState(1.0, 0.1, kd_n_per_m2=-5), "kd"),
        (lambda: Condition("wobble"), "unknown"),
        (lambda: Condition("jamming", 1.5), "between 0 and 1"),
        (lambda: Condition("jamming", 0.5, 0.1).resolved(DrillState(1.0, 0.3)), "outside"),
    ],
)
def test_bad_input_is_named(make, message: str) -> None:
    with pytest.raises(InputError, match=message):
        make()


def test_the_hard_material_load_never_buckles_the_auger() -> None:
    """The compressive tip load of the hard-material model stays below buckling: the
    Wittrick–Williams count finds no mode below α = 0.01 (none unstable) at full severity,
    for any length and depth, soft soil included."""
    from augerviz.models.roots import mode_count

    counts = []
    for length in np.linspace(0.5, 4.0, 8):
        for depth in np.linspace(0.0, 0.99, 6) * length:
            for kd in (0.2e6, PAPER_KD_N_PER_M2):
                batch = beam_batch(length, depth, "hard_material", 1.0, kd_n_per_m2=kd)
                counts.append(mode_count(batch, [0.01])[0])
    assert np.all(np.isfinite(counts))
    assert not np.any(counts)
