"""LIGGGHTS snapshot dumps -> `analysis.Snapshot` -> the run folder's NPZ.

`workflow.liggghts.commands` writes three dumps per depth (``atoms``,
``pairs``, ``walls``, full precision). Here they become one `Snapshot` in
the layout of the LAMMPS route (`analysis.runs.folder.write_snapshot`): particles
sorted by id; pair contacts with the total force on the first disk and the
contact point LIGGGHTS reports; wall contacts with ids -1 (bottom), -2
(sides), -3 (punch). A disk touches a primitive wall where its overlap r -
distance is positive, as in LIGGGHTS; the force is the wall fix's stored
per-atom force and the contact point the foot of the centre on the plane.
A disk on an edge or corner of the punch mesh may touch two of its
triangles: both contacts are kept.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.io.text.dump import first_frame
from analysis.snapshot import Snapshot

from ..scene import Scene
from .data import PAIR_COLUMNS, PRIMITIVE_WALLS, PUNCH_ID, WALL_COLUMNS, primitive_walls


def _local(columns: dict[str, np.ndarray], names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Local-dump columns ``c_x[1..n]`` by their LIGGGHTS meaning."""
    values = list(columns.values())
    if len(values) != len(names):
        raise InputError(f"expected {len(names)} local columns ({' '.join(names)}), got {len(values)}")
    return dict(zip(names, values))


def read_snapshot(scene: Scene, stem: Path) -> tuple[int, Snapshot]:
    """The snapshot of dumps ``<stem>.atoms.dump``, ``.pairs.dump`` and ``.walls.dump``.

    Returns
    -------
    timestep : int
    snapshot : Snapshot
        Validated.
    """
    atoms_header, atoms = first_frame(stem.with_name(stem.name + ".atoms.dump"))
    step, box, periodic = atoms_header.timestep, atoms_header.box, atoms_header.periodic
    order = np.argsort(atoms["id"], kind="stable")
    atoms = {name: values[order] for name, values in atoms.items()}
    ids = atoms["id"].astype(np.int64)
    positions = np.column_stack([atoms["x"], atoms["y"]])
    radii = atoms["radius"]

    pair_header, pair_columns = first_frame(stem.with_name(stem.name + ".pairs.dump"))
    pairs = _local(pair_columns, PAIR_COLUMNS)
    pair_ids = np.column_stack([pairs["id1"], pairs["id2"]]).astype(np.int64)
    _, first = np.unique(np.sort(pair_ids, axis=1), axis=0, return_index=True)  # newton off: once per rank
    first = np.sort(first)
    indices = np.searchsorted(ids, pair_ids[first])

    wall_particles, wall_ids, wall_forces, wall_points = [], [], [], []
    for name, position in primitive_walls(scene).items():
        style, wall_id = PRIMITIVE_WALLS[name]
        axis = 0 if style == "xplane" else 1
        touching = np.flatnonzero(radii - np.abs(positions[:, axis] - position) > 0)
        points = positions[touching].copy()
        points[:, axis] = position
        wall_particles.append(touching)
        wall_ids.append(np.full(touching.size, wall_id))
        wall_forces.append(np.column_stack([atoms[f"f_force_{name}[1]"], atoms[f"f_force_{name}[2]"]])[touching])
        wall_points.append(points)
    steps = {pair_header.timestep}
    walls_dump = stem.with_name(stem.name + ".walls.dump")
    if scene.punch is not None:
        wall_header, wall_columns = first_frame(walls_dump)
        steps.add(wall_header.timestep)
        punch = _local(wall_columns, WALL_COLUMNS)
        wall_particles.append(np.searchsorted(ids, punch["id1"].astype(np.int64)))
        wall_ids.append(np.full(punch["id1"].size, PUNCH_ID))
        wall_forces.append(np.column_stack([punch["fx"], punch["fy"]]))
        wall_points.append(np.column_stack([punch["cx"], punch["cy"]]))
    if steps != {step}:
        raise InputError(f"{stem}: the dumps are of different timesteps ({step} and {sorted(steps)})")

    snapshot = Snapshot(
        ids=ids,
        positions=positions,
        radii=radii,
        pairs=indices,
        forces=np.column_stack([pairs["fx"], pairs["fy"]])[first],
        contact_points=np.column_stack([pairs["cx"], pairs["cy"]])[first],
        wall_particles=np.concatenate([np.zeros(0, np.int64), *wall_particles]),
        wall_ids=np.concatenate([np.zeros(0, np.int64), *wall_ids]),
        wall_forces=np.concatenate([np.zeros((0, 2)), *wall_forces]),
        wall_points=np.concatenate([np.zeros((0, 2)), *wall_points]),
        box=box[:2],
        periodic=periodic[:2],
        velocities=np.column_stack([atoms["vx"], atoms["vy"]]),
    )
    return step, snapshot.validate()
