"""A fault persists, and so does nominal drilling — and its soil: a filter over windows.

The anomaly test (:mod:`augerviz.diagnostics.anomaly`) gives each window the likelihood of its
picks under nominal drilling at every ``κD`` of the nominal curve, ``e_k`` (scaled so their
mean is ``L_N``), and under the anomalous hypothesis, ``L_A``. A hidden state (nominal /
anomalous) evolves from window to window as a Markov chain: a nominal window is followed by an
onset with probability ``h_on`` (``onset_probability``), an anomalous one clears with
probability ``h_off`` (``clear_probability``). Alongside it the soil's ``κD`` evolves whatever
the state: a random walk of ``σ_κ`` (``kd_walk``, in ``log κD``) per window, and with
probability ``ρ`` (``kd_jump_probability``) a jump anywhere in the range (a new layer). The
forward filter over the joint state ``(nominal | anomalous) × κD_k``, ``α_N(k)``, ``α_A(k)``
(together summing to 1):

    β = (1 − ρ) W α + ρ Σα / K           (W: the walk's kernel on the κD grid)    (P0)
    q_N = (1 − h_on) β_N + h_off β_A,   q_A = h_on β_N + (1 − h_off) β_A          (P1)
    α_N ∝ q_N(k) e_k,   α_A ∝ q_A(k) L_A,   P_t = Σ α_A                           (P2)

so a window is judged against nominal drilling *at the κD the previous nominal windows have
shown*, not over the whole ±40 % range: a fault that moves the modes by a few per cent inside
the range (hard material raising the apparent stiffness) is a jump the soil did not make.
When the ``e_k`` are equal (no κD information, :meth:`PersistenceFilter.update` with a
likelihood ratio ``Λ``) the κD belief drops out and (P1)–(P2) reduce to the two-state filter

    q_t = P_{t−1} (1 − h_off) + (1 − P_{t−1}) h_on,   P_t = q_t Λ / (q_t Λ + 1 − q_t).

An onset is a jump the evidence must support: from ``P ≈ 0``, ``q ≈ h_on`` and the first
anomalous window needs ``Λ ≥ (1 − h_on) / h_on`` (5.7 with the defaults) to reach 0.5 alone;
a clear anomaly (``Λ`` in the thousands) still flags in its first window, a weaker one in its
second. A window without data (no picks) only predicts (P0)–(P1): the state is carried, the
window says nothing. The stationary anomalous share ``h_on / (h_on + h_off)`` is 0.22, close
to the anomaly test's own prior (0.2). ``h_on``/``h_off`` were chosen on the library recordings
(``benchmarks/bench_signal_diagnosis.py``): no clean nominal window above 0.5, every fault
that moves the modes ≥ 3 % off the nominal band flagged within two windows (``h_off`` 0.52).
The soil's walk (3 % per window) follows a κD that crosses its whole range in 30 windows
(``tests/test_anomaly.py``); the jump probability bounds what a sudden layer change costs: at
most a factor ``1/ρ`` on ``Λ`` for one window.

Once this drill's nominal picks are learnt (:mod:`augerviz.diagnostics.pick_baseline`), a
third chain, the *baseline* filter, runs (P0)–(P2) with ``e'_k``: the picks judged about the
learnt residual from the model with the learnt window-to-window spread instead of the model's
pick noise. The model's own error is most of that noise and the same in every window of one
drill, so a fault that moves a mode a few per cent inside the band, which the band and κD
filters take for another soil, stands out. Its κD jump probability ``ρ_b``
(``baseline_jump_probability``, 0.25) is larger: a new layer moves both picks along the
nominal curve, and the learnt spread is too narrow for the walk to follow it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from augerviz._types import FloatArray
from augerviz.diagnostics.anomaly import SignalAssessment
from augerviz.diagnostics.model_cloud import KD_FACTOR_RANGE, NOMINAL_KD_POINTS
from augerviz.diagnostics.pick_baseline import PickBaseline

__all__ = ["PersistenceFilter"]


@dataclass
class _Chain:
    """One forward filter (P0)–(P2) over ``(nominal | anomalous) × κD_k``."""

    onset: float
    clear: float
    kd_walk: float
    jump: float
    probability: float = 0.0
    nominal: FloatArray = field(init=False, repr=False)
    anomalous: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.reset(self.probability)

    def reset(self, probability: float) -> None:
        uniform = np.full(NOMINAL_KD_POINTS, 1.0 / NOMINAL_KD_POINTS)
        self.probability = probability
        self.nominal = (1.0 - probability) * uniform
        self.anomalous = probability * uniform

    def update(self, nominal_likelihoods: FloatArray | None, anomalous_likelihood: float) -> float:
        beta_n, beta_a = (self._drift(a) for a in (self.nominal, self.anomalous))
        q_n = (1.0 - self.onset) * beta_n + self.clear * beta_a
        q_a = self.onset * beta_n + (1.0 - self.clear) * beta_a
        if nominal_likelihoods is not None:
            post_n, post_a = q_n * nominal_likelihoods, q_a * anomalous_likelihood
            total = float(post_n.sum() + post_a.sum())
            if math.isfinite(total) and total > 0:
                q_n, q_a = post_n / total, post_a / total
        self.nominal, self.anomalous = q_n, q_a
        self.probability = float(min(max(q_a.sum(), 0.0), 1.0))
        return self.probability

    def copy_state(self, other: _Chain) -> None:
        self.probability = other.probability
        self.nominal, self.anomalous = other.nominal.copy(), other.anomalous.copy()

    def _drift(self, alpha: FloatArray) -> FloatArray:
        """(P0): the walk, then the jump."""
        walked = _walk_kernel(self.kd_walk) @ alpha
        prior: FloatArray = (1.0 - self.jump) * walked + self.jump * alpha.sum() / alpha.size
        return prior


@dataclass
class PersistenceFilter:
    """Forward filters over windows; ``probability`` is the largest of their
    ``P(anomalous | windows so far)``: the *band* filter judges each window against nominal
    drilling anywhere in the κD range (the ``e_k`` averaged), the *jump* filter against the
    κD the previous windows have shown (P0)–(P2). The band filter keeps a fault that stays
    outside the nominal band flagged; the jump filter sees an onset inside the band sooner,
    then takes a lasting shift for a new soil (hard material *is* stiffer ground to two
    frequencies) and lets it go. Once this drill's nominal picks are learnt
    (:mod:`augerviz.diagnostics.pick_baseline`), a third, the *baseline* filter, runs
    (P0)–(P2) with the picks judged against them: a change of a few per cent that the model's
    own error hides (:meth:`observe` only)."""

    onset_probability: float = 0.15
    clear_probability: float = 0.52
    probability: float = 0.0
    kd_walk: float = 0.03
    kd_jump_probability: float = 0.05
    #: The baseline filter's κD jump probability: a new layer moves both picks along the
    #: nominal curve, which the learnt spread is too narrow to follow by the walk.
    baseline_jump_probability: float = 0.25
    baseline: PickBaseline = field(default_factory=PickBaseline)
    _band: _Chain = field(init=False, repr=False)
    _jump: _Chain = field(init=False, repr=False)
    _tight: _Chain | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        for name in (
            "onset_probability",
            "clear_probability",
            "probability",
            "kd_jump_probability",
            "baseline_jump_probability",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} = {v}: must be in [0, 1]")
        if not (math.isfinite(self.kd_walk) and self.kd_walk >= 0.0):
            raise ValueError(f"kd_walk = {self.kd_walk}: must be ≥ 0")
        args = (self.onset_probability, self.clear_probability, self.kd_walk)
        self._band = _Chain(*args, self.kd_jump_probability, self.probability)
        self._jump = _Chain(*args, self.kd_jump_probability, self.probability)

    @property
    def band_probability(self) -> float:
        return self._band.probability

    @property
    def jump_probability(self) -> float:
        return self._jump.probability

    @property
    def baseline_probability(self) -> float:
        """The baseline filter's probability (NaN while no baseline is established)."""
        return self._tight.probability if self._tight is not None else math.nan

    @property
    def kd_belief(self) -> FloatArray:
        """The jump filter's ``P(κD_k | nominal, windows so far)`` on the nominal κD grid."""
        n = self._jump.nominal
        total = n.sum()
        return n / total if total > 0 else np.full(n.size, 1.0 / n.size)

    def predict(self) -> float:
        """(P1) of the two-state chain: the probability the next window is anomalous."""
        p = self.probability
        return p * (1.0 - self.clear_probability) + (1.0 - p) * self.onset_probability

    def update(self, likelihood_ratio: float | None) -> float:
        """One window judged by ``Λ`` alone (no κD information; ``None``: no data)."""
        if likelihood_ratio is None or math.isnan(likelihood_ratio):
            return self.update_window(None, 0.0)
        if math.isinf(likelihood_ratio):
            return self.update_window(np.zeros(NOMINAL_KD_POINTS), 1.0)
        return self.update_window(np.ones(NOMINAL_KD_POINTS), max(likelihood_ratio, 0.0))

    def update_window(
        self, nominal_likelihoods: FloatArray | None, anomalous_likelihood: float
    ) -> float:
        """One window: ``e_k`` per κD point and ``L_A`` (``None``: no data, predict only)."""
        if nominal_likelihoods is None:
            self._band.update(None, 0.0)
            self._jump.update(None, 0.0)
            if self._tight is not None:
                self._tight.update(None, 0.0)
        else:
            e = np.asarray(nominal_likelihoods, dtype=np.float64)
            if e.shape != (NOMINAL_KD_POINTS,):
                raise ValueError(
                    f"nominal_likelihoods: shape {e.shape}, expected ({NOMINAL_KD_POINTS},)"
                )
            self._band.update(np.full(e.size, e.mean()), anomalous_likelihood)
            self._jump.update(e, anomalous_likelihood)
        self.probability = max(self._band.probability, self._jump.probability)
        if self._tight is not None:
            self.probability = max(self.probability, self._tight.probability)
        return self.probability

    def observe(self, assessment: SignalAssessment | None) -> float:
        """One window as the anomaly test judged it (``None``: no picks, predict only), the
        baseline followed, used and learnt (:mod:`augerviz.diagnostics.pick_baseline`)."""
        if assessment is None:
            return self.update_window(None, 0.0)
        self.baseline.follow(assessment)
        if not self.baseline.established:
            self._tight = None
        tight = self.baseline.likelihoods(assessment)
        # The residual is learnt about the κD the previous windows showed, as the baseline
        # filter judges the next window (its own update then follows a slow κD walk); the
        # first one, with no previous window to say, about the κD it shows itself.
        belief = self.kd_belief
        self.update_window(assessment.nominal_likelihoods, assessment.anomalous_likelihood)
        model = max(self._band.probability, self._jump.probability)
        if self._tight is not None and tight is not None:
            self._tight.update(tight, assessment.anomalous_likelihood)
        was = self.baseline.established
        if self.baseline.count == 0:
            belief = self.kd_belief
        self.baseline.learn(assessment, belief, model, self.baseline_probability)
        if not self.baseline.established:
            self._tight = None
        elif not was:
            self._tight = _Chain(
                self.onset_probability,
                self.clear_probability,
                self.kd_walk,
                self.baseline_jump_probability,
            )
            self._tight.copy_state(self._jump)
        self.probability = model
        if self._tight is not None:
            self.probability = max(model, self._tight.probability)
        return self.probability

    def reset(self) -> None:
        """Forget the windows: nominal, κD anywhere in its range."""
        self.probability = 0.0
        self._band.reset(0.0)
        self._jump.reset(0.0)
        self._tight = None
        self.baseline.forget()


@functools.lru_cache(maxsize=8)
def _walk_kernel(kd_walk: float) -> FloatArray:
    """``W[i, j]``: from κD point ``j`` to ``i`` in one window (columns sum to 1: the range's
    edges reflect, mass is kept)."""
    n = NOMINAL_KD_POINTS
    step = math.log(KD_FACTOR_RANGE[1] / KD_FACTOR_RANGE[0]) / (n - 1)
    i = np.arange(n)
    if kd_walk <= 0:
        return np.eye(n)
    z = (i[:, None] - i[None, :]) * step / kd_walk
    w = np.exp(-0.5 * z * z)
    w /= w.sum(axis=0, keepdims=True)
    w.flags.writeable = False
    return w
