"""Particles from an MDAnalysis `Universe` over a LAMMPS dump; contacts from our own reader.

Many users already hold an MDAnalysis ``Universe`` of their per-atom dump
(``format="LAMMPSDUMP"``). This adapter takes the particle side from it and
the contacts from ``dump local`` files through `analysis.io.lammps` (MDAnalysis
cannot read ``dump local``). It is a convenience, not the fast path: MDAnalysis
parses dumps line by line in Python, several times slower than
`analysis.io.lammps.read_lammps`, and needs a constant atom count: a dump
whose atom count changes between frames (a ``fix pour`` run) is refused
with one message that names the frames and `analysis.io.lammps`.

What MDAnalysis changes, and how it is undone
---------------------------------------------
* **Origin.** MDAnalysis subtracts the lower box bounds (``xlo ylo zlo``) from
  every position and keeps only the box lengths. The adapter reads the bounds
  of the same frame from the dump header and adds them back, so positions,
  ``box`` and the contact points of the contact files share one frame.
* **Precision.** MDAnalysis stores positions (and velocities) as float32 and
  subtracts the origin in float32: positions carry a relative error of about
  6e-8 of their magnitude (a few nm in a 0.1 m box), which shows in overlaps
  and branch vectors at that level. Radii and the contact data keep the
  file's float64 values. Use `read_lammps` where that matters.
* **Dimension.** MDAnalysis always has x, y, z; the snapshot is 3D, or 2D
  by the readers' plane rule (`analysis.io.assemble.in_plane`: a z the same
  for every particle is a 2D run, read in xy; ``plane`` reads a quasi-2D
  file in a plane). Periodic flags come from the dump header's boundary
  flags. A dump without a z column (this project's 2D dumps) is refused by
  MDAnalysis.

Contacts follow `analysis.io.lammps.read_lammps`: without a mapping, a
contact file of this project's header is read with its mapping, and without
a wall file and wall mapping, wall contacts come from the project's ``fix
wall/gran`` columns of the per-atom dump, where it has them (float64, read
by our reader).
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..snapshot import Snapshot
from .assemble import AUTO, ContactFiles, Frame, describe_steps, in_plane, with_contacts
from .checks import TOUCHING_SLACK
from .columns import ColumnSpec
from .text.dump import DumpFile
from .text.header import FrameHeader

SIZE_COLUMNS = ("radius", "diameter")


def universe_from_dump(path: str | Path) -> Any:
    """An MDAnalysis ``Universe`` of a LAMMPS per-atom dump, with its radius (or diameter) column.

    Parameters
    ----------
    path : str or Path
        A LAMMPS per-atom dump (``dump custom ... id x y z radius``) with
        the same atom count in every frame.

    Returns
    -------
    MDAnalysis.Universe
        Over the dump (``format="LAMMPSDUMP"``), with the ``radius`` or
        ``diameter`` column as an additional column.

    Raises
    ------
    ImportError
        When MDAnalysis is not installed.
    InputError
        When the dump has neither a ``radius`` nor a ``diameter`` column, or
        its atom count changes between frames (which MDAnalysis cannot read).
    """
    import MDAnalysis

    with DumpFile(path) as dump:
        headers = list(dump.headers())
    size = next((name for name in SIZE_COLUMNS if name in headers[0].columns), None)
    if size is None:
        raise InputError(f"{path}: no radius or diameter column (ITEM: ATOMS has: {' '.join(headers[0].columns)})")
    changed = next((h for h in headers if h.count != headers[0].count), None)
    if changed is not None:
        raise _changing_count(path, headers[0], changed)
    return MDAnalysis.Universe(str(path), format="LAMMPSDUMP", additional_columns=[size])


def _changing_count(path: str | Path, first: FrameHeader, other: FrameHeader) -> InputError:
    """The one message for a dump whose atom count changes, which MDAnalysis cannot read."""
    return InputError(
        f"{path}: the number of atoms changes between frames ({first.count} at timestep {first.timestep}, "
        f"{other.count} at timestep {other.timestep}), and MDAnalysis reads only trajectories of a constant atom "
        "count; read the file with --format lammps (analysis.io.lammps.read_lammps), which takes each frame as it is"
    )


def read_mdanalysis(
    universe: Any, contacts: str | Path | None = None, columns: ColumnSpec = None, walls: object = None,
    wall_columns: object = None, frame: int | None = None, timestep: int | None = None, plane: str | None = AUTO,
    keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> Snapshot:
    """A validated `Snapshot` of one frame of an MDAnalysis ``Universe`` and its contact files.

    Parameters
    ----------
    universe : MDAnalysis.Universe, str or Path
        A Universe over a LAMMPS per-atom dump (``format="LAMMPSDUMP"``,
        built with ``additional_columns=["radius"]`` or ``["diameter"]``), or
        the path of such a dump (see `universe_from_dump`).
    contacts, columns, walls, wall_columns
        Contact files and their column mappings, as in
        `analysis.io.lammps.iter_lammps_frames`; their frames with the
        Universe's current timestep are used.
    frame : int, optional
        Trajectory frame to move the Universe to; None: its current frame.
    timestep : int, optional
        Move the Universe to the frame of this timestep instead (an error
        naming the timesteps there are where it has none).
    plane, keep_zero_force, touching_tolerance
        As `analysis.io.lammps.iter_lammps_frames`.

    Returns
    -------
    Snapshot
        Positions in m with the box origin restored (float32 precision, see
        `analysis.io.mdanalysis`), ``box`` and ``periodic`` from the dump header;
        3D, or 2D by the plane rule.

    Raises
    ------
    InputError
        When the Universe is not over a LAMMPS dump or has no radius column,
        its atom count changes, or as `analysis.io.lammps.iter_lammps_frames`.
    ImportError
        When MDAnalysis is not installed (``pip install 'forcechains[mdanalysis]'``).

    See Also
    --------
    analysis.io.lammps.read_lammps : the same files without MDAnalysis, in full float64.

    Examples
    --------
    Three disks in a row (MDAnalysis wants a ``type`` column) and their
    contacts; the dump's path stands for its Universe (`universe_from_dump`):

    >>> from pathlib import Path
    >>> import forcechains
    >>> box = '''ITEM: BOX BOUNDS ff ff pp
    ... 0 0.006
    ... 0 0.002
    ... -0.0005 0.0005
    ... '''
    >>> _ = Path("atoms.dump").write_text('''ITEM: TIMESTEP
    ... 1000
    ... ITEM: NUMBER OF ATOMS
    ... 3
    ... ''' + box + '''ITEM: ATOMS id type x y z radius
    ... 1 1 0.001 0.001 0 0.001
    ... 2 1 0.003 0.001 0 0.001
    ... 3 1 0.005 0.001 0 0.001
    ... ''')
    >>> _ = Path("pairs.dump").write_text('''ITEM: TIMESTEP
    ... 1000
    ... ITEM: NUMBER OF ENTRIES
    ... 2
    ... ''' + box + '''ITEM: ENTRIES id1 id2 fx fy
    ... 1 2 -10 0
    ... 2 3 -10 0
    ... ''')
    >>> snapshot = forcechains.read_mdanalysis("atoms.dump", "pairs.dump")
    >>> snapshot.dimension, snapshot.pairs.tolist(), snapshot.provenance.timestep
    (2, [[0, 1], [1, 2]], 1000)
    """
    if isinstance(universe, (str, Path)):
        universe = universe_from_dump(universe)
    trajectory = universe.trajectory
    if timestep is not None:
        frame = _frame_of_step(trajectory, timestep)
    if frame is not None:
        try:
            trajectory[frame]  # indexing moves the Universe to that frame
        except ValueError as error:
            if "atoms" not in str(error):
                raise
            with DumpFile(trajectory.filename) as dump:
                headers = list(dump.headers())
            raise _changing_count(trajectory.filename, headers[0], headers[frame]) from None
    ts = trajectory.ts
    header = _frame_header(trajectory)
    size = next((name for name in SIZE_COLUMNS if name in ts.data), None)
    if size is None:
        raise InputError(
            f"{trajectory.filename}: the Universe has no radius: build it with "
            "additional_columns=['radius'] (or ['diameter'])"
        )
    ids = np.asarray(universe.atoms.ids, dtype=np.int64)
    fields = {
        "ids": ids,
        "positions": ts.positions.astype(np.float64) + header.box[:, 0],
        "radii": np.asarray(ts.data[size], dtype=np.float64) * (0.5 if size == "diameter" else 1.0),
        "velocities": ts.velocities.astype(np.float64) if ts.has_velocities else None,
        "total_forces": ts.forces.astype(np.float64) if ts.has_forces else None,
        "box": header.box,
        "periodic": header.periodic,
    }
    label = lambda k: f"{trajectory.filename}, frame {ts.frame}, atom id {ids[k]}"  # noqa: E731
    particles = in_plane(fields, label, header.timestep, header.flags, plane, Path(trajectory.filename))
    files = ContactFiles.mapped(contacts, columns, walls, wall_columns, keep_zero_force, touching_tolerance)
    return with_contacts(particles, Path(trajectory.filename), files)


def iter_mdanalysis_frames(
    universe: Any, contacts: str | Path | None = None, timesteps: Collection[int] | None = None, **readings: Any,
) -> Iterator[Frame]:
    """Every frame of a Universe (or of the dump at a path) as `Frame` ``(timestep, snapshot)``, in order.

    Parameters
    ----------
    universe : MDAnalysis.Universe, str or Path
    contacts : path, optional
        As `read_mdanalysis`.
    timesteps : collection of int, optional
        Only the frames of these timesteps (others are passed over unread).
    **readings
        `read_mdanalysis`'s other contact files, mappings, ``plane``, ``keep_zero_force`` and ``touching_tolerance``.

    Yields
    ------
    Frame
        ``(timestep, snapshot)``, the snapshot as `read_mdanalysis` gives it.

    Raises
    ------
    ImportError
        When MDAnalysis is not installed (a path given).
    InputError
        As `read_mdanalysis`, while iterating.
    """
    if isinstance(universe, (str, Path)):
        universe = universe_from_dump(universe)
    for frame in range(len(universe.trajectory)):
        if timesteps is not None and universe.trajectory[frame].data["step"] not in timesteps:
            continue
        snapshot = read_mdanalysis(universe, contacts, frame=frame, **readings)
        yield Frame(snapshot.provenance.timestep, snapshot)


def _frame_of_step(trajectory: Any, timestep: int) -> int:
    """The index of the trajectory's frame at `timestep`."""
    with DumpFile(trajectory.filename) as dump:
        steps = [header.timestep for header in dump.headers()]
    if timestep not in steps:
        raise InputError(f"{trajectory.filename}: no frame at timestep {timestep} (it has {describe_steps(steps)})")
    return steps.index(timestep)


def _frame_header(trajectory: Any) -> FrameHeader:
    """The header of the trajectory's current frame in its dump file (box bounds, flags, timestep)."""
    if getattr(trajectory, "format", None) != "LAMMPSDUMP":
        raise InputError(
            f"{getattr(trajectory, 'filename', trajectory)}: the Universe must read a LAMMPS dump "
            "(format='LAMMPSDUMP'); its box origin is needed and only the dump header has it"
        )
    with DumpFile(trajectory.filename) as dump:
        for index, header in enumerate(dump.headers()):
            if index == trajectory.ts.frame:
                break
    if header.timestep != trajectory.ts.data["step"]:
        step = trajectory.ts.data["step"]
        raise InputError(f"{trajectory.filename}: frame {trajectory.ts.frame} of the dump is not at timestep {step}")
    return header
