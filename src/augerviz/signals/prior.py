"""Where the first two observed modes are likely to be, condition by condition, at a depth.

The paper searches one range per mode "based on the current drill depth and developed
structural dynamic models" (Sec. III.D.2); taken as the envelope over every condition up to a
rigid jam (:func:`augerviz.signals.analysis.search_ranges_hz`) it spans, for f2 on a 1 m auger at
the surface, 89–518 Hz, overlapping the f1 range. Here the same models give a *ranked* prior:
the observed ``(f1, f2)`` pairs (:func:`augerviz.models.modes.observed_modes`) of

- nominal drilling over the κD uncertainty (κD × 0.6–1.4, the training database's range, in 17
  steps: the second seen mode can switch between two neighbours as κD moves), half
  of the prior mass, and
- each of the six faults at six severities 0.25–1 and five κD (and seven locations for binding
  and jamming, 5–95 % of the buried length: a located fault's seen pair jumps with its
  location, and a binding between too few location rows is otherwise explained by nominal
  drilling's rows),
  the other half shared equally among the faults,

each pair blurred by a model uncertainty ``σ = 2 % · f + 0.3 Hz`` (:func:`model_sd_hz`), plus
a 5 % uniform floor over the envelope (a state between the grid rows is not impossible).
:meth:`ModePrior.log_density` scores a candidate pair; :attr:`ModePrior.nominal_ranges_hz`
are the informative ranges (the nominal pairs ± 3 σ) that ``spectrum`` prints;
:meth:`ModePrior.condition_ranges_hz` the ranges per condition, nominal first.

Depth: the rows are solved on the depth nodes of :mod:`augerviz.models.depth_nodes` (2 mm
apart at the surface, 5 cm from 35 cm down) and interpolated to the window's depth, to the
millimetre — the frequencies and the observabilities, and what the laser sees is read off the
interpolated observabilities. Near the surface the modes move fast with depth (a 1 m auger's
first mode is 9.0 Hz at the surface and 18.4 Hz 1 cm deep), so a coarser grid would leave a
shallow window's peak to a fault's rows.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from augerviz._types import FloatArray
from augerviz.models.depth_nodes import between_nodes, depth_bracket
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch
from augerviz.models.modes import observed_modes, seen_frequencies
from augerviz.models.tube import PAPER_KD_N_PER_M2

__all__ = [
    "ModePrior",
    "PriorNode",
    "install_prior_nodes",
    "mode_prior",
    "model_sd_hz",
    "prior_nodes",
    "solve_prior_nodes",
]

#: A depth node of the prior: ``(length_cm, depth_mm, sensor_cm, kd_kilo)`` (auger length in
#: cm, node depth in mm, LDV spot in cm, ``κD`` in kN/m²), the key :func:`mode_prior` solves
#: and caches the model under.
PriorNode = tuple[int, int, int, int]

Ranges = tuple[tuple[float, float], tuple[float, float]]

_NOMINAL_KD = tuple(float(v) for v in np.linspace(0.6, 1.4, 17))
_FAULT_KD = (0.6, 0.8, 1.0, 1.2, 1.4)
_SEVERITIES = (0.25, 0.4, 0.55, 0.7, 0.85, 1.0)
_LOCATIONS = tuple(float(v) for v in np.linspace(0.05, 0.95, 7))
_NOMINAL_MASS = 0.5
_UNIFORM_MASS = 0.05
_REL_SD = 0.02
_ABS_SD_HZ = 0.3
_LENGTH_GRID_M = 0.05
_UNSEEN_DENSITY = 1e-5
#: An unseen f1 is a hundred times less likely than an unseen f2: the lower mode is the stronger
#: (modal amplitudes fall with frequency), an f2 may be weak or beyond the band.
_UNSEEN_F1 = 1e-7


@dataclass(frozen=True, eq=False)
class ModePrior:
    """Prior rows: ``conditions[r]``, ``weights[r]`` (sum 1 − uniform mass), observed modes
    ``f1_hz[r]``, ``f2_hz[r]`` (NaN: not seen), the envelope ``((lo₁, hi₁), (lo₂, hi₂))``, and
    every mode of the row, ``modes_hz[r, k]`` (seen or not: a buried mode still leaves a small
    peak, which the row then explains; empty columns when not given) and its observability at
    the LDV, ``observability[r, k]`` (the amplitude there relative to the mode's largest)."""

    conditions: tuple[str, ...]
    weights: FloatArray
    f1_hz: FloatArray
    f2_hz: FloatArray
    envelope_hz: Ranges
    modes_hz: FloatArray = dataclasses.field(default_factory=lambda: np.empty((0, 0)))
    observability: FloatArray = dataclasses.field(default_factory=lambda: np.empty((0, 0)))

    @property
    def nominal_ranges_hz(self) -> Ranges:
        """Ranges of the nominal rows ± 3 σ (the informative search ranges)."""
        return self.condition_ranges_hz()["nominal"]

    def condition_ranges_hz(self) -> dict[str, Ranges]:
        """Per condition (nominal first, then by prior mass), its rows' ranges ± 3 σ."""
        out: dict[str, Ranges] = {}
        names = np.array(self.conditions)
        for name in dict.fromkeys(self.conditions):
            rows = names == name
            pair = [
                _padded_range(c) or (math.nan, math.nan)
                for c in (self.f1_hz[rows], self.f2_hz[rows])
            ]
            out[name] = (pair[0], pair[1])
        return out

    def log_density(self, f1_hz: FloatArray, f2_hz: FloatArray) -> FloatArray:
        """``ln p(f1, f2)`` for arrays of candidate pairs (a NaN entry: that mode unseen, a
        factor of 10⁻⁵ /Hz — below the uniform floor, so any genuine peak is preferred)."""
        a = np.asarray(f1_hz, dtype=np.float64)[..., None]
        b = np.asarray(f2_hz, dtype=np.float64)[..., None]
        g1 = _slot_density(a, self.f1_hz, _UNSEEN_F1)
        g2 = _slot_density(b, self.f2_hz, _UNSEEN_DENSITY)
        mix = (self.weights * g1 * g2).sum(axis=-1)
        log_density: FloatArray = np.log(mix + self._uniform_density)
        return log_density

    @property
    def _uniform_density(self) -> float:
        """The uniform floor's density over the envelope (per Hz²)."""
        (lo1, hi1), (lo2, hi2) = self.envelope_hz
        return _UNIFORM_MASS / max((hi1 - lo1) * (hi2 - lo2), 1e-9)

    def log_pair_density(
        self, frequency_hz: FloatArray, evidence: FloatArray, explain_weight: float
    ) -> FloatArray:
        """``ln p`` of every assignment of peaks to ``(f1, f2)`` *and* of the other peaks.

        ``frequency_hz``/``evidence`` (``ln SNR ≥ 0``) of ``n`` detected peaks; returns
        ``(n + 1, n + 1)``, entry ``[i, j]`` for ``f1 = peak i``, ``f2 = peak j`` (index ``n``:
        that mode unseen). A row explains a peak that sits on any of its modes, seen or not (a
        buried mode's small peak, a third mode); each peak a row leaves unexplained costs it
        ``explain_weight · evidence`` (a strong peak is unlikely to be noise), so the pair is
        read off the condition that accounts for the whole spectrum, not only for two peaks.
        Without ``modes_hz`` this is :meth:`log_density` of the pairs.
        """
        c = np.asarray(frequency_hz, dtype=np.float64)
        e = np.asarray(evidence, dtype=np.float64)
        cand = np.append(c, math.nan)[None, :]
        gs = [  # (R, n + 1)
            _slot_density(cand, self.f1_hz[:, None], _UNSEEN_F1),
            _slot_density(cand, self.f2_hz[:, None], _UNSEEN_DENSITY),
        ]
        uniform = self._uniform_density
        if self.modes_hz.size == 0 or c.size == 0:
            mix = np.einsum("r,ri,rj->ij", self.weights, gs[0], gs[1])
            log_density: FloatArray = np.log(mix + uniform)
            return log_density
        # Modes first, rows last: each elementwise step and the maximum over the modes then
        # run along the hundreds of rows, not along a handful of peaks or modes hundreds of
        # times (the same values, half the time). ``explained`` in row order, (R, n), as the
        # sums over it expect.
        mu = np.ascontiguousarray(self.modes_hz.T)[:, None, :]  # (K, 1, R)
        near = np.exp(-0.5 * ((c[None, :, None] - mu) / model_sd_hz(mu)) ** 2)  # (K, n, R)
        explained = np.ascontiguousarray(np.nan_to_num(near, nan=0.0).max(axis=0).T)
        cost = explain_weight * (1.0 - explained) * e[None, :]  # (R, n)
        total = cost.sum(axis=1)  # (R,)
        everything = explain_weight * float(e.sum())  # the uniform floor explains nothing
        base = min(float(total.min()), everything)
        # The chosen peaks are accounted for by the pair itself: their own cost is refunded.
        refund = np.append(cost, np.zeros((cost.shape[0], 1)), axis=1)  # (R, n + 1)
        a = gs[0] * np.exp(refund)
        b = gs[1] * np.exp(refund)
        mix = np.einsum("r,ri,rj->ij", self.weights * np.exp(base - total), a, b)
        e_all = np.append(explain_weight * e, 0.0)
        floor = uniform * np.exp(base - everything + e_all[:, None] + e_all[None, :])
        log_pairs: FloatArray = np.log(mix + floor) - base
        return log_pairs

    def most_likely_condition(self, f1_hz: float, f2_hz: float) -> str:
        """The condition whose rows explain the pair best (posterior mass)."""
        names = np.array(self.conditions)
        a, b = np.array([f1_hz]), np.array([f2_hz])
        best, best_mass = "nominal", -1.0
        for name in dict.fromkeys(self.conditions):
            rows = names == name
            sub = dataclasses.replace(self, weights=self.weights * rows)
            mass = float(np.exp(sub.log_density(a, b))[0])
            if mass > best_mass:
                best, best_mass = name, mass
        return best


def model_sd_hz(f: FloatArray | float) -> FloatArray:
    """The model uncertainty of a mode the prior puts at ``f`` (module doc): 2 % + 0.3 Hz. A
    wider blur merges rows of different κD; a narrower one is sharper than the ±2 % by which
    an independent model of the same drill differs from ours."""
    sd_hz: FloatArray = _REL_SD * np.asarray(f) + _ABS_SD_HZ
    return sd_hz


def _slot_density(cand: FloatArray, mu: FloatArray, unseen: float) -> FloatArray:
    """Density of candidate frequencies for one mode slot under rows of means ``mu``
    (broadcast): the model-error Gaussian, 0 where a row does not see the mode, ``unseen``
    for a NaN candidate."""
    sd = model_sd_hz(mu)
    g = np.exp(-0.5 * ((cand - mu) / sd) ** 2) / (math.sqrt(2 * math.pi) * sd)
    g = np.where(np.isfinite(mu), g, 0.0)
    return np.where(np.isnan(cand), unseen, g)


def _padded_range(f: FloatArray) -> tuple[float, float] | None:
    """The span of the finite ``f`` ± 3 σ of the model uncertainty (``None`` if none is)."""
    finite = f[np.isfinite(f)]
    if not finite.size:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    return (max(lo - 3 * float(model_sd_hz(lo)), 0.0), hi + 3 * float(model_sd_hz(hi)))


def _envelope(f1: FloatArray, f2: FloatArray) -> Ranges:
    env = [_padded_range(f) for f in (f1, f2)]
    unseen = (max(1.0 - 3 * float(model_sd_hz(1.0)), 0.0), 2.0 + 3 * float(model_sd_hz(2.0)))
    return (env[0] or unseen, env[1] or unseen)


def _frozen(*arrays: FloatArray) -> None:
    for a in arrays:
        a.flags.writeable = False


@functools.lru_cache(maxsize=1024)
def _node(length_cm: int, depth_mm: int, sensor_cm: int, kd_kilo: int) -> ModePrior:
    """The prior solved at one depth node (:mod:`augerviz.models.depth_nodes`)."""
    length, depth, sensor, kd = length_cm / 100, depth_mm / 1000, sensor_cm / 100, kd_kilo * 1e3
    depth = min(depth, length)
    sensor = min(sensor, length - depth)
    rows: list[tuple[str, float, float, float]] = []
    weights: list[float] = []
    per_fault = (1.0 - _NOMINAL_MASS) / (len(CONDITIONS) - 1)
    for name in CONDITIONS:
        if name == "nominal":
            block = [(name, 0.0, math.nan, kd * s) for s in _NOMINAL_KD]
            mass = _NOMINAL_MASS
        else:
            fractions = _LOCATIONS if name in LOCATED_CONDITIONS else (math.nan,)
            at = [length - depth + f * depth if math.isfinite(f) else math.nan for f in fractions]
            block = [(name, s, x, kd * k) for s in _SEVERITIES for x in at for k in _FAULT_KD]
            mass = per_fault
        rows.extend(block)
        weights.extend([mass / len(block)] * len(block))
    names, sev, loc, kds = zip(*rows, strict=True)
    batch = beam_batch(length, depth, list(names), sev, loc, kd_n_per_m2=kds)
    observed = observed_modes(batch, sensor)
    seen = observed.observed_hz
    f1, f2 = np.array(seen[:, 0], dtype=float), np.array(seen[:, 1], dtype=float)
    every = np.array(observed.frequencies_hz, dtype=float)
    obs = np.array(observed.observability, dtype=float)
    w = np.array(weights) * (1.0 - _UNIFORM_MASS)
    _frozen(w, f1, f2, every, obs)
    return ModePrior(tuple(names), w, f1, f2, _envelope(f1, f2), every, obs)


# A recording walks down in depth: the millimetres between nodes are rarely revisited, and
# each entry holds every row's modes (~70 kB at 557 rows), so few are kept.
@functools.lru_cache(maxsize=32)
def _between(length_cm: int, depth_mm: int, sensor_cm: int, kd_kilo: int) -> ModePrior:
    """The prior between two depth nodes: every row's modes and observabilities interpolated
    linearly in depth (the rows of two nodes are the same conditions, severities, location
    fractions and κD), and what the laser sees read off the interpolated observabilities.
    Taking the nearer node's pair instead is wrong wherever a mode crosses the observability
    threshold between the nodes (5 cm apart below 35 cm); how often the interpolated prior
    still disagrees with the model at the exact depth is measured by
    ``benchmarks/bench_mode_prior_depth.py``.
    """
    lo_mm, hi_mm, t = depth_bracket(depth_mm / 1000, length_cm / 100)
    a = _solved((length_cm, lo_mm, sensor_cm, kd_kilo))
    b = _solved((length_cm, hi_mm, sensor_cm, kd_kilo))
    every = between_nodes(a.modes_hz, b.modes_hz, t)
    obs = between_nodes(a.observability, b.observability, t)
    seen = seen_frequencies(every, obs)
    f1, f2 = np.array(seen[:, 0]), np.array(seen[:, 1])
    _frozen(f1, f2, every, obs)
    return dataclasses.replace(
        a, f1_hz=f1, f2_hz=f2, envelope_hz=_envelope(f1, f2), modes_hz=every, observability=obs
    )


#: Nodes solved in another process and installed here (:func:`install_prior_nodes`): read
#: before the solver's cache, never evicted (the caller installs what it will read).
_INSTALLED: dict[PriorNode, ModePrior] = {}


def _solved(node: PriorNode) -> ModePrior:
    installed = _INSTALLED.get(node)
    return installed if installed is not None else _node(*node)


def _state(
    length_m: float, depth_m: float, sensor_position_m: float, kd_n_per_m2: float
) -> tuple[PriorNode, tuple[PriorNode, ...], float]:
    """The state's key (depth in mm), the nodes the prior there is read from, and the weight
    of the upper one (0 or 1: the prior is that node's)."""
    length = max(_LENGTH_GRID_M, round(length_m / _LENGTH_GRID_M) * _LENGTH_GRID_M)
    length_cm = round(length * 100)
    depth_mm = min(max(round(depth_m * 1000.0), 0), length_cm * 10)
    lo, hi, t = depth_bracket(depth_mm / 1000, length)
    sensor_cm = round(min(max(sensor_position_m, 0.0), length - depth_mm / 1000) * 100)
    kd_kilo = round(kd_n_per_m2 / 1e3)
    key = (length_cm, depth_mm, sensor_cm, kd_kilo)
    if t <= 0.0:
        return key, ((length_cm, lo, sensor_cm, kd_kilo),), t
    if t >= 1.0:
        return key, ((length_cm, hi, sensor_cm, kd_kilo),), t
    # _between brackets the depth on the length in cm: the nodes it reads
    lo_mm, hi_mm, _ = depth_bracket(depth_mm / 1000, length_cm / 100)
    return key, ((length_cm, lo_mm, sensor_cm, kd_kilo), (length_cm, hi_mm, sensor_cm, kd_kilo)), t


def prior_nodes(
    length_m: float,
    depth_m: float,
    sensor_position_m: float,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
) -> tuple[PriorNode, ...]:
    """The depth nodes :func:`mode_prior` reads at this drill state (one, or the two around
    the depth)."""
    return _state(length_m, depth_m, sensor_position_m, kd_n_per_m2)[1]


def solve_prior_nodes(nodes: Iterable[PriorNode]) -> dict[PriorNode, ModePrior]:
    """The prior solved at each of ``nodes`` (from this process's cache where it holds them):
    a table to hand to :func:`install_prior_nodes` in another process. The prior at a node is
    a pure function of the node, so a table solved anywhere gives the same priors."""
    return {node: _solved(node) for node in nodes}


def install_prior_nodes(table: Mapping[PriorNode, ModePrior]) -> None:
    """Make :func:`mode_prior` read these nodes from ``table`` (a
    :func:`solve_prior_nodes` result, e.g. solved by another process) instead of solving
    them; the arrays are made read-only, as the solver's own are."""
    for node, prior in table.items():
        _frozen(prior.weights, prior.f1_hz, prior.f2_hz, prior.modes_hz, prior.observability)
        _INSTALLED[node] = prior


def mode_prior(
    length_m: float,
    depth_m: float,
    sensor_position_m: float,
    kd_n_per_m2: float = PAPER_KD_N_PER_M2,
) -> ModePrior:
    """The ranked prior at this auger length, depth and LDV spot: solved on the depth nodes
    of :func:`~augerviz.models.depth_nodes.depth_bracket` (fine near the surface, where the
    modes move fastest with depth) and interpolated to the millimetre between them; cached."""
    key, nodes, _ = _state(length_m, depth_m, sensor_position_m, kd_n_per_m2)
    if len(nodes) == 1:
        return _solved(nodes[0])
    return _between(*key)
