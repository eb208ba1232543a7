"""A synthetic polydisperse 2D packing of any size, built at NumPy speed.

Disks with radii uniform in [1.27, 2.54] mm (Table I) sit on a jittered
triangular lattice of spacing 2 * 2.0 mm; lattice neighbours that overlap are
in contact. Each contact pushes the disks apart with a normal force that
grows with depth (a gravity-like gradient) times a log-normal factor, plus a
tangential part under the Coulomb cap mu = 0.1; the bottom row rests on wall
-1. Not a mechanically equilibrated packing: a stand-in with realistic
contact counts and force heterogeneity for timing the analysis.
"""

from __future__ import annotations

import numpy as np

from analysis import Snapshot

R_MIN, R_MAX = 1.27e-3, 2.54e-3


def synthetic_packing(n_particles: int, seed: int = 0) -> Snapshot:
    """A 2D packing of about `n_particles` disks (exactly nx * ny), validated."""
    rng = np.random.default_rng(seed)
    nx = int(round(np.sqrt(n_particles * 2 / np.sqrt(3))))
    ny = int(np.ceil(n_particles / nx))
    spacing = 2.0 * 1.8e-3
    col, row = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    col, row = col.ravel()[:n_particles], row.ravel()[:n_particles]
    n = col.size
    x = (col + 0.5 * (row % 2)) * spacing
    y = row * spacing * np.sqrt(3) / 2
    positions = np.stack([x, y], axis=1) + rng.normal(scale=0.03 * spacing, size=(n, 2))
    radii = rng.uniform(R_MIN, R_MAX, size=n)
    index = np.full((ny, nx), -1, dtype=np.int64)
    index.ravel()[:n] = np.arange(n)
    pairs = []
    for d_row, d_col_even, d_col_odd in ((0, 1, 1), (1, -1, 0), (1, 0, 1)):
        for parity, d_col in ((0, d_col_even), (1, d_col_odd)):
            rows = np.arange(parity, ny - d_row, 2)
            src = index[rows][:, max(0, -d_col): nx - max(0, d_col)]
            dst = index[rows + d_row][:, max(0, d_col): nx - max(0, -d_col) if d_col < 0 else nx]
            dst = dst[:, : src.shape[1]]
            pairs.append(np.stack([src.ravel(), dst.ravel()], axis=1))
    pairs = np.concatenate(pairs)
    pairs = pairs[(pairs >= 0).all(axis=1)]
    branch = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    dist = np.linalg.norm(branch, axis=1)
    pairs, branch, dist = pairs[dist < radii[pairs].sum(axis=1)], branch[dist < radii[pairs].sum(axis=1)], dist[dist < radii[pairs].sum(axis=1)]
    unit = branch / dist[:, None]
    depth = (y.max() - positions[pairs, 1].mean(axis=1)) / (y.max() + spacing)
    normal = (0.2 + depth) * rng.lognormal(0.0, 0.8, size=dist.size)
    tangent = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    forces = -normal[:, None] * unit + (0.1 * normal * rng.uniform(-1, 1, dist.size))[:, None] * tangent
    bottom = np.flatnonzero(row == 0)
    wall_points = positions[bottom] - np.stack([np.zeros(bottom.size), radii[bottom]], axis=1)
    wall_forces = np.stack([np.zeros(bottom.size), 1.2 * rng.lognormal(0.0, 0.8, bottom.size)], axis=1)
    return Snapshot(
        ids=np.arange(1, n + 1), positions=positions, radii=radii, pairs=pairs, forces=forces,
        wall_particles=bottom, wall_ids=np.full(bottom.size, -1), wall_forces=wall_forces, wall_points=wall_points,
    ).validate()
