"""Geometry of the scene around the tube: the ground cut away around the borehole, the drill
mast and head, the three LDVs and the markers of a jam and of the bit. Frames as in
:mod:`augerviz.explorer.mesh` (world ``z`` up, ground surface at ``z = 0``)."""

from __future__ import annotations

import math

import numpy as np
import trimesh
import trimesh.creation
from numpy.typing import ArrayLike

from augerviz._types import FloatArray
from augerviz.explorer.mesh import MeshPiece
from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = [
    "HEAD_HEIGHT_M",
    "LDV_AZIMUTHS_RAD",
    "LDV_STANDOFF_M",
    "MAST_TOP_ABOVE_LENGTH_M",
    "bit_marker",
    "ground_pieces",
    "head_piece",
    "jam_marker",
    "ldv_pieces",
    "mast_piece",
]

#: Directions (azimuth from +x, radians) from which the three LDVs look at the tube: from
#: −x (measures u₁), from −y (measures u₂) and the diagonal between them.
LDV_AZIMUTHS_RAD: tuple[float, float, float] = (math.pi, 1.25 * math.pi, 1.5 * math.pi)
#: Distance of an LDV head from the tube axis, m.
LDV_STANDOFF_M = 0.3
#: Height of the drill head housing above the tube's top, m.
HEAD_HEIGHT_M = 0.14
#: The mast's top bar above the auger length (the head's highest position and a clearance).
MAST_TOP_ABOVE_LENGTH_M = HEAD_HEIGHT_M + 0.15 + 0.04
_HEAD_HALF_WIDTH_M = 0.05
_MAST_X_M = 0.12
_MAST_Y_M = 0.1


def _sector_points(r: float, span: tuple[float, float], n: int) -> FloatArray:
    theta = np.linspace(span[0], span[1], n)
    return np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)


def _square_points(half_width: float, theta: FloatArray) -> FloatArray:
    """Points on the square ``|x|, |y| = half_width`` along rays at ``theta``."""
    c, s = np.cos(theta), np.sin(theta)
    r = half_width / np.maximum(np.abs(c), np.abs(s))
    return np.stack([r * c, r * s], axis=1)


#: Angular span of the ground that is kept: the quadrant x < 0, y < 0 is cut away.
_GROUND_SPAN = (-0.5 * math.pi, math.pi)


def ground_pieces(
    depth_m: float,
    length_m: float,
    tube: AugerTube = DEFAULT_TUBE,
    *,
    half_width_m: float = 0.14,
    margin_m: float = 0.2,
    sections: int = 48,
) -> dict[str, MeshPiece]:
    """The ground in world coordinates (surface at ``z = 0``), cut away over the quadrant
    ``x < 0, y < 0`` so the embedded auger shows: ``"soil"``, a block ``length + margin``
    deep with the bore (the flute tips' diameter) through it, and ``"plug"``, the uncut soil
    inside the bore below the bit (absent when the bore reaches the block's bottom)."""
    thickness = length_m + margin_m
    r_b = 0.5 * tube.bore_diameter_m
    theta = np.linspace(*_GROUND_SPAN, sections + 1)
    corners = np.array([-0.25, 0.25, 0.75]) * math.pi  # square corners inside the span
    theta = np.unique(np.concatenate([theta, corners]))
    k = theta.size
    inner = np.stack([r_b * np.cos(theta), r_b * np.sin(theta)], axis=1)
    outer = _square_points(half_width_m, theta)
    pts = np.concatenate([inner, outer])
    i = np.arange(k - 1)
    tri = np.concatenate(
        [np.stack([i, k + i, k + i + 1], axis=1), np.stack([i, k + i + 1, i + 1], axis=1)]
    )
    soil = trimesh.creation.extrude_triangulation(pts, tri, thickness)
    out = {"soil": MeshPiece.from_trimesh(soil).translated((0.0, 0.0, -thickness))}
    plug_height = thickness - depth_m
    if plug_height > 1e-6:
        arc = _sector_points(r_b, _GROUND_SPAN, sections + 1)
        pts = np.concatenate([[[0.0, 0.0]], arc])
        j = np.arange(1, arc.shape[0])
        fan = np.stack([np.zeros_like(j), j, j + 1], axis=1)
        plug = trimesh.creation.extrude_triangulation(pts, fan, plug_height)
        out["plug"] = MeshPiece.from_trimesh(plug).translated((0.0, 0.0, -thickness))
    return out


def _box(lo: ArrayLike, hi: ArrayLike) -> MeshPiece:
    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    box = trimesh.creation.box(extents=hi_a - lo_a)
    return MeshPiece.from_trimesh(box).translated(0.5 * (lo_a + hi_a))


def mast_piece(length_m: float) -> MeshPiece:
    """The drill platform in world coordinates: two rails behind the bore (``y > 0``) from
    the ground to above the highest head position, a top cross-bar and two feet."""
    top = length_m + MAST_TOP_ABOVE_LENGTH_M - 0.04
    w = 0.02
    parts = []
    for x in (-_MAST_X_M, _MAST_X_M):
        parts.append(_box((x - w, _MAST_Y_M - w, 0.0), (x + w, _MAST_Y_M + w, top)))
        parts.append(_box((x - 0.05, _MAST_Y_M - 0.06, 0.0), (x + 0.05, _MAST_Y_M + 0.06, 0.02)))
    bar = 1.25 * w  # a little thicker than the rails: no shared corners
    parts.append(
        _box(
            (-_MAST_X_M - bar, _MAST_Y_M - bar, top),
            (_MAST_X_M + bar, _MAST_Y_M + bar, top + 2 * w),
        )
    )
    return MeshPiece.merged(parts)


def head_piece() -> MeshPiece:
    """Drill head in the tube frame: the housing on top of the tube and the carriage that
    rides on the mast."""
    hw = _HEAD_HALF_WIDTH_M
    housing = _box((-hw, -hw, 0.0), (hw, hw, HEAD_HEIGHT_M))
    motor = MeshPiece.from_trimesh(
        trimesh.creation.cylinder(radius=0.035, height=0.08, sections=32)
    ).translated((0.0, 0.0, HEAD_HEIGHT_M + 0.04))
    carriage = _box((-_MAST_X_M - 0.035, hw, 0.03), (_MAST_X_M + 0.035, _MAST_Y_M + 0.035, 0.11))
    return MeshPiece.merged([housing, motor, carriage])


def ldv_pieces(
    sensor_position_m: float, tube: AugerTube = DEFAULT_TUBE
) -> tuple[list[MeshPiece], FloatArray]:
    """The three LDV heads (boxes) in the tube frame and their beams, ``(3, 2, 3)`` line
    segments from each lens to the laser spot on the tube wall at ``sensor_position_m``
    (m from the head)."""
    h = -float(sensor_position_m)
    r_o = 0.5 * tube.outer_diameter_m
    boxes, beams = [], []
    body = trimesh.creation.box(extents=(0.16, 0.06, 0.07))
    for az in LDV_AZIMUTHS_RAD:
        d = np.array([math.cos(az), math.sin(az), 0.0])
        centre = d * (LDV_STANDOFF_M + 0.08) + (0.0, 0.0, h)
        c, s = math.cos(az), math.sin(az)  # the turn about the vertical, homogeneous
        rot = np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
        mesh = body.copy()
        mesh.apply_transform(rot)
        boxes.append(MeshPiece.from_trimesh(mesh).translated(centre))
        beams.append([d * LDV_STANDOFF_M + (0.0, 0.0, h), d * r_o + (0.0, 0.0, h)])
    return boxes, np.asarray(beams, float)


def jam_marker(tube: AugerTube = DEFAULT_TUBE) -> MeshPiece:
    """A ring around the bore wall (place it at the fault location ``L′``)."""
    r = 0.5 * tube.bore_diameter_m + 0.006
    return MeshPiece.from_trimesh(
        trimesh.creation.torus(major_radius=r, minor_radius=0.004, major_sections=48)
    )


def bit_marker(tube: AugerTube = DEFAULT_TUBE) -> MeshPiece:
    """A wider ring for faults at the bit (place it at ``z = L``)."""
    r = 0.5 * tube.bore_diameter_m + 0.012
    return MeshPiece.from_trimesh(
        trimesh.creation.torus(major_radius=r, minor_radius=0.005, major_sections=48)
    )
