"""The off-line database of Sec. III.D.3: sampling, exact frequencies, HDF5 round trip."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from augerviz.diagnostics.database import (
    COLUMNS,
    DatabaseSpec,
    bank_targets,
    build_database,
    joint_labels,
    model_constants,
    nominal_reference_table,
    observed_frequencies_hz,
    sample_parameters,
    sensor_positions_m,
    split_rows,
)
from augerviz.diagnostics.database_file import read_database, write_database
from augerviz.errors import InputError
from augerviz.models.faults import (
    CONDITIONS,
    Condition,
    DrillState,
    natural_frequencies_hz,
    state_batch,
)
from augerviz.models.tube import DEFAULT_TUBE


@pytest.fixture(scope="module")
def tiny():
    return build_database(DatabaseSpec(rows_per_condition=40, seed=3), progress=False)


def test_sampling_is_seeded_and_in_range() -> None:
    spec = DatabaseSpec(rows_per_condition=2000, seed=5)
    a, b = sample_parameters(spec), sample_parameters(spec)
    for key in COLUMNS[:5]:
        np.testing.assert_array_equal(a[key], b[key])
    other = sample_parameters(DatabaseSpec(rows_per_condition=2000, seed=6))
    assert not np.array_equal(a["length_m"], other["length_m"])
    assert len(a) == 2000 * len(CONDITIONS)
    assert a["length_m"].min() >= 1.0 and a["length_m"].max() <= 4.0
    eps = a.embedded_fraction
    assert eps.min() >= 0.0 and eps.max() <= 1.0 and eps.max() > 0.99 and eps.min() < 0.001
    # extra density at small embedded fractions (uniform would give 0.2)
    assert np.mean(eps < 0.2) > 0.25
    lo, hi = spec.kd_range_n_per_m2
    assert a["kd_n_per_m2"].min() >= lo and a["kd_n_per_m2"].max() <= hi
    assert lo == pytest.approx(0.6 * 1333e3) and hi == pytest.approx(1.4 * 1333e3)


def test_severity_and_location_sampling() -> None:
    db = sample_parameters(DatabaseSpec(rows_per_condition=1000, seed=1))
    assert np.all(db.rows_of("nominal")["severity"] == 0.0)
    for name in CONDITIONS[1:]:
        s = db.rows_of(name)["severity"]
        assert s.min() == 0.0 and s.max() == 1.0
        assert np.sum(s == 0.0) == 50 and np.sum(s == 1.0) == 50  # explicit endpoints
        assert 0.4 < s.mean() < 0.6
    for name in ("binding", "jamming"):
        part = db.rows_of(name)
        loc, length, depth = part["location_m"], part["length_m"], part["depth_m"]
        assert np.all((loc >= length - depth - 1e-12) & (loc <= length + 1e-12))
    assert np.all(np.isnan(db.rows_of("choking")["location_m"]))


def test_condition_streams_are_independent() -> None:
    full = sample_parameters(DatabaseSpec(rows_per_condition=100, seed=2))
    part = sample_parameters(
        DatabaseSpec(rows_per_condition=100, seed=2, conditions=("nominal", "jamming"))
    )
    for key in COLUMNS[:5]:
        np.testing.assert_array_equal(full.rows_of("jamming")[key], part.rows_of("jamming")[key])


def test_frequencies_are_the_exact_models(tiny) -> None:
    assert all(np.isfinite(tiny[k]).all() for k in COLUMNS[5:])
    rng = np.random.default_rng(0)
    for i in rng.choice(len(tiny), 8, replace=False):
        name = CONDITIONS[tiny.condition[i]]
        loc = tiny["location_m"][i]
        state = DrillState(tiny["length_m"][i], tiny["depth_m"][i], tiny["kd_n_per_m2"][i])
        cond = Condition(name, tiny["severity"][i], None if np.isnan(loc) else loc)
        # What the LDV sees: the observed modes at the row's sensor position.
        sensor = sensor_positions_m(np.array([state.length_m]), np.array([state.depth_m]))
        f = observed_frequencies_hz(state_batch(state, cond), sensor)[0]
        assert [tiny["f1_hz"][i], tiny["f2_hz"][i]] == pytest.approx(f, rel=1e-9)
        f0 = observed_frequencies_hz(state_batch(state, Condition()), sensor)[0]
        assert [tiny["f1_nominal_hz"][i], tiny["f2_nominal_hz"][i]] == pytest.approx(f0, rel=1e-9)
        model = natural_frequencies_hz(state, cond, 6)
        assert np.isin(np.round(f, 6), np.round(model, 6)).all()  # a subset of the model's modes
    zero = tiny["severity"] == 0.0
    np.testing.assert_allclose(tiny["f1_hz"][zero], tiny["f1_nominal_hz"][zero], rtol=1e-9)
    assert np.all(tiny.frequency_shift[tiny.condition == 0] == 0.0)


def test_hdf5_round_trip(tiny, tmp_path: Path) -> None:
    path = write_database(tiny, tmp_path / "sub" / "db.h5")
    back = read_database(path)
    assert back.spec == tiny.spec
    np.testing.assert_array_equal(back.condition, tiny.condition)
    for key in COLUMNS:
        np.testing.assert_array_equal(back[key], tiny[key])
    with h5py.File(path, "r") as h5:
        assert json.loads(h5.attrs["model_constants"]) == model_constants()
        assert json.loads(h5.attrs["spec"])["rows_per_condition"] == 40
        assert set(h5) == set(CONDITIONS)
        assert h5["jamming"].attrs["rows"] == 40
        assert list(h5["jamming"].attrs["severity_range"]) == [0.0, 1.0]
    assert [p.name for p in path.parent.iterdir()] == ["db.h5"]  # no temporary left


def test_write_is_atomic(tiny, tmp_path: Path) -> None:
    path = write_database(tiny, tmp_path / "db.h5")
    before = path.read_bytes()
    broken = type(tiny)(tiny.spec, tiny.condition, {"length_m": tiny["length_m"]})
    with pytest.raises(KeyError):
        write_database(broken, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["db.h5"]


def test_read_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        read_database(tmp_path / "missing.h5")
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    with pytest.raises(InputError, match="HDF5"):
        read_database(junk)


def test_spec_validation() -> None:
    with pytest.raises(InputError):
        DatabaseSpec(rows_per_condition=0)
    with pytest.raises(InputError):
        DatabaseSpec(length_range_m=(2.0, 1.0))
    with pytest.raises(InputError):
        DatabaseSpec(conditions=("nominal", "melting"))
    spec = DatabaseSpec(rows_per_condition=7, seed=9)
    assert DatabaseSpec.from_json(json.loads(json.dumps(spec.to_json()))) == spec


def test_targets_labels_and_split(tiny) -> None:
    target, member = bank_targets(tiny)
    c, s = tiny.condition, tiny["severity"]
    assert member[0].all()
    np.testing.assert_array_equal(target[0], 1.0 - s)
    k = CONDITIONS.index("jamming")
    np.testing.assert_array_equal(member[k], (c == k) | (c == 0))
    np.testing.assert_array_equal(target[k][member[k]], np.where(c == k, s, 0.0)[member[k]])
    labels = joint_labels(tiny)
    assert np.all(labels[s == 0.0] == 0) and np.all(labels[s > 0] == c[s > 0])
    split = split_rows(10_000, seed=1)
    assert set(np.unique(split)) == {0, 1, 2}
    assert 0.08 < np.mean(split == 2) < 0.12 and 0.08 < np.mean(split == 1) < 0.12
    np.testing.assert_array_equal(split, split_rows(10_000, seed=1))


def test_nominal_reference_table() -> None:
    log_length, fraction, table = nominal_reference_table((1.0, 4.0), n_length=3, n_fraction=5)
    assert table.shape == (3, 5, 2) and fraction[0] == 0.0 and fraction[-1] == 1.0
    length = float(np.exp(log_length[1]))
    f = natural_frequencies_hz(DrillState(length, fraction[2] * length), None, 2)
    scale = (
        2
        * np.pi
        * np.sqrt(DEFAULT_TUBE.mass_per_length_kg_per_m / DEFAULT_TUBE.flexural_rigidity_nm2)
    )
    np.testing.assert_allclose(table[1, 2], np.log(f * length**2 * scale), rtol=1e-10)
