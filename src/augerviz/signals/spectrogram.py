"""The LDV's time–frequency map of a whole recording (spectrogram), streamed block by block.

A short-time Fourier transform: segments of ``n`` samples (a power of two, the finest at or
below the requested resolution ``fs / n``) every ``n / 2`` samples, each with its mean
removed and a periodic Hann window ``w``, give the one-sided power spectral density

    ``P(f) = c |X(f)|² / (fs Σ w²)``,  ``c = 2`` (``1`` at DC and Nyquist),

in (m/s)²/Hz — what :func:`scipy.signal.spectrogram` returns with ``window="hann"``,
``noverlap=n//2``, ``detrend="constant"``, ``scaling="density"``, so that ``Σ P Δf`` is the
segment's mean square (Parseval, within the window's leakage). The channels' densities are
averaged (the laser's directions pooled). A long recording has far more segments than a
screen has columns: consecutive groups of ``g = ⌈segments / max_columns⌉`` segments are
averaged into one column (a Welch estimate per column), and neighbouring frequency bins are
averaged in groups until at most ``max_bins`` remain, so the result has the displayed
resolution. Memory is one block plus one segment plus the result, whatever the recording's
length: the samples come from an iterator of blocks (e.g. read through
:meth:`augerviz.recording.reader.Recording.read_samples`) and are never held whole.

A segment holding a dropout (NaN) is left out of its column; a column without any valid
segment is NaN. Levels are ``10 log10 P`` (dB re 1 (m/s)²/Hz).

:func:`harmonic_tracks_hz` gives the gear-mesh harmonics ``k Q f_r`` (Eq. 11) over the
columns from the telemetry rpm, and :func:`campbell_map` regroups the columns by rotation
speed (a Campbell diagram: harmonics are rays through the origin, natural frequencies are
horizontal lines).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from augerviz.errors import InputError
from augerviz.signals.harmonics import DEFAULT_GEAR_TEETH, mesh_frequency_hz

__all__ = [
    "DEFAULT_MAX_BINS",
    "DEFAULT_MAX_COLUMNS",
    "DEFAULT_SPECTROGRAM_RESOLUTION_HZ",
    "MAX_HARMONIC_ORDERS",
    "CampbellMap",
    "Spectrogram",
    "campbell_map",
    "harmonic_tracks_hz",
    "segment_length",
    "spectrogram_of_blocks",
]

FloatArray = NDArray[np.float64]
#: Frequency resolution asked of the segments (Hz): 0.5 Hz separates two modes a few Hz
#: apart and a 1 kHz recording's segments last 2 s.
DEFAULT_SPECTROGRAM_RESOLUTION_HZ = 0.5
#: Time columns of the result: about the pixels of a plot panel.
DEFAULT_MAX_COLUMNS = 720
#: Frequency bins of the result (neighbouring bins averaged beyond).
DEFAULT_MAX_BINS = 1024
#: Harmonic orders drawn at most (a crawling drill would otherwise ask for thousands).
MAX_HARMONIC_ORDERS = 40
#: Shortest segment (samples): below, a spectrum has no useful resolution.
_MIN_SEGMENT = 16
#: Samples processed per batch of segments (bounds the FFT work array).
_BATCH_SAMPLES = 1 << 20


@dataclass(frozen=True)
class Spectrogram:
    """A time–frequency map: ``level_db[i, j]`` at ``frequency_hz[i]``, ``time_s[j]``."""

    #: Centre of each column (s, the recording's clock).
    time_s: FloatArray
    #: Centre of each (possibly averaged) frequency bin (Hz).
    frequency_hz: FloatArray
    #: ``10 log10`` of the mean power spectral density, dB re 1 (m/s)²/Hz, shape
    #: ``(frequencies, columns)``; NaN for a column without a valid segment.
    level_db: NDArray[np.float32]
    #: Samples per segment and between segments.
    segment_samples: int
    hop_samples: int
    #: Segments averaged per column (the last column may hold fewer).
    segments_per_column: int
    sample_rate_hz: float
    #: Time span of the map (the first sample to the end of the last full segment).
    start_time_s: float
    end_time_s: float
    #: Segments left out because they held a dropout.
    skipped_segments: int

    @property
    def resolution_hz(self) -> float:
        """Frequency step of the segments (before any averaging of bins)."""
        return self.sample_rate_hz / self.segment_samples

    @property
    def nbytes(self) -> int:
        return int(self.level_db.nbytes + self.time_s.nbytes + self.frequency_hz.nbytes)


def segment_length(
    sample_rate_hz: float, resolution_hz: float = DEFAULT_SPECTROGRAM_RESOLUTION_HZ
) -> int:
    """Samples per segment: the smallest power of two with ``fs / n ≤ resolution_hz``."""
    rate, res = float(sample_rate_hz), float(resolution_hz)
    if not (math.isfinite(rate) and rate > 0.0):
        raise InputError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz}")
    if not (math.isfinite(res) and res > 0.0):
        raise InputError(f"resolution_hz must be finite and > 0, got {resolution_hz}")
    return max(_MIN_SEGMENT, 1 << max(0, math.ceil(math.log2(rate / res))))


def _as_block(block: ArrayLike, channels: int | None) -> FloatArray:
    b = np.asarray(block, dtype=np.float64)
    if b.ndim == 1:
        b = b[:, None]
    if b.ndim != 2 or (channels is not None and b.shape[1] != channels):
        raise InputError(f"LDV block of shape {b.shape} does not match {channels} channels")
    if np.isinf(b).any():
        raise InputError("LDV block holds an infinite sample")
    return b


class _Accumulator:
    """Column sums of segment densities (the only state that grows with the recording)."""

    def __init__(
        self, n: int, rate: float, *, columns: int, group: int, keep: int, pool: int
    ) -> None:
        self.n, self.rate, self.group, self.keep, self.pool = n, rate, group, keep, pool
        self.window = np.hanning(n + 1)[:-1]  # periodic Hann, as scipy's get_window("hann")
        self.scale = np.full(n // 2 + 1, 2.0 / (rate * float(np.sum(self.window**2))))
        self.scale[0] /= 2.0
        if n % 2 == 0:
            self.scale[-1] /= 2.0
        bins = -(-keep // pool)
        self.sums = np.zeros((columns, bins), dtype=np.float64)
        self.counts = np.zeros(columns, dtype=np.int64)
        self.segments = 0
        self.skipped = 0

    def add(self, segments: FloatArray) -> None:
        """Segments of shape ``(k, channels, n)``, in time order."""
        index = self.segments + np.arange(segments.shape[0])
        self.segments += segments.shape[0]
        valid = ~np.isnan(segments).any(axis=(1, 2))
        self.skipped += int((~valid).sum())
        if not valid.any():
            return
        x = segments[valid]
        x = (x - x.mean(axis=2, keepdims=True)) * self.window
        psd = (np.abs(np.fft.rfft(x, axis=2)) ** 2 * self.scale).mean(axis=1)[:, : self.keep]
        if self.pool > 1:
            pad = self.sums.shape[1] * self.pool - self.keep
            psd = np.pad(psd, ((0, 0), (0, pad)), constant_values=np.nan)
            psd = np.nanmean(psd.reshape(psd.shape[0], -1, self.pool), axis=2)
        column = index[valid] // self.group
        np.add.at(self.sums, column, psd)
        np.add.at(self.counts, column, 1)


def spectrogram_of_blocks(
    blocks: Iterable[ArrayLike],
    sample_rate_hz: float,
    n_samples: int,
    *,
    start_time_s: float = 0.0,
    resolution_hz: float = DEFAULT_SPECTROGRAM_RESOLUTION_HZ,
    max_columns: int = DEFAULT_MAX_COLUMNS,
    max_frequency_hz: float | None = None,
    max_bins: int = DEFAULT_MAX_BINS,
    progress: Callable[[float], None] | None = None,
) -> Spectrogram:
    """The spectrogram of ``n_samples`` samples arriving as ``blocks`` (arrays of shape
    ``(samples, channels)`` or ``(samples,)``, any sizes), see the module docstring.

    ``max_frequency_hz`` crops the map (default: Nyquist); ``progress(fraction)`` is called
    after each block. Samples past ``n_samples`` are ignored (a file that stores more than
    it declares cannot make more work); a recording shorter than one segment of the asked
    resolution gets the longest power-of-two segment it holds.
    """
    rate = float(sample_rate_hz)
    total = int(n_samples)
    if total < _MIN_SEGMENT:
        raise InputError(f"a spectrogram needs ≥ {_MIN_SEGMENT} samples, got {n_samples}")
    if int(max_columns) < 1 or int(max_bins) < 1:
        raise InputError(f"max_columns and max_bins must be ≥ 1, got {max_columns}, {max_bins}")
    n = segment_length(rate, resolution_hz)
    if n > total:
        n = 1 << math.floor(math.log2(total))
    hop = n // 2
    n_segments = (total - n) // hop + 1
    group = -(-n_segments // int(max_columns))
    columns = -(-n_segments // group)
    freqs = np.fft.rfftfreq(n, 1.0 / rate)
    top = freqs[-1] if max_frequency_hz is None else float(max_frequency_hz)
    if not (math.isfinite(top) and top > 0.0):
        raise InputError(f"max_frequency_hz must be finite and > 0, got {max_frequency_hz}")
    keep = max(1, int(np.searchsorted(freqs, top, side="right")))
    pool = -(-keep // int(max_bins))
    acc = _Accumulator(n, rate, columns=columns, group=group, keep=keep, pool=pool)

    carry: FloatArray | None = None
    consumed = 0
    batch = max(1, _BATCH_SAMPLES // n)  # segments per FFT call
    for block in blocks:
        if consumed >= total:
            break
        b = _as_block(block, None if carry is None else carry.shape[1])
        b = b[: total - consumed]
        consumed += b.shape[0]
        carry = b if carry is None else np.concatenate([carry, b])
        ready = (carry.shape[0] - n) // hop + 1 if carry.shape[0] >= n else 0
        ready = min(ready, n_segments - acc.segments)
        if ready > 0:
            view = sliding_window_view(carry, n, axis=0)[::hop]  # (k, channels, n)
            for lo in range(0, ready, batch):
                acc.add(view[lo : min(lo + batch, ready)])
            carry = carry[ready * hop :].copy()
        if progress is not None:
            progress(consumed / total)

    with np.errstate(divide="ignore", invalid="ignore"):
        mean = acc.sums / acc.counts[:, None]
        level = (10.0 * np.log10(mean)).T.astype(np.float32)
    level[:, acc.counts == 0] = np.nan
    done = -(-acc.segments // group) if acc.segments else 0
    first = np.arange(done) * group
    last = np.minimum(first + group, max(acc.segments, 1)) - 1
    centre = start_time_s + ((first + last) * hop / 2.0 + n / 2.0) / rate
    f = freqs[:keep]
    if pool > 1:
        f = np.pad(f, (0, acc.sums.shape[1] * pool - keep), constant_values=np.nan)
        f = np.nanmean(f.reshape(-1, pool), axis=1)
    return Spectrogram(
        time_s=centre.astype(np.float64),
        frequency_hz=f.astype(np.float64),
        level_db=np.ascontiguousarray(level[:, :done]),
        segment_samples=n,
        hop_samples=hop,
        segments_per_column=group,
        sample_rate_hz=rate,
        start_time_s=float(start_time_s),
        end_time_s=float(start_time_s + ((acc.segments - 1) * hop + n) / rate)
        if acc.segments
        else float(start_time_s),
        skipped_segments=acc.skipped,
    )


def _rpm_at(time_s: FloatArray, telemetry_time_s: ArrayLike, rpm: ArrayLike) -> FloatArray:
    """The telemetry rpm interpolated at ``time_s`` over its finite rows (NaN without any)."""
    t, r = np.asarray(telemetry_time_s, float), np.asarray(rpm, float)
    if t.shape != r.shape:
        raise InputError(f"telemetry time_s {t.shape} and rpm {r.shape} differ in shape")
    ok = np.isfinite(t) & np.isfinite(r)
    if not ok.any():
        return np.full(time_s.shape, np.nan)
    rpm_now: FloatArray = np.abs(np.interp(time_s, t[ok], r[ok]))
    return rpm_now


def harmonic_tracks_hz(
    time_s: ArrayLike,
    telemetry_time_s: ArrayLike,
    rotation_speed_rpm: ArrayLike,
    gear_teeth: int = DEFAULT_GEAR_TEETH,
    *,
    max_frequency_hz: float,
    max_orders: int = MAX_HARMONIC_ORDERS,
) -> FloatArray:
    """Eq. (11) over time: ``tracks[k−1, j] = k Q f_r(t_j)``, ``f_r = |rpm|/60`` interpolated
    from the telemetry at ``time_s``; NaN above ``max_frequency_hz`` or without rpm.

    The orders run to the highest that reaches ``max_frequency_hz`` at the slowest speed,
    at most ``max_orders``; shape ``(orders, times)`` (no row when the drill never turns).
    """
    times = np.asarray(time_s, float)
    top = float(max_frequency_hz)
    if not (math.isfinite(top) and top > 0.0):
        raise InputError(f"max_frequency_hz must be finite and > 0, got {max_frequency_hz}")
    mesh = _rpm_at(times, telemetry_time_s, rotation_speed_rpm) / 60.0
    mesh *= mesh_frequency_hz(60.0, gear_teeth)  # Q f_r, with the teeth checked once
    turning = mesh[np.isfinite(mesh) & (mesh > 1e-9)]
    if turning.size == 0:
        return np.empty((0, times.size))
    orders = min(int(max_orders), max(1, math.floor(top / float(turning.min()) * (1 + 1e-12))))
    tracks = np.arange(1, orders + 1)[:, None] * mesh[None, :]
    tracks[~(tracks <= top)] = np.nan
    return tracks


@dataclass(frozen=True)
class CampbellMap:
    """A spectrogram regrouped by rotation speed: ``level_db[i, j]`` at ``frequency_hz[i]``
    averaged over the columns whose rpm falls in bin ``j`` (centre ``rpm[j]``)."""

    rpm: FloatArray
    rpm_edges: FloatArray
    frequency_hz: FloatArray
    level_db: NDArray[np.float32]
    #: Columns averaged in each bin (0: NaN column).
    columns: NDArray[np.int64]


def campbell_map(
    spec: Spectrogram,
    telemetry_time_s: ArrayLike,
    rotation_speed_rpm: ArrayLike,
    *,
    bins: int = 60,
) -> CampbellMap:
    """The columns of ``spec`` averaged (in power) within ``bins`` equal rpm bins spanning
    the speeds the telemetry gives at the columns' times (rows without rpm left out)."""
    rpm = _rpm_at(spec.time_s, telemetry_time_s, rotation_speed_rpm)
    valid = np.isfinite(rpm) & np.isfinite(spec.level_db).all(axis=0)
    if not valid.any():
        raise InputError("no rotation speed at the spectrogram's times: no Campbell map")
    lo, hi = float(rpm[valid].min()), float(rpm[valid].max())
    if hi - lo < 1e-6:
        lo, hi = lo - 0.5, hi + 0.5
    edges = np.linspace(lo, hi, int(max(1, bins)) + 1)
    which = np.clip(np.searchsorted(edges, rpm[valid], side="right") - 1, 0, edges.size - 2)
    power = 10.0 ** (spec.level_db[:, valid].astype(np.float64) / 10.0)
    sums = np.zeros((spec.frequency_hz.size, edges.size - 1))
    np.add.at(sums.T, which, power.T)
    counts = np.bincount(which, minlength=edges.size - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        level = (10.0 * np.log10(sums / counts)).astype(np.float32)
    level[:, counts == 0] = np.nan
    return CampbellMap(
        rpm=(edges[:-1] + edges[1:]) / 2.0,
        rpm_edges=edges,
        frequency_hz=spec.frequency_hz,
        level_db=level,
        columns=counts.astype(np.int64),
    )
