"""The explorer's 3D scene for one browser session (``client.scene``).

Scene tree (world ``z`` up, ground surface at ``z = 0``, see :mod:`augerviz.explorer.mesh`)::

    /auger               frame at (0, 0, L − depth): the tube frame, moves with the depth
      /tube              frame turned by the spin angle about the tube axis
        /s00 … s23       tube segments: skinned meshes, one colour each (see
                         :mod:`augerviz.explorer.skinning`)
      /head              drill head housing and carriage
      /ldv               frame at the laser spot: three LDV heads and their beams
      /markers/jam       ring at the fault location L′ (jamming, binding)
      /markers/bit       ring at the bit (bit inclusion, hard material)
    /ground/soil, /ground/plug   cut-away ground with the bore hole
    /rig/mast            the platform's mast

The geometry goes to the browser when the auger length changes; the mode shape, as skin
weights, when it changes (by more than :data:`~augerviz.explorer.skinning.REWEIGHT_TOLERANCE`
of the amplitude) and a displaced frame needs it. A frame of the animation is one bone
translation per segment and the spin of ``/auger/tube``: a few hundred bytes, whatever the
tube's vertex count, drawn by the animation thread (:mod:`augerviz.explorer.animation`)
through viser's queue (:mod:`augerviz.explorer.poses`).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from augerviz.explorer.camera import camera_framing
from augerviz.explorer.colours import FAULT_COLOURS, NEUTRAL_GREY
from augerviz.explorer.mesh import AugerMesh, MeshPiece, TubeResolution, auger_mesh
from augerviz.explorer.poses import pose_mode_bones, set_pose
from augerviz.explorer.rig import (
    bit_marker,
    ground_pieces,
    head_piece,
    jam_marker,
    ldv_pieces,
    mast_piece,
)
from augerviz.explorer.skinning import (
    N_BONES,
    REWEIGHT_HOLD,
    REWEIGHT_INTERVAL_S,
    bone_translation,
    convex_weights,
    mode_weights,
    needs_reweight,
    spin_wxyz,
    weight_drift,
)
from augerviz.models.tube import DEFAULT_TUBE, AugerTube

__all__ = ["SceneLayout", "SessionScene", "camera_framing"]

_SOIL = (196, 164, 120)
_HEAD = (60, 90, 135)
_MAST = (95, 95, 100)
_LDV = (40, 40, 45)
_BEAM = (255, 30, 30)


@dataclass(frozen=True)
class SceneLayout:
    """Where things are: the few numbers the scene is built from (SI, m from the head)."""

    length_m: float
    depth_m: float
    sensor_position_m: float


class SessionScene:
    """Builds and updates one client's scene. Thread-safe: the animation thread calls
    :meth:`render_frame` while GUI callbacks change the geometry."""

    def __init__(
        self,
        scene: Any,
        atomic: Callable[[], AbstractContextManager[None]],
        layout: SceneLayout,
        resolution: TubeResolution | None = None,
        tube: AugerTube = DEFAULT_TUBE,
    ) -> None:
        self._scene = scene
        self._atomic = atomic
        self._tube = tube
        self._resolution = resolution or TubeResolution()
        self._lock = threading.RLock()
        self._layout = layout
        self._tube_handles: list[Any] = []
        self._retired: list[Any] = []
        self._weights: NDArray[np.float64] | None = None  # (V, 2) as sent
        self._pending: NDArray[np.float64] | None = None  # (V, 2) not sent yet
        self._reweighted_s = -math.inf
        self._built = False
        self._bone = np.zeros(3)
        self._offset = 0.0
        self._range = (0.0, 1.0)  # (lo, hi) of the convex weights in the browser
        self._angle = 0.0
        self._colours = np.zeros((0, 3), np.uint8)
        self._plug: Any = None
        self.frame_count = 0
        self.frame_cpu_s = 0.0
        self.geometry_sends = 0

        self._frame = scene.add_frame("/auger", show_axes=False)
        self._spin = scene.add_frame("/auger/tube", show_axes=False)
        self._head = self._add("/auger/head", head_piece(), _HEAD)
        self._ldv_frame = scene.add_frame("/auger/ldv", show_axes=False)
        boxes, beams = ldv_pieces(0.0, tube)
        for i, box in enumerate(boxes):
            self._add(f"/auger/ldv/head{i}", box, _LDV)
        scene.add_line_segments(
            "/auger/ldv/beams", beams, _BEAM, thickness=0.0015, thickness_units="world"
        )
        self._jam = self._add("/auger/markers/jam", jam_marker(tube), FAULT_COLOURS["jamming"])
        self._bit = self._add(
            "/auger/markers/bit", bit_marker(tube), FAULT_COLOURS["bit_inclusion"]
        )
        self._jam.visible = self._bit.visible = False
        self._build_length(layout)
        self._place(layout)

    # ------------------------------------------------------------------ building

    def _add(self, name: str, piece: MeshPiece, colour: tuple[int, int, int], **kw: Any) -> Any:
        return self._scene.add_mesh_simple(
            name,
            piece.vertices.astype(np.float32),
            piece.faces.astype(np.uint32),
            color=colour,
            **kw,
        )

    def _build_length(self, layout: SceneLayout) -> None:
        """Tube, mast and soil for the auger length (the slow path). The tube's segments are
        sent with the next mode shape (:meth:`set_mode_shape`), so that a length change sends
        its geometry once, weights included."""
        mesh = auger_mesh(layout.length_m, self._tube, self._resolution)
        with self._lock:
            # Removing a shown skinned mesh loses software WebGL's context (SwiftShader, as in
            # headless Chromium): hide the old segments; the new ones take their names (viser
            # replaces a node by name), and any name not taken is removed after the build.
            for h in self._tube_handles:
                h.visible = False
            self._retired, self._tube_handles = self._tube_handles, []
            if len(self._colours) != mesh.n_segments:
                self._colours = np.tile(np.asarray(NEUTRAL_GREY, np.uint8), (mesh.n_segments, 1))
            self._mesh: AugerMesh = mesh
            self._rest = mesh.rest_vertices.astype(np.float32)
            self._z = mesh.z_of_vertex
            self._slices = [mesh.segment_slice(i) for i in range(mesh.n_segments)]
            self._weights = self._pending = None
            self._built = False
        self._add("/rig/mast", mast_piece(layout.length_m), _MAST)
        soil = ground_pieces(layout.depth_m, layout.length_m, self._tube)["soil"]
        self._add("/ground/soil", soil, _SOIL, flat_shading=True)
        self._bit.position = (0.0, 0.0, -layout.length_m)

    def _build_tube(self, weights: NDArray[np.float64]) -> None:
        """Send the tube's segments as skinned meshes with ``weights`` (lock held)."""
        mesh, bind = self._mesh, np.zeros((N_BONES, 3))
        identity = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (N_BONES, 1))
        convex, lo, hi = convex_weights(weights[:, 1])
        self._tube_handles = [
            self._scene.add_mesh_skinned(
                f"/auger/tube/s{i:02d}",
                self._rest[sl],
                mesh.segment_faces[i].astype(np.uint32),
                bone_wxyzs=identity,
                bone_positions=bind,
                skin_weights=convex[sl],
                color=tuple(int(c) for c in self._colours[i]),
                cast_shadow=False,
                receive_shadow=False,
            )
            for i, sl in enumerate(self._slices)
        ]
        taken = {h.name for h in self._tube_handles}
        for h in self._retired:
            if h.name not in taken:
                h.remove()
        self._retired = []
        self._weights, self._built, self._range = weights, True, (lo, hi)
        self._bone, self._offset = np.zeros(3), math.nan
        self.geometry_sends += 1

    def _send_weights(self, weights: NDArray[np.float64]) -> None:
        """New skin weights for the built segments, in the order of the influences viser
        sent (its top four by weight at creation; the unused slots stay 0) (lock held)."""
        convex, lo, hi = convex_weights(weights[:, 1])
        for handle, sl in zip(self._tube_handles, self._slices, strict=True):
            indices = np.asarray(handle.skin_indices, np.int64)
            top = np.zeros(indices.shape, np.float32)
            top[:, :N_BONES] = np.take_along_axis(convex[sl], indices[:, :N_BONES], axis=1)
            handle.skin_weights = top
        self._weights, self._range, self._offset = weights, (lo, hi), math.nan
        self._bone = np.full(3, np.nan)  # the browser rebinds the skeleton: pose it again
        self.geometry_sends += 1

    def _place(self, layout: SceneLayout) -> None:
        """Depth and LDV spot (the fast path: positions and the small plug)."""
        self._frame.position = (0.0, 0.0, layout.length_m - layout.depth_m)
        self._ldv_frame.position = (0.0, 0.0, -layout.sensor_position_m)
        plug = ground_pieces(layout.depth_m, layout.length_m, self._tube).get("plug")
        if self._plug is not None:
            self._plug.remove()
            self._plug = None
        if plug is not None:  # the uncut soil below the bit
            self._plug = self._add("/ground/plug", plug, _SOIL, flat_shading=True)

    def set_layout(self, layout: SceneLayout) -> None:
        """Move / rebuild what changed."""
        with self._lock:
            old, self._layout = self._layout, layout
        if layout.length_m != old.length_m:
            self._build_length(layout)
        if layout != old:
            self._place(layout)

    # ------------------------------------------------------------------ state

    @property
    def mesh(self) -> AugerMesh:
        return self._mesh

    @property
    def segment_centres_m(self) -> NDArray[np.float64]:
        return self._mesh.segment_centres_m

    @property
    def segment_colours(self) -> NDArray[np.uint8]:
        """Current RGB of each tube segment, ``(N, 3)``."""
        with self._lock:
            return self._colours.copy()

    def set_segment_colours(self, colours: ArrayLike) -> None:
        c = np.asarray(colours, np.uint8)
        with self._lock:
            if c.shape != (self._mesh.n_segments, 3):
                raise ValueError(f"colours of shape {c.shape} for {self._mesh.n_segments} segments")
            for handle, rgb in zip(self._tube_handles, c, strict=False):
                handle.color = (int(rgb[0]), int(rgb[1]), int(rgb[2]))
            self._colours = c.copy()

    def set_markers(self, condition_name: str, location_m: float | None) -> None:
        """Show the ring of the imposed fault's location."""
        self._jam.visible = location_m is not None
        if location_m is not None:
            self._jam.position = (0.0, 0.0, -float(location_m))
            self._jam.color = FAULT_COLOURS[condition_name]
        self._bit.visible = condition_name in ("bit_inclusion", "hard_material")
        if self._bit.visible:
            self._bit.color = FAULT_COLOURS[condition_name]

    def set_mode_shape(self, z_m: ArrayLike, shape: ArrayLike) -> None:
        """The drawn mode: ``shape`` (max-normalised) sampled at ``z_m``, interpolated at
        every vertex's model coordinate, sent as the segments' skin weights: with the
        geometry after a length change, else alone with the next displaced frame when it
        moved by more than the tolerance (see :mod:`augerviz.explorer.skinning`)."""
        weights = mode_weights(self._z, z_m, shape)
        with self._lock:
            if not self._built:
                self._build_tube(weights)
            else:  # sent with the next displaced frame (render_frame)
                self._pending = weights if needs_reweight(self._weights, weights) else None

    @property
    def drawn_shape(self) -> NDArray[np.float64]:
        """The mode shape as the browser has it: the mode bone's weight at every vertex."""
        with self._lock:
            return np.zeros(self._z.size) if self._weights is None else self._weights[:, 1].copy()

    # ------------------------------------------------------------------ animation

    def _reweight_if_due(self) -> None:
        """Send the pending weights: at once when the shape drifted beyond the hold, else
        at most every ``REWEIGHT_INTERVAL_S`` (lock held)."""
        pending, sent = self._pending, self._weights
        assert pending is not None
        now = time.monotonic()
        due = now - self._reweighted_s >= REWEIGHT_INTERVAL_S
        if sent is None or due or weight_drift(sent, pending) > REWEIGHT_HOLD:
            self._send_weights(pending)
            self._pending, self._reweighted_s = None, now

    def render_frame(self, displacement_m: float, angle_rad: float) -> None:
        """One animation frame: the tube turned by ``angle_rad`` and moved by
        ``displacement_m × shape(z)``: the spin of ``/auger/tube`` and one bone translation
        per segment, each sent only when it changed."""
        t0 = time.thread_time()
        with self._lock:
            if not self._built:  # the first mode shape has not come yet
                return
            if self._pending is not None and displacement_m != 0.0:
                self._reweight_if_due()
            lo, hi = self._range
            bone = (hi - lo) * bone_translation(displacement_m, angle_rad)
            offset = lo * displacement_m
            with self._atomic():
                if angle_rad != self._angle:
                    set_pose(self._spin, "wxyz", spin_wxyz(angle_rad))
                    self._angle = angle_rad
                if offset != self._offset:  # the convex weights' base (see skinning)
                    set_pose(self._spin, "position", (offset, 0.0, 0.0))
                    self._offset = offset
                if not np.array_equal(bone, self._bone):
                    pose_mode_bones(self._tube_handles, bone)
                    self._bone = bone
        self.frame_cpu_s += time.thread_time() - t0
        self.frame_count += 1
