"""Read the current LAMMPS state into an `analysis.Snapshot`, gathered on rank 0.

Each rank reads its own atoms, its pair contacts (``compute pair/local``:
``fx fy`` is the normal force on the first atom, ``p1 p2`` the tangential
part, so their sum is the total) with the matching atom ids (``compute
property/local``), and its wall contacts from the walls' ``contacts`` arrays
(force on the particle and the contact point on the wall).

Reading atoms and wall contacts leaves the simulation untouched; reading
pair contacts does not: ``compute pair/local`` calls the granular pair
style's ``single()``, which rescales the tangential history of sliding
contacts. `workflow.lammps.probe` therefore reads pairs from a throw-away
probe instance.
"""

from __future__ import annotations

import numpy as np
from lammps import LMP_STYLE_ATOM, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

from analysis.io.columns import WALL_FIXES
from analysis.snapshot import Snapshot

from .commands import NAMES


def _local_array(lmp, compute: str, columns: int) -> np.ndarray:
    array = lmp.numpy.extract_compute(compute, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    if array is None:
        return np.zeros((0, columns))
    return np.array(array, dtype=np.float64).reshape(-1, columns)


def local_atoms(lmp) -> dict[str, np.ndarray]:
    """This rank's atoms: ids, positions, velocities, radii."""
    nlocal = lmp.extract_setting("nlocal")
    return {
        "ids": np.array(lmp.numpy.extract_atom("id")[:nlocal], dtype=np.int64),
        "positions": np.array(lmp.numpy.extract_atom("x")[:nlocal, :2]),
        "velocities": np.array(lmp.numpy.extract_atom("v")[:nlocal, :2]),
        "radii": np.array(lmp.numpy.extract_atom("radius")[:nlocal]),
    }


def local_pairs(lmp) -> dict[str, np.ndarray]:
    """This rank's pair contacts: atom ids and total force on the first."""
    forces = _local_array(lmp, NAMES.pair_force, 4)
    return {
        "pair_ids": _local_array(lmp, NAMES.pair_atoms, 2).astype(np.int64),
        "pair_forces": forces[:, 0:2] + forces[:, 2:4],
    }


def local_walls(lmp, walls: list[str]) -> dict[str, np.ndarray]:
    """This rank's wall contacts: atom ids, wall ids, forces on the disks, points on the walls."""
    nlocal = lmp.extract_setting("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal], dtype=np.int64)
    wall_ids, wall_atoms, wall_forces, wall_points = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [], []
    for wall in walls:
        contacts = lmp.numpy.extract_fix(wall, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)
        contacts = np.zeros((0, 8)) if contacts is None else np.asarray(contacts)[:nlocal]
        touching = contacts[:, 0] > 0
        wall_atoms.append(ids[touching])
        wall_ids.append(np.full(touching.sum(), WALL_FIXES[wall], dtype=np.int64))
        wall_forces.append(contacts[touching, 1:3])
        wall_points.append(contacts[touching, 4:6])
    return {
        "wall_atom_ids": np.concatenate(wall_atoms),
        "wall_ids": np.concatenate(wall_ids),
        "wall_forces": np.concatenate(wall_forces + [np.zeros((0, 2))]),
        "wall_points": np.concatenate(wall_points + [np.zeros((0, 2))]),
    }


def merge(parts: list[dict[str, np.ndarray]], box: np.ndarray, periodic: np.ndarray) -> Snapshot:
    """One `Snapshot` from the parts of all ranks: particles sorted by id.

    Each part is the union of `local_atoms`, `local_pairs` and `local_walls` of a rank.

    Pair contacts are deduplicated on their id pair (with ``newton off`` a
    pair straddling two ranks is listed by both); the contact point is the
    centre of the overlap on the line of centres, where LAMMPS applies the
    tangential force.
    """
    cat = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    order = np.argsort(cat["ids"], kind="stable")
    ids = cat["ids"][order]
    positions, radii, velocities = cat["positions"][order], cat["radii"][order], cat["velocities"][order]

    pair_ids, pair_forces = cat["pair_ids"].reshape(-1, 2), cat["pair_forces"].reshape(-1, 2)
    key = np.sort(pair_ids, axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    pair_ids, pair_forces = pair_ids[first], pair_forces[first]
    pairs = np.searchsorted(ids, pair_ids)

    lengths = box[:, 1] - box[:, 0]
    branch = positions[pairs[:, 0]] - positions[pairs[:, 1]]
    for axis in np.flatnonzero(periodic):
        branch[:, axis] -= lengths[axis] * np.round(branch[:, axis] / lengths[axis])
    distance = np.linalg.norm(branch, axis=1)
    normal = branch / distance[:, None]
    ri, rj = radii[pairs[:, 0]], radii[pairs[:, 1]]
    overlap = ri + rj - distance
    points = positions[pairs[:, 0]] - normal * (ri - 0.5 * overlap)[:, None]
    for axis in np.flatnonzero(periodic):
        points[:, axis] = box[axis, 0] + np.mod(points[:, axis] - box[axis, 0], lengths[axis])

    return Snapshot(
        ids=ids,
        positions=positions,
        radii=radii,
        pairs=pairs,
        forces=pair_forces,
        contact_points=points,
        wall_particles=np.searchsorted(ids, cat["wall_atom_ids"]),
        wall_ids=cat["wall_ids"],
        wall_forces=cat["wall_forces"],
        wall_points=cat["wall_points"],
        box=box,
        periodic=periodic,
        velocities=velocities,
    )


def box_of(lmp) -> tuple[np.ndarray, np.ndarray]:
    """The x-y box bounds, (2, 2), and which of x, y is periodic."""
    lo, hi, _, _, _, periodicity, _ = lmp.extract_box()
    return np.array([[lo[0], hi[0]], [lo[1], hi[1]]]), np.array(periodicity[:2], dtype=bool)
