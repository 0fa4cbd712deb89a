"""Geometry of the explorer scene: the fluted auger tube at true scale (the drill rig around
it is :mod:`augerviz.explorer.rig`).

Pure numpy + trimesh (no viser): every piece is a :class:`MeshPiece` of float vertices and
int faces that the explorer hands to the browser, and that the tests check for closure and
volume.

Frames and coordinates
----------------------
The model's axial coordinate ``z`` runs from the drill head (``z = 0``) down to the bit
(``z = L``). The tube is built in its own *tube frame*: origin on the axis at the head end,
local ``z`` up, so a point at model coordinate ``z`` has local height ``−z``. The scene puts
that frame at world ``(0, 0, L − depth)``: world ``z`` up, ground surface at ``z_world = 0``,
the head ``L − depth`` above it, the bit ``depth`` below it, i.e.
``z_world = (L − depth) − z`` (:func:`world_z`).

The tube
--------
Table 2: hollow tube ``d_o`` / ``d_i`` with one helical flute, a flange of axial thickness
``b_f`` and radial height ``h_f`` wound around the tube. Table 2 gives no flute pitch; the
drawing uses :data:`FLUTE_PITCH_M` = 5 cm (a right-handed single-start helix), which makes
the twist visible at every length without changing the model (the paper's models use the
plain tube's ``I``). The tube is cut into axial segments, each a separate piece (its tube
wall, the part of the flute whose centre line lies in the segment, and, in the last one, the
bit), so every segment can take its own colour. Every vertex carries its model coordinate
``z`` for :func:`deform`, which moves it laterally by ``u(z)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh
import trimesh.creation
from numpy.typing import ArrayLike, NDArray

from augerviz._types import FloatArray, IntArray
from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = [
    "FLUTE_PITCH_M",
    "AugerMesh",
    "MeshPiece",
    "TubeResolution",
    "auger_mesh",
    "deform",
    "world_z",
]


#: Flute pitch of the drawing (Table 2 gives none): one turn every 5 cm.
FLUTE_PITCH_M = 0.05
_BIT_LENGTH_M = 0.02


@dataclass(frozen=True)
class MeshPiece:
    """A triangle mesh: ``vertices`` ``(V, 3)`` float, ``faces`` ``(F, 3)`` vertex indices."""

    vertices: FloatArray
    faces: IntArray

    def to_trimesh(self) -> trimesh.Trimesh:
        """As a trimesh (coincident vertices merged, so closure can be checked)."""
        return trimesh.Trimesh(self.vertices, self.faces, process=True)

    def translated(self, offset: ArrayLike) -> MeshPiece:
        return MeshPiece(self.vertices + np.asarray(offset, float), self.faces)

    @staticmethod
    def from_trimesh(mesh: trimesh.Trimesh) -> MeshPiece:
        return MeshPiece(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))

    @staticmethod
    def merged(pieces: list[MeshPiece]) -> MeshPiece:
        """One piece of several (faces re-indexed)."""
        offsets = np.cumsum([0] + [p.vertices.shape[0] for p in pieces])
        return MeshPiece(
            np.concatenate([p.vertices for p in pieces]),
            np.concatenate([p.faces + o for p, o in zip(pieces, offsets, strict=False)]),
        )


@dataclass(frozen=True)
class TubeResolution:
    """How finely the tube is drawn. The defaults give ≈ 13k vertices for a 1 m auger."""

    segments: int = 24
    """Axial segments (separately coloured pieces)."""
    sides: int = 32
    """Vertices around the tube wall."""
    rings: int = 96
    """Axial rings of the tube wall over the whole length (at least 2 per segment)."""
    flute_steps_per_turn: int = 32
    """Cross-sections of the flute per turn (lowered on long augers, never below 12)."""
    max_flute_steps: int = 2000
    """Cap on the flute's cross-sections over the whole length."""

    def __post_init__(self) -> None:
        if self.segments < 1 or self.sides < 3 or self.rings < 2 or self.flute_steps_per_turn < 3:
            raise ValueError(f"tube resolution too coarse: {self}")


@dataclass(frozen=True)
class AugerMesh:
    """The segmented auger tube in the tube frame (local ``z`` = ``−z`` model).

    ``rest_vertices[offsets[i]:offsets[i + 1]]`` are segment ``i``'s vertices, with model
    coordinates ``z_of_vertex`` over the same range; ``segment_faces[i]`` index into that
    segment's own vertices.
    """

    length_m: float
    pitch_m: float
    rest_vertices: FloatArray
    z_of_vertex: FloatArray
    offsets: IntArray
    segment_faces: tuple[IntArray, ...]
    segment_bounds_m: FloatArray

    @property
    def n_segments(self) -> int:
        return len(self.segment_faces)

    @property
    def vertex_count(self) -> int:
        return int(self.rest_vertices.shape[0])

    @property
    def segment_centres_m(self) -> FloatArray:
        """Model coordinate of each segment's middle, m from the head."""
        b = self.segment_bounds_m
        return 0.5 * (b[:-1] + b[1:])

    def segment(self, i: int) -> MeshPiece:
        a, b = self.offsets[i], self.offsets[i + 1]
        return MeshPiece(self.rest_vertices[a:b], self.segment_faces[i])

    def segment_slice(self, i: int) -> slice:
        return slice(int(self.offsets[i]), int(self.offsets[i + 1]))


def world_z(z_m: ArrayLike, length_m: float, depth_m: float) -> FloatArray:
    """World height of model coordinate ``z`` (m from the head): ``(L − depth) − z``."""
    height_m: FloatArray = (length_m - depth_m) - np.asarray(z_m, dtype=float)
    return height_m


# --------------------------------------------------------------------------- the tube


def _tube_wall(
    r_outer: float, r_inner: float, heights: FloatArray, sides: int
) -> tuple[FloatArray, IntArray]:
    """Hollow cylinder between local heights ``heights`` (ascending), closed by two annular
    caps with their own vertices (crisp edges under smooth shading)."""
    theta = 2.0 * np.pi * np.arange(sides) / sides
    c, s = np.cos(theta), np.sin(theta)
    n_r = heights.size

    def ring(r: float, h: float) -> FloatArray:
        return np.stack([r * c, r * s, np.full(sides, h)], axis=1)

    outer = np.concatenate([ring(r_outer, h) for h in heights])
    inner = np.concatenate([ring(r_inner, h) for h in heights])
    ends = (heights[0], heights[-1])
    caps = np.concatenate([ring(r, h) for h in ends for r in (r_outer, r_inner)])
    vertices = np.concatenate([outer, inner, caps])
    j = np.arange(sides)
    jn = (j + 1) % sides
    faces = []
    inner0 = n_r * sides
    for k in range(n_r - 1):
        a, b = k * sides, (k + 1) * sides
        # Outer wall, normal outward: (a_j, a_j+1, b_j+1), (a_j, b_j+1, b_j).
        faces.append(np.stack([a + j, a + jn, b + jn], axis=1))
        faces.append(np.stack([a + j, b + jn, b + j], axis=1))
        ai, bi = inner0 + a, inner0 + b
        faces.append(np.stack([ai + j, bi + jn, ai + jn], axis=1))
        faces.append(np.stack([ai + j, bi + j, bi + jn], axis=1))
    cap0 = 2 * n_r * sides
    bo, bi_, to, ti = cap0, cap0 + sides, cap0 + 2 * sides, cap0 + 3 * sides
    # Top cap, normal +z: (i_j, o_j, o_j+1), (i_j, o_j+1, i_j+1); bottom reversed.
    faces.append(np.stack([ti + j, to + j, to + jn], axis=1))
    faces.append(np.stack([ti + j, to + jn, ti + jn], axis=1))
    faces.append(np.stack([bi_ + j, bo + jn, bo + j], axis=1))
    faces.append(np.stack([bi_ + j, bi_ + jn, bo + jn], axis=1))
    return vertices, np.concatenate(faces).astype(np.int64)


def _flute(
    r_in: float,
    r_out: float,
    thickness: float,
    theta: FloatArray,
    heights: FloatArray,
) -> tuple[FloatArray, IntArray]:
    """A closed helical bar: rectangular cross-section (radial ``r_in…r_out``, axial
    ``thickness``) swept through angles ``theta`` at centre heights ``heights``."""
    c, s = np.cos(theta), np.sin(theta)
    half = 0.5 * thickness
    corners = ((r_in, -half), (r_out, -half), (r_out, half), (r_in, half))  # CCW in (r, z)
    n = theta.size
    vertices = np.empty((n, 4, 3))
    for k, (r, dz) in enumerate(corners):
        vertices[:, k] = np.stack([r * c, r * s, heights + dz], axis=1)
    idx = np.arange(n * 4).reshape(n, 4)
    faces = []
    for k in range(4):
        kn = (k + 1) % 4
        a, b = idx[:-1, k], idx[:-1, kn]
        cc, d = idx[1:, kn], idx[1:, k]
        # Sweep along +θ: (A, C, B), (A, D, C) face outward.
        faces.append(np.stack([a, cc, b], axis=1))
        faces.append(np.stack([a, d, cc], axis=1))
    first, last = idx[0], idx[-1]
    faces.append(np.array([[first[0], first[1], first[2]], [first[0], first[2], first[3]]]))
    faces.append(np.array([[last[0], last[2], last[1]], [last[0], last[3], last[2]]]))
    return vertices.reshape(-1, 3), np.concatenate(faces).astype(np.int64)


def _bit(tube: AugerTube, length_m: float, sections: int) -> tuple[FloatArray, IntArray]:
    """A cone-shaped drill bit below the tube end (local heights ``−L`` to ``−L − 2 cm``)."""
    cone = trimesh.creation.cone(
        radius=0.5 * tube.bore_diameter_m, height=_BIT_LENGTH_M, sections=sections
    )
    v = np.asarray(cone.vertices, float).copy()
    v[:, 2] = -length_m - v[:, 2]  # apex down
    faces = np.asarray(cone.faces, np.int64)[:, ::-1]  # mirrored in z: keep normals outward
    return v, faces


def auger_mesh(
    length_m: float,
    tube: AugerTube = DEFAULT_TUBE,
    resolution: TubeResolution | None = None,
    pitch_m: float = FLUTE_PITCH_M,
) -> AugerMesh:
    """The auger tube of length ``length_m`` at true scale, in axial segments (tube frame)."""
    if not (math.isfinite(length_m) and length_m > 0):
        raise ValueError(f"length = {length_m}: must be > 0")
    if not pitch_m > 0:
        raise ValueError(f"pitch = {pitch_m}: must be > 0")
    res = resolution or TubeResolution()
    r_o, r_i = 0.5 * tube.outer_diameter_m, 0.5 * tube.inner_diameter_m
    r_flute_in = r_o - 0.25 * (r_o - r_i)  # sunk into the wall: no coplanar faces
    r_flute_out = r_o + tube.flange_height_m
    bf = tube.flange_length_m
    n = res.segments
    bounds = np.linspace(0.0, length_m, n + 1)
    turns = max((length_m - bf) / pitch_m, 0.0)
    steps_per_turn = res.flute_steps_per_turn
    if turns * steps_per_turn > res.max_flute_steps:
        steps_per_turn = max(12, int(res.max_flute_steps / max(turns, 1e-9)))
    # The flute's centre line runs from b_f/2 below the head to b_f/2 above the bit end.
    flute_z = (0.5 * bf, length_m - 0.5 * bf)

    vertices, zs, faces, offsets = [], [], [], [0]
    for i in range(n):
        za, zb = bounds[i], bounds[i + 1]
        k = max(2, math.ceil(res.rings * (zb - za) / length_m) + 1)
        heights = np.linspace(-zb, -za, k)  # ascending local heights
        v_wall, f_wall = _tube_wall(r_o, r_i, heights, res.sides)
        parts_v, parts_f = [v_wall], [f_wall]
        fa, fb = max(za, flute_z[0]), min(zb, flute_z[1])
        if fb > fa:
            # z increases downward, local height −z; a right-handed helix rises with θ.
            theta_a = 2.0 * np.pi * (length_m - fb) / pitch_m
            theta_b = 2.0 * np.pi * (length_m - fa) / pitch_m
            m = max(2, math.ceil((theta_b - theta_a) / (2.0 * np.pi) * steps_per_turn) + 1)
            theta = np.linspace(theta_a, theta_b, m)
            h = -length_m + pitch_m * theta / (2.0 * np.pi)
            v_fl, f_fl = _flute(r_flute_in, r_flute_out, bf, theta, h)
            parts_v.append(v_fl)
            parts_f.append(f_fl + v_wall.shape[0])
        if i == n - 1:
            v_bit, f_bit = _bit(tube, length_m, res.sides)
            parts_f.append(f_bit + sum(p.shape[0] for p in parts_v))
            parts_v.append(v_bit)
        v = np.concatenate(parts_v)
        vertices.append(v)
        zs.append(-v[:, 2])
        faces.append(np.concatenate(parts_f))
        offsets.append(offsets[-1] + v.shape[0])
    return AugerMesh(
        length_m=float(length_m),
        pitch_m=float(pitch_m),
        rest_vertices=np.concatenate(vertices),
        z_of_vertex=np.concatenate(zs),
        offsets=np.asarray(offsets, np.int64),
        segment_faces=tuple(faces),
        segment_bounds_m=bounds,
    )


def deform(
    rest_vertices: NDArray[np.floating],
    z_of_vertex: ArrayLike,
    displacement_m_of_z: Callable[[FloatArray], ArrayLike] | ArrayLike,
    *,
    angle_rad: float = 0.0,
) -> NDArray[np.floating]:
    """Tube vertices rotated by ``angle_rad`` about the tube axis, then moved laterally.

    ``displacement_m_of_z`` is either a function ``u(z)`` of the model coordinate (m from
    the head) or its values at the vertices; values ``(V,)`` move vertices along ``x``,
    ``(V, 2)`` along ``x`` and ``y`` (the paper's ``u₁``, ``u₂``). ``u = 0`` and angle 0
    return the rest vertices unchanged. The result has the dtype of ``rest_vertices``.
    """
    rest = np.asarray(rest_vertices)
    z = np.asarray(z_of_vertex, dtype=float)
    u = displacement_m_of_z(z) if callable(displacement_m_of_z) else displacement_m_of_z
    u = np.asarray(u, dtype=rest.dtype if rest.dtype.kind == "f" else float)
    if u.shape[0] != rest.shape[0] or u.ndim not in (1, 2) or (u.ndim == 2 and u.shape[1] != 2):
        raise ValueError(f"displacement of shape {u.shape} for {rest.shape[0]} vertices")
    out = rest.copy()
    if angle_rad:
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        x, y = rest[:, 0], rest[:, 1]
        out[:, 0] = c * x - s * y
        out[:, 1] = s * x + c * y
    if u.ndim == 1:
        out[:, 0] += u
    else:
        out[:, :2] += u
    return out


# --------------------------------------------------------------------------- the rig
