"""LAMMPS text dumps: per-atom ``dump custom`` files and ``dump local`` contact files.

The frame layout and its parsing are `analysis.io.text.dump`; the column
mappings of contact files `analysis.io.columns`; the snapshot built from the
frames `analysis.io.assemble`. This module is the LAMMPS reader over them.

Particles (``ITEM: ATOMS``), any column order, other columns ignored:

* ``id``; ``radius`` (or ``diameter``), m;
* positions ``x y [z]``, or scaled ``xs ys [zs]``, unwrapped ``xu yu [zu]``
  or scaled unwrapped ``xsu ysu [zsu]`` (first style found in that order).
  Unwrapped positions are wrapped into the box on periodic axes. Without a
  z column the data are 2D; with one whose value is the same for every
  particle (a LAMMPS ``dimension 2`` run writes z = 0) they are a 2D run,
  read in the xy plane and said so (``plane="auto"``, the default); a
  ``plane`` reads a quasi-2D file in that plane, None keeps 3D;
* velocities ``vx vy [vz]``, m/s, total forces ``fx fy [fz]``, N (what
  LAMMPS applied: contacts, walls and body forces, for the force-balance
  check `analysis.balance`) and ``mass``, kg, where present.

Contacts (any dump with named columns, ``dump local`` typically): a column
mapping (`analysis.io.columns`) says which columns hold each field. Rows
whose force is exactly zero are dropped (``compute pair/local`` at its
default cutoff lists neighbours that do not touch), unless
``keep_zero_force``. Wall contacts come from any number of sources, each a
file and a mapping (`analysis.io.assemble.wall_sources`): several ``fix
wall/gran`` fixes in one per-atom dump (``walls=atoms.dump`` with one
mapping per fix), or files of their own. Every file's frame is the one with
the particle frame's timestep. This project's own dumps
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

from collections.abc import Collection
from pathlib import Path

from ..snapshot import Snapshot
from .assemble import AUTO, ContactFiles, Frame, FrameStream, first_snapshot, iter_frames
from .checks import TOUCHING_SLACK
from .columns import ColumnSpec, parse_columns

__all__ = ["Frame", "iter_lammps_frames", "parse_columns", "read_lammps"]

WallSpec = str | Path | list | tuple | None
"""Wall files as the readers take them: a path, several, or ``(path, mapping)`` pairs (`analysis.io.assemble.wall_sources`)."""


def iter_lammps_frames(
    particles: str | Path, contacts: str | Path | None = None, columns: ColumnSpec = None,
    walls: WallSpec = None, wall_columns: ColumnSpec | list | tuple = None, timesteps: Collection[int] | None = None,
    plane: str | None = AUTO, keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> FrameStream:
    """Frames of a per-atom dump with their contacts, lazily, one validated `Snapshot` each.

    Parameters
    ----------
    particles : path
        Per-atom dump (``ITEM: ATOMS``), one or more frames; frames with no
        atoms are skipped (the stream's ``notes`` say so).
    contacts : path, optional
        Particle-particle contacts (``dump local``); each particle frame
        takes its frame of the same timestep. None: no pair contacts.
    columns : mapping string, TOML path, dict or ColumnSource, optional
        Column mapping of `contacts` (`analysis.io.columns`); None: this
        project's mapping on a contact file of its header, else fields read
        from columns of their own names.
    walls : path, list of paths, or list of ``(path, mapping)`` pairs, optional
        Wall contact files (`analysis.io.assemble.wall_sources`). None with
        no `wall_columns`: the project's wall columns of `particles`, if it
        has them, else no wall contacts.
    wall_columns : mapping, or a list of mappings
        Column mappings of `walls` (each needs ``wall`` and ``cx cy [cz]``);
        the k-th reads the k-th file, one file serves every mapping, and
        without `walls` they read `particles` (``fix wall/gran ... contacts``
        columns of the per-atom dump).
    timesteps : collection of int, optional
        Only these timesteps, each of which every file must have.
    plane : {"auto", "xy", "xz", "yz", None}
        ``"auto"``: a flat z is a 2D run, read in xy; a plane: read in it; None: the file's dimension.
    keep_zero_force : bool
        Keep contact rows whose force is exactly zero and that do not touch.
    touching_tolerance : float
        How far beyond touching (relative to the sum of the radii) a pair may
        reach before it is refused: 0.01; a cohesive law (JKR) may need 0.1.

    Returns
    -------
    FrameStream
        Yields `Frame` ``(timestep, snapshot)``; the snapshot keeps ``box``
        (d, 2), ``periodic`` (d,) and its ``provenance``; the stream's
        ``notes`` say which frames were skipped.

    Raises
    ------
    InputError
        Naming the file, the line and the problem (see
        `analysis.io.text.dump.DumpFile.read`, `Snapshot.validate`,
        `analysis.io.assemble.iter_frames`).

    See Also
    --------
    read_lammps : one frame.

    Examples
    --------
    Two frames of two touching disks (1 mm radius) and their contact, in
    files whose columns carry the field names, so that no mapping is needed:

    >>> from pathlib import Path
    >>> import forcechains
    >>> header = '''ITEM: TIMESTEP
    ... {step}
    ... ITEM: NUMBER OF {what}
    ... {count}
    ... ITEM: BOX BOUNDS ff ff pp
    ... 0 0.004
    ... 0 0.002
    ... -0.0005 0.0005
    ... '''
    >>> atoms = '''ITEM: ATOMS id x y radius
    ... 1 0.001 0.001 0.001
    ... 2 0.003 0.001 0.001
    ... '''
    >>> pairs = '''ITEM: ENTRIES id1 id2 fx fy
    ... 1 2 {force} 0
    ... '''
    >>> _ = Path("atoms.dump").write_text("".join(
    ...     header.format(step=step, what="ATOMS", count=2) + atoms for step in (0, 100)))
    >>> _ = Path("pairs.dump").write_text("".join(
    ...     header.format(step=step, what="ENTRIES", count=1) + pairs.format(force=force)
    ...     for step, force in ((0, -1.0), (100, -2.5))))
    >>> for timestep, snapshot in forcechains.iter_lammps_frames("atoms.dump", "pairs.dump"):
    ...     print(timestep, snapshot.forces[0].tolist())
    0 [-1.0, 0.0]
    100 [-2.5, 0.0]
    """
    files = ContactFiles.mapped(contacts, columns, walls, wall_columns, keep_zero_force, touching_tolerance)
    return iter_frames(particles, files, timesteps, plane)


def read_lammps(
    particles: str | Path, contacts: str | Path | None = None, columns: ColumnSpec = None,
    walls: WallSpec = None, wall_columns: ColumnSpec | list | tuple = None, timestep: int | None = None,
    plane: str | None = AUTO, keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> Snapshot:
    """One validated `Snapshot`: the first frame of the particle file with atoms, or the one at `timestep`.

    Every other file's frame is the one with the particle frame's timestep;
    later frames are not read (`iter_lammps_frames` reads them all, lazily).

    Parameters
    ----------
    particles : str or Path
        Per-atom dump (``dump custom ... id x y [z] radius ...``, the columns:
        `analysis.io.lammps`), one or more frames; frames with no atoms are skipped.
    contacts : str or Path, optional
        Particle-particle contacts (``dump local``). None: no pair contacts.
    columns : mapping string, TOML path, dict or ColumnSource, optional
        Column mapping of `contacts` (`analysis.io.columns`), e.g.
        ``"id1=c_pl[1],id2=c_pl[2],fx=c_pf[1],fy=c_pf[2]"``; None: this
        project's mapping on a contact file of its header, else fields read
        from columns of their own names (``id1 id2 fx fy [fz] [cx cy [cz]]``).
    walls : path, list of paths, or list of ``(path, mapping)`` pairs, optional
        Wall contact files (`analysis.io.assemble.wall_sources`). None with
        no `wall_columns`: the project's wall columns of `particles`, if it
        has them, else no wall contacts.
    wall_columns : mapping, or a list of mappings, optional
        Column mappings of `walls` (each needs ``wall`` and ``cx cy [cz]``);
        without `walls` they read `particles` (the ``fix wall/gran ...
        contacts`` columns of the per-atom dump).
    timestep : int, optional
        Read the frame of this timestep in every file; None: the first
        frame of `particles` with atoms.
    plane : {"auto", "xy", "xz", "yz", None}
        ``"auto"`` (default): a z the same for every particle is a 2D run,
        read in xy; a plane: read in it; None: the file's own dimension.
    keep_zero_force : bool
        Keep contact rows whose force is exactly zero and that do not touch
        (default: dropped, they are neighbours within the cutoff, not
        contacts; ``provenance`` counts them).
    touching_tolerance : float
        How far beyond touching (relative to the sum of the radii) a pair may
        reach before it is refused: 0.01; a cohesive law (JKR) may need 0.1.

    Returns
    -------
    Snapshot
        Validated; positions (N, d) in m, forces (M, d) in N, ``box`` (d, 2)
        and ``periodic`` (d,) from the dump header, ``provenance`` saying
        which timestep was read and what was dropped or decided.

    Raises
    ------
    InputError
        As `iter_lammps_frames` (naming the file, the line and the problem),
        or when a file has no frame at `timestep` (naming it and the
        timesteps it has).

    See Also
    --------
    iter_lammps_frames : every frame, lazily.
    analysis.io.liggghts.read_liggghts : LIGGGHTS' ``pair/gran/local`` dumps.

    Examples
    --------
    Three disks of radius 1 mm in a row, pressed together with 10 N: a
    per-atom dump and a ``dump local`` of ``compute property/local patom1
    patom2`` (``c_p``) and ``compute pair/local fx fy`` (``c_f``), as a
    LAMMPS ``dimension 2`` run writes them (z = 0).

    >>> from pathlib import Path
    >>> import forcechains
    >>> _ = Path("atoms.dump").write_text('''ITEM: TIMESTEP
    ... 1000
    ... ITEM: NUMBER OF ATOMS
    ... 3
    ... ITEM: BOX BOUNDS ff ff pp
    ... 0 0.006
    ... 0 0.002
    ... -0.0005 0.0005
    ... ITEM: ATOMS id x y z radius
    ... 1 0.001 0.001 0 0.001
    ... 2 0.003 0.001 0 0.001
    ... 3 0.005 0.001 0 0.001
    ... ''')
    >>> _ = Path("pairs.dump").write_text('''ITEM: TIMESTEP
    ... 1000
    ... ITEM: NUMBER OF ENTRIES
    ... 2
    ... ITEM: BOX BOUNDS ff ff pp
    ... 0 0.006
    ... 0 0.002
    ... -0.0005 0.0005
    ... ITEM: ENTRIES c_p[1] c_p[2] c_f[1] c_f[2]
    ... 1 2 -10 0
    ... 2 3 -10 0
    ... ''')
    >>> snapshot = forcechains.read_lammps("atoms.dump", "pairs.dump",
    ...                                    columns="id1=c_p[1],id2=c_p[2],fx=c_f[1],fy=c_f[2]")
    >>> snapshot.dimension, snapshot.ids.tolist(), snapshot.pairs.tolist()
    (2, [1, 2, 3], [[0, 1], [1, 2]])
    >>> snapshot.provenance.timestep, snapshot.provenance.plane
    (1000, 'xy')
    """
    wanted = None if timestep is None else {timestep}
    frames = iter_lammps_frames(particles, contacts, columns, walls, wall_columns, wanted, plane, keep_zero_force,
                                touching_tolerance)
    return first_snapshot(frames, particles, timestep)
