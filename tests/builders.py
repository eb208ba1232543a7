"""Small hand-made packings with known answers, shared by the analysis tests."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import minimum_spanning_tree

from analysis import Snapshot


def normal_contacts(positions, radii, pairs, magnitudes, ids=None, spectators=0, walls=None):
    """A snapshot whose contacts push along the line of centres (compression).

    Parameters
    ----------
    positions : (n, d) centres; radii : (n,); pairs : (M, 2) index pairs
    magnitudes : (M,) compressive normal force magnitudes, N
    ids : particle ids (default 1..)
    spectators : number of unloaded particles added far away, so that the
        loaded ones lie above the eq. (5) mean
    walls : optional list of (particle index, wall id, force vector, point)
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
    """`count` points from `start` by `step`."""
    return np.asarray(start, float) + np.arange(count)[:, None] * np.asarray(step, float)


def chain_pairs(indices):
    """Consecutive contacts along a list of particle indices."""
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
    |sigma3|, in cos and with the eq. (5) mean are everywhere.
    With `touching`, each radius is grown to half the distance to its
    farthest contact partner (at least), so that every contact touches, as
    the file readers require (`analysis.io.checks.check_touching`).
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


def write_csv_files(folder, snapshot):
    """The 2D particle-particle contacts of `snapshot` as the CSV interchange (``p.csv``, ``c.csv`` in `folder`).

    Values are written exactly (repr); walls and contact points are left out. Returns both paths.
    """
    particles, contacts = folder / "p.csv", folder / "c.csv"
    ids = snapshot.ids
    particles.write_text("id,x,y,radius\n" + "".join(f"{i},{x!r},{y!r},{r!r}\n" for i, (x, y), r in
                                                     zip(ids, snapshot.positions.tolist(), snapshot.radii.tolist())))
    rows = [f"{ids[a]},{ids[b]},{fx!r},{fy!r}\n" for (a, b), (fx, fy) in zip(snapshot.pairs, snapshot.forces.tolist())]
    contacts.write_text("i,j,fx,fy\n" + "".join(rows))
    return particles, contacts


def write_run_folder(folder, snapshots, scene_text: str, forces_csv: str | None = None):
    """A run folder of `forcechains simulate` without an engine: its scene, its snapshots, optionally forces.csv.

    Parameters
    ----------
    folder : Path
    snapshots : dict of depth (fraction of the bed height) -> Snapshot; step k, time k x 0.1 s in depth order
    scene_text : the ``scene.toml`` text
    forces_csv : the ``forces.csv`` text, if any
    """
    from analysis.run_folder import FORCES_FILE, SCENE_FILE, SNAPSHOT_DIR, snapshot_path, write_snapshot

    (folder / SNAPSHOT_DIR).mkdir(parents=True)
    (folder / SCENE_FILE).write_text(scene_text)
    for k, (depth, snapshot) in enumerate(sorted(snapshots.items())):
        write_snapshot(snapshot_path(folder, depth), snapshot, depth, step=k, time=0.1 * k)
    if forces_csv is not None:
        (folder / FORCES_FILE).write_text(forces_csv)
    return folder
