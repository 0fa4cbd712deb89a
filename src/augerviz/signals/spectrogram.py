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
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray
from augerviz.errors import InputError
from augerviz.signals.harmonics import DEFAULT_GEAR_TEETH, mesh_frequency_hz

__all__ = [
    "DEFAULT_MAX_BINS",
    "DEFAULT_MAX_COLUMNS",
    "DEFAULT_SPECTROGRAM_RESOLUTION_HZ",
    "MAX_HARMONIC_ORDERS",
    "CampbellMap",
    "Spectrogram",
    "SpectrogramBuilder",
    "campbell_map",
    "harmonic_tracks_hz",
    "rpm_at",
    "segment_length",
    "spectrogram_of_blocks",
]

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


class SpectrogramBuilder:
    """The spectrogram of a stream, fed block by block (see the module docstring).

    Columns average ``segments_per_column`` consecutive segments; only the newest
    ``keep_columns`` columns are kept (``None``: all), so a live stream of hours holds its
    last minutes in fixed memory. :meth:`spectrogram` gives the map so far (the newest column
    may be partial).
    """

    def __init__(
        self,
        sample_rate_hz: float,
        *,
        start_time_s: float = 0.0,
        segment_samples: int,
        segments_per_column: int = 1,
        max_frequency_hz: float | None = None,
        max_bins: int = DEFAULT_MAX_BINS,
        keep_columns: int | None = None,
    ) -> None:
        rate = float(sample_rate_hz)
        if not (math.isfinite(rate) and rate > 0.0):
            raise InputError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz}")
        n = int(segment_samples)
        if n < _MIN_SEGMENT or int(segments_per_column) < 1 or int(max_bins) < 1:
            raise InputError(
                f"segment_samples ≥ {_MIN_SEGMENT}, segments_per_column ≥ 1 and max_bins ≥ 1 "
                f"are needed, got {segment_samples}, {segments_per_column}, {max_bins}"
            )
        if keep_columns is not None and int(keep_columns) < 1:
            raise InputError(f"keep_columns must be ≥ 1, got {keep_columns}")
        freqs = np.fft.rfftfreq(n, 1.0 / rate)
        top = freqs[-1] if max_frequency_hz is None else float(max_frequency_hz)
        if not (math.isfinite(top) and top > 0.0):
            raise InputError(f"max_frequency_hz must be finite and > 0, got {max_frequency_hz}")
        self.sample_rate_hz, self.start_time_s = rate, float(start_time_s)
        self.segment_samples, self.hop_samples = n, n // 2
        self.segments_per_column = int(segments_per_column)
        self._keep = max(1, int(np.searchsorted(freqs, top, side="right")))
        self._pool = -(-self._keep // int(max_bins))
        bins = -(-self._keep // self._pool)
        f = np.pad(freqs[: self._keep], (0, bins * self._pool - self._keep), constant_values=np.nan)
        self.frequency_hz: FloatArray = np.nanmean(f.reshape(bins, self._pool), axis=1)
        self._window = np.hanning(n + 1)[:-1]  # periodic Hann, as scipy's get_window("hann")
        self._scale = np.full(n // 2 + 1, 2.0 / (rate * float(np.sum(self._window**2))))
        self._scale[0] /= 2.0
        if n % 2 == 0:
            self._scale[-1] /= 2.0
        self._columns: deque[tuple[int, FloatArray, int]] = deque(maxlen=keep_columns)
        self._carry: FloatArray | None = None
        #: Samples fed, segments analysed and segments left out (a dropout in them).
        self.samples = 0
        self.segments = 0
        self.skipped_segments = 0

    def feed(self, block: ArrayLike) -> None:
        """Append samples, shape ``(samples, channels)`` or ``(samples,)``."""
        carry = self._carry
        b = _as_block(block, None if carry is None else carry.shape[1])
        self.samples += b.shape[0]
        carry = b if carry is None else np.concatenate([carry, b])
        n, hop = self.segment_samples, self.hop_samples
        ready = (carry.shape[0] - n) // hop + 1 if carry.shape[0] >= n else 0
        if ready > 0:
            view = sliding_window_view(carry, n, axis=0)[::hop]  # (k, channels, n)
            batch = max(1, _BATCH_SAMPLES // (n * carry.shape[1]))
            for lo in range(0, ready, batch):
                self._add(view[lo : min(lo + batch, ready)])
            carry = carry[ready * hop :].copy()
        self._carry = carry

    def _add(self, segments: FloatArray) -> None:
        """Segments of shape ``(k, channels, n)``, in time order."""
        index = self.segments + np.arange(segments.shape[0])
        self.segments += segments.shape[0]
        valid = np.asarray(~np.isnan(segments).any(axis=(1, 2)), dtype=bool)
        self.skipped_segments += int((~valid).sum())
        column = index // self.segments_per_column
        psd = np.zeros((segments.shape[0], self.frequency_hz.size))
        if valid.any():
            x = segments[valid]
            x = (x - x.mean(axis=2, keepdims=True)) * self._window
            p = (np.abs(np.fft.rfft(x, axis=2)) ** 2 * self._scale).mean(axis=1)[:, : self._keep]
            if self._pool > 1:
                pad = self.frequency_hz.size * self._pool - self._keep
                p = np.pad(p, ((0, 0), (0, pad)), constant_values=np.nan)
                p = np.nanmean(p.reshape(p.shape[0], -1, self._pool), axis=2)
            psd[valid] = p
        for c in np.unique(column):
            mine = column == c
            total, count = psd[mine].sum(axis=0), int(valid[mine].sum())
            if self._columns and self._columns[-1][0] == c:
                _, old, n_old = self._columns.pop()
                total, count = total + old, count + n_old
            self._columns.append((int(c), total, count))

    def spectrogram(self) -> Spectrogram:
        """The map of what was fed (the kept columns)."""
        g, hop, n, rate = (
            self.segments_per_column,
            self.hop_samples,
            self.segment_samples,
            (self.sample_rate_hz),
        )
        index = np.array([c for c, _, _ in self._columns], dtype=np.int64)
        counts = np.array([k for _, _, k in self._columns], dtype=np.int64)
        sums = np.array([s for _, s, _ in self._columns]).reshape(index.size, -1)
        with np.errstate(divide="ignore", invalid="ignore"):
            level = (10.0 * np.log10(sums / counts[:, None])).T.astype(np.float32)
        level[:, counts == 0] = np.nan
        first = index * g
        last = np.minimum(first + g, max(self.segments, 1)) - 1
        centre = self.start_time_s + ((first + last) * hop / 2.0 + n / 2.0) / rate
        end = self.start_time_s + ((self.segments - 1) * hop + n) / rate
        return Spectrogram(
            time_s=centre.astype(np.float64),
            frequency_hz=self.frequency_hz.copy(),
            level_db=np.ascontiguousarray(level),
            segment_samples=n,
            hop_samples=hop,
            segments_per_column=g,
            sample_rate_hz=rate,
            start_time_s=float(self.start_time_s + first[0] * hop / rate)
            if index.size
            else self.start_time_s,
            end_time_s=float(end) if self.segments else self.start_time_s,
            skipped_segments=self.skipped_segments,
        )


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
    ``(samples, channels)`` or ``(samples,)``, any sizes), see the module docstring: at
    most ``max_columns`` columns over the whole span.

    ``max_frequency_hz`` crops the map (default: Nyquist); ``progress(fraction)`` is called
    after each block. Samples past ``n_samples`` are ignored (a file that stores more than
    it declares cannot make more work); a recording shorter than one segment of the asked
    resolution gets the longest power-of-two segment it holds.
    """
    total = int(n_samples)
    if total < _MIN_SEGMENT:
        raise InputError(f"a spectrogram needs ≥ {_MIN_SEGMENT} samples, got {n_samples}")
    if int(max_columns) < 1:
        raise InputError(f"max_columns must be ≥ 1, got {max_columns}")
    n = min(segment_length(sample_rate_hz, resolution_hz), 1 << math.floor(math.log2(total)))
    n_segments = (total - n) // (n // 2) + 1
    builder = SpectrogramBuilder(
        sample_rate_hz,
        start_time_s=start_time_s,
        segment_samples=n,
        segments_per_column=-(-n_segments // int(max_columns)),
        max_frequency_hz=max_frequency_hz,
        max_bins=max_bins,
    )
    for block in blocks:
        if builder.samples >= total:
            break
        builder.feed(np.asarray(block)[: total - builder.samples])
        if progress is not None:
            progress(builder.samples / total)
    return builder.spectrogram()


def rpm_at(time_s: ArrayLike, telemetry_time_s: ArrayLike, rpm: ArrayLike) -> FloatArray:
    """``|rpm|`` of the telemetry interpolated at ``time_s`` over its finite rows (held at
    the ends; NaN without any finite row)."""
    times = np.asarray(time_s, float)
    t, r = np.asarray(telemetry_time_s, float), np.asarray(rpm, float)
    if t.shape != r.shape:
        raise InputError(f"telemetry time_s {t.shape} and rpm {r.shape} differ in shape")
    ok = np.isfinite(t) & np.isfinite(r)
    if not ok.any():
        return np.full(times.shape, np.nan)
    rpm_now: FloatArray = np.abs(np.interp(times, t[ok], r[ok]))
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
    mesh = rpm_at(times, telemetry_time_s, rotation_speed_rpm) / 60.0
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
    rpm = rpm_at(spec.time_s, telemetry_time_s, rotation_speed_rpm)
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
