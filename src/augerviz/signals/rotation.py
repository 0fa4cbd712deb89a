"""Rotation speed inside one analysis window: per-sample rpm from the telemetry and its runs.

The gear-mesh harmonics of Eq. (11) sit at ``n · teeth · rpm / 60``: when the rpm changes
inside a 20 s window (an rpm step, a jam stopping the auger, a field operator turning the
speed), notches at the window's *mean* rpm miss both sets of harmonics. The harmonic filter
therefore notches each run of nearly constant rpm with that run's own harmonics
(:func:`~augerviz.signals.harmonics.filter_window`). A run ends where the rpm has moved so far that
the highest notched harmonic shifts by half a notch half-width; runs shorter than
``min_duration_s`` are merged into their neighbour (each run's zero-phase filter has edge
transients, so many tiny runs would cost more than they fix).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from augerviz._types import FloatArray

__all__ = ["MIN_RUN_S", "RotationRun", "rotation_runs", "rpm_per_sample"]


#: Runs shorter than this are merged into a neighbour.
MIN_RUN_S = 2.0


@dataclass(frozen=True)
class RotationRun:
    """Samples ``[start, stop)`` of a window turning at about ``rotation_speed_rpm``."""

    start: int
    stop: int
    rotation_speed_rpm: float


def rpm_per_sample(
    row_time_s: ArrayLike,
    row_rpm: ArrayLike,
    start_time_s: float,
    n_samples: int,
    sample_rate_hz: float,
    *,
    fallback_rpm: float = math.nan,
    interpolate: bool = False,
) -> FloatArray:
    """The telemetry's rotation speed held from row to row at each sample time of a window
    (``fallback_rpm`` before the first finite row and where a row is missing); with
    ``interpolate``, linear between the rows instead (a drill's speed is continuous: a held
    step puts a kink into the mesh phase at every row), from the rows up to the last sample
    only (a live window reads the same), held after the last of them."""
    t_rows = np.asarray(row_time_s, dtype=float)
    rpm = np.asarray(row_rpm, dtype=float)
    keep = np.isfinite(t_rows) & np.isfinite(rpm)
    t_rows, rpm = t_rows[keep], rpm[keep]
    n = int(n_samples)
    if not t_rows.size or n <= 0:
        return np.full(max(n, 0), fallback_rpm)
    # Sample i is at start + i / rate; row j holds from the first sample at or after it. The
    # rows are few and the samples many (200,000 in a 10 kHz window): find the row
    # boundaries among the samples, not every sample among the rows.
    if interpolate:
        # Only rows up to the window's last sample: a live follower has not read the next
        # one yet, and the window must be analysed the same live and afterwards.
        last = start_time_s + (n - 1) / sample_rate_hz
        upto = int(np.searchsorted(t_rows, last, side="right"))
        out = np.full(n, fallback_rpm)
        if upto == 0:
            return out
        first = _first_sample_at(float(t_rows[0]), start_time_s, sample_rate_hz, n)
        t = start_time_s + np.arange(first, n) / sample_rate_hz
        out[first:] = np.interp(t, t_rows[:upto], rpm[:upto])
        return out
    bounds = [_first_sample_at(float(tr), start_time_s, sample_rate_hz, n) for tr in t_rows]
    lengths = np.diff(np.array([0, *bounds, n]))
    return np.repeat(np.concatenate([[fallback_rpm], rpm]), lengths)


def _first_sample_at(t_s: float, start_s: float, rate_hz: float, n: int) -> int:
    """The first ``i`` in ``[0, n]`` with ``start_s + i / rate_hz ≥ t_s``, evaluated as the
    window's sample times are (so a row exactly on a sample starts there)."""
    guess = (t_s - start_s) * rate_hz
    i = min(max(math.ceil(guess), 0), n) if math.isfinite(guess) else (0 if guess < 0 else n)
    while i > 0 and start_s + (i - 1) / rate_hz >= t_s:
        i -= 1
    while i < n and start_s + i / rate_hz < t_s:
        i += 1
    return i


def rotation_runs(
    rpm: ArrayLike,
    sample_rate_hz: float,
    top_frequency_hz: float,
    half_width_hz: float,
    min_duration_s: float = MIN_RUN_S,
) -> tuple[RotationRun, ...]:
    """Runs of nearly constant rpm in a per-sample rotation speed (a scalar is one run).

    A new run starts where the rpm differs from the current run's first value by more than
    ``0.5 · half_width_hz / top_frequency_hz`` (relative): the highest harmonic up to
    ``top_frequency_hz`` would move by half a notch half-width. Non-finite samples continue
    the run they are in. Each run reports the median of its finite rpm (``nan`` if none).
    """
    values = np.atleast_1d(np.asarray(rpm, dtype=float))
    n = values.size
    tolerance = 0.5 * half_width_hz / top_frequency_hz
    starts = [0]
    reference = math.nan
    # The telemetry is held from row to row: only sample-to-sample changes can start a run.
    changes = np.flatnonzero(values[1:] != values[:-1]) + 1 if n > 1 else np.array([], int)
    finite_values = values[np.isfinite(values)]
    if finite_values.size:
        reference = float(finite_values[0])
    for i in changes:
        v = values[i]
        if not math.isfinite(v):
            continue
        if not math.isfinite(reference):
            reference = float(v)
            continue
        if abs(v - reference) > tolerance * max(abs(reference), 1e-9):
            starts.append(int(i))
            reference = float(v)
    bounds = _merge_short([*starts, n], max(1, round(min_duration_s * sample_rate_hz)))
    # A merged blip must not split its surroundings: neighbours turning alike join again.
    runs = [_run(values, a, b) for a, b in itertools.pairwise(bounds)]
    k = 0
    while k < len(runs) - 1:
        a, b = runs[k].rotation_speed_rpm, runs[k + 1].rotation_speed_rpm
        if abs(a - b) <= tolerance * max(abs(a), abs(b), 1e-9):
            runs[k : k + 2] = [_run(values, runs[k].start, runs[k + 1].stop)]
        else:
            k += 1
    return tuple(runs)


def _run(values: FloatArray, start: int, stop: int) -> RotationRun:
    """The run ``[start, stop)`` at the median of its finite rpm (robust to a merged blip)."""
    finite = values[start:stop][np.isfinite(values[start:stop])]
    return RotationRun(start, stop, float(np.median(finite)) if finite.size else math.nan)


def _merge_short(bounds: list[int], min_len: int) -> list[int]:
    """Drop inner boundaries until every run is at least ``min_len`` long (or one run)."""
    bounds = list(bounds)
    while len(bounds) > 2:
        lengths = np.diff(bounds)
        k = int(np.argmin(lengths))
        if lengths[k] >= min_len:
            break
        # Merge run k into its shorter neighbour (the first and last have only one).
        if k == 0:
            del bounds[1]
        elif k == len(lengths) - 1:
            del bounds[-2]
        elif lengths[k - 1] <= lengths[k + 1]:
            del bounds[k]
        else:
            del bounds[k + 1]
    return bounds
