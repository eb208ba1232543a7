"""LIGGGHTS contact dumps: ``compute pair/gran/local`` and ``compute wall/gran/local``.

LIGGGHTS writes these computes through ``dump local`` with columns named
after the compute (``c_3[1] c_3[2] ...``), so the meaning of a column is
given by its position alone. LIGGGHTS 3.8 (``src/compute_pair_gran_local.cpp``)
writes the requested keywords in a fixed order, whatever order they were
asked in, with these sizes:

==================  ====  ================================  ==============================
keyword             size  pair columns                      wall columns
==================  ====  ================================  ==============================
pos                 6     p1x p1y p1z p2x p2y p2z           cx cy cz px py pz (contact point, particle)
vel                 6     v1x v1y v1z v2x v2y v2z           wvx wvy wvz vx vy vz
id                  3     id1 id2 periodic                  mesh tri id1 (mesh id, triangle, particle)
force               3     fx fy fz                          fx fy fz
force_normal        3     fnx fny fnz                       fnx fny fnz
force_tangential    3     ftx fty ftz                       ftx fty ftz
torque              3     tx ty tz                          tx ty tz
torque_normal       3     tnx tny tnz                       tnx tny tnz
torque_tangential   3     ttx tty ttz                       ttx tty ttz
history             n     h1 ... hn (n: the pair style's)   h1 ... hn
contactArea         1     area                              area
delta               1     overlap                           overlap
contactPoint        3     cx cy cz                          (not written for walls)
ms_id               2     ms1 ms2                           ms1 ms2
heatFlux            1     heat (always the last column)     heat
==================  ====  ================================  ==============================

The LIGGGHTS documentation lists ``heatFlux`` before ``contactPoint``, but
the source writes the heat flux into the last column; this module follows
the source. With no keyword at all LIGGGHTS writes its default set, ``pos
vel id force torque history contactArea`` (`LIGGGHTS_DEFAULT`).

The force (``force``, or ``force_normal`` plus ``force_tangential``) is the
one on particle ``id1`` due to ``id2`` (pairs) or due to the wall (walls).
The pair ``periodic`` flag (1: the pair touches across a periodic boundary)
is checked against the minimum image of the particle positions: a mismatch
is an `InputError` (see `analysis.io.checks.check_touching`). The
particle positions and radii come from the per-atom dump beside the contact
dumps (LIGGGHTS per-atom dumps are LAMMPS dumps); the ``pos`` columns are
not used for the geometry. Wall contacts need ``id``, ``force`` and ``pos``
(the contact point); mesh ``m`` (0-based, the order of the meshes in ``fix
wall/gran``) becomes wall id ``-(m + 1)``, or ``first_wall_id - m``.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..lib.renamed import renamed
from ..snapshot import Snapshot
from .assemble import AUTO, ContactFiles, FrameStream, WallSource, first_snapshot, iter_frames
from .checks import TOUCHING_SLACK
from .columns import Source
from .text.header import AXES, FrameHeader

ORDER: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("pos", ("p1x", "p1y", "p1z", "p2x", "p2y", "p2z"), ("cx", "cy", "cz", "px", "py", "pz")),
    ("vel", ("v1x", "v1y", "v1z", "v2x", "v2y", "v2z"), ("wvx", "wvy", "wvz", "vx", "vy", "vz")),
    ("id", ("id1", "id2", "periodic"), ("mesh", "tri", "id1")),
    *((key, names, names) for key, names in (
        ("force", ("fx", "fy", "fz")),
        ("force_normal", ("fnx", "fny", "fnz")),
        ("force_tangential", ("ftx", "fty", "ftz")),
        ("torque", ("tx", "ty", "tz")),
        ("torque_normal", ("tnx", "tny", "tnz")),
        ("torque_tangential", ("ttx", "tty", "ttz")),
    )),
    ("history", (), ()),
    ("contactArea", ("area",), ("area",)),
    ("delta", ("overlap",), ("overlap",)),
    ("contactPoint", ("cx", "cy", "cz"), ("cpx", "cpy", "cpz")),
    ("ms_id", ("ms1", "ms2"), ("ms1", "ms2")),
    ("heatFlux", ("heat",), ("heat",)),
)
"""(keyword, pair column names, wall column names) in the order LIGGGHTS 3.8 writes them."""
KEYWORDS = tuple(key for key, _, _ in ORDER)
DEFAULT_KEYWORDS = ("id", "pos", "delta", "force")
LIGGGHTS_DEFAULT = ("pos", "vel", "id", "force", "torque", "history", "contactArea")


def liggghts_columns(
    keywords: Sequence[str] = DEFAULT_KEYWORDS, history: int = 0, wall: bool = False
) -> tuple[str, ...]:
    """Names of the columns LIGGGHTS writes for `keywords`, in file order.

    Parameters
    ----------
    keywords : sequence of str
        The keywords of ``compute pair/gran/local`` (or ``wall/gran/local``),
        any order; empty: LIGGGHTS' default set.
    history : int
        Number of history values of the pair (or wall) style, for ``history``.
    wall : bool
        Names of ``compute wall/gran/local`` instead of ``pair/gran/local``.

    Raises
    ------
    InputError
        For an unknown keyword, or ``history`` without a positive size.
    """
    chosen = set(keywords or LIGGGHTS_DEFAULT)
    unknown = sorted(chosen - set(KEYWORDS))
    if unknown:
        raise InputError(f"unknown LIGGGHTS keyword(s) {', '.join(unknown)} (known: {' '.join(KEYWORDS)})")
    if "history" in chosen and history <= 0:
        raise InputError("keyword 'history' needs the number of history values of the pair style (history=N)")
    names: list[str] = []
    for key, pair_names, wall_names in ORDER:
        if key == "history" and key in chosen:
            names += [f"h{k + 1}" for k in range(history)]
        elif key in chosen:
            names += wall_names if wall else pair_names
    return tuple(names)


@dataclass(frozen=True)
class LiggghtsLayout:
    """Column mapping of a LIGGGHTS local dump, from its keywords (a `ColumnSource`).

    Attributes
    ----------
    keywords : tuple of str
    history : int
        History values per contact (``history`` keyword).
    wall : bool
        A ``wall/gran/local`` dump.
    first_wall_id : int
        Wall id of mesh 0; mesh m gets ``first_wall_id - m``.
    """

    keywords: tuple[str, ...] = DEFAULT_KEYWORDS
    history: int = 0
    wall: bool = False
    first_wall_id: int = -1

    def resolve(self, header: FrameHeader) -> dict[str, Source]:
        """Where each contact field is, by position in the ``ITEM: ENTRIES`` line of `header`.

        Raises
        ------
        InputError
            When the file has another number of columns than the keywords give.
        """
        names = liggghts_columns(self.keywords, self.history, self.wall)
        self._check(header, names)
        column = dict(zip(names, header.columns))
        direct = ("id1", "id2", "periodic", "cx", "cy", "cz")
        sources = {name: Source((column[name],)) for name in direct if name in column}
        for axis in AXES:
            parts = [f"f{axis}"] if f"f{axis}" in column else [f"fn{axis}", f"ft{axis}"]
            if all(part in column for part in parts):
                sources[f"f{axis}"] = Source(tuple(column[part] for part in parts))
        if self.wall and "mesh" in column:
            sources["wall"] = Source((column["mesh"],), scale=-1.0, offset=float(self.first_wall_id))
        return sources

    def _check(self, header: FrameHeader, names: tuple[str, ...]) -> None:
        """InputError unless the keywords give what a snapshot needs and the file has their columns."""
        chosen, style = set(self.keywords or LIGGGHTS_DEFAULT), "wall/gran/local" if self.wall else "pair/gran/local"
        needed = {"id", "pos"} if self.wall else {"id"}
        has_force = "force" in chosen or {"force_normal", "force_tangential"} <= chosen
        if not needed <= chosen or not has_force:
            raise InputError(
                f"{header.path}: {style} needs the keywords {' '.join(sorted(needed))} and force "
                f"(or force_normal and force_tangential), got {' '.join(self.keywords)}"
            )
        if len(header.columns) != len(names):
            raise InputError(
                f"{header.path}: ITEM: {header.kind} has {len(header.columns)} columns, but "
                f"{style} {' '.join(self.keywords) or '(no keywords)'} writes {len(names)}: {' '.join(names)}"
            )


@renamed(pairs="contacts")
def iter_liggghts_frames(
    particles: str | Path, contacts: str | Path | None = None, walls: str | Path | Sequence[str | Path] | None = None,
    keywords: Sequence[str] = DEFAULT_KEYWORDS, wall_keywords: Sequence[str] = DEFAULT_KEYWORDS, history: int = 0,
    wall_history: int | None = None, timesteps: Collection[int] | None = None, first_wall_id: int = -1,
    plane: str | None = AUTO, keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> FrameStream:
    """Frames of a LIGGGHTS per-atom dump with its pair and wall contact dumps, lazily.

    Parameters
    ----------
    particles : path
        Per-atom dump (LAMMPS format, see `analysis.io.lammps`).
    contacts : path, optional
        ``compute pair/gran/local`` dump (the old keyword ``pairs`` still works); each particle frame takes its frame of the same timestep.
    walls : path or sequence of paths, optional
        ``compute wall/gran/local`` dumps (one per wall fix), each read with
        `wall_keywords`; every wall contact of every file is kept.
    keywords, wall_keywords : sequence of str
        Keywords the computes were defined with (any order; empty: LIGGGHTS'
        default set).
    history, wall_history : int
        History values per contact, where ``history`` is among the keywords;
        `wall_history` defaults to `history`.
    timesteps : collection of int, optional
        Only these timesteps, each of which every file must have.
    first_wall_id : int
        Wall id of mesh 0 of each wall dump (mesh m: ``first_wall_id - m``);
        -3 reads a run of this project, whose only mesh is the punch.
    plane, keep_zero_force, touching_tolerance
        As `analysis.io.lammps.iter_lammps_frames`.

    Returns
    -------
    FrameStream
        Yields `Frame` ``(timestep, snapshot)``, validated, periodic flags checked.

    Raises
    ------
    InputError
        Naming the file, the line and the problem (while iterating).

    See Also
    --------
    read_liggghts : one frame, and an example of the files.
    """
    pair_layout = LiggghtsLayout(tuple(keywords), history)
    wall_layout = LiggghtsLayout(tuple(wall_keywords), history if wall_history is None else wall_history, wall=True,
                                 first_wall_id=first_wall_id)
    paths = [] if walls is None else [walls] if isinstance(walls, (str, Path)) else list(walls)
    files = ContactFiles(contacts, pair_layout, tuple(WallSource(Path(path), wall_layout) for path in paths),
                         keep_zero_force=keep_zero_force, touching_tolerance=touching_tolerance)
    return iter_frames(particles, files, timesteps, plane)


@renamed(pairs="contacts")
def read_liggghts(
    particles: str | Path, contacts: str | Path | None = None, walls: str | Path | Sequence[str | Path] | None = None,
    keywords: Sequence[str] = DEFAULT_KEYWORDS, wall_keywords: Sequence[str] = DEFAULT_KEYWORDS, history: int = 0,
    wall_history: int | None = None, timestep: int | None = None, first_wall_id: int = -1,
    plane: str | None = AUTO, keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
) -> Snapshot:
    """One validated `Snapshot`: the first frame with atoms, or the one at `timestep`.

    Every other file's frame is the one with the particle frame's timestep;
    later frames are not read (`iter_liggghts_frames` reads them all, lazily).

    Parameters
    ----------
    particles : str or Path
        Per-atom dump (LAMMPS format: ``dump custom ... id x y z radius``,
        see `analysis.io.lammps`).
    contacts : str or Path, optional
        ``compute pair/gran/local`` dump (the old keyword ``pairs`` still
        works). None: no pair contacts.
    walls : str, Path or sequence of them, optional
        ``compute wall/gran/local`` dumps (one per wall fix), each read with
        `wall_keywords`; every wall contact of every file is kept.
    keywords : sequence of str
        Keywords ``compute pair/gran/local`` was defined with, any order
        (LIGGGHTS writes them in a fixed order: the table of `analysis.io.liggghts`); default
        ``("id", "pos", "delta", "force")``; empty: LIGGGHTS' default set.
    wall_keywords : sequence of str
        The same for ``compute wall/gran/local`` (default as `keywords`).
    history : int
        History values per pair contact, where ``"history"`` is among the
        keywords (default 0).
    wall_history : int, optional
        History values per wall contact; None: `history`.
    timestep : int, optional
        Read the frame of this timestep in every file; None: the first frame
        of `particles` with atoms.
    first_wall_id : int
        Wall id of mesh 0 of each wall dump (mesh m: ``first_wall_id - m``);
        -1 by default, -3 reads a run of this project, whose only mesh is the punch.
    plane : {"auto", "xy", "xz", "yz", None}
        ``"auto"`` (default): a z the same for every particle is a 2D run,
        read in xy; a plane: read in it; None: keep 3D.
    keep_zero_force : bool
        Keep contact rows whose force is exactly zero and that do not touch.
    touching_tolerance : float
        How far beyond touching (relative to the sum of the radii) a pair may
        reach before it is refused: 0.01; a cohesive law (JKR) may need 0.1.

    Returns
    -------
    Snapshot
        Validated, periodic flags checked; positions in m, forces in N (the
        force on ``id1`` due to ``id2`` or the wall).

    Raises
    ------
    InputError
        Naming the file, the line and the problem (a column count that does
        not match the keywords, an unknown id, a pair beyond touching...),
        or when a file has no frame at `timestep`.

    See Also
    --------
    iter_liggghts_frames : every frame, lazily.
    analysis.io.lammps.read_lammps : LAMMPS dumps with a column mapping.

    Examples
    --------
    Two touching spheres (radius 1 mm) of a flat LIGGGHTS bed (z = 0) and
    their contact, from ``compute pair/gran/local id force`` (columns
    ``id1 id2 periodic fx fy fz``):

    >>> from pathlib import Path
    >>> import forcechains
    >>> box = '''ITEM: BOX BOUNDS ff ff ff
    ... 0 0.004
    ... 0 0.002
    ... -0.001 0.001
    ... '''
    >>> _ = Path("atoms.dump").write_text('''ITEM: TIMESTEP
    ... 500
    ... ITEM: NUMBER OF ATOMS
    ... 2
    ... ''' + box + '''ITEM: ATOMS id x y z radius
    ... 1 0.001 0.001 0 0.001
    ... 2 0.003 0.001 0 0.001
    ... ''')
    >>> _ = Path("pairs.dump").write_text('''ITEM: TIMESTEP
    ... 500
    ... ITEM: NUMBER OF ENTRIES
    ... 1
    ... ''' + box + '''ITEM: ENTRIES c_pc[1] c_pc[2] c_pc[3] c_pc[4] c_pc[5] c_pc[6]
    ... 1 2 0 -3.0 0 0
    ... ''')
    >>> snapshot = forcechains.read_liggghts("atoms.dump", "pairs.dump", keywords=("id", "force"))
    >>> snapshot.dimension, snapshot.forces.tolist()
    (2, [[-3.0, 0.0]])
    """
    wanted = None if timestep is None else {timestep}
    frames = iter_liggghts_frames(particles, contacts, walls, keywords, wall_keywords, history, wall_history, wanted,
                                  first_wall_id, plane, keep_zero_force, touching_tolerance)
    return first_snapshot(frames, particles, timestep)
