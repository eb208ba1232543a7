"""LAMMPS text dumps: per-atom ``dump custom`` files and ``dump local`` contact files.

The frame layout and its parsing are `analysis.io.dump`; the column
mappings of contact files `analysis.io.columns`; the snapshot built from the
frames `analysis.io.assemble`. This module is the LAMMPS reader over them.

Particles (``ITEM: ATOMS``), any column order, other columns ignored:

* ``id``; ``radius`` (or ``diameter``), m;
* positions ``x y [z]``, or scaled ``xs ys [zs]``, unwrapped ``xu yu [zu]``
  or scaled unwrapped ``xsu ysu [zsu]`` (first style found in that order).
  Unwrapped positions are wrapped into the box on periodic axes. The data are
  3D exactly when the z column is present (a LAMMPS ``dimension 2`` run
  dumped with ``z`` is then a flat 3D set: use
  `analysis.projection.project_to_plane`);
* velocities ``vx vy [vz]``, m/s, where all are present.

Contacts (any dump with named columns, ``dump local`` typically): a column
mapping (`analysis.io.columns`) says which columns hold each field. Wall
contacts come from a second file and mapping. This project's own dumps
(``snapshots/depth-*.atoms.dump`` and ``.contacts.dump`` of a run folder)
need neither: without a mapping, a contact file with this project's header
is read with its mapping (`analysis.io.columns.PROJECT_CONTACT_COLUMNS`), and
without a wall file and wall mapping, the wall contacts are read from the
``fix wall/gran`` columns of the per-atom file (``f_bottom[1]`` ...,
`analysis.io.columns.project_wall_columns`), where it has them.

A ``periodic`` column is checked against the geometry: a contact is across
the boundary exactly when the separation of the two centres (as the
particle file gives them) exceeds half the box length on a periodic axis,
and any disagreement is an `InputError` naming the line, because then the
particle file, the contact file and the box do not describe one state.

Precision: LAMMPS writes dump values with ``%g`` (6 significant digits)
unless told otherwise. For ids in a ``dump local`` that is wrong beyond
999999 (``1.23457e+06``); the reader recognises such rounded ids and
refuses them. For positions it costs the overlaps (a 6-digit position in a
0.1 m box is good to 1e-7 m): write both dumps with ``dump_modify ID format
float %.16g``.

Each contact must appear once: ``dump local`` of a run with ``newton off``
on several processors lists a pair straddling two processors twice, which
`Snapshot.validate` refuses; run with ``newton on`` (the LAMMPS default).

Multi-frame files are read lazily, one frame at a time (`iter_lammps_frames`).
SI units throughout (LAMMPS ``units si``); other unit systems pass through
unconverted.
"""

from __future__ import annotations

from collections.abc import Collection, Generator
from pathlib import Path

from ..snapshot import Snapshot
from .assemble import ContactFiles, Frame, first_snapshot, iter_frames
from .columns import ColumnSpec, parse_columns

__all__ = ["Frame", "iter_lammps_frames", "parse_columns", "read_lammps"]


def iter_lammps_frames(
    particles: str | Path, contacts: str | Path | None = None, columns: ColumnSpec = None,
    walls: str | Path | None = None, wall_columns: ColumnSpec = None, timesteps: Collection[int] | None = None,
) -> Generator[Frame, None, None]:
    """Frames of a per-atom dump with their contacts, lazily, one validated `Snapshot` each.

    Parameters
    ----------
    particles : path
        Per-atom dump (``ITEM: ATOMS``), one or more frames.
    contacts : path, optional
        Particle-particle contacts (``dump local``), with the same
        timesteps frame for frame. None: no pair contacts.
    columns : mapping string, TOML path, dict or ColumnSource, optional
        Column mapping of `contacts` (`analysis.io.columns`); None: this
        project's mapping on a contact file of its header, else fields read
        from columns of their own names.
    walls : path, optional
        Wall contacts, with the same timesteps. None (and no `wall_columns`):
        the project's wall columns of `particles`, if it has them, else no
        wall contacts.
    wall_columns : as `columns`
        Column mapping of `walls` (needs ``wall`` and ``cx cy [cz]``).
    timesteps : collection of int, optional
        Only these timesteps; the other frames are skipped unread.

    Yields
    ------
    Frame
        ``(timestep, snapshot)``; the snapshot keeps ``box`` (d, 2) and
        ``periodic`` (d,) of the particle file.

    Raises
    ------
    InputError
        Naming the file, the line and the problem (see
        `analysis.io.dump.DumpFile.read`, `Snapshot.validate`), or frames of
        the files that do not match.
    """
    files = ContactFiles.mapped(contacts, columns, walls, wall_columns)
    yield from iter_frames(particles, files, timesteps)


def read_lammps(
    particles: str | Path, contacts: str | Path | None = None, columns: ColumnSpec = None,
    walls: str | Path | None = None, wall_columns: ColumnSpec = None, timestep: int | None = None,
) -> Snapshot:
    """One validated `Snapshot`: the first frame of the files, or the one at `timestep`.

    Parameters as `iter_lammps_frames`; later frames are not read.

    Raises
    ------
    InputError
        As `iter_lammps_frames`, or when no frame has `timestep`.
    """
    wanted = None if timestep is None else {timestep}
    frames = iter_lammps_frames(particles, contacts, columns, walls, wall_columns, wanted)
    return first_snapshot(frames, particles, timestep)
