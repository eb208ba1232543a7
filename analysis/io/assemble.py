"""Snapshots from dump frames: particles of a per-atom frame, contacts of the frames of the same timestep.

Shared by the LAMMPS, LIGGGHTS and MDAnalysis readers. The particle side is
a per-atom frame (``ITEM: ATOMS``, `particle_fields`) or fields read
elsewhere (MDAnalysis, `in_plane`); the contacts come from the frames of
the contact files with the same timestep, each through its column mapping
(`analysis.io.columns`). The result is a validated `Snapshot`.

What a reading decides, and says (`analysis.snapshot.Provenance`):

* **Frames by timestep.** Every file's frame is the one with the particle
  frame's timestep, whatever its position in the file (a dump defined later
  in an input starts later). A frame with no atoms (step 0 of a ``fix
  pour`` run) is skipped; a timestep asked for that a file lacks is an
  error naming the file and the timesteps it has; while iterating, a frame
  of the particle file that some contact file lacks is skipped, and said.
* **Contacts are touching pairs.** A contact row whose force is exactly
  zero in every component and whose particles do not overlap (centre
  distance at least the sum of the radii, minimum image; for a wall, the
  contact point at least the radius from the centre) is not a contact
  (``compute pair/local`` at its default cutoff lists every neighbour pair
  within it, touching or not): dropped, and counted, unless
  ``keep_zero_force``. A touching pair with zero force (a dashpot's pull
  clamped by ``limit_damping``) stays a contact. A pair whose centres are more than
  1% beyond the sum of the radii apart (minimum image) is an error
  (`analysis.io.checks.check_touching`).
* **2D runs.** A per-atom frame whose z is the same for every particle is a
  2D run (LAMMPS ``dimension 2`` writes z = 0): it is read in the xy plane
  (disks), unless another plane or none is asked for.
* **Several walls.** Any number of wall sources (a file and its mapping;
  one file may serve several mappings, the per-atom file too): every wall
  contact of every source is kept, so that a particle touching several
  walls has each of their forces in eq. (1).

Contact ids are checked against the particle ids and against LAMMPS' ``%g``
rounding, and a pair ``periodic`` field against the minimum image.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Collection, Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..projection import PLANES
from ..snapshot import Labeller, Provenance, Snapshot, Where
from .text.blocks import allocate
from .checks import (
    TOUCHING_SLACK,
    check_touching,
    contact_indices,
    untouched_pairs,
    untouched_walls,
    wrap_lengths,
)
from .columns import (
    ColumnMap,
    ColumnSource,
    ColumnSpec,
    DefaultPairColumns,
    Source,
    column_source,
    evaluate,
    project_wall_columns,
    resolve_fields,
)
from .text.dump import DumpFile
from .text.header import AXES, FrameHeader
from .text.table import integer_column

POSITION_STYLES = (("", False, False), ("u", False, True), ("s", True, False), ("su", True, True))
"""(column suffix, scaled, unwrapped), in the order they are looked for."""
AUTO = "auto"
"""The plane rule of the readers: 2D where the file's z is the same for every particle, else the file's dimension."""
PLANE_CHOICES = (AUTO, *PLANES, None)
"""What the readers' ``plane`` takes: `AUTO`, a plane of `analysis.projection.PLANES`, or None (the file's dimension)."""
TOUCHING_HINT = "a periodic box needs its box and periodic axes; positions and radii in one length unit"


class Frame(NamedTuple):
    """One frame of a multi-frame dump: its timestep and its validated `Snapshot`."""

    timestep: int
    snapshot: Snapshot


class WallSource(NamedTuple):
    """One source of wall contacts: a file (None: the per-atom file of the particles) and its column mapping."""

    path: Path | None
    mapping: ColumnSource


def wall_sources(walls: object, wall_columns: object) -> tuple[WallSource, ...]:
    """The wall sources of a reading, from the readers' ``walls`` and ``wall_columns`` arguments.

    Parameters
    ----------
    walls : path, sequence of paths, sequence of ``(path, mapping)`` pairs, or None
        Wall contact files. Pairs give each file its mapping (and ignore `wall_columns`).
    wall_columns : mapping spec, sequence of mapping specs, or None
        Their column mappings (`analysis.io.columns.parse_columns`). The k-th
        mapping reads the k-th file; one file given once serves every
        mapping, one mapping given once serves every file; mappings without
        a file read the per-atom file (``fix wall/gran ... contacts`` columns).

    Returns
    -------
    tuple of WallSource
        Empty when neither is given.

    Raises
    ------
    InputError
        When the numbers of files and mappings cannot be paired, or a mapping is bad.
    """
    if walls is not None and not isinstance(walls, (str, Path)) and all(isinstance(w, tuple) for w in walls):
        return tuple(WallSource(Path(path), column_source(mapping)) for path, mapping in walls)
    paths = [] if walls is None else [Path(walls)] if isinstance(walls, (str, Path)) else [Path(w) for w in walls]
    many = isinstance(wall_columns, (list, tuple))
    mappings = [] if wall_columns is None else list(wall_columns) if many else [wall_columns]
    if not paths:
        return tuple(WallSource(None, column_source(mapping)) for mapping in mappings)
    if not mappings:
        mappings = [None]
    if len(paths) == 1:
        paths = paths * len(mappings)
    elif len(mappings) == 1:
        mappings = mappings * len(paths)
    if len(paths) != len(mappings):
        raise InputError(
            f"{len(paths)} wall files and {len(mappings)} wall column mappings: give as many --walls as "
            "--wall-columns (the k-th mapping reads the k-th file), or one --walls that all the mappings read, "
            "or one --wall-columns that every file is read with"
        )
    return tuple(WallSource(path, column_source(mapping)) for path, mapping in zip(paths, mappings))


@dataclass(frozen=True)
class ContactFiles:
    """The contact files of a reading and the column mappings of their frames.

    Attributes
    ----------
    pairs : path or None
        Particle-particle contacts (``dump local``); None: no pair contacts.
    pair_columns : ColumnSource
        Column mapping of `pairs`.
    walls : tuple of WallSource
        Wall contacts, each from its file (None: the per-atom file) and mapping.
    walls_of_particles : bool
        Where `walls` is empty, the wall contacts of the per-atom frame's
        columns of this project's layout (`analysis.io.columns.project_wall_columns`).
    keep_zero_force : bool
        Keep contact rows whose force is exactly zero in every component and
        whose particles do not touch (default: drop them, they are neighbours).
    touching_tolerance : float
        How far beyond the sum of the radii (relative) a pair contact may
        reach before it is refused (`analysis.io.checks.check_touching`).
    """

    pairs: str | Path | None = None
    pair_columns: ColumnSource = field(default_factory=lambda: ColumnMap({}))
    walls: tuple[WallSource, ...] = ()
    walls_of_particles: bool = False
    keep_zero_force: bool = False
    touching_tolerance: float = TOUCHING_SLACK

    @classmethod
    def mapped(
        cls, pairs: str | Path | None, columns: ColumnSpec, walls: object, wall_columns: object,
        keep_zero_force: bool = False, touching_tolerance: float = TOUCHING_SLACK,
    ) -> ContactFiles:
        """Contact files with mappings as the readers take them (`column_source`, `wall_sources`).

        Pairs without `columns`: `DefaultPairColumns`; without `walls` and
        `wall_columns`: `walls_of_particles`.
        """
        return cls(pairs, column_source(columns, DefaultPairColumns()), wall_sources(walls, wall_columns),
                   walls_of_particles=walls is None and wall_columns is None, keep_zero_force=keep_zero_force,
                   touching_tolerance=touching_tolerance)

    def paths(self) -> list[Path]:
        """The distinct contact files (not the per-atom file), in the order given."""
        given = ([self.pairs] if self.pairs is not None else []) + [w.path for w in self.walls if w.path is not None]
        return list(dict.fromkeys(Path(path) for path in given))


class FrameIndex:
    """The frames of one open dump file by timestep (the first frame of each), scanned once.

    Attributes
    ----------
    dump : DumpFile
    by_step : dict of int to FrameHeader
    """

    def __init__(self, dump: DumpFile) -> None:
        self.dump = dump
        self.by_step: dict[int, FrameHeader] = {}
        for header in dump.headers():
            self.by_step.setdefault(header.timestep, header)

    def describe(self) -> str:
        """The timesteps the file has, in a few words (for messages)."""
        return describe_steps(list(self.by_step))


def describe_steps(steps: Sequence[int]) -> str:
    """``"timesteps 0, 1000, 2000"``, or the first three, the last two and the count where there are many."""
    if not steps:
        return "no frames"
    shown = [str(s) for s in steps] if len(steps) <= 8 else [*map(str, steps[:3]), "...", *map(str, steps[-2:])]
    return f"timestep{'s' if len(steps) > 1 else ''} {', '.join(shown)}" + (
        f" ({len(steps)} frames)" if len(steps) > 8 else "")


@dataclass(frozen=True)
class ContactFrame:
    """One frame of an open contact file and the column mappings of its rows (their rows follow each other)."""

    dump: DumpFile
    header: FrameHeader
    mappings: tuple[ColumnSource, ...]


@dataclass(frozen=True)
class Particles:
    """The particle side of one snapshot, read from a per-atom frame or elsewhere.

    Attributes
    ----------
    fields : dict
        `Snapshot` keyword arguments in the kept axes: ``ids``, ``positions``,
        ``radii``, ``velocities``, ``total_forces``, ``masses``, ``box``, ``periodic``.
    axes : tuple of int
        The axes of the file kept (0, 1 for a 2D reading; 0, 1, 2 in 3D).
    label : Labeller
        Names the place of a particle row in its source.
    timestep : int
    flags : tuple of str or None
        The file's boundary flags, those of the kept axes first (`kept_first`).
    notes : tuple of str
        What the reading decided (a flat z read as 2D).
    plane : str or None
        The plane read in, None where the file's own dimension was kept.
    """

    fields: dict
    axes: tuple[int, ...]
    label: Labeller
    timestep: int
    flags: tuple[str, ...] | None
    notes: tuple[str, ...] = ()
    plane: str | None = None

    @property
    def letters(self) -> tuple[str, ...]:
        """The kept axes as letters, ``("x", "y")``."""
        return tuple(AXES[axis] for axis in self.axes)


class FrameStream(Iterator[Frame]):
    """The frames of a reading, lazily, and what was skipped on the way (`notes`).

    An iterator of `Frame`; `close` stops it and closes its files.

    Attributes
    ----------
    steps : list of int
        The timesteps of the particle file's frames scanned so far.
    empty : list of int
        Those skipped for having no atoms.
    missing : dict of Path to list of int
        Those skipped because the contact file had no frame of their timestep.
    source : Path
        The particle file.
    """

    def __init__(self, frames: Callable[[FrameStream], Iterator[Frame]]) -> None:
        self.steps: list[int] = []
        self.empty: list[int] = []
        self.missing: dict[Path, list[int]] = {}
        self.source: Path | None = None
        self._frames = frames(self)

    def __next__(self) -> Frame:
        return next(self._frames)

    def close(self) -> None:
        """Stop reading; the files are closed."""
        self._frames.close()

    @property
    def notes(self) -> tuple[str, ...]:
        """One sentence per kind of frame skipped so far."""
        notes = []
        if self.empty:
            notes.append(f"{self.source}: skipped {len(self.empty)} frame{'s' if len(self.empty) > 1 else ''} with no "
                         f"atoms ({describe_steps(self.empty)})")
        for path, steps in self.missing.items():
            notes.append(f"{self.source}: skipped {len(steps)} frame{'s' if len(steps) > 1 else ''} that {path} has no "
                         f"frame for ({describe_steps(steps)})")
        return tuple(notes)


def iter_frames(
    particles: str | Path, files: ContactFiles, timesteps: Collection[int] | None = None, plane: str | None = AUTO,
) -> FrameStream:
    """Frames of a per-atom dump with their contacts, lazily, one validated `Snapshot` each.

    Parameters
    ----------
    particles : path
        Per-atom dump (``ITEM: ATOMS``), one or more frames.
    files : ContactFiles
        Contact files; each frame's contacts are the frames of the same timestep.
    timesteps : collection of int, optional
        Only these timesteps of the particle file (the others are skipped
        unread); each frame of them must have atoms, and every contact file
        a frame of its timestep.
    plane : {"auto", "xy", "xz", "yz", None}
        `in_plane`'s rule.

    Returns
    -------
    FrameStream
        Yields `Frame` ``(timestep, snapshot)``, the snapshot with ``box`` (d, 2),
        ``periodic`` (d,) and its `Provenance`.

    Raises
    ------
    InputError
        From `DumpFile.read` or `Snapshot.validate`; for a timestep asked for
        that a contact file lacks (naming the file and its timesteps) or
        whose frame has no atoms; when no frame of the particle file is in
        every contact file.
    """
    if plane not in PLANE_CHOICES:
        raise InputError(f"unknown plane {plane!r} (choose one of {', '.join(map(str, PLANE_CHOICES))})")

    def frames(stream: FrameStream) -> Iterator[Frame]:
        with ExitStack() as stack:
            atoms = stack.enter_context(DumpFile(particles))
            stream.source = atoms.path
            indexes = {path: FrameIndex(stack.enter_context(DumpFile(path))) for path in files.paths()}
            yielded = 0
            for header in atoms.headers():
                stream.steps.append(header.timestep)
                if timesteps is not None and header.timestep not in timesteps:
                    continue
                if header.count == 0:
                    if timesteps is not None:
                        raise InputError(f"{atoms.path}: the frame at timestep {header.timestep} has no atoms")
                    stream.empty.append(header.timestep)
                    continue
                lacking = [path for path, index in indexes.items() if header.timestep not in index.by_step]
                if lacking and timesteps is not None:
                    path = lacking[0]
                    raise InputError(f"{path}: no frame at timestep {header.timestep} (it has "
                                     f"{indexes[path].describe()})")
                if lacking:
                    for path in lacking:
                        stream.missing.setdefault(path, []).append(header.timestep)
                    continue
                read = particle_fields(atoms, header, plane)
                contacts = contact_frames(files, indexes, atoms, header, read)
                yield Frame(header.timestep, assemble(read, contacts, files))
                yielded += 1
            if not yielded and (stream.missing or stream.empty):
                have = "; ".join(f"{path} has {index.describe()}" for path, index in indexes.items())
                raise InputError(f"{atoms.path}: no frame with atoms at a timestep every file has"
                                 + (f" ({have})" if have else ""))

    return FrameStream(frames)


def contact_frames(
    files: ContactFiles, indexes: dict[Path, FrameIndex], atoms: DumpFile, atoms_header: FrameHeader,
    particles: Particles,
) -> dict[str, list[ContactFrame]]:
    """The contact frames of one timestep: ``"pairs"`` and ``"walls"``, each a list of `ContactFrame`.

    Wall sources of one file share one `ContactFrame` (their rows are read
    in one pass); a source without a file reads the per-atom frame; with no
    wall source and `files.walls_of_particles`, this project's wall columns
    of the per-atom frame are used, where it has them.
    """
    step = atoms_header.timestep
    frames: dict[str, list[ContactFrame]] = {}
    if files.pairs is not None:
        index = indexes[Path(files.pairs)]
        frames["pairs"] = [ContactFrame(index.dump, index.by_step[step], (files.pair_columns,))]
    by_file: dict[Path | None, list[ColumnSource]] = {}
    for source in files.walls:
        by_file.setdefault(source.path, []).append(source.mapping)
    if not files.walls and files.walls_of_particles:
        mappings = project_wall_columns(atoms_header, particles.letters)
        if mappings:
            by_file[None] = list(mappings)
    walls = []
    for path, mappings in by_file.items():
        if path is None:
            walls.append(ContactFrame(atoms, atoms_header, tuple(mappings)))
        else:
            walls.append(ContactFrame(indexes[path].dump, indexes[path].by_step[step], tuple(mappings)))
    if walls:
        frames["walls"] = walls
    return frames


def with_contacts(particles: Particles, atoms_path: Path, files: ContactFiles) -> Snapshot:
    """A validated `Snapshot` of particles read elsewhere (MDAnalysis), with the contacts of their timestep.

    Parameters
    ----------
    particles : Particles
        From `in_plane`, with the timestep of their frame.
    atoms_path : Path
        The per-atom dump they were read from (for wall columns in it).
    files : ContactFiles

    Raises
    ------
    InputError
        As `iter_frames`, or when a contact file has no frame at the timestep (naming its timesteps).
    """
    with ExitStack() as stack:
        indexes = {path: FrameIndex(stack.enter_context(DumpFile(path))) for path in files.paths()}
        for path, index in indexes.items():
            if particles.timestep not in index.by_step:
                raise InputError(f"{path}: no frame at timestep {particles.timestep} (it has {index.describe()})")
        atoms = stack.enter_context(DumpFile(atoms_path))
        header = next((h for h in atoms.headers() if h.timestep == particles.timestep), None)
        if header is None:
            raise InputError(f"{atoms_path}: no frame at timestep {particles.timestep}")
        return assemble(particles, contact_frames(files, indexes, atoms, header, particles), files)


def first_snapshot(frames: FrameStream, particles: str | Path, timestep: int | None) -> Snapshot:
    """The snapshot of the first of `frames` (already filtered to `timestep`), with the stream's notes; the rest stay unread."""
    for frame in frames:
        notes = frames.notes
        frames.close()
        snapshot = frame.snapshot
        snapshot.provenance = snapshot.provenance.with_notes(notes)
        return snapshot
    raise InputError(f"{particles}: no frame" + ("" if timestep is None else f" at timestep {timestep}")
                     + f" (it has {describe_steps(frames.steps)})")


@dataclass(frozen=True)
class _Contacts:
    """Contact fields of one source's kept rows, the labeller of their file lines, fields read side by side."""

    fields: dict[str, np.ndarray]
    label: Labeller
    stacked: dict[tuple[str, ...], np.ndarray] = field(default_factory=dict)

    @property
    def rows(self) -> int:
        return next(iter(self.fields.values())).shape[0]

    def column(self, names: list[str]) -> np.ndarray:
        """The fields `names` side by side, (rows, len(names)): the array they were read into, if any."""
        given = self.stacked.get(tuple(names))
        return np.column_stack([self.fields[name] for name in names]) if given is None else given

    def without(self, dropped: np.ndarray) -> _Contacts:
        """These contacts without the rows where `dropped` (M,) bool is True; labels still name the file lines."""
        if not dropped.any():
            return self
        kept = np.flatnonzero(~dropped)
        label = self.label
        return _Contacts({name: values[kept] for name, values in self.fields.items()}, lambda k: label(int(kept[k])))

    @staticmethod
    def joined(parts: list[_Contacts]) -> _Contacts:
        """The contacts of several sources, one after the other."""
        if len(parts) == 1:
            return parts[0]
        offsets = np.cumsum([0] + [part.rows for part in parts])

        def label(k: int) -> str:
            part = int(np.searchsorted(offsets, k, side="right")) - 1
            return parts[part].label(k - int(offsets[part]))

        names = [name for name in parts[0].fields if all(name in part.fields for part in parts)]
        return _Contacts({name: np.concatenate([part.fields[name] for part in parts]) for name in names}, label)


def assemble(particles: Particles, contacts: dict[str, list[ContactFrame]], files: ContactFiles) -> Snapshot:
    """A validated `Snapshot` from the particles and the frames of the contact files of their timestep.

    Parameters
    ----------
    particles : Particles
    contacts : dict
        ``"pairs"`` and/or ``"walls"``: the `ContactFrame` list of each kind.
    files : ContactFiles
        Their rules: ``keep_zero_force``, ``touching_tolerance``.

    Returns
    -------
    Snapshot
        Validated, with its `Provenance`; pairs more than 1% too far apart
        refused (`check_touching`); a pair file with a ``periodic`` field has
        had its flags checked in the same pass.
    """
    fields = dict(particles.fields)
    ids = fields["ids"]
    force, point = [f"f{a}" for a in particles.letters], [f"c{a}" for a in particles.letters]
    where = Where(particle=particles.label)
    dropped, notes = {}, list(particles.notes)
    pairs = None
    lengths = wrap_lengths(fields["box"], fields["periodic"], len(force))
    positions, radii = fields["positions"], fields["radii"]
    if "pairs" in contacts:
        pairs = _kind(contacts["pairs"], ["id1", "id2", *force], [*point, "periodic"], (force, point))
        indices = np.empty((pairs.rows, 2), dtype=np.int64)
        for column, name in enumerate(("id1", "id2")):
            indices[:, column] = contact_indices(ids, pairs.fields[name], pairs.label)
        if not files.keep_zero_force:
            drop = untouched_pairs(pairs.column(force), positions, radii, indices, lengths)
            if drop.any():  # (no copy of the indices when nothing is dropped)
                pairs, indices, dropped["pairs"] = pairs.without(drop), indices[~drop], int(np.count_nonzero(drop))
        fields.update(
            pairs=indices,
            forces=pairs.column(force),
            contact_points=pairs.column(point) if point[0] in pairs.fields else None,
        )
        where.pair = pairs.label
    else:
        fields.update(pairs=np.zeros((0, 2)), forces=np.zeros((0, len(force))))
    if "walls" in contacts:
        walls = _kind(contacts["walls"], ["id1", *force, *point, "wall"], [], (force, point))
        touching = contact_indices(ids, walls.fields["id1"], walls.label)
        if not files.keep_zero_force:
            drop = untouched_walls(walls.column(force), walls.column(point), positions, radii, touching, lengths)
            if drop.any():
                walls, touching, dropped["walls"] = walls.without(drop), touching[~drop], int(np.count_nonzero(drop))
        fields.update(
            wall_particles=touching,
            wall_ids=integer_column(walls.fields["wall"], "wall id", walls.label),
            wall_forces=walls.column(force),
            wall_points=walls.column(point),
        )
        where.wall = walls.label
    notes += _zero_force_notes(dropped)
    provenance = Provenance(timestep=particles.timestep, boundary=particles.flags, notes=tuple(notes),
                            dropped_zero_force={kind: n for kind, n in dropped.items() if n}, plane=particles.plane)
    snapshot = Snapshot(**fields, provenance=provenance).validate(where)
    if pairs is not None:
        check_touching(snapshot, pairs.label, TOUCHING_HINT, files.touching_tolerance, pairs.fields.get("periodic"))
    return snapshot


def _zero_force_notes(dropped: dict[str, int]) -> list[str]:
    """The sentences saying how many zero-force rows were dropped, and why."""
    why = {"pairs": "neighbours within the cutoff that do not touch (compute pair/local lists every neighbour pair)",
           "walls": "particles that do not touch the wall"}
    return [f"{kind}: {n:,} rows with zero force dropped: {why[kind]}; --keep-zero-force keeps them"
            for kind, n in dropped.items() if n]


def _kind(
    frames: list[ContactFrame], required: list[str], optional: list[str], stacked: tuple[list[str], ...],
) -> _Contacts:
    """The contacts of one kind (pairs or walls) from all its frames, one after the other."""
    return _Contacts.joined([_contacts(frame, required, optional, stacked) for frame in frames])


def particle_fields(dump: DumpFile, header: FrameHeader, plane: str | None = AUTO) -> Particles:
    """Ids, positions, radii, velocities, total forces, masses, box and periodic flags of one per-atom frame.

    Parameters
    ----------
    dump : DumpFile
        The open per-atom dump.
    header : FrameHeader
        One of its frames (``ITEM: ATOMS``), with at least one row.
    plane : {"auto", "xy", "xz", "yz", None}
        `in_plane`'s rule.

    Returns
    -------
    Particles
        ``positions`` (N, d) m, ``radii`` (N,) m, ``velocities`` (N, d) m/s
        where ``vx vy [vz]`` are all there, ``total_forces`` (N, d) N where
        ``fx fy [fz]`` are, ``masses`` (N,) kg where ``mass`` is, ``box``
        (d, 2) m, ``periodic`` (d,).
    """
    if header.kind != "ATOMS":
        raise InputError(f"{dump.path}: particles need a per-atom dump (ITEM: ATOMS), got ITEM: {header.kind}")
    columns = header.columns
    suffix, scaled, unwrapped = next((s for s in POSITION_STYLES if f"x{s[0]}" in columns), POSITION_STYLES[0])
    d = 3 if f"z{suffix}" in columns else 2
    size = "radius" if "radius" in columns or "diameter" not in columns else "diameter"
    vectors = {key: [f"{prefix}{a}" for a in AXES[:d]] for key, prefix in (("velocities", "v"), ("total_forces", "f"))}
    present = {key: names for key, names in vectors.items() if all(name in columns for name in names)}
    coordinates = [f"{a}{suffix}" for a in AXES[:d]]
    # x and y of each vector into an (N, 2) array, z beside it: a flat 3D file (a 2D run) is then read in
    # the xy plane without copying its vectors out of (N, 3) arrays
    planar = 2 if d == 3 and plane in (AUTO, "xy") else d
    positions, radii = allocate((header.count, planar)), allocate(header.count)
    arrays = {key: allocate((header.count, planar)) for key in present}
    out = {name: positions[:, k] for k, name in enumerate(coordinates[:planar])} | {size: radii}
    for key, names in present.items():
        out |= {name: arrays[key][:, k] for k, name in enumerate(names[:planar])}
    names = ["id", *coordinates, size, *(name for names in present.values() for name in names)]
    if "mass" in columns:
        names.append("mass")
    table = dump.read(header, names, out, integers=["id"])
    in_xy = False  # a 3D file read in the xy plane (asked for, or a flat z) as it was read
    if planar < d:
        z = table[coordinates[2]]
        in_xy = plane == "xy" or bool(np.all(z == z[0]))
        if in_xy:
            d = 2
        else:  # 3D after all: each vector with its z
            positions = np.column_stack([positions, z])
            arrays = {key: np.column_stack([arrays[key], table[names[2]]]) for key, names in present.items()}
    box, periodic = header.box[:d], header.periodic[:d]
    lengths = box[:, 1] - box[:, 0]
    if scaled:  # in place, the same arithmetic as box[:, 0] + positions * lengths
        positions *= lengths
        positions += box[:, 0]
    if unwrapped:
        for axis in np.flatnonzero(periodic):
            positions[:, axis] = box[axis, 0] + np.mod(positions[:, axis] - box[axis, 0], lengths[axis])
    if size == "diameter":
        radii *= 0.5
    fields = {
        "ids": integer_column(table["id"], "id", header.row_label()),
        "positions": positions,
        "radii": radii,
        "velocities": arrays.get("velocities"),
        "total_forces": arrays.get("total_forces"),
        "masses": table.get("mass"),
        "box": box,
        "periodic": periodic,
    }
    particles = in_plane(fields, header.row_label(), header.timestep, header.flags, None if in_xy else plane,
                         dump.path)
    if in_xy:  # already in the plane: what `in_plane` makes of a 3D file read in xy
        notes = () if plane == "xy" else (_flat_note(dump.path, float(z[0])),)
        return replace(particles, notes=notes, plane="xy")
    return particles


def _flat_note(path: Path, z: float) -> str:
    """The note of a 3D file whose particles all have the same z, read as 2D."""
    return (f"{path}: z is {z:g} m for every particle: a 2D run, analysed in the xy plane as disks "
            "(V = pi r^2 t, t from --thickness; --plane none keeps 3D)")


def in_plane(
    fields: dict, label: Labeller, timestep: int, flags: tuple[str, ...] | None, plane: str | None, path: Path,
) -> Particles:
    """The particle fields of a file in the plane the reading asks for.

    Parameters
    ----------
    fields : dict
        `Snapshot` keyword arguments of the particles as the file has them
        (``positions`` (N, 2) or (N, 3), vectors alike, ``box`` (d, 2), ``periodic`` (d,)).
    label : Labeller
    timestep : int
    flags : tuple of str or None
        The file's boundary flags, x y z, as its header writes them.
    plane : {"auto", "xy", "xz", "yz", None}
        ``"auto"``: a 3D file whose z is the same for every particle is a 2D
        run, read in the xy plane (said in the notes); otherwise the file's
        dimension. A plane: its two axes (3D files). None: the file's dimension.
    path : Path
        The file, for messages.

    Returns
    -------
    Particles
    """
    d = fields["positions"].shape[1]
    if plane is not None and plane != AUTO and d == 2:
        if plane != "xy":
            raise InputError(f"{path}: has no z column, so it cannot be read in the {plane} plane")
        plane = None
    notes: tuple[str, ...] = ()
    if plane == AUTO:
        z = fields["positions"][:, 2] if d == 3 else None
        flat = z is not None and bool(np.all(z == z[0]))
        if flat:
            notes = (_flat_note(path, z[0]),)
        plane = "xy" if flat else None
    axes = tuple(range(d)) if plane is None else PLANES[plane]
    if plane is not None:
        fields = {name: _axes_of(name, value, list(axes)) for name, value in fields.items()}
    return Particles(fields, axes, label, timestep, kept_first(flags, axes), notes, plane)


def kept_first(flags: tuple[str, ...] | None, axes: tuple[int, ...]) -> tuple[str, ...] | None:
    """Boundary flags of the kept `axes`, then those of the others (where a 2D viewer file puts them)."""
    if flags is None:
        return None
    return tuple(flags[axis] for axis in axes) + tuple(flag for axis, flag in enumerate(flags) if axis not in axes)


def _axes_of(name: str, value: np.ndarray | None, axes: list[int]) -> np.ndarray | None:
    """One particle field with only `axes` of its spatial dimension (contiguous)."""
    if value is None or name in ("ids", "radii", "masses"):
        return value
    if name in ("box", "periodic"):
        return value[axes]
    return np.ascontiguousarray(value[:, axes])


def _contacts(
    frame: ContactFrame, required: list[str], optional: list[str], stacked: tuple[list[str], ...]
) -> _Contacts:
    """Contact fields of one frame, the rows of each mapping in turn, rows with ``touching == 0`` dropped.

    The columns of all mappings are parsed in one pass over the frame. With
    one mapping and no ``touching`` field every row is a contact: the fields
    of each group of `stacked` (the force, the contact point) that the
    mapping gives all of are read straight into one (rows, len(group)) array.
    """
    header = frame.header
    per_mapping = [resolve_fields(mapping, header, required, optional + ["touching"]) for mapping in frame.mappings]
    names = list(dict.fromkeys(c for sources in per_mapping for source in sources.values() for c in source.columns))
    if not names:
        raise InputError(f"{frame.dump.path}: the column mapping names no column of the file, only constants")
    if len(per_mapping) == 1 and "touching" not in per_mapping[0]:
        return _contacts_in_place(frame, per_mapping[0], names, stacked)
    table = frame.dump.read(header, names)
    parts, rows = [], []
    for sources in per_mapping:
        fields = {name: evaluate(source, table, header.count) for name, source in sources.items()}
        kept = np.flatnonzero(fields.pop("touching") != 0) if "touching" in fields else None
        parts.append(fields if kept is None else {name: values[kept] for name, values in fields.items()})
        rows.append(np.arange(header.count) if kept is None else kept)
    fields = {name: np.concatenate([part[name] for part in parts]) for name in parts[0]} if len(parts) > 1 else parts[0]
    file_rows = np.concatenate(rows)
    label = header.row_label()
    return _Contacts(fields, lambda k: label(int(file_rows[k])))


def _contacts_in_place(
    frame: ContactFrame, sources: dict[str, Source], names: list[str], stacked: tuple[list[str], ...]
) -> _Contacts:
    """`_contacts` of a frame whose every row is a contact: stacked fields read into their arrays, ids as integers."""
    count = frame.header.count
    blocks = {tuple(group): allocate((count, len(group))) for group in stacked if all(f in sources for f in group)}
    into = {name: block[:, k] for group, block in blocks.items() for k, name in enumerate(group)}
    uses = Counter(column for source in sources.values() for column in source.columns)
    direct = {name: source.columns[0] for name, source in sources.items() if len(source.columns) == 1
              and (source.scale, source.offset) == (1.0, 0.0) and uses[source.columns[0]] == 1}
    table = frame.dump.read(frame.header, names, {direct[name]: into[name] for name in into if name in direct},
                            integers=[direct[name] for name in ("id1", "id2") if name in direct])
    fields = {}
    for name, source in sources.items():
        values = evaluate(source, table, count)
        if name in into and values is not into[name]:
            into[name][:] = values
        fields[name] = into.get(name, values)
    return _Contacts(fields, frame.header.row_label(), blocks)
