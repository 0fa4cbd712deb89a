"""The telemetry-based (boundary-condition, "BC") system of Sec. IV.C, sample by sample.

Running in parallel with the signal-based system, it diagnoses from the drill telemetry alone
every telemetry sample (2 s in the paper) and triggers at once when a parameter breaches a
limit — a jam's sudden stop of rotation is flagged on the first sample that shows it. Each
fault's signature (Sec. III.A), by what it needs to know of the drill:

========  ===========================================  ==========================  ========
fault     any drill, no baseline                       baseline (fractions)        profile
========  ===========================================  ==========================  ========
binding   an auger-torque catch over the recent        a torque spike              rated
          floor; the rotation dipping (stick-slip)                                 torque
choking   a fluctuating rate of penetration            … with a sustained rise     rated
                                                                                   torque
bit incl. a bit-torque catch over the recent floor     a bit-torque spike          rated
jamming   the rotation collapsing with the torque up   rpm under a fraction        stall
hard      —                                            specific energy up; rop     force
                                                       down with the force up
corkscr.  tension on the auger (absolute)              —                           —
========  ===========================================  ==========================  ========

A stream's first samples have no recent floor when they come: a fault present from the first
sample whose catches land on them (a sample is instantaneous, and at some periods the samples
alias the revolution so that the next ones miss the catch for tens of seconds) would never be
judged. They are judged once, against the four samples after them, on the sample that
completes those (``opening_torque_catch``, ``opening_bit_catch``): the same rise over the
level between catches, read backwards, under the same bars. The rotation's dip is not read
backwards: stick-slip comes with the catch that causes it, which the torque shows, and the
dip alone is the noisier of the two — against four samples at the wide bar of a learning
baseline, a noisy drill's speed wanders that far now and then.

The baseline is learnt only from samples on which nothing looks wrong (no signature fired,
no limit breached, no gap) and is *established* after ``established_samples`` of them; until
then it is *learning*, its ratios are not used, and :meth:`TelemetryMonitor.discard_learning`
(the pipeline calls it when the signal path finds the window anomalous) forgets what was
learnt — a recording that starts inside a fault must not learn the fault as its normal.
"""

from __future__ import annotations

import math
import statistics
from collections import deque

from augerviz.diagnostics.limits import (
    BASELINE_STATES,
    NO_PROFILE,
    TelemetryDiagnosis,
    TelemetryLimits,
    limit_breaches,
    over,
    ramp,
)
from augerviz.diagnostics.signatures import (
    catch_ratio,
    dip_ratio,
    fluctuation,
    mse_ratio,
    opening_catch,
    relative_noise,
    rotation_collapsed,
)
from augerviz.models.faults import CONDITIONS
from augerviz.recording.reader import TelemetrySample

__all__ = ["TelemetryMonitor"]

#: A rate of penetration whose recent spread exceeds this fraction of its baseline fluctuates
#: (choking); once choking is the diagnosis it stays so down to the second, lower bar. Without
#: an established baseline (no torque rise to confirm it) the spread must be twice as large.
_ROP_FLUCTUATING = 0.15
_ROP_STILL_FLUCTUATING = 0.08
_CHOKING_ESTABLISHED_ROWS = 2
#: A catch or a dip stands this many noise standard deviations out of the baseline's noise:
#: over the floor of six samples (≈ −1.3 σ) a nominal sample reaches it about once in 10⁴.
_NOISE_MULTIPLE = 4.5
#: The stream's first samples, which :func:`~augerviz.diagnostics.signatures.catch_ratio`
#: cannot judge (it needs two earlier values for a floor), are judged against the four after
#: them — the floor the running test reads from its recent samples (the second lowest of
#: four, the median for a dip) — on the sample that completes those
#: (:func:`~augerviz.diagnostics.signatures.opening_catch`).
_OPENING_SAMPLES = 2
_OPENING_FLOOR_SAMPLES = 4
#: The smallest catch and dip (fractions) however quiet the drill.
_CATCH_FLOOR = 0.1
_DIP_FLOOR = 0.04
#: The latest sample's specific energy is back in the nominal band under this share of the
#: rise that signals hard material.
_MSE_RETURN = 0.5
#: The bit torque is steady while its recent spread is under this fraction of its mean.
_STEADY_BIT = 0.2
_KEYS = (
    "auger_torque_Nm",
    "bit_torque_Nm",
    "rotation_speed_rpm",
    "rate_of_penetration_mm_s",
    "downhole_force_N",
)


def _median(values: deque[float]) -> float:
    # statistics.median on the ≤ 30 learnt values: np.median's array round trip cost
    # 6 % of `diagnose` (five baselines per telemetry row), for the same value.
    return float(statistics.median(values)) if values else math.nan


class TelemetryMonitor:
    """Stateful BC system: feed telemetry samples in time order, get a diagnosis each.

    ``profile``: the drill profile's name reported with each diagnosis (its limits are in
    ``limits``, :func:`~augerviz.diagnostics.limits.limits_for`)."""

    def __init__(self, limits: TelemetryLimits | None = None, profile: str | None = None) -> None:
        self.limits = limits or TelemetryLimits()
        self.profile = profile or NO_PROFILE
        n = self.limits.baseline_samples
        self._base: dict[str, deque[float]] = {k: deque(maxlen=n) for k in _KEYS}
        k = self.limits.recent_samples
        self._recent: dict[str, deque[float]] = {key: deque(maxlen=k) for key in _KEYS}
        # Choking's sustained rise is the floor of the recent torque: binding's catches lift
        # most samples, not the ones between them.
        self._recent_torque: deque[float] = deque(maxlen=self.limits.recent_samples)
        self._recent_rop: deque[float] = deque(maxlen=self.limits.recent_samples)
        self._choking_rows = 0
        self._learnt = 0
        # (auger torque, bit torque) of the stream's first samples without a gap.
        self._opening: list[tuple[float, float]] = []

    def _baseline(self, key: str) -> float:
        return _median(self._base[key])

    @property
    def baseline_size(self) -> int:
        """Samples learnt into the baselines so far (nothing looked wrong on them)."""
        return len(self._base["auger_torque_Nm"])

    @property
    def established(self) -> bool:
        lim = self.limits
        return self._learnt >= min(lim.established_samples, lim.baseline_samples)

    @property
    def baseline_state(self) -> str:
        """``learning`` or ``established``."""
        return BASELINE_STATES[1] if self.established else BASELINE_STATES[0]

    def discard_learning(self) -> None:
        """Forget a baseline still being learnt (something looked wrong after all)."""
        if not self.established:
            for values in self._base.values():
                values.clear()
            self._learnt = 0

    def _threshold(self, nm: float | None, fraction: float, base: float) -> float:
        return nm if nm is not None else fraction * base

    def _variability_bar(self, key: str, mid: float, fraction: float, floor: float) -> float:
        """A catch or dip threshold: ``fraction`` until the baseline is established, then
        :data:`_NOISE_MULTIPLE` times the baseline's own relative noise (robust: 1.4826 × its
        median absolute deviation about ``mid``, the baseline's median), between ``floor`` and
        ``fraction``: a quiet drill's catches are seen smaller than a noisy one's."""
        if not self.established:
            return fraction
        values = self._base[key]
        if not mid > 0:
            return fraction
        return min(fraction, max(floor, relative_noise(values, mid, _NOISE_MULTIPLE)))

    def _opening_catches(self, sample: TelemetrySample, stopped: bool) -> tuple[float, float]:
        """The auger-torque and bit-torque catches of the stream's first
        :data:`_OPENING_SAMPLES` samples over the :data:`_OPENING_FLOOR_SAMPLES` after them,
        on the sample that completes those (zeros on every other sample). A fault present
        from the first sample whose catches land on the first samples is otherwise never
        seen: they had no floor when they came, and became the floor of the samples after
        them."""
        opening = self._opening
        values = (sample.auger_torque_Nm, sample.bit_torque_Nm)
        if (
            len(opening) >= _OPENING_SAMPLES + _OPENING_FLOOR_SAMPLES
            or sample.has_gap
            or stopped
            or not all(math.isfinite(v) for v in values)
        ):
            return 0.0, 0.0
        opening.append(values)
        if len(opening) < _OPENING_SAMPLES + _OPENING_FLOOR_SAMPLES:
            return 0.0, 0.0
        first, later = opening[:_OPENING_SAMPLES], opening[_OPENING_SAMPLES:]
        return (
            opening_catch([v[0] for v in first], [v[0] for v in later]),
            opening_catch([v[1] for v in first], [v[1] for v in later]),
        )

    def update(self, sample: TelemetrySample) -> TelemetryDiagnosis:
        lim = self.limits
        rules: list[str] = []
        probs = dict.fromkeys(CONDITIONS, 0.0)
        degraded = sample.has_gap
        base = {k: self._baseline(k) for k in _KEYS}
        torque_base, bit_base = base["auger_torque_Nm"], base["bit_torque_Nm"]
        rpm_base, rop_base = base["rotation_speed_rpm"], base["rate_of_penetration_mm_s"]
        force_base = base["downhole_force_N"]
        relative = self.established
        torque, bit = sample.auger_torque_Nm, sample.bit_torque_Nm
        rpm, rop = sample.rotation_speed_rpm, sample.rate_of_penetration_mm_s
        torque_excess = torque - torque_base
        bit_excess = bit - bit_base
        rpm_ratio = rpm / rpm_base if rpm_base > 0 else math.nan
        breaches = limit_breaches(sample, lim)
        recent = self._recent
        dropped = relative and math.isfinite(rpm_ratio) and rpm_ratio < lim.rpm_drop_fraction
        collapsed = rotation_collapsed(
            rpm,
            torque,
            recent["rotation_speed_rpm"],
            recent["auger_torque_Nm"],
            lim.rpm_drop_fraction,
        )
        stopped = dropped or collapsed or "stall" in breaches
        if stopped:
            # A jam's torque says nothing about choking: forget it once rotation resumes.
            self._recent_torque.clear()
        elif math.isfinite(torque):
            self._recent_torque.append(torque)
        if math.isfinite(rop):
            self._recent_rop.append(rop)
        if not relative:
            rules.append("warming_up")
        recent_torque = min(self._recent_torque) if self._recent_torque else math.nan

        def signature(rel: float, absolute: float, rel_rule: str, abs_rule: str) -> float:
            p = max(rel if relative else 0.0, absolute)
            if p > 0:
                rules.append(rel_rule if relative and rel >= absolute else abs_rule)
            return p

        def mark(p: float, rule: str) -> float:
            if p > 0:
                rules.append(rule)
            return p

        if dropped or collapsed:
            ref = rpm_base if dropped else statistics.median(recent["rotation_speed_rpm"])
            ratio = rpm / ref if ref > 0 else 0.0
            probs["jamming"] = min(
                1.0, 0.6 + (lim.rpm_drop_fraction - ratio) / lim.rpm_drop_fraction
            )
            rules.append("rpm_drop" if dropped else "rotation_collapse")
        if "stall" in breaches and lim.min_rotation_rpm is not None:
            stall = min(1.0, 0.6 + (lim.min_rotation_rpm - rpm) / max(lim.min_rotation_rpm, 1.0))
            probs["jamming"] = max(probs["jamming"], stall)
            rules.append("stall")
        # An established choking (decided on consecutive rows) persists down to about half the
        # fluctuation that starts one: the spread of four rop samples is itself noisy. One
        # choking row is not enough: a binding's step down in rop reads as a fluctuation for a
        # row or two.
        rise_bar = self._threshold(
            lim.auger_torque_rise_nm, lim.auger_torque_rise_fraction, torque_base
        )
        # A torque floor risen over the baseline is half of choking's signature already: the
        # rate of penetration need only fluctuate by the lower bar to complete it.
        risen = relative and recent_torque - torque_base >= rise_bar
        established = self._choking_rows >= _CHOKING_ESTABLISHED_ROWS or risen
        bar = _ROP_STILL_FLUCTUATING if established else _ROP_FLUCTUATING
        spread = fluctuation(self._recent_rop, rop_base if relative else math.nan)
        if spread > bar:
            probs["choking"] = signature(
                ramp(
                    recent_torque - torque_base,
                    self._threshold(
                        lim.auger_torque_rise_nm, lim.auger_torque_rise_fraction, torque_base
                    ),
                ),
                over(recent_torque, lim.max_auger_torque_nm, lim.auger_torque_rise_fraction),
                "torque_rise_rop_fluctuating",
                "torque_limit_rop_fluctuating",
            )
        if probs["choking"] == 0 and not relative and len(self._recent_rop) >= 3:
            probs["choking"] = mark(ramp(spread, 2.0 * bar), "rop_fluctuating")
        catch = catch_ratio(torque, recent["auger_torque_Nm"])
        torque_bar = self._variability_bar(
            "auger_torque_Nm", torque_base, lim.catch_fraction, _CATCH_FLOOR
        )
        rpm_bar = self._variability_bar(
            "rotation_speed_rpm", rpm_base, lim.stick_slip_fraction, _DIP_FLOOR
        )
        dip = dip_ratio(rpm, recent["rotation_speed_rpm"])
        opening = self._opening_catches(sample, stopped)
        if probs["choking"] == 0:
            probs["binding"] = signature(
                ramp(
                    torque_excess,
                    self._threshold(
                        lim.auger_torque_spike_nm, lim.auger_torque_spike_fraction, torque_base
                    ),
                ),
                over(torque, lim.max_auger_torque_nm, lim.auger_torque_spike_fraction),
                "auger_torque_spike",
                "auger_torque_limit",
            )
            probs["binding"] = max(
                probs["binding"],
                mark(ramp(catch, torque_bar), "torque_catch"),
                mark(ramp(dip, rpm_bar) if not stopped else 0.0, "stick_slip"),
                mark(ramp(opening[0], torque_bar), "opening_torque_catch"),
            )
        hard = 0.0
        if not stopped:
            rop_ratio = rop / rop_base if rop_base > 0 else math.nan
            rop_low = math.isfinite(rop_ratio) and rop_ratio < lim.rop_low_fraction
            force_thr = self._threshold(
                lim.downhole_force_rise_n, lim.downhole_force_rise_fraction, force_base
            )
            hard = signature(
                ramp(sample.downhole_force_N - force_base, force_thr) if rop_low else 0.0,
                over(
                    sample.downhole_force_N,
                    lim.max_downhole_force_n,
                    lim.downhole_force_rise_fraction,
                ),
                "rop_low_force_high",
                "downhole_force_limit",
            )
            bits = [v for v in (*recent["bit_torque_Nm"], bit) if math.isfinite(v)]
            rops = [v for v in (*recent["rate_of_penetration_mm_s"], rop) if math.isfinite(v)]
            mean_bit = statistics.fmean(bits) if relative and len(bits) >= 3 and rops else 0.0
            # The energy per volume cut, while the bit torque is steady (a harder rock loads
            # the bit evenly; a pebble's catches make it jump, and a hard layer's end makes it
            # fall): from the recent median bit torque and rop. The medians lag a hard layer's
            # end by half the recent samples: the latest sample's own ratio back inside the
            # nominal band (under half the rise) ends it. That is tested first: nominal
            # drilling is back, and needs neither the spread (an exact sum, the costliest of
            # a telemetry row) nor the medians.
            if (
                mean_bit > 0
                and not (
                    mse_ratio(bit, rpm, rop, (bit_base, rpm_base, rop_base))
                    < 1.0 + _MSE_RETURN * (lim.mse_rise_factor - 1.0)
                )
                and statistics.pstdev(bits) / mean_bit <= _STEADY_BIT
            ):
                ratio = mse_ratio(
                    statistics.median(bits),
                    rpm,
                    statistics.median(rops),
                    (bit_base, rpm_base, rop_base),
                )
                hard = max(
                    hard,
                    mark(ramp(ratio - 1.0, lim.mse_rise_factor - 1.0), "specific_energy_rise"),
                )
        if hard > 0:
            probs["hard_material"] = hard
            # A harder formation loads the whole auger: its torque rise is no catch.
            probs["binding"] *= 0.5
        else:
            probs["bit_inclusion"] = max(
                signature(
                    ramp(
                        bit_excess,
                        self._threshold(
                            lim.bit_torque_spike_nm, lim.bit_torque_spike_fraction, bit_base
                        ),
                    ),
                    over(bit, lim.max_bit_torque_nm, lim.bit_torque_spike_fraction),
                    "bit_torque_spike",
                    "bit_torque_limit",
                ),
                mark(
                    ramp(catch_ratio(bit, recent["bit_torque_Nm"]), lim.catch_fraction),
                    "bit_torque_catch",
                ),
                mark(ramp(opening[1], lim.catch_fraction), "opening_bit_catch"),
            )
        if stopped:
            # Jamming is the extreme of binding, choking and bit inclusion (Sec. III.A):
            # once rotation stops it is the diagnosis, its causes are secondary.
            for cause in ("binding", "choking", "bit_inclusion"):
                probs[cause] *= 0.5
        if "tension" in breaches:
            probs["corkscrewing"] = min(
                1.0, 0.5 + 0.5 * sample.downhole_force_N / (4 * lim.tension_n)
            )
            rules.append("tension")
        if "power_limit" in breaches:
            rules.append("power_limit")  # the drive is saturated: it will slow down
        worst = max(probs[c] for c in CONDITIONS[1:])
        probs["nominal"] = 1.0 - worst
        fault = max(CONDITIONS[1:], key=lambda c: probs[c])
        condition = fault if probs[fault] >= lim.decision_probability else "nominal"
        self._choking_rows = self._choking_rows + 1 if condition == "choking" else 0
        if worst == 0.0 and not degraded and not breaches:
            # Only drilling on which nothing looks wrong teaches the baselines.
            for key, values in self._base.items():
                value = getattr(sample, key)
                if math.isfinite(value):
                    values.append(value)
            self._learnt += 1
        if not stopped:
            # A stopped drill's samples stay out of the recent ones: the rotation keeps its
            # pre-jam median (a long jam stays collapsed) and the drilling after it is compared
            # with drilling, not with the jam's zero rate of penetration.
            for key, values in recent.items():
                value = getattr(sample, key)
                if math.isfinite(value):
                    values.append(value)

        if degraded:
            rules.append("telemetry_gap")
        return TelemetryDiagnosis(
            time_s=sample.time_s,
            depth_m=sample.depth_m,
            probabilities=probs,
            condition=condition,
            rules=tuple(rules),
            degraded=degraded,
            auger_torque_excess_nm=torque_excess,
            bit_torque_excess_nm=bit_excess,
            rpm_ratio=rpm_ratio,
            baseline=self.baseline_state,
            profile=self.profile,
        )
