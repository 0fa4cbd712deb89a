"""A fault persists, and so does nominal drilling: a two-state filter over windows.

The anomaly test (:mod:`augerviz.diagnostics.anomaly`) gives each window a likelihood ratio
``Λ_t = p(x_t | anomalous) / p(x_t | nominal)``. A hidden state (nominal / anomalous) evolves
from window to window as a Markov chain: a nominal window is followed by an onset with
probability ``h_on`` (``onset_probability``), an anomalous one clears with probability
``h_off`` (``clear_probability``). The forward filter (a two-state HMM):

    q_t = P_{t−1} (1 − h_off) + (1 − P_{t−1}) h_on                          (P1)
    P_t = q_t Λ_t / (q_t Λ_t + 1 − q_t)                                       (P2)

An onset is a jump the evidence must support: from ``P ≈ 0``, ``q ≈ h_on`` and the first
anomalous window needs ``Λ ≥ (1 − h_on) / h_on`` (5.7 with the defaults) to reach 0.5 alone;
a clear anomaly (``Λ`` in the thousands) still flags in its first window, a weaker one in
its second. A window without data (no picks) only predicts (P1): the state is carried, the
window says nothing. The stationary anomalous share ``h_on / (h_on + h_off)`` is 0.22, close to
the anomaly test's own prior (0.2). The defaults were chosen on the library recordings
(``benchmarks/bench_signal_diagnosis.py``): no clean nominal window above 0.5, every fault
that moves the modes ≥ 3 % off the nominal band flagged within two windows (``h_off`` 0.52, set
with the default identification: 0.50 kept one post-fault window of fault_tour anomalous).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PersistenceFilter"]


@dataclass
class PersistenceFilter:
    """The forward filter (P1)–(P2); ``probability`` is ``P(anomalous | windows so far)``."""

    onset_probability: float = 0.15
    clear_probability: float = 0.52
    probability: float = 0.0

    def __post_init__(self) -> None:
        for name in ("onset_probability", "clear_probability", "probability"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} = {v}: must be in [0, 1]")

    def predict(self) -> float:
        """(P1): the probability the next window is anomalous before seeing it."""
        p = self.probability
        return p * (1.0 - self.clear_probability) + (1.0 - p) * self.onset_probability

    def update(self, likelihood_ratio: float | None) -> float:
        """One window: (P1) then (P2) with its ``Λ`` (``None``: no data, predict only)."""
        q = self.predict()
        if likelihood_ratio is None or math.isnan(likelihood_ratio):
            self.probability = q
        elif math.isinf(likelihood_ratio):
            self.probability = 1.0
        else:
            num = q * max(likelihood_ratio, 0.0)
            self.probability = num / (num + 1.0 - q) if num + 1.0 - q > 0 else q
        return self.probability

    def reset(self) -> None:
        self.probability = 0.0
