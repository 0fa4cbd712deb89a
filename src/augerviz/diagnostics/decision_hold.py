"""A fused decision that holds: a two-state temporal model over the per-sample decisions.

A fault persists, and so does nominal drilling. Binding and bit inclusion show their
signature in catches, and a telemetry sample may fall between two catches: a per-sample
decision then blinks between the fault and nominal. :class:`DecisionHold` keeps a decided
fault through such gaps for as long as the evidence itself says:

- An *episode* is a run of samples showing a fault (*catches*) at most
  ``episode_memory_samples`` apart. A lone catch is no episode yet: it is shown on its own
  sample and the next ``lone_samples`` samples within ``lone_hold_s`` of it, so a lone noisy
  sample is a decision or three, not seconds of them at a slow telemetry period; a second
  catch confirms it.
- A catch is felt once a revolution, but a rock on the wall or a pebble under the bit hinders
  the drilling on every sample (:mod:`augerviz.diagnostics.progress`). A sample whose rate of
  penetration is hindered (``lasting``) counts, while a catch fault is held, as a sample
  showing it — up to ``lasting_bridge_s`` after the last catch. It keeps the fault through the
  gaps between catches, and when the fault ends the rate returns on the first sample.
- The share of the episode's samples that are catches (or hindered; from its first to its
  last, with a weak prior of ``prior_catch_share`` over ``prior_samples`` pseudo-samples)
  estimates ``d``, how likely a sample is to show the fault while it lasts.
- After ``m`` nominal samples over ``τ`` seconds since the last catch, the fault lasting
  explains them with probability ``exp(−τ / fault_lifetime_s) · (1 − d)^m``, its end with
  ``1 − exp(−τ / fault_lifetime_s)`` (after the end every sample is nominal). The decision
  clears once the end is the likelier: an episode of dense catches clears after a nominal
  sample or two, sparse catches (a slow telemetry period, a narrow catch) are bridged for
  longer — never past ``clear_after_s``: the last sample before that deadline (the next
  would come after it, one telemetry period on) clears.

A fault is taken up at once when the evidence is strong or decisive (the pipeline: a
telemetry signature while its baseline is still learning — with no noise estimate yet, the
signatures use wide fixed bars, 30 % over the recent floor for a catch, that nominal
drilling does not reach), the fault is immediate (jamming, corkscrewing) or the episode
confirmed (a second catch), else once it is seen on
``confirm_samples`` of the last ``confirm_window`` samples. A fault with a sustained signature
(:data:`SUSTAINED`: a stopped auger, a pull on it, a harder formation's specific energy) has
no gaps to bridge and clears after ``sustained_clear_after_s``. The hold reports how long the
present decision has held.

The settings' defaults (the prior, the lifetime, the memory, the lone samples and their
3 s, the 60 s bridge of hindered progress) were chosen on seed set ``tune`` of
``benchmarks/bench_telemetry.py``; the deadline is the 10 s within which a decision should
clear after a fault's end.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from augerviz.errors import InputError

__all__ = ["DecisionHold", "HoldSettings"]

#: Faults decided on their first sample whatever their probability.
IMMEDIATE = ("jamming", "corkscrewing")
#: Faults whose telemetry signature lasts as long as the fault (no catches between samples).
SUSTAINED = ("jamming", "corkscrewing", "hard_material")


@dataclass(frozen=True)
class HoldSettings:
    """How the held decision takes up and clears a fault."""

    #: The longest a held fault is bridged without a sample showing it (s): the temporal
    #: model clears it sooner where the episode's catches are dense.
    clear_after_s: float = 10.0
    #: A fault with a sustained signature (:data:`SUSTAINED`) clears after this long (s).
    sustained_clear_after_s: float = 4.0
    #: The mean lifetime of a fault (s): the prior rate at which a held fault ends.
    fault_lifetime_s: float = 300.0
    #: Catches at most this many samples apart belong to one episode: a second one confirms
    #: a lone first. In samples, not seconds: a sample lands on a catch with a chance set by
    #: the catch's share of a revolution, whatever the telemetry period.
    episode_memory_samples: int = 6
    #: A lone catch (no second one within ``episode_memory_samples``) is held over this many
    #: further samples …
    lone_samples: int = 2
    #: … that come less than this long after it (s): at a slow telemetry period a lone
    #: sample is not held for longer than at a fast one.
    lone_hold_s: float = 3.0
    #: A sample of hindered progress (:mod:`augerviz.diagnostics.progress`) keeps a held
    #: catch fault alive, as a catch would, up to this long after the last catch (s): a rock
    #: on the wall or a pebble under the bit is felt once a revolution, a formation that
    #: drills slower for good is no catch.
    lasting_bridge_s: float = 60.0
    #: The prior share of a fault's samples that land on a catch, and its weight in samples.
    prior_catch_share: float = 0.15
    prior_samples: float = 2.0
    #: A per-sample fault at least this probable is taken up at once.
    strong_probability: float = 0.75
    #: Otherwise it must be seen on this many of the last ``confirm_window`` samples.
    confirm_samples: int = 2
    confirm_window: int = 3

    def __post_init__(self) -> None:
        for name in (
            "clear_after_s",
            "sustained_clear_after_s",
            "prior_samples",
            "lone_hold_s",
            "lasting_bridge_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} = {value}: must be ≥ 0")
        if not (math.isfinite(self.fault_lifetime_s) and self.fault_lifetime_s > 0):
            raise InputError(f"fault_lifetime_s = {self.fault_lifetime_s}: must be > 0")
        if not 0.0 < self.prior_catch_share < 1.0:
            raise InputError(f"prior_catch_share = {self.prior_catch_share}: must be in (0, 1)")
        for name in ("lone_samples", "episode_memory_samples"):
            if getattr(self, name) < 0:
                raise InputError(f"{name} = {getattr(self, name)}: must be ≥ 0")
        if not 1 <= self.confirm_samples <= self.confirm_window:
            raise InputError("confirm_samples must be between 1 and confirm_window")


def _fault_still_likelier(
    catch_share: float, misses: int, gap_s: float, fault_lifetime_s: float
) -> bool:
    """Whether ``misses`` nominal samples over ``gap_s`` since the last catch are still better
    explained by the fault lasting (each sample missing a catch with ``1 − catch_share``) than
    by its end (module doc)."""
    lasting = math.exp(-gap_s / fault_lifetime_s)
    return lasting * (1.0 - catch_share) ** misses > 1.0 - lasting


class DecisionHold:
    """Feed per-sample decisions in time order; get the held decision and its age."""

    def __init__(self, settings: HoldSettings | None = None) -> None:
        self.settings = settings or HoldSettings()
        self.condition = "nominal"
        self.since_s: float | None = None
        self._raw: deque[str] = deque(maxlen=self.settings.confirm_window)
        self._index = 0
        # The present episode of catches (any fault): its first and last catch (sample index,
        # time), and how many samples showed a fault.
        self._first = 0
        self._last = (-1, -math.inf)
        self._catches = 0
        self._last_catch_s = -math.inf
        self._previous_s = -math.inf
        self._step_s = math.inf

    def reset(self) -> None:
        self.__init__(self.settings)  # type: ignore[misc]

    def _takes_up(self, raw: str, probability: float, decisive: bool) -> bool:
        s = self.settings
        if decisive or raw in IMMEDIATE or probability >= s.strong_probability:
            return True
        if self.condition == "nominal" and self._catches >= 2:
            return True  # a confirmed episode; a held fault is renamed only on the rules below
        return sum(r == raw for r in self._raw) >= s.confirm_samples

    @property
    def catch_share(self) -> float:
        """The present episode's estimated share of samples on a catch (module doc)."""
        s = self.settings
        span = self._last[0] - self._first + 1
        return (self._catches + s.prior_catch_share * s.prior_samples) / (span + s.prior_samples)

    def _clears(self, time_s: float) -> bool:
        s = self.settings
        gap_s = time_s - self._last[1]
        if self.condition in SUSTAINED:
            return gap_s >= s.sustained_clear_after_s
        misses = self._index - self._last[0]
        if self._catches < 2:
            # A lone catch is no episode yet: it is shown on its own sample and the next
            # ``lone_samples``, however short the telemetry period.
            return misses > s.lone_samples or gap_s >= s.lone_hold_s
        if gap_s + self._step_s > s.clear_after_s:
            # The next sample would come past the deadline: this one is the last that can
            # clear within ``clear_after_s`` of the fault's end.
            return True
        return not _fault_still_likelier(self.catch_share, misses, gap_s, s.fault_lifetime_s)

    def update(
        self,
        time_s: float,
        raw: str,
        probability: float,
        lasting: bool = False,
        decisive: bool = False,
    ) -> tuple[str, float]:
        """The held decision after the per-sample decision ``raw`` (its fault's
        ``probability``) at ``time_s``, and how long it has held (s). ``lasting``: the
        sample shows, otherwise than by the fault's signature, that a held catch fault
        lasts (hindered progress, :mod:`augerviz.diagnostics.progress`). ``decisive``: the
        sample's fault is taken up on its own, whatever its probability (a signature over
        the wide bar the telemetry uses while its baseline is still learning)."""
        s = self.settings
        self._index += 1
        self._step_s = time_s - self._previous_s
        self._previous_s = time_s
        self._raw.append(raw)
        if self.since_s is None:
            self.since_s = time_s
        if raw != "nominal":
            if self._index - self._last[0] > s.episode_memory_samples:
                self._first, self._catches = self._index, 0
            self._catches += 1
            self._last = (self._index, time_s)
            self._last_catch_s = time_s
            if raw != self.condition and self._takes_up(raw, probability, decisive):
                self.condition, self.since_s = raw, time_s
        elif (
            lasting
            and self.condition not in SUSTAINED
            and self.condition != "nominal"
            and time_s - self._last_catch_s <= s.lasting_bridge_s
        ):
            # Evidence that the held fault lasts: the sample counts as one showing it.
            self._catches += 1
            self._last = (self._index, time_s)
        elif self.condition != "nominal" and self._clears(time_s):
            self.condition, self.since_s = "nominal", time_s
        return self.condition, time_s - self.since_s
