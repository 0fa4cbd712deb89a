"""Telemetry signatures that hold on any drill: ratios and variability, not levels.

Each is a pure function of the last few telemetry samples (and, for the ratios, of a learnt
baseline), dimensionless, so a 5 N·m light drill and a 30 N·m test rig read alike:

- a *catch* (binding's auger-torque catch on a wall rock once per revolution, bit inclusion's
  on a pebble, Sec. III.A): a sample's rise over the floor of the recent samples, as a
  fraction of that floor (:func:`catch_ratio`);
- *stick-slip*: the rotation dipping below its recent median (:func:`dip_ratio`);
- a catch *at the opening* of a stream (:func:`opening_catch`): the first samples have no
  recent floor to be judged against, so a fault present from the first sample whose catches
  land on them is seen only once later samples give the floor — the same rise, read
  backwards;
- a *fluctuating* rate of penetration (choking): the spread of the recent values over their
  mean (:func:`fluctuation`);
- a *collapse* of the rotation (jamming): the speed under a fraction of its recent median
  while the torque is above its own (:func:`rotation_collapsed`);
- the mechanical specific energy of Teale (1965), the energy spent per volume of rock cut,
  ``MSE = F / A + 2π N T / (A · ROP)`` (F the down-hole force, A the bit's area, N the rotation
  in rev/s, T the bit torque, ROP in m/s): a property of the formation, not of the drill. Its
  ratio to the baseline's does not need the bit's area (:func:`mse_ratio`); with a profile's
  bit diameter it is also in pascals (:func:`specific_energy_pa`).
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Sequence

__all__ = [
    "catch_ratio",
    "dip_ratio",
    "fluctuation",
    "mse_ratio",
    "opening_catch",
    "relative_noise",
    "rotation_collapsed",
    "specific_energy_pa",
]


def _finite(values: Sequence[float]) -> list[float]:
    return [v for v in values if math.isfinite(v)]


def catch_ratio(value: float, recent: Sequence[float]) -> float:
    """``value``'s rise over the floor of ``recent`` (the level between catches), as a
    fraction of that floor; 0 without a positive floor or with fewer than 2 recent values.
    The floor is the lowest value, or the second lowest of four or more: one low noise
    sample is not the level between catches, and over it the next ordinary sample would
    read as a catch."""
    past = _finite(recent)
    if len(past) < 2 or not math.isfinite(value):
        return 0.0
    floor = sorted(past)[1] if len(past) >= 4 else min(past)
    return max(0.0, (value - floor) / floor) if floor > 0 else 0.0


def dip_ratio(value: float, recent: Sequence[float]) -> float:
    """How far ``value`` dips under the median of ``recent``, as a fraction of it."""
    past = _finite(recent)
    if len(past) < 2 or not math.isfinite(value):
        return 0.0
    mid = statistics.median(past)
    return max(0.0, (mid - value) / mid) if mid > 0 else 0.0


def opening_catch(opening: Sequence[float], later: Sequence[float]) -> float:
    """The largest catch (:func:`catch_ratio`) of the stream's ``opening`` samples over the
    ``later`` ones.

    A catch is a sample standing over the level between catches, whichever side of it that
    level was read: the stream's first samples were never judged (no recent floor existed),
    and the samples right after them are their floor. A catch at the opening then reads as
    one once the floor is known, a few samples late, instead of never."""
    return max((catch_ratio(v, later) for v in opening), default=0.0)


#: median |X − Y| of two independent normal values is 0.954 σ.
_MEDIAN_ABS_DIFFERENCE = 0.6745 * math.sqrt(2.0)


def relative_noise(values: Sequence[float], mid: float, multiple: float = 1.0) -> float:
    """``multiple`` times the robust relative noise of ``values`` about their median ``mid``:
    1.4826 × their median absolute deviation (a standard deviation for Gaussian noise) over
    ``mid``."""
    mad = statistics.median(abs(v - mid) for v in values)
    return multiple * 1.4826 * mad / mid


def fluctuation(recent: Sequence[float], reference: float = math.nan) -> float:
    """How much ``recent`` jumps from one sample to the next over ``reference`` (default:
    their own mean): the median absolute successive difference, scaled to a standard
    deviation for noise. A single step (a fault ending, the rate of penetration recovering)
    moves one difference and not the median; a fluctuation moves them all."""
    values = _finite(recent)
    if len(values) < 3:
        return 0.0
    ref = reference if math.isfinite(reference) and reference > 0 else statistics.fmean(values)
    jumps = [abs(b - a) for a, b in itertools.pairwise(values)]
    return statistics.median(jumps) / _MEDIAN_ABS_DIFFERENCE / ref if ref > 0 else 0.0


def rotation_collapsed(
    rpm: float,
    torque_nm: float,
    recent_rpm: Sequence[float],
    recent_torque: Sequence[float],
    fraction: float,
) -> bool:
    """The rotation below ``fraction`` of its recent median while the auger torque is at or
    above its recent median: a drive loaded to a stop, whatever the drill."""
    rpms, torques = _finite(recent_rpm), _finite(recent_torque)
    if len(rpms) < 2 or len(torques) < 2 or not (math.isfinite(rpm) and math.isfinite(torque_nm)):
        return False
    mid = statistics.median(rpms)
    return mid > 0 and rpm < fraction * mid and torque_nm >= statistics.median(torques)


def specific_energy_pa(
    force_n: float, bit_torque_nm: float, rpm: float, rop_mm_s: float, bit_diameter_m: float
) -> float:
    """Teale's mechanical specific energy (Pa); NaN without penetration."""
    area = math.pi * bit_diameter_m**2 / 4.0
    rop = rop_mm_s * 1e-3
    if not (area > 0 and rop > 0 and math.isfinite(rop)):
        return math.nan
    return force_n / area + 2.0 * math.pi * (rpm / 60.0) * bit_torque_nm / (area * rop)


def _rotary_term(bit_torque_nm: float, rpm: float, rop_mm_s: float) -> float:
    """The rotary part of the specific energy times the bit's area (J/m): the share that
    dominates in rock (Teale's second term)."""
    if not (rop_mm_s > 0 and math.isfinite(rop_mm_s)):
        return math.inf if bit_torque_nm > 0 and rpm > 0 else math.nan
    return 2.0 * math.pi * (rpm / 60.0) * bit_torque_nm / (rop_mm_s * 1e-3)


def mse_ratio(
    bit_torque_nm: float, rpm: float, rop_mm_s: float, base: tuple[float, float, float]
) -> float:
    """The specific energy's rotary term over the baseline's (``base``: bit torque, rpm,
    rop); the bit's area cancels. NaN where either is undefined."""
    now = _rotary_term(bit_torque_nm, rpm, rop_mm_s)
    ref = _rotary_term(*base)
    if not (math.isfinite(ref) and ref > 0) or math.isnan(now):
        return math.nan
    return now / ref
