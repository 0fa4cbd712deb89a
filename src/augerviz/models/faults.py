"""The seven drilling conditions as support/segment changes of one beam (paper Sec. III.C).

Every condition maps a drill state (auger length, depth, foundation modulus, head springs) and
a severity ``s ∈ [0, 1]`` onto the same three-segment tube of :mod:`augerviz.models.beam`:

    segment 0: head → ground surface (free, Eq. 6)
    segment 1: surface → L′ (embedded, Winkler foundation κD, Eq. 7)
    segment 2: L′ → bit (embedded)

with a spring joint at ``L′`` (jam or binding) and springs at the bit. ``s = 0`` is exactly the
nominal drilling model for every fault. See ``docs/models.md`` for the physical reasoning.

Severity mappings (``κ_ref``, ``β_ref`` are the point stiffnesses of the calibrated soil,
below):

- jamming (paper, Fig. 12–13): ``κz = κ_ref s/(1−s)``, ``βz = β_ref s/(1−s)`` at ``L′``;
  ``s = 1`` is a fixed connection at ``L′``.
- binding: a rock protruding from the wall, a lateral point contact ``κb = κ_ref s/(1−s)`` at
  ``L′`` (no rotational restraint: a point contact does not resist rotation).
- bit inclusion: the bit caught on a pebble, ``κ = κ_ref s/(1−s)`` at the bit (pinned at 1).
- choking: cuttings packed in the embedded flutes stiffen the contact and load the tube,
  ``κD → κD (1 + 3s)``, ``m → m (1 + 0.5s)`` over the embedded length.
- hard material: the bit pressed on a hard face, compressive tip load ``P = s · 500 N``
  (EI u'''' + P u'' …) with finite face springs ``κ = s κ_ref``, ``β = s β_ref`` at the bit.
- corkscrewing: the flutes screw into the wall and pull, tension ``T = s · 8 kN`` between head
  and surface, ``T/2`` (the mean of a linear decay to the bit) over the embedded length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import cast, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz._types import ConditionName
from augerviz.errors import InputError
from augerviz.models.beam import BeamBatch, omega_scale_rad_per_s
from augerviz.models.roots import natural_alphas
from augerviz.models.tube import (
    DEFAULT_TUBE,
    PAPER_BS_NM_PER_RAD,
    PAPER_KD_N_PER_M2,
    PAPER_KS_N_PER_M,
    AugerTube,
)

__all__ = [
    "CHOKING_MASS_GAIN",
    "CHOKING_STIFFENING",
    "CONDITIONS",
    "CORKSCREW_MAX_TENSION_N",
    "HARD_MATERIAL_MAX_LOAD_N",
    "LOCATED_CONDITIONS",
    "REFERENCE_BETA_NM_PER_RAD",
    "REFERENCE_KAPPA_N_PER_M",
    "Condition",
    "DrillState",
    "batch_frequencies_hz",
    "beam_batch",
    "condition_name",
    "frequencies_from_alphas",
    "natural_frequencies_hz",
    "severity_from_spring",
    "spring_from_severity",
    "state_batch",
]

#: The drilling conditions, in the order of the networks' outputs and the JSON (the names of
#: :data:`~augerviz._types.ConditionName`).
CONDITIONS: tuple[str, ...] = get_args(ConditionName)
#: Conditions that act at a location ``L′`` on the embedded auger.
LOCATED_CONDITIONS: frozenset[str] = frozenset({"binding", "jamming"})


def condition_name(name: str) -> ConditionName:
    """``name`` as a condition name, or :class:`~augerviz.errors.InputError` naming the choices."""
    if name in CONDITIONS:
        return cast(ConditionName, name)
    raise InputError(f"condition {name!r} is unknown; choose one of {', '.join(CONDITIONS)}")


def _reference_springs(tube: AugerTube, kd_n_per_m2: float) -> tuple[float, float]:
    """Point stiffnesses of an infinite beam on the calibrated Winkler soil:
    ``8EIλ³`` (force) and ``4EIλ`` (moment), ``λ = (κD / 4EI)^¼`` (Hetényi)."""
    ei = tube.flexural_rigidity_nm2
    lam = (kd_n_per_m2 / (4.0 * ei)) ** 0.25
    return 8.0 * ei * lam**3, 4.0 * ei * lam


#: Half-severity springs: at ``s = 0.5`` a jam is as stiff as the soil's own point stiffness.
REFERENCE_KAPPA_N_PER_M, REFERENCE_BETA_NM_PER_RAD = _reference_springs(
    DEFAULT_TUBE, PAPER_KD_N_PER_M2
)
CHOKING_STIFFENING = 3.0
CHOKING_MASS_GAIN = 0.5
HARD_MATERIAL_MAX_LOAD_N = 500.0
CORKSCREW_MAX_TENSION_N = 8000.0


def spring_from_severity(severity: ArrayLike, reference: float) -> NDArray[np.float64]:
    """``κ = κ_ref s / (1 − s)``: 0 at ``s = 0``, ``κ_ref`` at ``s = ½``, ``∞`` at ``s = 1``."""
    s = np.asarray(severity, dtype=float)
    full = s >= 1.0
    return np.where(full, np.inf, reference * s / np.where(full, 1.0, 1.0 - s))


def severity_from_spring(spring: ArrayLike, reference: float) -> NDArray[np.float64]:
    """Inverse of :func:`spring_from_severity`: ``s = κ / (κ + κ_ref)``."""
    k = np.asarray(spring, dtype=float)
    return np.where(np.isinf(k), 1.0, k / (np.where(np.isinf(k), 0.0, k) + reference))


@dataclass(frozen=True)
class DrillState:
    """Where the drill is: auger length, drill depth and the calibrated supports (SI)."""

    length_m: float = 1.0
    depth_m: float = 0.0
    kd_n_per_m2: float = PAPER_KD_N_PER_M2
    ks_n_per_m: float = PAPER_KS_N_PER_M
    bs_nm_per_rad: float = PAPER_BS_NM_PER_RAD
    tube: AugerTube = field(default=DEFAULT_TUBE)

    def __post_init__(self) -> None:
        checks = (
            ("length", self.length_m, self.length_m > 0, "must be > 0 m"),
            ("depth", self.depth_m, self.depth_m >= 0, "must be ≥ 0 m"),
            ("kd", self.kd_n_per_m2, self.kd_n_per_m2 >= 0, "must be ≥ 0 N/m²"),
            ("ks", self.ks_n_per_m, self.ks_n_per_m > 0, "must be > 0 N/m"),
            ("bs", self.bs_nm_per_rad, self.bs_nm_per_rad > 0, "must be > 0 N·m/rad"),
        )
        for name, value, ok, why in checks:
            if not (math.isfinite(value) or name in {"ks", "bs"}) or not ok:
                raise InputError(f"{name} = {value:g}: {why}")
        if self.depth_m > self.length_m:
            raise InputError(
                f"depth = {self.depth_m:g} m is greater than the auger length {self.length_m:g} m"
            )

    @property
    def surface_m(self) -> float:
        """Position of the ground surface, ``L − depth`` (from the head)."""
        return self.length_m - self.depth_m


@dataclass(frozen=True)
class Condition:
    """A drilling condition: its name, severity ``s ∈ [0, 1]`` and, for binding and jamming,
    the location ``L′`` in metres from the drill head (default: mid-embedded).

    ``kz_n_per_m`` / ``bz_nm_per_rad`` give the springs directly (jamming, binding, bit
    inclusion), ``axial_load_n`` the load directly (hard material: compression, corkscrewing:
    tension); each overrides the severity mapping.
    """

    name: str = "nominal"
    severity: float = 0.0
    location_m: float | None = None
    kz_n_per_m: float | None = None
    bz_nm_per_rad: float | None = None
    axial_load_n: float | None = None

    def __post_init__(self) -> None:
        if self.name not in CONDITIONS:
            raise InputError(
                f"fault {self.name!r} is unknown; choose one of {', '.join(CONDITIONS)}"
            )
        if not (0.0 <= self.severity <= 1.0):
            raise InputError(f"strength = {self.severity:g}: must be between 0 and 1")
        for label, value in (("kz", self.kz_n_per_m), ("bz", self.bz_nm_per_rad)):
            if value is not None and not value >= 0:
                raise InputError(f"{label} = {value:g}: must be ≥ 0 (inf for a fixed connection)")
        if self.axial_load_n is not None and not (
            math.isfinite(self.axial_load_n) and self.axial_load_n >= 0
        ):
            raise InputError(f"axial load = {self.axial_load_n:g} N: must be a finite value ≥ 0")

    def resolved(self, state: DrillState) -> Condition:
        """Validate against the drill state and fill the default location."""
        if self.name not in LOCATED_CONDITIONS:
            return self
        loc = self.location_m
        if loc is None:
            loc = state.length_m - 0.5 * state.depth_m
        tol = 1e-9 * state.length_m
        if not (state.surface_m - tol <= loc <= state.length_m + tol):
            raise InputError(
                f"location = {loc:g} m is outside the embedded auger "
                f"[{state.surface_m:g}, {state.length_m:g}] m (metres from the drill head)"
            )
        return replace(self, location_m=min(max(loc, state.surface_m), state.length_m))


def beam_batch(
    length_m: ArrayLike,
    depth_m: ArrayLike,
    condition: ArrayLike,
    severity: ArrayLike = 0.0,
    location_m: ArrayLike = np.nan,
    *,
    kd_n_per_m2: ArrayLike = PAPER_KD_N_PER_M2,
    ks_n_per_m: ArrayLike = PAPER_KS_N_PER_M,
    bs_nm_per_rad: ArrayLike = PAPER_BS_NM_PER_RAD,
    kz_n_per_m: ArrayLike = np.nan,
    bz_nm_per_rad: ArrayLike = np.nan,
    axial_load_n: ArrayLike = np.nan,
    tube: AugerTube = DEFAULT_TUBE,
) -> BeamBatch:
    """Vectorised: one beam per element of the broadcast inputs. ``condition`` holds names
    (or indices into :data:`CONDITIONS`); ``nan`` in the override arrays means "use the
    severity mapping", ``nan`` location means mid-embedded. Inputs are assumed validated
    (:class:`DrillState`, :class:`Condition` do that for single states)."""
    cond = np.asarray(condition)
    if cond.dtype.kind in "US":
        lookup = {name: i for i, name in enumerate(CONDITIONS)}
        try:
            cond = np.array([lookup[str(c)] for c in cond.ravel()], int).reshape(cond.shape)
        except KeyError as exc:
            raise InputError(f"fault {exc.args[0]!r} is unknown") from None
    arrays = np.broadcast_arrays(
        *(
            np.asarray(a, dtype=float)
            for a in (
                length_m,
                depth_m,
                severity,
                location_m,
                kd_n_per_m2,
                ks_n_per_m,
                bs_nm_per_rad,
                kz_n_per_m,
                bz_nm_per_rad,
                axial_load_n,
            )
        ),
        cond.astype(int),
    )
    L, depth, s, loc, kd, ks, bs, kz_in, bz_in, load_in, code = (a.reshape(-1) for a in arrays)
    n = L.size
    is_ = {c: code == i for i, c in enumerate(CONDITIONS)}
    # Each fault's changes are skipped where no beam has it (most batches hold one or two).
    has = {c: bool(m.any()) for c, m in is_.items()}
    surface = L - depth
    k_ref, b_ref = REFERENCE_KAPPA_N_PER_M, REFERENCE_BETA_NM_PER_RAD
    joint_at = L
    joint_k = np.zeros((n, 2))
    joint_b = np.zeros((n, 2))
    tip_k = np.zeros(n)
    tip_b = np.zeros(n)
    if has["binding"] or has["jamming"] or has["bit_inclusion"]:
        located = is_["binding"] | is_["jamming"]
        loc = np.where(np.isnan(loc), L - 0.5 * depth, loc)
        joint_at = np.where(located, np.clip(loc, surface, L), L)
        kz = np.where(np.isnan(kz_in), spring_from_severity(s, k_ref), kz_in)
        bz = np.where(np.isnan(bz_in), spring_from_severity(s, b_ref), bz_in)
        joint_k[:, 1] = np.where(located, kz, 0.0)
        joint_b[:, 1] = np.where(is_["jamming"], bz, 0.0)
        tip_k = np.where(is_["bit_inclusion"], kz, tip_k)

    seg_len = np.stack([surface, joint_at - surface, L - joint_at], axis=1)
    fraction = seg_len / L[:, None]
    foundation = np.stack([np.zeros(n), kd, kd], axis=1)
    mass_ratio = np.ones((n, 3))
    compression = np.zeros((n, 3))

    if has["choking"]:
        choke = is_["choking"]
        foundation[:, 1:] *= np.where(choke, 1.0 + CHOKING_STIFFENING * s, 1.0)[:, None]
        mass_ratio[:, 1:] = np.where(choke, 1.0 + CHOKING_MASS_GAIN * s, 1.0)[:, None]

    if has["hard_material"]:
        hard = is_["hard_material"]
        load = np.where(np.isnan(load_in), s * HARD_MATERIAL_MAX_LOAD_N, load_in)
        compression = np.where(hard[:, None], load[:, None], compression)
        tip_k = np.where(hard, s * k_ref, tip_k)
        tip_b = np.where(hard, s * b_ref, tip_b)

    if has["corkscrewing"]:
        cork = is_["corkscrewing"]
        tension = np.where(np.isnan(load_in), s * CORKSCREW_MAX_TENSION_N, load_in)
        compression = np.where(
            cork[:, None], -tension[:, None] * np.array([1.0, 0.5, 0.5]), compression
        )

    return BeamBatch.from_arrays(
        length_m=L,
        flexural_rigidity_nm2=tube.flexural_rigidity_nm2,
        mass_per_length_kg_per_m=tube.mass_per_length_kg_per_m,
        segment_fraction=fraction,
        segment_foundation_n_per_m2=foundation,
        segment_mass_ratio=mass_ratio,
        segment_compression_n=compression,
        head_translational_n_per_m=ks,
        head_rotational_nm_per_rad=bs,
        tip_translational_n_per_m=tip_k,
        tip_rotational_nm_per_rad=tip_b,
        joint_translational_n_per_m=joint_k,
        joint_rotational_nm_per_rad=joint_b,
    )


def state_batch(state: DrillState, condition: Condition) -> BeamBatch:
    """The one-beam batch of a validated state and condition."""
    c = condition.resolved(state)

    def opt(v: float | None) -> float:
        return np.nan if v is None else v

    return beam_batch(
        state.length_m,
        state.depth_m,
        c.name,
        c.severity,
        opt(c.location_m),
        kd_n_per_m2=state.kd_n_per_m2,
        ks_n_per_m=state.ks_n_per_m,
        bs_nm_per_rad=state.bs_nm_per_rad,
        kz_n_per_m=opt(c.kz_n_per_m),
        bz_nm_per_rad=opt(c.bz_nm_per_rad),
        axial_load_n=opt(c.axial_load_n),
        tube=state.tube,
    )


def frequencies_from_alphas(batch: BeamBatch, alphas: ArrayLike) -> NDArray[np.float64]:
    """``f = α² sqrt(EI/(mL⁴)) / 2π`` (Eq. 4), ``alphas`` of shape ``(B, n)``."""
    a = np.asarray(alphas, dtype=float)
    frequencies_hz: NDArray[np.float64] = (
        a**2 * omega_scale_rad_per_s(batch)[:, None] / (2.0 * math.pi)
    )
    return frequencies_hz


def batch_frequencies_hz(batch: BeamBatch, n_modes: int = 3) -> NDArray[np.float64]:
    """Natural frequencies in Hz of every beam of a batch, ``(B, n_modes)``."""
    return frequencies_from_alphas(batch, natural_alphas(batch, n_modes))


def natural_frequencies_hz(
    state: DrillState, condition: Condition | None = None, n_modes: int = 3
) -> NDArray[np.float64]:
    """The first ``n_modes`` natural frequencies (Hz) of a drill state under a condition."""
    if n_modes < 1:
        raise InputError(f"modes = {n_modes}: must be ≥ 1")
    batch = state_batch(state, condition or Condition())
    frequencies_hz: NDArray[np.float64] = batch_frequencies_hz(batch, n_modes)[0]
    return frequencies_hz
