"""The CSV interchange format: the route for in-house DEM codes.

``particles.csv``: a header and at least ``id,x,y,radius`` (``z`` too in 3D;
the dimension is 3 exactly when a ``z`` column is present); other columns are
ignored. ``contacts.csv``: at least ``i,j,fx,fy`` (``fz`` in 3D), optionally
``cx,cy[,cz]``, the contact point. Each contact appears once; the force is
the one on ``i`` due to ``j`` (N), and ``j`` receives its opposite. A negative
``j`` is a wall: the force acts on ``i`` alone, and the contact point is then
required. Lengths in m, forces in N.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..snapshot import Snapshot, Where
from .table import integer_ids, line_of_row, read_columns, read_header

AXES = ("x", "y", "z")


def read_csv(particles_path: str | Path, contacts_path: str | Path) -> Snapshot:
    """Read a particle file and a contact file into a validated `Snapshot`.

    Raises
    ------
    InputError
        Naming the file, the line and the problem (missing column, NaN or
        infinite value, duplicate id, unknown id, self-contact, wall contact
        without contact point, radius <= 0, empty file).
    """
    particles_path, contacts_path = Path(particles_path), Path(contacts_path)
    header = read_header(particles_path)
    d = 3 if "z" in header else 2
    names = ["id", *AXES[:d], "radius"]
    table = read_columns(particles_path, header, names)
    if table.shape[0] == 0:
        raise InputError(f"{particles_path}: no particles (header only)")
    ids = integer_ids(particles_path, table[:, 0], "id")

    header = read_header(contacts_path)
    names = ["i", "j", *(f"f{a}" for a in AXES[:d])]
    point_names = [f"c{a}" for a in AXES[:d]]
    has_points = any(name in header for name in point_names)
    if has_points:
        names += point_names
    contacts = read_columns(contacts_path, header, names)
    first = _indices(contacts_path, ids, integer_ids(contacts_path, contacts[:, 0], "i"), np.arange(contacts.shape[0]))
    second = integer_ids(contacts_path, contacts[:, 1], "j")
    wall = second < 0
    pair_rows, wall_rows = np.flatnonzero(~wall), np.flatnonzero(wall)
    if wall_rows.size and not has_points:
        raise InputError(
            f"{contacts_path}, line {line_of_row(contacts_path, int(wall_rows[0]))}: wall contact "
            f"(j = {second[wall_rows[0]]}) needs a contact point: add columns {','.join(point_names)}"
        )
    force = contacts[:, 2 : 2 + d]
    point = contacts[:, 2 + d :] if has_points else None
    snapshot = Snapshot(
        ids=ids,
        positions=table[:, 1 : 1 + d],
        radii=table[:, 1 + d],
        pairs=np.stack([first[pair_rows], _indices(contacts_path, ids, second[pair_rows], pair_rows)], axis=1),
        forces=force[pair_rows],
        contact_points=point[pair_rows] if has_points else None,
        wall_particles=first[wall_rows],
        wall_ids=second[wall_rows],
        wall_forces=force[wall_rows],
        wall_points=point[wall_rows] if has_points else np.zeros((0, d)),
    )
    where = Where(
        particle=lambda k: f"{particles_path}, line {line_of_row(particles_path, k)}",
        pair=lambda k: f"{contacts_path}, line {line_of_row(contacts_path, int(pair_rows[k]))}",
        wall=lambda k: f"{contacts_path}, line {line_of_row(contacts_path, int(wall_rows[k]))}",
    )
    return snapshot.validate(where)


def _indices(path: Path, ids: np.ndarray, wanted: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Indices into `ids` of the `wanted` ids; InputError at the first unknown one."""
    order = np.argsort(ids, kind="stable")
    position = np.searchsorted(ids[order], wanted).clip(max=ids.size - 1)
    unknown = np.flatnonzero(ids[order][position] != wanted)
    if unknown.size:
        k = unknown[0]
        raise InputError(f"{path}, line {line_of_row(path, int(rows[k]))}: particle id {wanted[k]} is not in the particle file")
    return order[position]
