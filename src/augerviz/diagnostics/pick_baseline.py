"""The picks of this drill's nominal windows, learnt: a fault is a change from them.

The anomaly test (:mod:`augerviz.diagnostics.anomaly`) judges a pick against the structural
model with a pick noise ``σ`` of 2.5 % + 0.4 Hz: the model's own error (an independent model of
the same drill differs by ±2 % per mode), the depth error, the peak bias. Most of that error is
the same in every window of one drill at one depth: the picks of consecutive nominal windows
agree to well under 1 %. A binding or a choking that moves a mode by 3–10 % inside the model's
band (a stiffer soil would explain it, were it not that the previous windows showed the soil)
is then a change the model's ``σ`` cannot see and the drill's own scatter can.

**The baseline.** While the windows look nominal (the anomaly probability of the band and κD
filters under ``learn_below``, no pick the picker's fallback; until the baseline is
established, the residual within three ``σ`` of (B1) of those learnt so far), each window's
residual from the model, ``r = x − Σ_k b_k c_k`` (``x = log f`` of the picks, ``c_k`` the
nominal curve at κD point ``k``, ``b`` the κD filter's belief from the previous windows), is
learnt per mode over the last ``memory_windows``: its mean ``δ`` and its scatter, with the
model's ``σ₀`` as a prior worth ``prior_windows`` windows,

    s_i² = (ν₀ σ₀,i² + Σ_j (r_ij − δ_i)²) / (ν₀ + n − 1),   σ_i² = s_i² (1 + 1/n)     (B1)

(the predictive spread of the next window's residual, the mean's own error included), the
larger of the two for both modes: the scatter is the drill's (the Welch estimate, the wander of
the speed), and the κD belief the residual is taken about follows part of one mode's. The
scatter is learnt, not assumed: picks that scatter by several per cent from window to window
(a weak mode, a noisy drill) learn a spread as wide, and the baseline is no sharper than the
model. After ``established_windows`` such windows the baseline judges each window by the
nominal likelihood of its picks about the learnt curve,

    e'_k = (1 − ε_b) K w_k p(x | c_k + δ, σ) + ε_b e_k                                 (B2)

(the pick model of :func:`~augerviz.diagnostics.anomaly.pick_likelihood` with ``σ`` of (B1);
with probability ``ε_b`` the window scatters more than the learnt ones did and the model's
``e_k`` stands), in a third forward filter beside the band and κD ones
(:mod:`augerviz.diagnostics.persistence`).

**What it forgets.** The residual belongs to the mode the LDV sees at this depth: when the
nominal curve moves by more than ``switch_shift`` between windows (another mode becomes the
second seen one, a segment is added, the depth moves fast near the surface) the baseline is
dropped and learnt again. A change the band and κD filters keep calling nominal for
``relearn_windows`` windows is taken as the drill's new normal (a fault present from the
start, learnt as the baseline, ends; a new soil layer) and the baseline is learnt again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from augerviz._types import FloatArray
from augerviz.diagnostics.anomaly import PickNoise, SignalAssessment, pick_likelihood

__all__ = ["PickBaseline"]

#: A window this many ``σ`` (B1) from the residual learnt so far is not learnt.
_OUTLIER_SIGMAS = 3.0


@dataclass
class PickBaseline:
    """The learnt residual of the nominal picks from the model (module docstring)."""

    established_windows: int = 3
    relearn_windows: int = 6
    prior_windows: float = 1.0
    learn_below: float = 0.2
    switch_shift: float = 0.03
    #: The learnt mean forgets: at most this many windows weigh in (the residual drifts with
    #: depth as the model's error does).
    memory_windows: int = 20
    #: ``ε_b``: the chance that a window's picks scatter more than the learnt windows showed
    #: (then the model's pick noise stands): one odd window raises the odds of an anomaly at
    #: most ``1/ε_b`` times over what the model alone says.
    slip_probability: float = 0.05
    noise: PickNoise = field(default_factory=PickNoise)
    count: float = 0.0
    _mean: FloatArray = field(default_factory=lambda: np.zeros(2), repr=False)
    _m2: FloatArray = field(default_factory=lambda: np.zeros(2), repr=False)
    _prior_var: FloatArray = field(default_factory=lambda: np.zeros(2), repr=False)
    _curve: FloatArray | None = field(default=None, repr=False)
    _disagreeing: int = 0

    @property
    def established(self) -> bool:
        return self.count >= self.established_windows

    def forget(self) -> None:
        self.count = 0.0
        self._mean = np.zeros(2)
        self._m2 = np.zeros(2)
        self._disagreeing = 0

    def sigma(self) -> FloatArray:
        """``σ_i`` of (B1), in ``log f``: the larger of the two modes' for both (module
        docstring)."""
        n = max(self.count, 1.0)
        s2 = (self.prior_windows * self._prior_var + self._m2) / (self.prior_windows + n - 1.0)
        spread: FloatArray = np.full(2, math.sqrt(float(s2.max()) * (1.0 + 1.0 / n)))
        return spread

    def follow(self, assessment: SignalAssessment) -> None:
        """Drop the baseline when the nominal curve jumped since the last window."""
        curve = assessment.nominal_log_hz
        previous, self._curve = self._curve, curve
        if previous is None or previous.shape != curve.shape:
            self.forget()
            return
        both = np.isfinite(previous).all(axis=1) & np.isfinite(curve).all(axis=1)
        if 2 * int(both.sum()) < curve.shape[0]:
            self.forget()
            return
        if float(np.max(np.abs(curve[both] - previous[both]))) > self.switch_shift:
            self.forget()

    def likelihoods(self, assessment: SignalAssessment) -> FloatArray | None:
        """``e'_k`` (module docstring), or ``None`` while not established."""
        if not self.established or assessment.log_picks.size != 2:
            return None
        centres = assessment.nominal_log_hz + self._mean[None, :]
        finite = np.asarray(np.isfinite(centres).all(axis=1), dtype=bool)
        safe = np.where(finite[:, None], centres, 0.0)
        p = pick_likelihood(
            assessment.log_picks,
            safe,
            self.noise,
            assessment.band_log_hz,
            assessment.fallback,
            mesh=assessment.mesh,
            sigma=self.sigma()[None, :],
        )
        tight = np.where(finite, p * assessment.nominal_scale, 0.0)
        broad = assessment.nominal_likelihoods
        if broad.shape != tight.shape:
            broad = np.zeros_like(tight)
        e: FloatArray = (1.0 - self.slip_probability) * tight + self.slip_probability * broad
        return e

    def learn(
        self,
        assessment: SignalAssessment,
        kd_belief: FloatArray,
        probability: float,
        baseline_probability: float,
    ) -> None:
        """Learn the window's residual if it looks nominal; count a lasting disagreement."""
        if self.established and baseline_probability >= 0.5 and probability < 0.5:
            self._disagreeing += 1
            if self._disagreeing >= self.relearn_windows:
                self.forget()
            return
        if probability >= self.learn_below or any(assessment.fallback):
            return
        curve = assessment.nominal_log_hz
        finite = np.asarray(np.isfinite(curve).all(axis=1), dtype=bool)
        weight = np.where(finite, kd_belief, 0.0)
        if assessment.log_picks.size != 2 or not weight.sum() > 0:
            return
        reference = (weight[:, None] * np.where(finite[:, None], curve, 0.0)).sum(0) / weight.sum()
        residual = assessment.log_picks - reference
        if not np.all(np.isfinite(residual)):
            return
        if self.count == 0:
            self._prior_var = self.noise.sigma(assessment.log_picks) ** 2
        elif np.any(np.abs(residual - self._mean) > _OUTLIER_SIGMAS * self.sigma()):
            # Not yet established, and unlike the windows learnt so far: a fault the model
            # calls nominal is not learnt; a lasting change starts the baseline again.
            self._disagreeing += 1
            if self._disagreeing >= self.relearn_windows:
                self.forget()
            return
        if self.count >= self.memory_windows:
            keep = (self.memory_windows - 1.0) / self.count
            self.count *= keep
            self._m2 = self._m2 * keep
        self._disagreeing = 0
        self.count += 1.0
        delta = residual - self._mean
        self._mean = self._mean + delta / self.count
        self._m2 = self._m2 + delta * (residual - self._mean)
        if not math.isfinite(float(self._m2.sum())):
            self.forget()
