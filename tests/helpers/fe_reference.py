"""Independent finite-element reference for the beam models (tests only).

Hermite cubic Euler–Bernoulli elements with consistent mass, consistent Winkler foundation
stiffness and consistent geometric stiffness for the axial load; springs added at nodes
(an infinite spring removes the degree of freedom). Nothing here is shared with
``augerviz.models.beam``: it is written from the textbook element matrices.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg


@dataclass
class FEBeam:
    length_m: float
    ei_nm2: float
    mass_kg_per_m: float
    # Piecewise properties over [z0, z1): (z0, z1, foundation, mass_ratio, compression)
    zones: list[tuple[float, float, float, float, float]] = field(default_factory=list)
    # Point springs: (z, k_translational, k_rotational); inf = fixed
    springs: list[tuple[float, float, float]] = field(default_factory=list)

    def properties(self, z: float) -> tuple[float, float, float]:
        for z0, z1, k, mu, p in self.zones:
            if z0 <= z < z1:
                return k, mu, p
        return 0.0, 1.0, 0.0

    def frequencies_hz(self, n_elements: int = 200, n_modes: int = 3) -> np.ndarray:
        points = {0.0, self.length_m}
        points |= {z for z0, z1, *_ in self.zones for z in (z0, z1)}
        points |= {s[0] for s in self.springs}
        points = sorted(p for p in points if 0.0 <= p <= self.length_m)
        nodes = [points[0]]
        for a, b in itertools.pairwise(points):
            n = max(1, round(n_elements * (b - a) / self.length_m))
            nodes.extend(np.linspace(a, b, n + 1)[1:])
        nodes = np.array(nodes)
        ndof = 2 * nodes.size
        K = np.zeros((ndof, ndof))
        M = np.zeros((ndof, ndof))
        ei = self.ei_nm2
        for e in range(nodes.size - 1):
            h = nodes[e + 1] - nodes[e]
            k_f, mu, p = self.properties(0.5 * (nodes[e] + nodes[e + 1]))
            m = self.mass_kg_per_m * mu
            ke = (
                ei
                / h**3
                * np.array(
                    [
                        [12, 6 * h, -12, 6 * h],
                        [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                        [-12, -6 * h, 12, -6 * h],
                        [6 * h, 2 * h * h, -6 * h, 4 * h * h],
                    ]
                )
            )
            me = (
                h
                / 420.0
                * np.array(
                    [
                        [156, 22 * h, 54, -13 * h],
                        [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                        [54, 13 * h, 156, -22 * h],
                        [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
                    ]
                )
            )
            kg = (
                1.0
                / (30.0 * h)
                * np.array(
                    [
                        [36, 3 * h, -36, 3 * h],
                        [3 * h, 4 * h * h, -3 * h, -h * h],
                        [-36, -3 * h, 36, -3 * h],
                        [3 * h, -h * h, -3 * h, 4 * h * h],
                    ]
                )
            )
            dofs = slice(2 * e, 2 * e + 4)
            K[dofs, dofs] += ke + k_f * me - p * kg
            M[dofs, dofs] += m * me
        fixed = []
        for z, kt, kr in self.springs:
            i = int(np.argmin(np.abs(nodes - z)))
            for dof, k in ((2 * i, kt), (2 * i + 1, kr)):
                if np.isinf(k):
                    fixed.append(dof)
                else:
                    K[dof, dof] += k
        free = np.setdiff1d(np.arange(ndof), fixed)
        w2 = scipy.linalg.eigh(
            K[np.ix_(free, free)],
            M[np.ix_(free, free)],
            eigvals_only=True,
            subset_by_index=[0, n_modes - 1],
        )
        return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)


def fe_from_batch(batch, row: int = 0) -> FEBeam:  # type: ignore[no-untyped-def]
    """The FE model of one beam of an ``augerviz.models.beam.BeamBatch`` (segments → zones, head,
    joint and tip springs → point springs). Reads only the batch's physical fields."""
    length = float(batch.length_m[row])
    edges = np.concatenate([[0.0], np.cumsum(batch.segment_fraction[row])]) * length
    edges[-1] = length + 1e-12  # the last zone includes the tip node
    zones = [
        (
            float(edges[s]),
            float(edges[s + 1]),
            float(batch.segment_foundation_n_per_m2[row, s]),
            float(batch.segment_mass_ratio[row, s]),
            float(batch.segment_compression_n[row, s]),
        )
        for s in range(batch.n_segments)
        if edges[s + 1] > edges[s]
    ]
    springs = [
        (
            0.0,
            float(batch.head_translational_n_per_m[row]),
            float(batch.head_rotational_nm_per_rad[row]),
        ),
        (
            length,
            float(batch.tip_translational_n_per_m[row]),
            float(batch.tip_rotational_nm_per_rad[row]),
        ),
    ]
    for j in range(batch.n_segments - 1):
        k = float(batch.joint_translational_n_per_m[row, j])
        b = float(batch.joint_rotational_nm_per_rad[row, j])
        if k or b:
            springs.append((float(edges[j + 1]), k, b))
    return FEBeam(
        length,
        float(batch.flexural_rigidity_nm2[row]),
        float(batch.mass_per_length_kg_per_m[row]),
        zones=zones,
        springs=springs,
    )
