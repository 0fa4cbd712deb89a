"""Geometry of the explorer scene (augerviz.explorer.mesh) and the fault colour mapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from augerviz.errors import InputError
from augerviz.explorer.colours import (
    FAULT_COLOURS,
    NEUTRAL_GREY,
    fault_profile,
    imposed_probabilities,
    segment_colours,
)
from augerviz.explorer.mesh import (
    FLUTE_PITCH_M,
    MeshPiece,
    TubeResolution,
    auger_mesh,
    deform,
    world_z,
)
from augerviz.explorer.rig import (
    bit_marker,
    ground_pieces,
    head_piece,
    jam_marker,
    ldv_pieces,
    mast_piece,
)
from augerviz.models.faults import CONDITIONS
from augerviz.models.tube import DEFAULT_TUBE


@pytest.fixture(scope="module")
def auger():
    return auger_mesh(1.0)


def test_default_resolution_is_in_budget(auger) -> None:
    assert 10_000 <= auger.vertex_count <= 20_000
    assert auger.n_segments == TubeResolution().segments
    assert auger_mesh(4.0).vertex_count <= 21_000  # flute steps are capped on long augers


def test_segments_are_closed_solids(auger) -> None:
    for i in (0, auger.n_segments // 2, auger.n_segments - 1):
        mesh = auger.segment(i).to_trimesh()
        assert mesh.is_watertight
        assert mesh.is_winding_consistent
        assert mesh.volume > 0


def test_tube_volume_is_tube_wall_plus_flute(auger) -> None:
    t = DEFAULT_TUBE
    wall = math.pi / 4 * (t.outer_diameter_m**2 - t.inner_diameter_m**2)
    total = sum(auger.segment(i).to_trimesh().volume for i in range(auger.n_segments - 1))
    length = auger.segment_bounds_m[-2]
    # The flute adds b_f × h_f (plus the part sunk into the wall) along its helix.
    assert total > 0.97 * wall * length * (1 - 2 / auger.n_segments)  # polygon < circle
    r_mid = 0.5 * t.outer_diameter_m + 0.5 * t.flange_height_m
    helix = length / FLUTE_PITCH_M * math.hypot(2 * math.pi * r_mid, FLUTE_PITCH_M)
    flute = t.flange_length_m * t.flange_height_m * helix
    assert total == pytest.approx(wall * length + flute, rel=0.12)


def test_tube_dimensions_are_table_2(auger) -> None:
    t = DEFAULT_TUBE
    v, z = auger.rest_vertices, auger.z_of_vertex
    tube = (z > 0.01) & (z < 0.99)
    r = np.hypot(v[tube, 0], v[tube, 1])
    assert r.max() == pytest.approx(0.5 * t.outer_diameter_m + t.flange_height_m, rel=1e-9)
    assert r.min() == pytest.approx(0.5 * t.inner_diameter_m, rel=1e-9)
    # The wall itself: vertices exactly on the outer and the inner diameter.
    assert np.isclose(r, 0.5 * t.outer_diameter_m).sum() > 1000
    assert np.isclose(r, 0.5 * t.inner_diameter_m).sum() > 1000
    # From the head (z = 0) to the bit's tip.
    assert auger.z_of_vertex.min() == pytest.approx(0.0, abs=1e-12)
    assert z.max() == pytest.approx(1.0 + 0.02)  # the bit below the tube end
    np.testing.assert_allclose(v[:, 2], -z)  # tube frame: local height is −z


def test_flute_twists_at_the_documented_pitch(auger) -> None:
    t = DEFAULT_TUBE
    v, z = auger.rest_vertices, auger.z_of_vertex
    r = np.hypot(v[:, 0], v[:, 1])
    tip = np.isclose(r, 0.5 * t.outer_diameter_m + t.flange_height_m) & (z < 0.99)
    theta = np.unwrap(np.arctan2(v[tip, 1], v[tip, 0])[np.argsort(z[tip])])
    zt = np.sort(z[tip])
    # The flute tip corners lie on a helix: angle linear in z, one turn per pitch.
    slope = np.polyfit(zt, theta, 1)[0]
    assert abs(slope) == pytest.approx(2 * math.pi / FLUTE_PITCH_M, rel=0.02)
    # Axial thickness of the flange is b_f: tip corners come in pairs b_f apart.
    one_angle = np.abs(np.angle(np.exp(1j * (theta - theta[0])))) < 1e-6
    gaps = np.diff(np.sort(zt[one_angle]))
    assert np.min(gaps) == pytest.approx(t.flange_length_m, rel=1e-6)


def test_deform_moves_vertices_by_the_field_at_their_z(auger) -> None:
    rest, z = auger.rest_vertices, auger.z_of_vertex

    def u(zz: np.ndarray) -> np.ndarray:
        return 0.01 * np.sin(np.pi * zz)

    out = deform(rest, z, u)
    np.testing.assert_allclose(out[:, 0] - rest[:, 0], u(z), atol=1e-15)
    np.testing.assert_array_equal(out[:, 1:], rest[:, 1:])
    # Zero field: unchanged; values instead of a function; two lateral directions.
    np.testing.assert_array_equal(deform(rest, z, np.zeros_like), rest)
    np.testing.assert_array_equal(deform(rest, z, np.zeros(z.size)), rest)
    both = deform(rest, z, np.stack([u(z), -u(z)], axis=1))
    np.testing.assert_allclose(both[:, :2] - rest[:, :2], np.stack([u(z), -u(z)], 1), atol=1e-15)
    # Rotation about the axis keeps radii and heights.
    turned = deform(rest, z, np.zeros(z.size), angle_rad=0.7)
    np.testing.assert_allclose(np.hypot(*turned[:, :2].T), np.hypot(*rest[:, :2].T), atol=1e-12)
    np.testing.assert_array_equal(turned[:, 2], rest[:, 2])
    # float32 in, float32 out (the animation's fast path).
    assert deform(rest.astype(np.float32), z, u).dtype == np.float32
    with pytest.raises(ValueError):
        deform(rest, z, np.zeros(3))


def test_world_coordinates() -> None:
    # Head L − depth above the ground, surface at 0, bit depth below it.
    np.testing.assert_allclose(world_z([0.0, 0.7, 1.0], 1.0, 0.3), [0.7, 0.0, -0.3])


def test_ground_is_cut_away_with_the_bore() -> None:
    pieces = ground_pieces(0.3, 1.0)
    soil, plug = pieces["soil"].to_trimesh(), pieces["plug"].to_trimesh()
    assert soil.is_watertight and plug.is_watertight
    assert soil.volume > 0 and plug.volume > 0
    lo, hi = soil.bounds
    assert hi[2] == pytest.approx(0.0) and lo[2] == pytest.approx(-1.2)
    # Three quarters of the block minus three quarters of the bore.
    r_b = 0.5 * DEFAULT_TUBE.bore_diameter_m
    block = 0.75 * (hi[0] - lo[0]) * (hi[1] - lo[1]) * 1.2
    assert soil.volume == pytest.approx(block - 0.75 * math.pi * r_b**2 * 1.2, rel=2e-3)
    # The bore is open down to the bit: the plug starts at −depth.
    assert plug.bounds[1][2] == pytest.approx(-0.3)
    assert plug.volume == pytest.approx(0.75 * math.pi * r_b**2 * 0.9, rel=3e-3)
    # Nothing of the ground in the cut-away quadrant x < 0, y < 0.
    v = pieces["soil"].vertices
    assert not np.any((v[:, 0] < -1e-9) & (v[:, 1] < -1e-9))
    assert "plug" not in ground_pieces(1.2, 1.0)


def test_rig_pieces_are_closed() -> None:
    for piece in (mast_piece(1.0), head_piece(), jam_marker(), bit_marker()):
        mesh = piece.to_trimesh()
        assert mesh.is_watertight
        assert mesh.volume > 0
    assert mast_piece(2.0).vertices[:, 2].max() > 2.0 + 0.14  # above the highest head


def test_ldv_beams_end_on_the_tube_at_the_sensor_position() -> None:
    boxes, beams = ldv_pieces(0.2)
    assert len(boxes) == 3 and beams.shape == (3, 2, 3)
    np.testing.assert_allclose(beams[:, :, 2], -0.2)
    r_end = np.hypot(beams[:, 1, 0], beams[:, 1, 1])
    np.testing.assert_allclose(r_end, 0.5 * DEFAULT_TUBE.outer_diameter_m)
    for box in boxes:
        assert box.to_trimesh().is_watertight
        centre = box.vertices.mean(axis=0)
        assert centre[2] == pytest.approx(-0.2)


def test_merged_pieces_reindex_faces() -> None:
    a = MeshPiece(np.zeros((3, 3)), np.array([[0, 1, 2]]))
    b = MeshPiece(np.ones((3, 3)), np.array([[0, 2, 1]]))
    m = MeshPiece.merged([a, b])
    assert m.faces.tolist() == [[0, 1, 2], [3, 5, 4]]


# --------------------------------------------------------------------------- colours


def test_nominal_is_neutral_grey() -> None:
    z = np.linspace(0.0, 1.0, 24)
    for probs in ({"nominal": 1.0}, {}, {"jamming": 0.0}):
        colours = segment_colours(z, probs, length_m=1.0, depth_m=0.3)
        assert (colours == np.asarray(NEUTRAL_GREY)).all()


@pytest.mark.parametrize(
    ("name", "hot", "cold"),
    [
        ("jamming", 0.8, 0.1),
        ("binding", 0.8, 0.3),
        ("bit_inclusion", 1.0, 0.5),
        ("hard_material", 1.0, 0.5),
        ("choking", 0.9, 0.3),
    ],
)
def test_faults_colour_where_they_act(name: str, hot: float, cold: float) -> None:
    z = np.array([hot, cold])
    c = segment_colours(z, {name: 1.0}, length_m=1.0, depth_m=0.4, location_m=0.8).astype(int)
    target = np.asarray(FAULT_COLOURS[name])
    grey = np.asarray(NEUTRAL_GREY)
    assert np.abs(c[0] - target).sum() <= 6  # full colour where it acts
    assert np.abs(c[1] - grey).sum() <= 6  # grey away from it


def test_corkscrewing_runs_along_the_whole_flute() -> None:
    z = np.linspace(0.0, 1.0, 11)
    p = fault_profile("corkscrewing", z, length_m=1.0, depth_m=0.5)
    assert p.min() > 0.3 and p[-1] == pytest.approx(1.0)


def test_colour_strength_follows_probability() -> None:
    z = np.array([0.8])
    grey = np.asarray(NEUTRAL_GREY, float)
    dist = [
        np.abs(
            segment_colours(z, {"jamming": p}, length_m=1.0, depth_m=0.4, location_m=0.8) - grey
        ).sum()
        for p in (0.0, 0.3, 0.6, 1.0)
    ]
    assert dist == sorted(dist) and dist[0] == 0


def test_colour_input_is_validated() -> None:
    with pytest.raises(InputError):
        segment_colours([0.5], {"wobble": 0.5}, length_m=1.0, depth_m=0.3)
    with pytest.raises(InputError):
        segment_colours([0.5], {"jamming": 1.5}, length_m=1.0, depth_m=0.3)
    assert set(imposed_probabilities("choking", 0.4)) == {"choking", "nominal"}
    assert imposed_probabilities("nominal", 0.9) == {"nominal": 1.0}
    assert set(FAULT_COLOURS) == set(CONDITIONS)
