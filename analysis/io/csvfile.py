"""The CSV interchange format: the route for in-house DEM codes.

``particles.csv``: a header and at least ``id,x,y,radius`` (``z`` too in 3D;
the dimension is 3 exactly when a ``z`` column is present); optionally
``fx,fy[,fz]``, the total force on the particle (N), and ``mass`` (kg), for
the force-balance check (`analysis.balance`); other columns are ignored. ``contacts.csv``: at least ``i,j,fx,fy`` (``fz`` in 3D), optionally
``cx,cy[,cz]``, the contact point. Each contact appears once; the force is
the one on ``i`` due to ``j`` (N), and ``j`` receives its opposite. A negative
``j`` is a wall: the force acts on ``i`` alone, and the contact point is then
required. The contact point of a particle-particle row may be left empty
(all its cells): it is then not given for that contact, as if the file had no
``cx,cy`` columns (the point on the line of centres, see
`analysis.stress.particle_stress`). Lengths in m, forces in N.

A contact row whose force is exactly zero and whose particles do not touch
is not a contact: dropped (``keep_zero_force`` keeps it). A pair more than
1% beyond touching is an error: a periodic box must be given (``box``,
``periodic``: the CSV has none of its own) for contacts across it to take
the minimum image.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..lib.renamed import renamed
from ..snapshot import Provenance, Snapshot, Where
from .checks import TOUCHING_SLACK, check_touching, untouched_pairs, untouched_walls, wrap_lengths
from .text.table import (
    file_lines,
    ids_to_indices,
    integer_column,
    line_of_row,
    read_columns,
    read_columns_with_empty,
    read_header,
)

AXES = ("x", "y", "z")


@renamed(particles_path="particles", contacts_path="contacts")
def read_csv(
    particles: str | Path, contacts: str | Path, box: np.ndarray | None = None,
    periodic: Sequence[bool] | None = None, keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> Snapshot:
    """Read a particle file and a contact file into a validated `Snapshot`.

    Parameters
    ----------
    particles, contacts : path
        The two CSV files (the format: `analysis.io.csvfile`); the old keywords
        ``particles_path``, ``contacts_path`` still work.
    box : (d, 2) array-like, m, optional
        Lower and upper bound per axis; needed for `periodic`.
    periodic : (d,) bools, optional
        Periodic axes: branch vectors and contact arms then take the minimum image.
    keep_zero_force : bool
        Keep contact rows whose force is exactly zero in every component
        (default: dropped, they are not contacts; the snapshot's
        ``provenance`` counts them).
    touching_tolerance : float
        How far beyond touching (relative to the sum of the radii) a pair may
        reach before it is refused: 0.01; a cohesive law (JKR) may need 0.1.

    Returns
    -------
    Snapshot
        Validated; 2D or 3D as the particle file's columns say, positions
        and radii in m, forces in N, ``provenance`` counting the dropped
        zero-force rows.

    Raises
    ------
    InputError
        Naming the file, the line and the problem (missing column, NaN or
        infinite value, duplicate id, unknown id, self-contact, wall contact
        without contact point, a contact point partly empty, radius <= 0,
        empty file, a box of another dimension, a pair whose centres are more
        than 1% beyond the sum of its radii apart).

    See Also
    --------
    write_csv : the inverse, exactly.
    analysis.find_force_chains : what to do with the snapshot.

    Examples
    --------
    Three disks of radius 1 mm in a row, pressed together with 10 N at each
    contact (the force on ``i`` due to ``j``: compression pushes ``i`` away
    from ``j``), the first resting on wall -1 (a negative ``j``, with its
    contact point):

    >>> from pathlib import Path
    >>> import forcechains
    >>> _ = Path("particles.csv").write_text('''id,x,y,radius
    ... 1,0.001,0.001,0.001
    ... 2,0.003,0.001,0.001
    ... 3,0.005,0.001,0.001
    ... ''')
    >>> _ = Path("contacts.csv").write_text('''i,j,fx,fy,cx,cy
    ... 1,2,-10.0,0.0,,
    ... 2,3,-10.0,0.0,,
    ... 1,-1,0.0,2.0,0.001,0.0
    ... ''')
    >>> snapshot = forcechains.read_csv("particles.csv", "contacts.csv")
    >>> snapshot.dimension, snapshot.n_particles, snapshot.pairs.tolist()
    (2, 3, [[0, 1], [1, 2]])
    >>> snapshot.wall_ids.tolist(), snapshot.wall_forces.tolist()
    ([-1], [[0.0, 2.0]])
    """
    particles_path, contacts_path = Path(particles), Path(contacts)
    header = read_header(particles_path)
    d = 3 if "z" in header else 2
    names = ["id", *AXES[:d], "radius"]
    table = read_columns(particles_path, header, names)
    if table.shape[0] == 0:
        raise InputError(f"{particles_path}: no particles (header only)")
    ids = integer_column(table[:, 0], "id", file_lines(particles_path))
    box, periodic = _box(box, periodic, d, particles_path)
    force_names = [f"f{a}" for a in AXES[:d]]
    total_forces = read_columns(particles_path, header, force_names) if set(force_names) <= set(header) else None
    masses = read_columns(particles_path, header, ["mass"])[:, 0] if "mass" in header else None

    header = read_header(contacts_path)
    names = ["i", "j", *(f"f{a}" for a in AXES[:d])]
    point_names = [f"c{a}" for a in AXES[:d]]
    has_points = any(name in header for name in point_names)
    if has_points:
        contacts, empty = read_columns_with_empty(contacts_path, header, names + point_names, point_names)
    else:
        contacts = read_columns(contacts_path, header, names)
    contact_lines = file_lines(contacts_path)
    first = ids_to_indices(ids, integer_column(contacts[:, 0], "i", contact_lines), contact_lines)
    second = integer_column(contacts[:, 1], "j", contact_lines)
    wall = second < 0
    force = contacts[:, 2 : 2 + d]
    pair_rows, wall_rows = np.flatnonzero(~wall), np.flatnonzero(wall)
    if wall_rows.size and not has_points:
        raise InputError(
            f"{contacts_path}, line {line_of_row(contacts_path, int(wall_rows[0]))}: wall contact "
            f"(j = {second[wall_rows[0]]}) needs a contact point: add columns {','.join(point_names)}"
        )
    point = contacts[:, 2 + d :] if has_points else None
    if has_points:
        _check_points(contacts_path, point, empty, second, point_names)
    positions, radii = table[:, 1 : 1 + d], table[:, 1 + d]
    partner = ids_to_indices(ids, second[pair_rows], file_lines(contacts_path, pair_rows))
    dropped = {"pairs": 0, "walls": 0}
    if not keep_zero_force:
        lengths = wrap_lengths(box, periodic, d)
        pairs = np.stack([first[pair_rows], partner], axis=1)
        drop = untouched_pairs(force[pair_rows], positions, radii, pairs, lengths)
        pair_rows, partner, dropped["pairs"] = pair_rows[~drop], partner[~drop], int(np.count_nonzero(drop))
        if wall_rows.size:
            drop = untouched_walls(force[wall_rows], point[wall_rows], positions, radii, first[wall_rows], lengths)
            wall_rows, dropped["walls"] = wall_rows[~drop], int(np.count_nonzero(drop))
    why = {"pairs": "particles that do not touch", "walls": "particles that do not touch their wall"}
    notes = tuple(f"{contacts_path}: {n:,} {kind[:-1]} rows with zero force dropped: {why[kind]}; "
                  "--keep-zero-force keeps them" for kind, n in dropped.items() if n)
    snapshot = Snapshot(
        ids=ids,
        positions=positions,
        radii=radii,
        pairs=np.stack([first[pair_rows], partner], axis=1),
        forces=force[pair_rows],
        contact_points=point[pair_rows] if has_points and not empty[pair_rows].all() else None,
        wall_particles=first[wall_rows],
        wall_ids=second[wall_rows],
        wall_forces=force[wall_rows],
        wall_points=point[wall_rows] if has_points else np.zeros((0, d)),
        box=box,
        periodic=periodic,
        total_forces=total_forces,
        masses=masses,
        provenance=Provenance(notes=notes, dropped_zero_force={kind: n for kind, n in dropped.items() if n}),
    )
    where = Where(
        particle=file_lines(particles_path),
        pair=file_lines(contacts_path, pair_rows),
        wall=file_lines(contacts_path, wall_rows),
    )
    snapshot.validate(where)
    check_touching(snapshot, where.pair, "a periodic box needs --box and --periodic (Python: box=, periodic=); "
                   "positions and radii in m", touching_tolerance)
    return snapshot


def _box(box: object, periodic: object, d: int, path: Path) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The box (d, 2) and periodic flags (d,) of a CSV reading, checked against the particles' dimension."""
    if box is None:
        if periodic is not None and np.any(periodic):
            raise InputError("periodic axes need a box: give --box X0,X1,Y0,Y1[,Z0,Z1] (Python: box=)")
        return None, None
    box = np.asarray(box, dtype=np.float64).reshape(-1, 2)
    if box.shape[0] != d:
        raise InputError(f"{path}: the particles are {d}D ({'with' if d == 3 else 'without'} a z column), "
                         f"but the box has {box.shape[0]} axes")
    flags = np.zeros(d, dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    if flags.shape != (d,):
        raise InputError(f"periodic flags must have {d} entries, one per axis, got {flags.tolist()}")
    return box, flags


def _check_points(path: Path, points: np.ndarray, empty: np.ndarray, second: np.ndarray, names: list[str]) -> None:
    """InputError at the first row whose contact point is partly empty, empty on a wall row, or NaN written out.

    Parameters
    ----------
    points : (rows, d) float64, m
        The contact point columns, NaN in empty cells.
    empty : (rows, d) bool
        The empty cells.
    second : (rows,) int64
        The ``j`` column (negative: a wall).
    """
    partly = empty.any(axis=1) & ~empty.all(axis=1)
    on_wall = empty.any(axis=1) & (second < 0)
    written_nan = np.isnan(points).any(axis=1) & ~empty.any(axis=1)
    bad = np.flatnonzero(partly | on_wall | written_nan)
    if not bad.size:
        return
    row = int(bad[0])
    place = f"{path}, line {line_of_row(path, row)}"
    if on_wall[row]:
        raise InputError(
            f"{place}: wall contact (j = {second[row]}) needs a contact point: its {','.join(names)} cells are empty"
        )
    if partly[row]:
        raise InputError(f"{place}: contact point partly empty: give all of {','.join(names)} or leave all empty")
    raise InputError(f"{place}: contact point is not finite: {points[row].tolist()}")


@renamed(particles_path="particles", contacts_path="contacts")
def write_csv(
    snapshot: Snapshot, particles: str | Path, contacts: str | Path,
    particle_columns: dict[str, np.ndarray] | None = None,
    contact_columns: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
) -> None:
    """Write `snapshot` as the CSV interchange that `read_csv` reads back exactly.

    ``particles.csv``: ``id,x,y[,z],radius`` and, where the snapshot has
    them, ``fx,fy[,fz]`` (total force, N) and ``mass`` (kg), then
    `particle_columns` (name -> (N,) values, which `read_csv` ignores).
    ``contacts.csv``: ``i,j,fx,fy[,fz]`` and ``cx,cy[,cz]`` where any contact
    has a point (walls always do; a pair without one has empty cells): the
    pair rows, then the wall rows (``j`` the negative wall id), then
    `contact_columns` (name -> (pair values (M,), wall values (K,))). Values
    with 17 significant digits (``%.17g``: every float64 exactly), SI units.
    Each file is written under a temporary name and renamed.

    Parameters
    ----------
    snapshot : Snapshot
    particles, contacts : str or Path
        The two files written.
    particle_columns : dict of str to (N,) array, optional
        Extra particle columns, after the standard ones.
    contact_columns : dict of str to ((M,) array, (K,) array), optional
        Extra contact columns: the pair rows' values and the wall rows'.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> from analysis.io.csvfile import read_csv, write_csv
    >>> from analysis.testing import random_packing
    >>> snapshot = random_packing(np.random.default_rng(0), 4, 4, touching=True)
    >>> write_csv(snapshot, "particles.csv", "contacts.csv")
    >>> again = read_csv("particles.csv", "contacts.csv")
    >>> bool(np.array_equal(again.forces, snapshot.forces))
    True
    """
    particle_columns, contact_columns = particle_columns or {}, contact_columns or {}
    d = snapshot.dimension
    axes = AXES[:d]
    columns = [snapshot.ids, snapshot.positions, snapshot.radii]
    names = ["id", *axes, "radius"]
    if snapshot.total_forces is not None:
        columns.append(snapshot.total_forces)
        names += [f"f{a}" for a in axes]
    if snapshot.masses is not None:
        columns.append(snapshot.masses)
        names.append("mass")
    columns += list(particle_columns.values())
    names += list(particle_columns)
    _write_table(Path(particles), names, columns)
    has_points = snapshot.contact_points is not None or snapshot.wall_particles.size > 0
    pair_points = snapshot.contact_points if snapshot.contact_points is not None else \
        np.full((snapshot.pairs.shape[0], d), np.nan)
    names = ["i", "j", *(f"f{a}" for a in axes), *(f"c{a}" for a in axes if has_points), *contact_columns]
    pairs = [snapshot.ids[snapshot.pairs], snapshot.forces, *([pair_points] if has_points else []),
             *(values[0] for values in contact_columns.values())]
    walls = [snapshot.ids[snapshot.wall_particles], snapshot.wall_ids, snapshot.wall_forces, snapshot.wall_points,
             *(values[1] for values in contact_columns.values())]
    _write_table(Path(contacts), names, pairs, walls)


def _write_table(path: Path, names: list[str], *blocks: list[np.ndarray]) -> None:
    """A CSV file: the header, then the rows of each block (its columns side by side; NaN as an empty cell)."""
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w") as stream:
        stream.write(",".join(names) + "\n")
        for columns in blocks:
            if not len(columns[0]):
                continue
            parts = [np.asarray(column).reshape(len(column), -1) for column in columns]
            integer = [part.dtype.kind in "iu" for part in parts for _ in range(part.shape[1])]
            for row in np.column_stack([part.astype(np.float64) for part in parts]):
                stream.write(",".join("" if np.isnan(v) else f"{v:.0f}" if whole else f"{v:.17g}"
                                      for v, whole in zip(row, integer)) + "\n")
    temporary.replace(path)
