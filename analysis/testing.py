"""Packings for tests, examples and benchmarks (as freud's ``data`` module): small hand-made ones with known answers,
random jittered grids, and a synthetic packing of any size.

* `normal_contacts`, `line`, `chain_pairs`: a snapshot of given centres whose
  contacts push along the line of centres (known-answer cases);
* `random_packing`: a jittered grid (2D or 3D) with random compressive
  forces, walls, contact points, a spanning forest or an exact lattice;
* `synthetic_packing`: about N disks with Table I's radii, built at NumPy
  speed (the benchmarks' packing).

`synthetic_packing`: disks with radii uniform in [1.27, 2.54] mm (Table I) sit on a jittered
triangular lattice of spacing 2 * 2.0 mm; lattice neighbours that overlap are
in contact. Each contact pushes the disks apart with a normal force that
grows with depth (a gravity-like gradient) times a log-normal factor, plus a
tangential part under the Coulomb cap mu = 0.1; the bottom row rests on wall
-1. Not a mechanically equilibrated packing: a stand-in with realistic
contact counts and force heterogeneity for timing the analysis.

Every snapshot is validated; forces in N, lengths in m (`synthetic_packing`)
or in units of the grid (the others), compression as the paper's sign
convention has it: a contact force pushes its particle away from the other.
"""

from __future__ import annotations

import numpy as np

from .snapshot import Snapshot

__all__ = ["chain_pairs", "line", "normal_contacts", "random_packing", "synthetic_packing"]

def normal_contacts(positions, radii, pairs, magnitudes, ids=None, spectators=0, walls=None):
    """A snapshot whose contacts push along the line of centres (compression).

    Parameters
    ----------
    positions : (n, d) array-like
        Particle centres.
    radii : (n,) array-like
        Particle radii.
    pairs : (M, 2) array-like of int
        Contacts as index pairs into `positions`.
    magnitudes : (M,) array-like
        Compressive normal force magnitudes, N: the force on ``pairs[k, 0]``
        points away from ``pairs[k, 1]``.
    ids : (n + spectators,) array-like of int, optional
        Particle ids (default 1, 2, ...).
    spectators : int
        Unloaded particles added far away, so that the loaded ones lie above
        the eq. (5) mean.
    walls : list of (particle index, wall id, force vector, point), optional
        Wall contacts.

    Returns
    -------
    Snapshot
        Validated.

    Examples
    --------
    >>> import numpy as np
    >>> from analysis.testing import chain_pairs, line, normal_contacts
    >>> snapshot = normal_contacts(line([0, 0], [2, 0], 3), np.ones(3), chain_pairs(range(3)), [1.0, 1.0])
    >>> snapshot.forces[:, 0].tolist()
    [-1.0, -1.0]
    """
    positions = np.asarray(positions, dtype=float)
    radii = np.asarray(radii, dtype=float)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    d = positions.shape[1]
    if spectators:
        far = positions.max(axis=0) + 10.0 * radii.max()
        extra = far + 3.0 * radii.max() * np.arange(spectators)[:, None] * np.eye(d)[0]
        positions = np.vstack([positions, extra])
        radii = np.concatenate([radii, np.full(spectators, radii.min())])
    n = positions.shape[0]
    branch = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    forces = -np.asarray(magnitudes, dtype=float)[:, None] * unit  # on the first, away from the second
    walls = walls or []
    return Snapshot(
        ids=np.arange(1, n + 1) if ids is None else ids,
        positions=positions,
        radii=radii,
        pairs=pairs,
        forces=forces,
        wall_particles=[w[0] for w in walls],
        wall_ids=[w[1] for w in walls],
        wall_forces=np.array([w[2] for w in walls], dtype=float).reshape(-1, d),
        wall_points=np.array([w[3] for w in walls], dtype=float).reshape(-1, d),
    ).validate()


def line(start, step, count):
    """`count` points from `start` by `step`: a (count, d) float array.

    Parameters
    ----------
    start, step : (d,) array-like
    count : int

    Returns
    -------
    (count, d) float64
    """
    return np.asarray(start, float) + np.arange(count)[:, None] * np.asarray(step, float)


def chain_pairs(indices):
    """Consecutive contacts along a list of particle indices.

    Parameters
    ----------
    indices : sequence of int

    Returns
    -------
    list of [int, int]
        ``[[i0, i1], [i1, i2], ...]``.
    """
    return [[a, b] for a, b in zip(indices[:-1], indices[1:])]


def random_packing(rng: np.random.Generator, nx: int, ny: int, d: int = 2, walls: bool = True, points: bool = False,
                   tangential: float = 0.3, tree: bool = False,
                   lattice: bool = False, touching: bool = False) -> Snapshot:
    """A jittered-grid polydisperse packing with random compressive contact forces.

    Neighbours on the grid (axes and diagonals) are in contact; each contact
    carries a log-normal normal force and a random tangential part up to
    `tangential` times it. With `walls`, the bottom row touches wall -1.
    With `tree`, only a random spanning forest of the contacts is kept: the
    link graph then has no cycle, so no walk can meet itself and the chains
    do not depend on which side of a start particle is walked first.
    With `lattice`, an exact square lattice of unit disks with axis contacts
    and small integer normal forces: every product is exact, so ties in
    ``|sigma3|``, in cos and with the eq. (5) mean are everywhere.
    With `touching`, each radius is grown to half the distance to its
    farthest contact partner (at least), so that every contact touches, as
    the file readers require (`analysis.io.checks.check_touching`).

    Parameters
    ----------
    rng : numpy.random.Generator
        The jitter, radii and forces.
    nx, ny : int
        Grid columns and rows (``nx * ny`` particles; ``nx * ny * 2`` in 3D,
        two layers).
    d : {2, 3}
        Dimension.
    walls, points, tree, lattice, touching : bool
        As above; `points`: each pair contact gets an explicit contact point
        on the line of centres, splitting it in the ratio of the two radii.
    tangential : float
        Largest tangential force as a fraction of the normal force.

    Returns
    -------
    Snapshot
        Validated; lengths in units of the grid (spacing 2, radii 0.85 to 1,
        or larger with `touching`), forces in N.

    Examples
    --------
    >>> import numpy as np
    >>> from analysis.testing import random_packing
    >>> snapshot = random_packing(np.random.default_rng(0), 8, 8, touching=True)
    >>> snapshot.n_particles, snapshot.dimension
    (64, 2)
    """
    shape = (nx, ny) if d == 2 else (nx, ny, 2)
    grid = np.stack(np.meshgrid(*[np.arange(s) for s in shape], indexing="ij"), axis=-1).reshape(-1, d).astype(float)
    n = grid.shape[0]
    spacing = 2.0
    positions = grid * spacing + (0.0 if lattice else rng.uniform(-0.15, 0.15, size=(n, d)))
    radii = np.ones(n) if lattice else rng.uniform(0.85, 1.0, size=n)
    index = np.arange(n).reshape(shape)
    pairs = []
    offsets = [o for o in np.ndindex(*(3,) * d) if not lattice or sum(k != 1 for k in o) == 1]
    for offset in offsets:
        delta = np.array(offset) - 1
        if tuple(delta) <= (0,) * d:
            continue
        source = index[tuple(slice(max(0, -k), s - max(0, k)) for k, s in zip(delta, shape))]
        target = index[tuple(slice(max(0, k), s - max(0, -k)) for k, s in zip(delta, shape))]
        pairs.append(np.stack([source.ravel(), target.ravel()], axis=1))
    pairs = np.concatenate(pairs)
    keep = rng.random(pairs.shape[0]) < 0.8
    pairs = pairs[keep]
    if tree:
        from scipy.sparse import coo_matrix  # SciPy only for a spanning forest: analysis.testing stays light
        from scipy.sparse.csgraph import minimum_spanning_tree

        weights = coo_matrix((rng.random(pairs.shape[0]) + 0.1, (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        forest = minimum_spanning_tree(weights).tocoo()
        pairs = np.stack([forest.row, forest.col], axis=1).astype(np.int64)
    branch = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    if touching:
        reach = np.zeros(n)
        np.maximum.at(reach, pairs.ravel(), np.repeat(0.5 * np.linalg.norm(branch, axis=1), 2))
        radii = np.maximum(radii, reach)
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    normal = rng.integers(1, 4, size=pairs.shape[0]).astype(float) if lattice else rng.lognormal(0.0, 1.0, size=pairs.shape[0])
    tangential = 0.0 if lattice else tangential
    tangent = rng.normal(size=unit.shape)
    tangent -= np.einsum("md,md->m", tangent, unit)[:, None] * unit
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    forces = -normal[:, None] * unit + (tangential * normal * rng.uniform(-1, 1, size=normal.shape))[:, None] * tangent
    contact_points = None
    if points:
        share = radii[pairs[:, 0]] / (radii[pairs[:, 0]] + radii[pairs[:, 1]])
        contact_points = positions[pairs[:, 0]] + branch * share[:, None]
    wall_particles = np.flatnonzero(grid[:, 1] == 0) if walls else np.zeros(0, int)
    wall_points = positions[wall_particles].copy()
    wall_points[:, 1] -= radii[wall_particles]
    wall_forces = np.zeros((wall_particles.size, d))
    wall_forces[:, 1] = rng.integers(1, 4, size=wall_particles.size) if lattice else rng.lognormal(0.0, 1.0, size=wall_particles.size)
    ids = rng.permutation(np.arange(1, n + 1) * 3)
    return Snapshot(
        ids=ids, positions=positions, radii=radii, pairs=pairs, forces=forces, contact_points=contact_points,
        wall_particles=wall_particles, wall_ids=np.full(wall_particles.size, -1), wall_forces=wall_forces,
        wall_points=wall_points,
    ).validate()


R_MIN, R_MAX = 1.27e-3, 2.54e-3


def synthetic_packing(n_particles: int, seed: int = 0) -> Snapshot:
    """A 2D packing of `n_particles` disks with Table I's radii, validated (`analysis.testing`).

    Parameters
    ----------
    n_particles : int
        Number of disks, on a jittered triangular lattice of about square
        shape.
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed, the same packing.

    Returns
    -------
    Snapshot
        Radii uniform in [1.27, 2.54] mm, lengths in m, forces in N, the
        bottom row on wall -1.

    Examples
    --------
    >>> from analysis.testing import synthetic_packing
    >>> synthetic_packing(1000, seed=1).n_particles
    1000
    """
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
