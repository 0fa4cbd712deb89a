"""What each condition predicts for the picked ``(f1, f2)`` at one drill state.

The signal-based diagnosis judges a window against the models at the window's depth and
auger length: nominal drilling over the foundation modulus' uncertainty, and every fault over
its severity, location and ``κD``. This module lays those predictions out as a *cloud*:
points ``log f = (log f1, log f2)`` of the first two modes the LDV sees
(:func:`augerviz.diagnostics.database.observed_frequencies_hz`, the networks' own
definition), each with its condition and a prior weight.

Grid (documented, fixed):

- ``κD`` log-uniform over ``KD_FACTOR_RANGE`` × the calibrated modulus — the networks'
  training range (:class:`augerviz.diagnostics.database.DatabaseSpec`, ±40 %). Nominal:
  ``NOMINAL_KD_NODES`` solved points, interpolated linearly in ``log κD`` to
  ``NOMINAL_KD_POINTS`` (the nominal curve must be smooth on the scale of the pick noise),
  every mode and its observability, and what the laser sees read off them;
  faults: ``FAULT_KD_FACTORS``.
- fault severity ``s`` on ``SEVERITIES`` (``s = 1`` is the rigid limit), location (binding,
  jamming) at ``LOCATION_FRACTIONS`` of the embedded part below the surface.

Solved on the depth nodes of :mod:`augerviz.models.depth_nodes` (cached per auger length,
sensor position and ``κD``) and interpolated linearly in depth the same way (every mode, its
observability, then the seen pair; as :mod:`augerviz.signals.prior` does): ~40 ms per
node; nodes are
2 mm apart at the surface, where the first centimetre of soil doubles a short auger's first
mode, and 5 cm apart (≈ 100 s of drilling at the library's rates of penetration) from 35 cm
down.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from augerviz._types import FloatArray
from augerviz.diagnostics.database import with_stand_ins
from augerviz.models.depth_nodes import between_nodes, depth_bracket
from augerviz.models.faults import CONDITIONS, LOCATED_CONDITIONS, beam_batch
from augerviz.models.modes import observed_modes, seen_frequencies

__all__ = [
    "KD_FACTOR_RANGE",
    "SEVERITIES",
    "CloudNode",
    "ConditionCloud",
    "cloud_nodes",
    "condition_cloud",
    "install_cloud_nodes",
    "solve_cloud_nodes",
]

#: A depth node of the model cloud: ``(length_cm, depth_mm, sensor_mm, kd_kilo)`` (auger
#: length in cm, node depth in mm, LDV spot in mm, ``κD`` in kN/m²), the key
#: :func:`condition_cloud` solves and caches the cloud's modes under.
CloudNode = tuple[int, int, int, int]


#: The networks' training range of ``κD`` around the calibrated value (DatabaseSpec).
KD_FACTOR_RANGE = (0.6, 1.4)
NOMINAL_KD_NODES = 9
NOMINAL_KD_POINTS = 41
FAULT_KD_FACTORS = (0.6, 0.92, 1.4)
SEVERITIES = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
LOCATION_FRACTIONS = (0.03, 0.2, 0.5, 0.8)


@dataclass(frozen=True, eq=False)
class ConditionCloud:
    """Model predictions at one drill state: point ``k`` is condition ``condition[k]``
    (index into :data:`CONDITIONS`) at ``severity[k]`` with ``log_f_hz[k] = (log f1, log f2)``
    and a prior weight ``weight[k]`` (the weights of one condition sum to 1)."""

    condition: NDArray[np.int64]
    severity: FloatArray
    log_f_hz: FloatArray
    weight: FloatArray

    @property
    def nominal(self) -> NDArray[np.bool_]:
        nominal: NDArray[np.bool_] = self.condition == 0
        return nominal


def _grid() -> tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray]:
    """``(condition, severity, location fraction, κD factor)`` of every fault point."""
    rows = []
    for index, name in enumerate(CONDITIONS[1:], start=1):
        fractions = LOCATION_FRACTIONS if name in LOCATED_CONDITIONS else (math.nan,)
        for s in SEVERITIES:
            for frac in fractions:
                for k in FAULT_KD_FACTORS:
                    rows.append((index, s, frac, k))
    a = np.array(rows, dtype=float)
    return a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3]


_FAULT_GRID = _grid()
_LOG_KD_RANGE = (math.log(KD_FACTOR_RANGE[0]), math.log(KD_FACTOR_RANGE[1]))
_NOMINAL_KD = np.exp(np.linspace(*_LOG_KD_RANGE, NOMINAL_KD_NODES))
_NOMINAL_KD_FINE = np.exp(np.linspace(*_LOG_KD_RANGE, NOMINAL_KD_POINTS))
_NEAREST_KD_NODE = np.abs(np.log(_NOMINAL_KD_FINE[:, None] / _NOMINAL_KD[None, :])).argmin(axis=1)


def _along_kd(values: FloatArray) -> FloatArray:
    """Every mode's ``values`` at the solved nominal ``κD`` ``(N, K)``, interpolated mode by mode
    in ``log κD`` to the fine points ``(NOMINAL_KD_POINTS, K)`` (a mode the solver missed at a
    node: the nearer node's value)."""
    x, fine = np.log(_NOMINAL_KD), np.log(_NOMINAL_KD_FINE)
    out = np.stack([np.interp(fine, x, values[:, k]) for k in range(values.shape[1])], axis=1)
    return np.where(np.isnan(out), values[_NEAREST_KD_NODE], out)


@functools.lru_cache(maxsize=512)
def _node(
    length_cm: int, depth_mm: int, sensor_mm: int, kd_kilo: int
) -> tuple[FloatArray, FloatArray]:
    """Every mode's ``log f`` and observability for every cloud point (nominal first) at one
    depth node, ``(P, K)`` each."""
    length, depth = length_cm / 100.0, min(depth_mm / 1000.0, length_cm / 100.0)
    sensor, kd = sensor_mm / 1000.0, kd_kilo * 1e3
    n = _NOMINAL_KD.size
    nominal = observed_modes(
        beam_batch(np.full(n, length), np.full(n, depth), 0, kd_n_per_m2=kd * _NOMINAL_KD),
        np.full(n, sensor),
    )
    log_f = [_along_kd(np.log(nominal.frequencies_hz))]
    obs = [_along_kd(nominal.observability)]
    cond, sev, frac, kdf = _FAULT_GRID
    surface = length - depth
    faults = np.empty((cond.size, log_f[0].shape[1]))
    fault_obs = np.empty_like(faults)
    for index in np.unique(cond):
        rows = np.flatnonzero(cond == index)
        batch = beam_batch(
            np.full(rows.size, length),
            np.full(rows.size, depth),
            int(index),
            sev[rows],
            surface + frac[rows] * depth,
            kd_n_per_m2=kd * kdf[rows],
        )
        modes = observed_modes(batch, np.full(rows.size, sensor))
        faults[rows], fault_obs[rows] = np.log(modes.frequencies_hz), modes.observability
    every, seen = np.concatenate([*log_f, faults]), np.concatenate([*obs, fault_obs])
    every.flags.writeable = seen.flags.writeable = False
    return every, seen


def _weights(condition: NDArray[np.int64], good: NDArray[np.bool_]) -> FloatArray:
    w = good.astype(float)
    for c in np.unique(condition):
        m = condition == c
        total = w[m].sum()
        w[m] = w[m] / total if total > 0 else 0.0
    return w


#: Nodes solved in another process and installed here (:func:`install_cloud_nodes`): read
#: before the solver's cache, never evicted (the caller installs what it will read).
_INSTALLED: dict[CloudNode, tuple[FloatArray, FloatArray]] = {}


def _solved(node: CloudNode) -> tuple[FloatArray, FloatArray]:
    installed = _INSTALLED.get(node)
    return installed if installed is not None else _node(*node)


def _state(
    length_m: float, depth_m: float, sensor_position_m: float, kd_n_per_m2: float
) -> tuple[tuple[CloudNode, ...], float]:
    """The nodes the cloud at this state is read from and the weight of the upper one."""
    length_cm = max(1, round(length_m * 100.0))
    lo, hi, t = depth_bracket(depth_m, length_cm / 100.0)
    sensor_mm, kd_kilo = round(sensor_position_m * 1000.0), round(kd_n_per_m2 / 1e3)
    if t > 0.0:
        return ((length_cm, lo, sensor_mm, kd_kilo), (length_cm, hi, sensor_mm, kd_kilo)), t
    return ((length_cm, lo, sensor_mm, kd_kilo),), t


def cloud_nodes(
    length_m: float, depth_m: float, sensor_position_m: float, kd_n_per_m2: float
) -> tuple[CloudNode, ...]:
    """The depth nodes :func:`condition_cloud` reads at this drill state (one, or the two
    around the depth)."""
    return _state(length_m, depth_m, sensor_position_m, kd_n_per_m2)[0]


def solve_cloud_nodes(
    nodes: Iterable[CloudNode],
) -> dict[CloudNode, tuple[FloatArray, FloatArray]]:
    """Every mode's ``log f`` and observability of the cloud at each of ``nodes`` (from this
    process's cache where it holds them): a table to hand to :func:`install_cloud_nodes` in
    another process. The cloud at a node is a pure function of the node."""
    return {node: _solved(node) for node in nodes}


def install_cloud_nodes(table: Mapping[CloudNode, tuple[FloatArray, FloatArray]]) -> None:
    """Make :func:`condition_cloud` read these nodes from ``table`` (a
    :func:`solve_cloud_nodes` result, e.g. solved by another process) instead of solving
    them; the arrays are made read-only, as the solver's own are."""
    for node, (log_f, observability) in table.items():
        log_f.flags.writeable = observability.flags.writeable = False
        _INSTALLED[node] = (log_f, observability)


def condition_cloud(
    length_m: float, depth_m: float, sensor_position_m: float, kd_n_per_m2: float
) -> ConditionCloud:
    """The model cloud at this drill state (module docstring), interpolated in depth."""
    nodes, t = _state(length_m, depth_m, sensor_position_m, kd_n_per_m2)
    log_every, obs = _solved(nodes[0])
    if t > 0.0:
        # Every mode and its observability interpolated in depth, and what the laser sees
        # read off the result: where a mode crosses the threshold between two nodes (5 cm
        # apart below 35 cm) a slot-by-slot interpolation made values of no mode at all, and
        # the nearer node's pair is another pair than the model's at the depth.
        b_every, b_obs = _solved(nodes[1])
        log_every, obs = between_nodes(log_every, b_every, t), between_nodes(obs, b_obs, t)
    every = np.exp(log_every)
    log_f = np.log(with_stand_ins(seen_frequencies(every, obs), every))
    cond = np.concatenate([np.zeros(NOMINAL_KD_POINTS, np.int64), _FAULT_GRID[0]])
    severity = np.concatenate([np.zeros(NOMINAL_KD_POINTS), _FAULT_GRID[1]])
    good = np.asarray(np.isfinite(log_f).all(axis=1), dtype=np.bool_)
    log_f = np.where(good[:, None], log_f, 0.0)
    return ConditionCloud(cond, severity, log_f, _weights(cond, good))
