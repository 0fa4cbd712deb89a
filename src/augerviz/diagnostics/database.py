"""Off-line database of model parameters and natural frequencies (paper Sec. III.D.3).

"To train the neural networks, a database with various values for the model parameters (e.g.,
depth, jamming strength and location, etc.) and the corresponding natural frequencies is
created for each drilling mode (nominal drilling and six drilling faults)." This module samples
those parameters, solves the exact models of :mod:`augerviz.models.faults` for the first two natural
frequencies, and stores the result in HDF5.

Sampling, per condition (each condition has its own seeded stream, so the rows of one
condition do not depend on how many rows the others have):

- auger length ``L`` uniform in ``length_range_m`` (1–4 m);
- embedded fraction ``ε = depth/L`` over ``[0, 1]``: uniform, except a share
  ``shallow_share`` drawn as ``u²`` (extra density at small embedded fractions, where the
  drill spends its first minutes and the frequencies change fastest);
- foundation modulus ``κD`` log-uniform in ``kd_factor_range`` × the calibrated 1333 kN/m²
  (drilling media vary);
- severity ``s``: ``0`` for nominal; for a fault uniform in ``[0, 1]`` plus explicit ``s = 0``
  and ``s = 1`` rows (``endpoint_share`` each; ``s = 1`` is an infinite spring for jamming,
  binding and bit inclusion, exact in the solver);
- location ``L′`` (binding, jamming) uniform on the embedded part ``[L − depth, L]``.

Every row also stores the *nominal* frequencies at the same ``L``, depth and ``κD``: they are
not a network input (``κD`` is unknown at run time) but tell how observable a fault row is.

Everything here is pure except :func:`write_database` and :func:`read_database`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.models.faults import (
    CHOKING_MASS_GAIN,
    CHOKING_STIFFENING,
    CONDITIONS,
    CORKSCREW_MAX_TENSION_N,
    HARD_MATERIAL_MAX_LOAD_N,
    LOCATED_CONDITIONS,
    REFERENCE_BETA_NM_PER_RAD,
    REFERENCE_KAPPA_N_PER_M,
    beam_batch,
)
from augerviz.models.modes import OBSERVED_THRESHOLD, observed_modes
from augerviz.models.tube import (
    DEFAULT_TUBE,
    PAPER_BS_NM_PER_RAD,
    PAPER_KD_N_PER_M2,
    PAPER_KS_N_PER_M,
)

#: LDV spot positions (m from the head) the database spreads over (the library uses 0.25–0.3).
SENSOR_RANGE_M = (0.2, 0.35)

__all__ = [
    "COLUMNS",
    "SENSOR_RANGE_M",
    "Database",
    "DatabaseSpec",
    "bank_targets",
    "build_database",
    "joint_labels",
    "model_constants",
    "nominal_reference_table",
    "observed_frequencies_hz",
    "sample_parameters",
    "sensor_positions_m",
    "split_rows",
    "with_stand_ins",
]


#: Stored per-row columns (all float64; ``location_m`` is nan where it does not apply).
COLUMNS: tuple[str, ...] = (
    "length_m",
    "depth_m",
    "kd_n_per_m2",
    "severity",
    "location_m",
    "f1_hz",
    "f2_hz",
    "f1_nominal_hz",
    "f2_nominal_hz",
)
_INPUTS = COLUMNS[:5]


def model_constants() -> dict[str, Any]:
    """The model constants a database (and networks trained on it) depend on."""
    return {
        "flexural_rigidity_nm2": DEFAULT_TUBE.flexural_rigidity_nm2,
        "mass_per_length_kg_per_m": DEFAULT_TUBE.mass_per_length_kg_per_m,
        "ks_n_per_m": PAPER_KS_N_PER_M,
        "bs_nm_per_rad": PAPER_BS_NM_PER_RAD,
        "kd_reference_n_per_m2": PAPER_KD_N_PER_M2,
        "reference_kappa_n_per_m": REFERENCE_KAPPA_N_PER_M,
        "reference_beta_nm_per_rad": REFERENCE_BETA_NM_PER_RAD,
        "choking_stiffening": CHOKING_STIFFENING,
        "choking_mass_gain": CHOKING_MASS_GAIN,
        "hard_material_max_load_n": HARD_MATERIAL_MAX_LOAD_N,
        "corkscrew_max_tension_n": CORKSCREW_MAX_TENSION_N,
        "conditions": list(CONDITIONS),
        "observed_modes": {"threshold": OBSERVED_THRESHOLD, "sensor_range_m": list(SENSOR_RANGE_M)},
    }


@dataclass(frozen=True)
class DatabaseSpec:
    """How the off-line database is sampled (Sec. III.D.3). ``rows_per_condition`` rows for
    each of ``conditions``; see the module docstring for the distributions."""

    rows_per_condition: int = 8000
    length_range_m: tuple[float, float] = (1.0, 4.0)
    kd_factor_range: tuple[float, float] = (0.6, 1.4)
    shallow_share: float = 0.3
    endpoint_share: float = 0.05
    seed: int = 0
    conditions: tuple[str, ...] = CONDITIONS

    def __post_init__(self) -> None:
        lo, hi = self.length_range_m
        klo, khi = self.kd_factor_range
        if self.rows_per_condition < 1:
            raise InputError(f"rows = {self.rows_per_condition}: must be ≥ 1")
        if not 0 < lo <= hi:
            raise InputError(f"length range {lo:g}–{hi:g} m: need 0 < min ≤ max")
        if not 0 < klo <= khi:
            raise InputError(f"κD factor range {klo:g}–{khi:g}: need 0 < min ≤ max")
        if not (0 <= self.shallow_share <= 1 and 0 <= self.endpoint_share <= 0.5):
            raise InputError("shallow share must be in [0, 1] and endpoint share in [0, 0.5]")
        unknown = [c for c in self.conditions if c not in CONDITIONS]
        if unknown or len(set(self.conditions)) != len(self.conditions):
            raise InputError(f"conditions {self.conditions}: unknown or repeated {unknown}")

    @property
    def kd_range_n_per_m2(self) -> tuple[float, float]:
        return (
            self.kd_factor_range[0] * PAPER_KD_N_PER_M2,
            self.kd_factor_range[1] * PAPER_KD_N_PER_M2,
        )

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["conditions"] = list(self.conditions)
        out["length_range_m"] = list(self.length_range_m)
        out["kd_factor_range"] = list(self.kd_factor_range)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> DatabaseSpec:
        kwargs = {f.name: data[f.name] for f in fields(cls) if f.name in data}
        for key in ("conditions", "length_range_m", "kd_factor_range"):
            if key in kwargs:
                kwargs[key] = tuple(kwargs[key])
        return cls(**kwargs)


@dataclass(frozen=True)
class Database:
    """Rows of all conditions: ``condition`` holds indices into :data:`CONDITIONS`, the other
    columns are :data:`COLUMNS`. Frequencies are ``nan`` until :func:`build_database`."""

    spec: DatabaseSpec
    condition: NDArray[np.int64]
    columns: dict[str, FloatArray] = field(repr=False)

    def __len__(self) -> int:
        return int(self.condition.size)

    def __getitem__(self, name: str) -> FloatArray:
        return self.columns[name]

    def take(self, index: NDArray[Any]) -> Database:
        """The rows ``index`` (indices or a boolean mask)."""
        return Database(
            self.spec, self.condition[index], {k: v[index] for k, v in self.columns.items()}
        )

    def rows_of(self, name: str) -> Database:
        """The rows of one condition."""
        return self.take(self.condition == CONDITIONS.index(name))

    @property
    def embedded_fraction(self) -> FloatArray:
        return self["depth_m"] / self["length_m"]

    @property
    def frequency_shift(self) -> FloatArray:
        """``max_i |log(f_i / f_i,nominal)|``: how far the fault moved the frequencies from the
        nominal model at the same ``κD`` (0 for nominal rows) — its observability."""
        a = np.abs(np.log(self["f1_hz"] / self["f1_nominal_hz"]))
        b = np.abs(np.log(self["f2_hz"] / self["f2_nominal_hz"]))
        return np.maximum(a, b)


def sample_parameters(spec: DatabaseSpec) -> Database:
    """Draw the model parameters of every row (frequencies left ``nan``). Pure and seeded."""
    n = spec.rows_per_condition
    conds: list[NDArray[np.int64]] = []
    cols: dict[str, list[FloatArray]] = {k: [] for k in COLUMNS}
    log_kd = np.log(spec.kd_range_n_per_m2)
    for name in spec.conditions:
        index = CONDITIONS.index(name)
        rng = np.random.default_rng([spec.seed, index])
        length = rng.uniform(*spec.length_range_m, n)
        u = rng.uniform(0.0, 1.0, n)
        eps = np.where(rng.uniform(0.0, 1.0, n) < spec.shallow_share, u**2, u)
        depth = eps * length
        kd = np.exp(rng.uniform(log_kd[0], log_kd[1], n))
        if name == "nominal":
            severity = np.zeros(n)
        else:
            severity = rng.uniform(0.0, 1.0, n)
            k = round(spec.endpoint_share * n)
            order = rng.permutation(n)
            severity[order[:k]] = 0.0
            severity[order[k : 2 * k]] = 1.0
        where = rng.uniform(0.0, 1.0, n)
        location = length - where * depth if name in LOCATED_CONDITIONS else np.full(n, np.nan)
        conds.append(np.full(n, index, dtype=np.int64))
        for key, value in zip(_INPUTS, (length, depth, kd, severity, location), strict=True):
            cols[key].append(value)
        for key in COLUMNS[5:]:
            cols[key].append(np.full(n, np.nan))
    return Database(spec, np.concatenate(conds), {k: np.concatenate(v) for k, v in cols.items()})


def sensor_positions_m(length_m: FloatArray, depth_m: FloatArray) -> FloatArray:
    """Where the LDV spot is for each row: spread deterministically over
    :data:`SENSOR_RANGE_M`, always on the tube above ground."""
    lo, hi = SENSOR_RANGE_M
    # A function of the row's own values (so a row can be re-evaluated on its own).
    frac = np.modf((7.31 * length_m + 13.7 * depth_m) * 0.6180339887498949 * 1e3)[0]
    return np.minimum(lo + (hi - lo) * frac, np.maximum(length_m - depth_m - 0.02, 0.0))


def observed_frequencies_hz(batch: Any, sensor_m: FloatArray) -> FloatArray:
    """The first two frequencies the LDV sees (:func:`augerviz.models.modes.observed_modes`): the
    networks must learn what the peak picking measures, not buried modes it never sees.
    Where fewer than two are seen, the model's own next modes stand in."""
    seen = observed_modes(batch, sensor_m)
    return with_stand_ins(seen.observed_hz, seen.frequencies_hz)


def with_stand_ins(observed_hz: FloatArray, frequencies_hz: FloatArray) -> FloatArray:
    """The seen pair ``(B, 2)`` with each unseen slot (NaN) filled by the model's mode of that
    rank among all of its modes ``(B, K)`` (:func:`observed_frequencies_hz`'s convention)."""
    out = np.array(observed_hz, dtype=np.float64)
    missing = ~np.isfinite(out)
    if missing.any():
        out[missing] = np.asarray(frequencies_hz, dtype=np.float64)[:, :2][missing]
    return out


def _solve(db: Database, rows: NDArray[np.intp], nominal: bool) -> FloatArray:
    c = db.columns
    batch = beam_batch(
        c["length_m"][rows],
        c["depth_m"][rows],
        0 if nominal else db.condition[rows],
        0.0 if nominal else c["severity"][rows],
        c["location_m"][rows],
        kd_n_per_m2=c["kd_n_per_m2"][rows],
    )
    return observed_frequencies_hz(
        batch, sensor_positions_m(c["length_m"][rows], c["depth_m"][rows])
    )


def build_database(
    spec: DatabaseSpec, *, chunk_rows: int = 2000, progress: bool = True
) -> Database:
    """Sample the parameters and solve the exact models for the first two natural frequencies
    of every row (and the nominal ones at the same ``L``, depth, ``κD``), chunk by chunk under
    a tqdm progress bar. ~3000 rows/s on one core."""
    from tqdm.auto import tqdm

    db = sample_parameters(spec)
    cols = {k: v.copy() for k, v in db.columns.items()}
    # (condition, nominal?) chunks: one topology per call keeps the solver on its fast path.
    jobs: list[tuple[NDArray[np.intp], bool]] = []
    for index in np.unique(db.condition):
        rows = np.flatnonzero(db.condition == index)
        for nominal in (False, True) if index else (False,):
            jobs += [(rows[i : i + chunk_rows], nominal) for i in range(0, rows.size, chunk_rows)]
    with tqdm(
        total=sum(r.size for r, _ in jobs), desc="database", unit="solve", disable=not progress
    ) as bar:
        for rows, nominal in jobs:
            f = _solve(db, rows, nominal)
            keys = ("f1_nominal_hz", "f2_nominal_hz") if nominal else ("f1_hz", "f2_hz")
            cols[keys[0]][rows], cols[keys[1]][rows] = f[:, 0], f[:, 1]
            if not nominal and not db.condition[rows[0]]:
                cols["f1_nominal_hz"][rows], cols["f2_nominal_hz"][rows] = f[:, 0], f[:, 1]
            bar.update(rows.size)
    if not all(np.isfinite(cols[k]).all() for k in COLUMNS[5:]):
        raise RuntimeError("the solver returned no root for some database rows")
    return Database(spec, db.condition, cols)


def nominal_reference_table(
    length_range_m: tuple[float, float], n_length: int = 16, n_fraction: int = 49
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(log L grid, ε grid, log α_i² table (n_length, n_fraction, 2))`` of the nominal model
    at the calibrated ``κD``: the reference the networks' frequency-ratio features are taken
    against. ``α² = 2π f L² sqrt(m/EI)`` (Eq. 4); the ε grid is denser near the surface."""
    lo, hi = np.log(length_range_m[0]), np.log(length_range_m[1])
    if hi - lo < 1e-3:  # one length: a narrow band around it keeps the grid strictly increasing
        lo, hi = lo - 1e-3, hi + 1e-3
    log_length = np.linspace(lo, hi, n_length)
    fraction = np.linspace(0.0, 1.0, n_fraction) ** 1.5
    ll, ff = np.meshgrid(np.exp(log_length), fraction, indexing="ij")
    lengths, depths = ll.ravel(), ff.ravel() * ll.ravel()
    f = observed_frequencies_hz(beam_batch(lengths, depths, 0), sensor_positions_m(lengths, depths))
    scale = (
        2.0
        * np.pi
        * np.sqrt(DEFAULT_TUBE.mass_per_length_kg_per_m / DEFAULT_TUBE.flexural_rigidity_nm2)
    )
    table = np.log(f * (ll.ravel() ** 2)[:, None] * scale).reshape(n_length, n_fraction, 2)
    return log_length, fraction, table


def bank_targets(db: Database) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Per-condition network targets ``(7, N)`` and membership ``(7, N)`` (Sec. III.D.3).

    Row ``k`` is the training set of the condition-``k`` network: a fault network sees its
    own rows with target = severity and the nominal rows with target 0; the nominal network
    sees every row with target ``1 − s``."""
    s, c = db["severity"], db.condition
    target = np.zeros((len(CONDITIONS), len(db)))
    member = np.zeros((len(CONDITIONS), len(db)), dtype=bool)
    target[0], member[0] = 1.0 - s, True
    for k in range(1, len(CONDITIONS)):
        member[k] = (c == k) | (c == 0)
        target[k] = np.where(c == k, s, 0.0)
    return target, member


def joint_labels(db: Database) -> NDArray[np.int64]:
    """Joint-classifier labels (beyond Sec. III.D.3): the row's condition, except that
    severity-0 fault rows (exactly the nominal model) are labelled nominal."""
    return np.where(db["severity"] > 0.0, db.condition, 0).astype(np.int64)


def split_rows(n: int, seed: int, validation: float = 0.1, test: float = 0.1) -> NDArray[np.int8]:
    """Seeded split labels: 0 train, 1 validation (model selection, temperature), 2 test."""
    u = np.random.default_rng([seed, 7919]).uniform(size=n)
    return np.where(u < test, 2, np.where(u < test + validation, 1, 0)).astype(np.int8)
