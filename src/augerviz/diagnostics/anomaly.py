"""Is this window nominal drilling? A calibrated anomaly probability from two frequencies.

Before the question "which fault", each window is judged against nominal drilling given what
is not known about it: the foundation modulus ``κD`` (log-uniform over ±40 % of the
calibrated value, the networks' training range) and the errors of the peak picking.

**Pick model.** In ``x = log f`` a picked frequency of a true mode ``c = log f_mode`` is
(:class:`PickNoise`)

- good with probability ``1 − ε``: ``x ~ N(c, σ²)``, ``σ² = σ_rel² + (σ_abs / f)²`` (the
  relative part: model error, depth error, peak bias of a damped resonance; the absolute
  part: the Welch resolution);
- wrong with probability ``ε`` (``ε_fallback`` when the picker's own rules say the pick is
  the nearest-harmonic fallback, ``nearest_harmonic_f1``/``_f2``): anywhere in the band,
  ``x ~ U(log f_lo, log f_hi)`` (a harmonic, a notch skirt, another mode);
- and, for the pair, a *split* with probability ``s``: both picks on the flanks of the first
  mode's resonance, ``x1 ∈ [c1 − δ, c1]``, ``x2 ∈ [c1, c1 + δ]``
  (uniform, widened by one σ).

A pick that falls on a gear-mesh order, within one σ of ``k · N_teeth · rpm / 60``
(:func:`mesh_order_rules`), is wrong with probability ``ε_mesh`` (``mesh_error_probability``,
1 by default: the pick says nothing, and the window is judged by the other one). Where the
mesh line sits among the modes its residue after the harmonic removal is as likely as the
mode, so an anomaly explained only by such a pick is not evidence of a fault — unless the
signal itself tells them apart: a residue keeps the phase of the order's carrier, a mode does
not (:mod:`augerviz.signals.mesh_residue`), and a pick whose carrier lock is under
``RESIDUE_LOCK`` is a mode on the order (``mode_on_order_f1``/``_f2``) and counts as any pick.

So ``p(x | c) = (1 − s) Π_i [(1 − ε_i) N(x_i; c_i, σ_i) + ε_i / W] + s · S(x; c1)``, with
``W = log(f_hi / f_lo)``.

**Hypotheses.** Nominal: the mean of ``p(x | c)`` over the nominal ``κD`` curve
(:mod:`augerviz.diagnostics.model_cloud`), ``L_N``. Anomalous: a mixture of the six fault
models (equal weights, each the mean over its severities, locations and ``κD``), ``L_F``,
and, with weight ``η`` (``unknown_share``), an anomaly like no model, ``U = 1 / W²``:
``L_A = (1 − η) L_F + η U``. With the prior ``π`` (``prior_anomalous``) the window's anomaly
probability is

    P(anomalous | x) = π L_A / (π L_A + (1 − π) L_N)                         (A1)

and the likelihood ratio ``Λ = L_A / L_N`` is what the persistence filter
(:mod:`augerviz.diagnostics.persistence`) accumulates over windows — with, per point of the
nominal κD curve, the picks' nominal likelihood ``e_k`` (mean ``L_N``), so it can also judge a
window against the κD the previous windows have shown. (A1) is calibrated under
this generative model (``tests/test_anomaly.py`` draws nominal windows with ``κD`` from its
range and picks from the noise model, with and without faults, and checks both the
reliability of (A1) and the false-alarm rate).

**Which fault (the likelihood method, beyond the paper).** ``P(c | x)`` of every condition
under the same prior (nominal ``1 − π``, each fault ``π (1 − η) / 6``): the six fault
likelihoods ``L_c`` weigh the fault models against each other by how well they explain the
picks.

**Signal confidence.** How well the two frequencies single out the decided condition:
``P(decided | x)`` with equal priors on the seven conditions and only faults of severity
≥ ``CONFIDENT_SEVERITY`` — a mild fault is not a fault to tell apart. Where hard material and
corkscrewing shift the modes by well under 1 % (short augers), their likelihoods equal the
nominal one and the confidence is about 1/3, whatever the verdict. ``alternatives``: the
conditions at least half as likely as the decided one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from augerviz._types import FloatArray
from augerviz.diagnostics.model_cloud import KD_FACTOR_RANGE, ConditionCloud, condition_cloud
from augerviz.models.faults import CONDITIONS
from augerviz.signals.mesh_residue import RESIDUE_LOCK

__all__ = [
    "AnomalyModel",
    "PickNoise",
    "SignalAssessment",
    "assess_picks",
    "assess_window",
    "finite_picks",
    "mesh_order_rules",
    "nominal_shift",
    "pick_likelihood",
]

#: Faults below this severity do not count against the signal confidence.
CONFIDENT_SEVERITY = 0.5
#: A condition this fraction as likely as the decided one is an alternative.
ALTERNATIVE_RATIO = 0.5
_N_FAULTS = len(CONDITIONS) - 1


@dataclass(frozen=True)
class PickNoise:
    """The measurement model of a picked frequency (module docstring; ``x = log f``)."""

    relative_sigma: float = 0.025
    absolute_sigma_hz: float = 0.4
    error_probability: float = 0.01
    fallback_error_probability: float = 0.5
    #: A pick on a gear-mesh order (module docstring).
    mesh_error_probability: float = 1.0
    split_probability: float = 0.05
    split_width: float = 0.15
    #: The band a wrong pick lands in: this factor below the lowest / above the highest
    #: model frequency at the drill state.
    band_factor: tuple[float, float] = (1 / 3, 4.0)

    def sigma(self, log_f: FloatArray) -> FloatArray:
        return np.sqrt(self.relative_sigma**2 + (self.absolute_sigma_hz / np.exp(log_f)) ** 2)


@dataclass(frozen=True)
class AnomalyModel:
    """The anomaly test's priors and its pick model (module docstring)."""

    noise: PickNoise = field(default_factory=PickNoise)
    prior_anomalous: float = 0.2
    unknown_share: float = 0.2
    #: The anomaly probability at which a window counts as anomalous (the pipeline applies it
    #: to the persistence filter's probability; the benchmarks also to (A1) alone).
    threshold: float = 0.5


@dataclass(frozen=True)
class SignalAssessment:
    """One window judged by its two frequencies (module docstring).

    ``likelihood_ratio`` is ``Λ = L_A / L_N``; ``window_probability`` is (A1);
    ``probabilities`` the likelihood method's ``P(c | x)`` per condition;
    ``fault_probabilities`` the same given anomalous (summing to 1 over the faults);
    ``kd_factor`` the nominal ``κD`` (÷ the calibrated one) that explains the picks best;
    ``nominal_shift`` how far the picks lie from the nominal band,
    ``min_κD max_i |log(f_i / f_i,nominal(κD))|`` (:func:`nominal_shift`);
    ``confidence`` and ``alternatives`` per decided condition via :meth:`confidence_of`."""

    likelihood_ratio: float
    window_probability: float
    probabilities: dict[str, float]
    fault_probabilities: dict[str, float]
    kd_factor: float
    nominal_shift: float
    confident_likelihoods: dict[str, float]
    #: ``e_k``: the picks' likelihood under nominal drilling at each point of the nominal
    #: ``κD`` curve, scaled so that their mean is ``L_N`` (the persistence filter tracks κD).
    nominal_likelihoods: FloatArray = field(default_factory=lambda: np.empty(0), compare=False)
    #: ``L_A``.
    anomalous_likelihood: float = math.nan
    #: What a judge of the picks against a learnt baseline needs
    #: (:mod:`augerviz.diagnostics.pick_baseline`): the picks ``x = log f``, the nominal curve
    #: ``log f_i,nominal(κD_k)`` ``(K, 2)`` (NaN where the LDV sees no such pair), the scale
    #: that turns a pick density into ``e_k`` (``K ·`` the point's weight), the wrong-pick band
    #: and which picks are the picker's fallback / on a gear-mesh order.
    log_picks: FloatArray = field(default_factory=lambda: np.empty(0), compare=False)
    nominal_log_hz: FloatArray = field(default_factory=lambda: np.empty((0, 2)), compare=False)
    nominal_scale: FloatArray = field(default_factory=lambda: np.empty(0), compare=False)
    band_log_hz: tuple[float, float] = (math.nan, math.nan)
    fallback: tuple[bool, bool] = (False, False)
    mesh: tuple[bool, bool] = (False, False)

    def confidence_of(self, condition: str) -> tuple[float, tuple[str, ...]]:
        """``(P(condition | x)`` with equal priors and severe faults only, the alternatives)."""
        like = self.confident_likelihoods
        total = sum(like.values())
        if not total > 0:
            return 0.0, tuple(c for c in CONDITIONS if c != condition)
        mine = like.get(condition, 0.0)
        others = tuple(
            c for c in CONDITIONS if c != condition and like[c] >= ALTERNATIVE_RATIO * mine
        )
        return mine / total, others


def finite_picks(f1_hz: float | None, f2_hz: float | None) -> bool:
    """Both picks present and positive (a picker may give ``None`` or NaN for no peak)."""
    return all(v is not None and math.isfinite(v) and v > 0 for v in (f1_hz, f2_hz))


#: The highest gear-mesh order a pick is checked against.
MAX_MESH_ORDER = 6


def mesh_order_rules(
    f1_hz: float,
    f2_hz: float,
    rotation_speed_rpm: float,
    gear_teeth: int,
    noise: PickNoise | None = None,
    *,
    carrier_lock: tuple[float, float] = (math.nan, math.nan),
) -> tuple[str, ...]:
    """``mesh_order_f1`` / ``mesh_order_f2`` for a pick within one pick σ of a gear-mesh order
    ``k · N_teeth · rpm / 60`` (k = 1 … :data:`MAX_MESH_ORDER`; the rpm and the tooth count are
    known, so where the mesh lines fall is known): such a pick may be the line's residue.

    ``carrier_lock``: each pick's :func:`~augerviz.signals.mesh_residue.carrier_lock` (NaN:
    not measured). A pick on an order whose lock is under
    :data:`~augerviz.signals.mesh_residue.RESIDUE_LOCK` keeps no phase of the carrier: it is
    a mode sitting on the order, not the order's residue, and gets ``mode_on_order_f1`` /
    ``_f2`` instead (the pick counts as any other)."""
    n = noise or PickNoise()
    mesh_hz = gear_teeth * rotation_speed_rpm / 60.0
    if not (math.isfinite(mesh_hz) and mesh_hz > 0):
        return ()
    orders = mesh_hz * np.arange(1, MAX_MESH_ORDER + 1)
    out = []
    for slot, f in enumerate((f1_hz, f2_hz)):
        if not (math.isfinite(f) and f > 0):
            continue
        sigma = float(n.sigma(np.array([math.log(f)]))[0])
        if float(np.min(np.abs(np.log(f / orders)))) <= sigma:
            lock = carrier_lock[slot]
            free = math.isfinite(lock) and lock < RESIDUE_LOCK
            out.append(f"{'mode_on_order' if free else 'mesh_order'}_f{slot + 1}")
    return tuple(out)


def _fallbacks(rules: Sequence[str]) -> tuple[bool, bool]:
    return ("nearest_harmonic_f1" in rules, "nearest_harmonic_f2" in rules)


def _mesh_orders(rules: Sequence[str]) -> tuple[bool, bool]:
    return ("mesh_order_f1" in rules, "mesh_order_f2" in rules)


def pick_likelihood(
    log_picks: FloatArray,
    centres: FloatArray,
    noise: PickNoise,
    band_log_hz: tuple[float, float],
    fallback: tuple[bool, bool] = (False, False),
    *,
    mesh: tuple[bool, bool] = (False, False),
    sigma: FloatArray | None = None,
) -> FloatArray:
    """``p(x | c)`` of the picks ``x = log f`` (2,) for every centre ``c`` (P, 2);
    ``fallback`` / ``mesh``: which picks are the picker's fallback / on a gear-mesh order;
    ``sigma`` (broadcast to ``c``) replaces the noise model's ``σ`` (a learnt scatter)."""
    width = band_log_hz[1] - band_log_hz[0]
    sigma = noise.sigma(centres) if sigma is None else np.broadcast_to(sigma, centres.shape)
    z = (log_picks[None, :] - centres) / sigma
    gauss = np.exp(-0.5 * z * z) / (math.sqrt(2.0 * math.pi) * sigma)
    eps = np.array(
        [
            noise.mesh_error_probability
            if on_mesh
            else noise.fallback_error_probability
            if fb
            else noise.error_probability
            for fb, on_mesh in zip(fallback, mesh, strict=True)
        ]
    )
    inside = (band_log_hz[0] <= log_picks) & (log_picks <= band_log_hz[1])
    wrong = np.where(inside, 1.0 / width, 0.0)
    single = np.prod((1.0 - eps) * gauss + eps * wrong, axis=1)
    # Both split picks sit on the first mode's resonance: its σ widens both boxes.
    c1, s1 = centres[:, 0], sigma[:, 0]
    d = noise.split_width
    x1, x2 = log_picks
    in_split = (x1 >= c1 - d - s1) & (x1 <= c1 + s1) & (x2 >= c1 - s1) & (x2 <= c1 + d + s1)
    split = np.where(in_split & (x2 > x1), 1.0 / (d + 2.0 * s1) ** 2, 0.0)
    density: FloatArray = (1.0 - noise.split_probability) * single + noise.split_probability * split
    return density


def assess_picks(
    f1_hz: float,
    f2_hz: float,
    cloud: ConditionCloud,
    model: AnomalyModel | None = None,
    rules: Sequence[str] = (),
) -> SignalAssessment:
    """Judge the picks against a model cloud (the module's equations)."""
    m = model or AnomalyModel()
    log_picks = np.log(np.array([f1_hz, f2_hz], dtype=float))
    finite = cloud.weight > 0
    lo = float(np.min(cloud.log_f_hz[finite])) + math.log(m.noise.band_factor[0])
    hi = float(np.max(cloud.log_f_hz[finite])) + math.log(m.noise.band_factor[1])
    band = (lo, hi)
    p = pick_likelihood(
        log_picks, cloud.log_f_hz, m.noise, band, _fallbacks(rules), mesh=_mesh_orders(rules)
    )
    wp = p * cloud.weight
    like = np.bincount(cloud.condition, weights=wp, minlength=len(CONDITIONS))
    severe = (cloud.condition == 0) | (cloud.severity >= CONFIDENT_SEVERITY)
    w_severe = np.where(severe, cloud.weight, 0.0)
    norm = np.bincount(cloud.condition, weights=w_severe, minlength=len(CONDITIONS))
    like_severe = np.bincount(cloud.condition, weights=p * w_severe, minlength=len(CONDITIONS))
    like_severe = np.where(norm > 0, like_severe / np.where(norm > 0, norm, 1.0), 0.0)
    unknown = 1.0 / (hi - lo) ** 2
    l_nominal = float(like[0])
    l_faults = float(like[1:].mean())
    l_anomalous = (1.0 - m.unknown_share) * l_faults + m.unknown_share * unknown
    prior = m.prior_anomalous
    evidence = prior * l_anomalous + (1.0 - prior) * l_nominal
    window_p = prior * l_anomalous / evidence
    ratio = l_anomalous / l_nominal if l_nominal > 0 else math.inf
    fault_prior = prior * (1.0 - m.unknown_share) / _N_FAULTS
    probs = {"nominal": (1.0 - prior) * l_nominal / evidence}
    for k, name in enumerate(CONDITIONS[1:], start=1):
        probs[name] = fault_prior * float(like[k]) / evidence
    total_f = float(like[1:].sum())
    fault_probs = {
        name: (float(like[k]) / total_f if total_f > 0 else 1.0 / _N_FAULTS)
        for k, name in enumerate(CONDITIONS[1:], start=1)
    }
    nominal_rows = np.flatnonzero(cloud.nominal)
    per_kd = nominal_rows.size * wp[nominal_rows]
    best = nominal_rows[int(np.argmax(p[nominal_rows]))]
    kd_factor = _kd_factor(int(best - nominal_rows[0]), nominal_rows.size)
    return SignalAssessment(
        likelihood_ratio=ratio,
        window_probability=window_p,
        probabilities=probs,
        fault_probabilities=fault_probs,
        kd_factor=kd_factor,
        nominal_shift=nominal_shift(log_picks, cloud),
        confident_likelihoods={c: float(like_severe[k]) for k, c in enumerate(CONDITIONS)},
        nominal_likelihoods=per_kd,
        anomalous_likelihood=l_anomalous,
        log_picks=log_picks,
        nominal_log_hz=np.where(
            (cloud.weight[nominal_rows] > 0)[:, None], cloud.log_f_hz[nominal_rows], np.nan
        ),
        nominal_scale=nominal_rows.size * cloud.weight[nominal_rows],
        band_log_hz=band,
        fallback=_fallbacks(rules),
        mesh=_mesh_orders(rules),
    )


def nominal_shift(log_f_hz: FloatArray, cloud: ConditionCloud) -> float:
    """``min_κD max_i |x_i − log f_i,nominal(κD)|``: the distance of ``(log f1, log f2)`` from
    the nominal band (the nominal curve over the ``κD`` range), as a relative shift."""
    nominal = cloud.log_f_hz[cloud.nominal & (cloud.weight > 0)]
    return float(np.min(np.max(np.abs(nominal - np.asarray(log_f_hz)[None, :]), axis=1)))


def _kd_factor(position: int, n: int) -> float:
    lo, hi = np.log(KD_FACTOR_RANGE)
    return float(np.exp(lo + (hi - lo) * position / max(n - 1, 1)))


def assess_window(
    f1_hz: float | None,
    f2_hz: float | None,
    *,
    depth_m: float,
    length_m: float,
    sensor_position_m: float,
    kd_n_per_m2: float,
    rules: Sequence[str] = (),
    model: AnomalyModel | None = None,
) -> SignalAssessment | None:
    """:func:`assess_picks` at the window's drill state; ``None`` without two picks or
    without a drill state (no data: the signal says nothing)."""
    state = (depth_m, length_m)
    if f1_hz is None or f2_hz is None:
        return None
    if not finite_picks(f1_hz, f2_hz) or not all(math.isfinite(v) for v in state):
        return None
    if length_m <= 0:
        return None
    cloud = condition_cloud(length_m, depth_m, sensor_position_m, kd_n_per_m2)
    return assess_picks(float(f1_hz), float(f2_hz), cloud, model, rules)
