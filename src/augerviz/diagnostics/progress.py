"""Drilling progress: whether the rate of penetration is hindered, sample by sample.

A drilling fault is "any condition that hinders progress with the normal drilling procedure"
(paper, Sec. III.A). Binding and bit inclusion show their *signature* in catches, once per
revolution, which an instantaneous telemetry sample sees only when it lands on one; but the
rock on the wall and the pebble under the bit hinder the cutting on every sample, between the
catches too. The rate of penetration read on each sample is therefore evidence, on every
sample, that a held catch fault lasts — and its return to the drilling before the fault is
evidence, on the first sample after the end, that it has ended.

:class:`ProgressReference` keeps the rate of penetration of the latest samples of nominal
drilling (the held decision nominal) and freezes while a fault is held, so that the fault's
own slower drilling never becomes the reference. A sample is *hindered* when its rate is under
the reference's median by more than ``noise_multiple`` times the reference's own robust
relative noise (1.4826 × its median absolute deviation over its median), and at least by
``min_drop_fraction``: a one-sided test at about 3 σ, so a sample of nominal drilling is
hindered about once in 700, on a quiet drill or a noisy one alike. A sample joins the
reference ``commit_delay_s`` after it was taken, and only if no fault was held meanwhile: the
samples of an onset before it is detected, or of a gap between two held stretches of one
fault, drill at the fault's rate.

The reference freezes while a fault is held, but the drill's own rate keeps drifting with the
formation: after a long fault, nominal drilling that has drifted slower than the frozen
reference would read as hindered and keep the ended fault held. The reference's own trend
says how fast this drill drifts: the Theil–Sen slope of its samples (the median of their
pairwise slopes, as a fraction of its median per second; one noisy sample does not tilt it).
Given a sample's time, the drop that reads as hindered widens by that slope, where it is
downward, times the age of the reference (from its middle sample): a sample must be under the
reference by more than the drill's noise *and* by more than the drift the drill itself showed
could have taken it since. An upward trend widens nothing: it cannot make a nominal sample
read slower. The delay (20 s, one analysis window) and the 3 σ were chosen
on seed set ``tune`` of ``benchmarks/bench_telemetry.py``; the reference's 15 samples are
enough for a median and a median absolute deviation and few enough to follow a slow drift.
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections import deque
from dataclasses import dataclass

from augerviz.diagnostics.signatures import relative_noise
from augerviz.errors import InputError

__all__ = ["ProgressReference", "ProgressSettings"]


@dataclass(frozen=True)
class ProgressSettings:
    """When the rate of penetration reads as hindered (module doc)."""

    #: The reference is the median of this many latest samples of nominal drilling.
    reference_samples: int = 15
    #: Below this many, the reference is not established and no sample is hindered.
    min_reference_samples: int = 6
    #: A hindered sample is under the reference by this many robust noise deviations …
    noise_multiple: float = 3.0
    #: … and by at least this fraction of the reference: a tenth of the progress lost.
    min_drop_fraction: float = 0.1
    #: A sample of nominal drilling joins the reference only once this long has passed with
    #: no fault held (s): a gradual onset drills slower before any sample shows the fault,
    #: and the samples of a gap between two held stretches of one fault are the fault's.
    commit_delay_s: float = 20.0

    def __post_init__(self) -> None:
        if not 2 <= self.min_reference_samples <= self.reference_samples:
            raise InputError(
                f"min_reference_samples = {self.min_reference_samples}: must be between 2 "
                f"and reference_samples ({self.reference_samples})"
            )
        if not (math.isfinite(self.noise_multiple) and self.noise_multiple >= 0):
            raise InputError(f"noise_multiple = {self.noise_multiple}: must be ≥ 0")
        if not (math.isfinite(self.commit_delay_s) and self.commit_delay_s >= 0):
            raise InputError(f"commit_delay_s = {self.commit_delay_s}: must be ≥ 0")
        if not 0.0 < self.min_drop_fraction < 1.0:
            raise InputError(f"min_drop_fraction = {self.min_drop_fraction}: must be in (0, 1)")


class ProgressReference:
    """Feed each sample's rate of penetration and its held decision; ask whether the next
    sample is hindered."""

    def __init__(self, settings: ProgressSettings | None = None) -> None:
        self.settings = settings or ProgressSettings()
        self._rates: deque[float] = deque(maxlen=self.settings.reference_samples)
        self._times: deque[float] = deque(maxlen=self.settings.reference_samples)
        self._pending: deque[tuple[float, float]] = deque()
        # The reference's downward trend (a fraction of its median per second, ≥ 0) and the
        # time of its middle sample, computed when first asked after a sample joined.
        self._fall_per_s = 0.0
        self._middle_s = math.nan
        self._trend_stale = False

    @property
    def established(self) -> bool:
        return len(self._rates) >= self.settings.min_reference_samples

    def _median_and_bar(self) -> tuple[float, float]:
        """The reference's median and the drop under it (a fraction of it) that reads as
        hindered; NaN for the bar while the reference is not established."""
        s = self.settings
        if not self.established:
            return math.nan, math.nan
        mid = statistics.median(self._rates)
        if not mid > 0:
            return mid, math.nan
        return mid, max(s.min_drop_fraction, relative_noise(self._rates, mid, s.noise_multiple))

    def bar_fraction(self) -> float:
        """The drop under the reference's median (a fraction of it) that reads as hindered;
        NaN while the reference is not established."""
        return self._median_and_bar()[1]

    def drift_fraction(self, time_s: float) -> float:
        """How far under the reference's median (a fraction of it) the drill's own downward
        trend may have taken its rate by ``time_s`` (module doc); 0 without a trend."""
        if not (self.established and math.isfinite(time_s)):
            return 0.0
        if self._trend_stale:
            self._learn_trend()
        if not math.isfinite(self._middle_s):
            return 0.0
        return self._fall_per_s * max(0.0, time_s - self._middle_s)

    def hindered(self, rate_mm_s: float, time_s: float = math.nan) -> bool:
        """Whether a sample drilling at ``rate_mm_s`` (taken at ``time_s``; without it the
        drift is not allowed for) is under the reference (module doc)."""
        mid, bar = self._median_and_bar()
        if not (math.isfinite(bar) and math.isfinite(rate_mm_s)):
            return False
        # The drift only widens the bar: a sample over the noise's bar needs no trend (the
        # Theil–Sen slope's pairs are taken only for a sample that could be hindered).
        if not rate_mm_s < (1.0 - bar) * mid:
            return False
        return rate_mm_s < (1.0 - bar - self.drift_fraction(time_s)) * mid

    def _learn_trend(self) -> None:
        """The Theil–Sen slope of the reference's samples, downward part, as a fraction of
        its median per second; and the time of its middle sample."""
        self._trend_stale = False
        times, rates = self._times, self._rates
        self._middle_s = statistics.median(times) if times else math.nan
        slopes = [
            (r2 - r1) / (t2 - t1)
            for (t1, r1), (t2, r2) in itertools.combinations(zip(times, rates, strict=True), 2)
            if t2 > t1
        ]
        mid = statistics.median(rates) if rates else math.nan
        if not slopes or not mid > 0:
            self._fall_per_s = 0.0
            return
        self._fall_per_s = max(0.0, -statistics.median(slopes) / mid)

    def observe(self, time_s: float, rate_mm_s: float, nominal: bool) -> None:
        """Learn a sample of nominal drilling (``nominal``: the held decision) once
        ``commit_delay_s`` has passed without a fault held; a held fault discards the samples
        still waiting and leaves the reference as it was."""
        if not nominal:
            self._pending.clear()
            return
        if math.isfinite(rate_mm_s) and rate_mm_s >= 0:
            self._pending.append((time_s, rate_mm_s))
        delay = self.settings.commit_delay_s
        joined = False
        while self._pending and self._pending[0][0] <= time_s - delay:
            t, rate = self._pending.popleft()
            self._times.append(t)
            self._rates.append(rate)
            joined = True
        if joined:
            self._trend_stale = True

    def reset(self) -> None:
        self._rates.clear()
        self._times.clear()
        self._pending.clear()
        self._fall_per_s, self._middle_s, self._trend_stale = 0.0, math.nan, False
