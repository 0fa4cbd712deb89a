"""Pictures of the spectrogram tab: a time–frequency (or rpm–frequency) map as an RGB array.

:func:`map_picture` draws a level map (dB, a viridis colour scale over its 2nd–99.8th
percentiles, NaN in grey), its axes, a colour bar and the gear-mesh harmonic tracks once;
:meth:`MapPicture.marked` copies that base and adds what moves: the identified f1, f2 and the
current-time (or current-rpm) marker. Drawing is numpy for the map and Pillow for lines and
text; the arrays go to ``gui.add_image`` (:mod:`augerviz.explorer.spectrogram`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from PIL import Image, ImageDraw, ImageFont

from augerviz._types import FloatArray

__all__ = ["PICTURE_SIZE", "MapPicture", "colour_levels", "map_picture", "nice_ticks"]

#: Pixels of a picture (width, height): twice the plot panel's 420 px, for sharp text on
#: high-density screens (the browser scales it to the panel).
PICTURE_SIZE = (840, 500)
_FONT_PX = 21
_MARGIN = (78, 44, 92, 58)  # left, top, right, bottom
_NAN_GREY = np.array([90, 90, 90], dtype=np.uint8)
#: Viridis, sampled at 11 points (matplotlib's, public domain): perceptually uniform.
_VIRIDIS = np.array(
    [
        (68, 1, 84),
        (72, 35, 116),
        (64, 67, 135),
        (52, 94, 141),
        (41, 120, 142),
        (32, 144, 140),
        (34, 167, 132),
        (68, 190, 112),
        (121, 209, 81),
        (189, 222, 38),
        (253, 231, 37),
    ],
    dtype=np.float64,
)
_LUT = np.stack(
    [np.interp(np.linspace(0, 10, 256), np.arange(11), _VIRIDIS[:, k]) for k in range(3)], axis=1
).astype(np.uint8)
TRACK_COLOUR = (255, 80, 80)
PICK_COLOURS = ((255, 255, 255), (255, 170, 0))
MARKER_COLOUR = (255, 255, 255)
PLAYHEAD_COLOUR = (200, 30, 30)


@functools.cache
def _font(size: int = _FONT_PX) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except (OSError, ValueError, TypeError):  # Pillow without FreeType: the bitmap font
        return ImageFont.load_default()


def nice_ticks(lo: float, hi: float, count: int = 6) -> FloatArray:
    """Round tick values (1, 2, 2.5, 5 × 10^k apart) inside ``[lo, hi]``, about ``count``."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return np.array([lo], dtype=np.float64)
    raw = (hi - lo) / max(count, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return np.arange(first, hi + step * 1e-9, step, dtype=np.float64)


def colour_levels(level_db: ArrayLike) -> tuple[float, float]:
    """The dB range the colours span: the 2nd–99.8th percentiles of the finite levels (a few
    strong harmonics do not wash out the rest), at least 1 dB wide."""
    finite = np.asarray(level_db, float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return (0.0, 1.0)
    lo, hi = (float(v) for v in np.percentile(finite, [2.0, 99.8]))
    return (lo, max(hi, lo + 1.0))


def _label(value: float) -> str:
    return f"{value:.0f}" if abs(value) >= 10 or value == int(value) else f"{value:g}"


@dataclass(frozen=True)
class MapPicture:
    """A drawn map: ``base`` (height, width, 3) and where its axes put values."""

    base: NDArray[np.uint8]
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    #: The plot area in pixels: left, top, right, bottom (exclusive).
    box: tuple[int, int, int, int]

    def x_px(self, x: ArrayLike) -> FloatArray:
        left, _, right, _ = self.box
        lo, hi = self.x_range
        px: FloatArray = left + (np.asarray(x, float) - lo) / (hi - lo) * (right - left - 1)
        return px

    def y_px(self, y: ArrayLike) -> FloatArray:
        _, top, _, bottom = self.box
        lo, hi = self.y_range
        py: FloatArray = bottom - 1 - (np.asarray(y, float) - lo) / (hi - lo) * (bottom - top - 1)
        return py

    def marker_column(self, x: float) -> int | None:
        """The pixel column of ``x`` (``None`` outside the plot): what a moved marker
        changes, so an unmoved one is not sent again."""
        if not math.isfinite(x) or not self.x_range[0] <= x <= self.x_range[1]:
            return None
        return round(float(self.x_px(x)))

    def marked(
        self,
        picks: Sequence[tuple[ArrayLike, ArrayLike]] = (),
        marker_x: float | None = None,
    ) -> NDArray[np.uint8]:
        """The base with ``picks`` (``(x, f)`` per identified mode: f1 white, f2 orange) and
        a vertical marker at ``marker_x``."""
        image = Image.fromarray(self.base)
        draw = ImageDraw.Draw(image)
        left, top, right, bottom = self.box
        for (x, f), colour in zip(picks, PICK_COLOURS, strict=False):
            xs, ys = self.x_px(x), self.y_px(f)
            ok = np.isfinite(xs) & np.isfinite(ys)
            ok &= (xs >= left) & (xs < right) & (ys >= top) & (ys < bottom)
            for px, py in zip(xs[ok], ys[ok], strict=True):
                draw.ellipse((px - 3.5, py - 3.5, px + 3.5, py + 3.5), outline=colour, width=2)
        column = None if marker_x is None else self.marker_column(marker_x)
        if column is not None:
            draw.line((column, top, column, bottom - 1), fill=MARKER_COLOUR, width=3)
            draw.polygon(
                ((column - 9, top - 12), (column + 9, top - 12), (column, top)),
                fill=MARKER_COLOUR,
            )
        return np.asarray(image, dtype=np.uint8)

    def playhead(self, x: float, height: int = 34) -> NDArray[np.uint8]:
        """A strip as wide as the picture with a pointer at ``x`` on its axis and the value
        (``t = 150.0 s``): sent under the map whenever the time moves (a few hundred bytes
        of PNG, where the map is tens of kB)."""
        width = self.base.shape[1]
        image = Image.new("RGB", (width, height), (255, 255, 255))
        draw = ImageDraw.Draw(image)
        column = self.marker_column(x)
        if column is not None:
            draw.polygon(((column - 10, 14), (column + 10, 14), (column, 0)), fill=PLAYHEAD_COLOUR)
            draw.line((column, 0, column, height - 1), fill=PLAYHEAD_COLOUR, width=3)
            text = f"{x:.1f}"
            anchor = "ra" if column > width / 2 else "la"
            draw.text(
                (column + (-14 if anchor == "ra" else 14), 2),
                text,
                fill=(30, 30, 30),
                font=_font(),
                anchor=anchor,
            )
        return np.asarray(image, dtype=np.uint8)


def _raster(
    level_db: NDArray[np.float32],
    x: FloatArray,
    y: FloatArray,
    picture: MapPicture,
    levels: tuple[float, float],
) -> NDArray[np.uint8]:
    """The map's pixels: each pixel takes the nearest column and frequency bin."""
    left, top, right, bottom = picture.box
    px_x = picture.x_range[0] + (np.arange(left, right) - left + 0.5) / (right - left) * (
        picture.x_range[1] - picture.x_range[0]
    )
    px_y = picture.y_range[0] + (bottom - 0.5 - np.arange(top, bottom)) / (bottom - top) * (
        picture.y_range[1] - picture.y_range[0]
    )
    col = _nearest(x, px_x)
    row = _nearest(y, px_y)
    values = level_db[np.ix_(row, col)].astype(np.float64)
    lo, hi = levels
    scaled = np.clip((values - lo) / (hi - lo), 0.0, 1.0)
    rgb = _LUT[np.nan_to_num(scaled * 255.0, nan=0.0).astype(np.int64)]
    rgb[~np.isfinite(values)] = _NAN_GREY
    # Pixels beyond the data's span (before its first or after its last column) are grey.
    half = (np.diff(x).min() / 2.0) if x.size > 1 else 0.5
    outside = (px_x < x[0] - half) | (px_x > x[-1] + half)
    rgb[:, outside] = _NAN_GREY
    return rgb


def _nearest(centres: FloatArray, values: FloatArray) -> NDArray[np.int64]:
    i = np.clip(np.searchsorted(centres, values), 1, max(centres.size - 1, 1))
    if centres.size == 1:
        return np.zeros(values.size, dtype=np.int64)
    left_closer = np.abs(values - centres[i - 1]) <= np.abs(centres[i] - values)
    return np.asarray(i - left_closer, dtype=np.int64)


def map_picture(
    level_db: NDArray[np.float32],
    x: ArrayLike,
    frequency_hz: ArrayLike,
    *,
    x_range: tuple[float, float],
    max_frequency_hz: float,
    x_label: str,
    title: str,
    tracks: Sequence[tuple[ArrayLike, ArrayLike]] = (),
    size: tuple[int, int] = PICTURE_SIZE,
) -> MapPicture:
    """Draw ``level_db`` (frequencies × columns at ``x``) from 0 to ``max_frequency_hz`` over
    ``x_range``, with ``tracks`` (``(x, f)`` lines: the gear-mesh harmonics) in red."""
    width, height = size
    left, top, right, bottom = _MARGIN[0], _MARGIN[1], width - _MARGIN[2], height - _MARGIN[3]
    xs, ys = np.asarray(x, float), np.asarray(frequency_hz, float)
    lo, hi = float(x_range[0]), float(x_range[1])
    if not hi > lo:
        hi = lo + 1.0
    frame = MapPicture(
        np.zeros((height, width, 3), np.uint8),
        (lo, hi),
        (0.0, float(max_frequency_hz)),
        (left, top, right, bottom),
    )
    levels = colour_levels(level_db)
    canvas = np.full((height, width, 3), 255, dtype=np.uint8)
    if xs.size and ys.size:
        canvas[top:bottom, left:right] = _raster(level_db, xs, ys, frame, levels)
    else:
        canvas[top:bottom, left:right] = _NAN_GREY
    image = Image.fromarray(canvas)
    draw = ImageDraw.Draw(image)
    font = _font()
    for tx, ty in tracks:
        px, py = frame.x_px(tx), frame.y_px(ty)
        ok = np.isfinite(px) & np.isfinite(py)
        # a track is drawn in runs of finite points (NaN: above the map or no rpm)
        for span in np.split(np.arange(px.size), np.flatnonzero(np.diff(ok.astype(int))) + 1):
            run = span[ok[span]]
            if run.size >= 2:
                draw.line(list(zip(px[run], py[run], strict=True)), fill=TRACK_COLOUR, width=2)
            elif run.size == 1:
                draw.point((float(px[run[0]]), float(py[run[0]])), fill=TRACK_COLOUR)
    # axes: a frame, ticks and labels
    draw.rectangle((left - 1, top - 1, right, bottom), outline=(0, 0, 0), width=1)
    for value in nice_ticks(lo, hi):
        p = float(frame.x_px(value))
        draw.line((p, bottom, p, bottom + 6), fill=(0, 0, 0), width=1)
        draw.text((p, bottom + 8), _label(value), fill=(0, 0, 0), font=font, anchor="ma")
    for value in nice_ticks(0.0, float(max_frequency_hz)):
        p = float(frame.y_px(value))
        draw.line((left - 6, p, left - 1, p), fill=(0, 0, 0), width=1)
        draw.text((left - 9, p), _label(value), fill=(0, 0, 0), font=font, anchor="rm")
    draw.text(((left + right) / 2, height - 4), x_label, fill=(0, 0, 0), font=font, anchor="md")
    draw.text((4, top - 6), "Hz", fill=(0, 0, 0), font=font, anchor="ld")
    draw.text((left, 6), title, fill=(0, 0, 0), font=font, anchor="la")
    _colour_bar(draw, canvas_box=(right + 14, top, right + 30, bottom), levels=levels, font=font)
    return MapPicture(np.asarray(image, dtype=np.uint8), (lo, hi), frame.y_range, frame.box)


def _colour_bar(
    draw: ImageDraw.ImageDraw,
    *,
    canvas_box: tuple[int, int, int, int],
    levels: tuple[float, float],
    font: ImageFont.FreeTypeFont | ImageFont.ImageFont,
) -> None:
    x0, y0, x1, y1 = canvas_box
    for y in range(y0, y1):
        c = _LUT[round((y1 - 1 - y) / max(y1 - y0 - 1, 1) * 255)]
        draw.line((x0, y, x1, y), fill=(int(c[0]), int(c[1]), int(c[2])))
    draw.rectangle((x0, y0, x1, y1), outline=(0, 0, 0), width=1)
    lo, hi = levels
    for value in nice_ticks(lo, hi, 4):
        y = y1 - 1 - (value - lo) / (hi - lo) * (y1 - y0 - 1)
        draw.text((x1 + 4, y), f"{value:.0f}", fill=(0, 0, 0), font=font, anchor="lm")
    draw.text((x0 - 4, y0 - 6), "dB", fill=(0, 0, 0), font=font, anchor="ld")
