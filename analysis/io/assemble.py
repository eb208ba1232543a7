"""Snapshots from dump frames: particles of a per-atom frame, contacts of the matching contact frames.

Shared by the LAMMPS, LIGGGHTS and MDAnalysis readers. The particle side is
a per-atom frame (``ITEM: ATOMS``, `particle_fields`) or fields read
elsewhere (MDAnalysis); the contacts come from the frames of the contact
files with the same timestep, each through its column mapping
(`analysis.io.columns`). The result is a validated `Snapshot`; contact ids
are checked against the particle ids and against LAMMPS' ``%g`` rounding,
and a pair ``periodic`` field against the minimum image.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Generator, Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..snapshot import Labeller, Snapshot, Where
from .blocks import allocate
from .checks import check_periodic_flags, contact_indices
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
from .dump import AXES, DumpFile, FrameHeader, place
from .table import integer_column

POSITION_STYLES = (("", False, False), ("u", False, True), ("s", True, False), ("su", True, True))
"""(column suffix, scaled, unwrapped), in the order they are looked for."""


class Frame(NamedTuple):
    """One frame of a multi-frame dump: its timestep and its validated `Snapshot`."""

    timestep: int
    snapshot: Snapshot


@dataclass(frozen=True)
class ContactFiles:
    """The contact files of a reading and the column mappings of their frames.

    Attributes
    ----------
    pairs : path or None
        Particle-particle contacts (``dump local``); None: no pair contacts.
    pair_columns : ColumnSource
        Column mapping of `pairs`.
    walls : path or None
        Wall contacts; None: none, or those of the per-atom file (`walls_of_particles`).
    wall_columns : ColumnSource
        Column mapping of `walls` (gives ``wall`` and ``cx cy [cz]``).
    walls_of_particles : bool
        Where `walls` is None, the wall contacts of the per-atom frame's
        columns of this project's layout (`analysis.io.columns.project_wall_columns`).
    """

    pairs: str | Path | None = None
    pair_columns: ColumnSource = field(default_factory=lambda: ColumnMap({}))
    walls: str | Path | None = None
    wall_columns: ColumnSource = field(default_factory=lambda: ColumnMap({}))
    walls_of_particles: bool = False

    @classmethod
    def mapped(
        cls, pairs: str | Path | None, columns: ColumnSpec, walls: str | Path | None, wall_columns: ColumnSpec
    ) -> ContactFiles:
        """Contact files with mappings as the readers take them (`column_source`), this project's by default.

        Pairs without `columns`: `DefaultPairColumns`; without `walls` and
        `wall_columns`: `walls_of_particles`.
        """
        return cls(pairs, column_source(columns, DefaultPairColumns()), walls, column_source(wall_columns),
                   walls_of_particles=walls is None and wall_columns is None)

    def open(self, stack: ExitStack) -> dict[str, DumpFile]:
        """The files given, opened on `stack`: ``"pairs"`` and/or ``"walls"``."""
        paths = {"pairs": self.pairs, "walls": self.walls}
        return {kind: stack.enter_context(DumpFile(path)) for kind, path in paths.items() if path is not None}

    def frames(
        self, dumps: dict[str, DumpFile], headers: dict[str, FrameHeader], atoms: DumpFile, atoms_header: FrameHeader,
        dimension: int,
    ) -> dict[str, ContactFrame]:
        """The `ContactFrame` of each of `dumps` (by kind) at `headers[kind]`; the particles' walls.

        `atoms` and `atoms_header` are the per-atom file and frame of the
        particles, of `dimension` 2 or 3 (for `walls_of_particles`).
        """
        mappings = {"pairs": (self.pair_columns,), "walls": (self.wall_columns,)}
        frames = {kind: ContactFrame(dump, headers[kind], mappings[kind]) for kind, dump in dumps.items()}
        wall_mappings = project_wall_columns(atoms_header, dimension) if self.walls_of_particles else ()
        if self.walls is None and wall_mappings:
            frames["walls"] = ContactFrame(atoms, atoms_header, wall_mappings)
        return frames


@dataclass(frozen=True)
class ContactFrame:
    """One frame of an open contact file and the column mappings of its rows (their rows follow each other)."""

    dump: DumpFile
    header: FrameHeader
    mappings: tuple[ColumnSource, ...]


def iter_frames(
    particles: str | Path, files: ContactFiles, timesteps: Collection[int] | None = None
) -> Generator[Frame, None, None]:
    """Frames of a per-atom dump with their contacts, lazily, one validated `Snapshot` each.

    Parameters
    ----------
    particles : path
        Per-atom dump (``ITEM: ATOMS``), one or more frames.
    files : ContactFiles
        Contact files with the same timesteps as `particles`, frame for frame.
    timesteps : collection of int, optional
        Only these timesteps; the other frames are skipped unread.

    Yields
    ------
    Frame
        The timestep and the validated snapshot, with ``box`` (d, 2) and
        ``periodic`` (d,) from the particle file's header.

    Raises
    ------
    InputError
        From `DumpFile.read` or `Snapshot.validate`, or when a contact file
        has no frame, or a frame of another timestep, where the particle file has one.
    """
    with ExitStack() as stack:
        atoms = stack.enter_context(DumpFile(particles))
        dumps = files.open(stack)
        streams = {kind: dump.headers() for kind, dump in dumps.items()}
        for header in atoms.headers():
            partners = {kind: _partner(header, dumps[kind], stream) for kind, stream in streams.items()}
            if timesteps is not None and header.timestep not in timesteps:
                continue
            fields = particle_fields(atoms, header)
            contacts = files.frames(dumps, partners, atoms, header, fields["positions"].shape[1])
            yield Frame(header.timestep, assemble(fields, header.row_label(), contacts))


def with_contacts(
    fields: dict[str, np.ndarray], particle_label: Labeller, atoms_header: FrameHeader, files: ContactFiles
) -> Snapshot:
    """A validated `Snapshot` of particles read elsewhere, with the contacts of their timestep.

    Parameters
    ----------
    fields : dict
        `Snapshot` keyword arguments of the particles (see `particle_fields`).
    particle_label : Labeller
        Names the place of a particle row in its source.
    atoms_header : FrameHeader
        The frame of the per-atom dump the particles are of; the contact
        files are read at their first frame with its timestep.
    files : ContactFiles

    Returns
    -------
    Snapshot

    Raises
    ------
    InputError
        As `iter_frames`, or when a contact file has no frame at the timestep.
    """
    timestep = atoms_header.timestep
    with ExitStack() as stack:
        dumps = files.open(stack)
        headers = {}
        for kind, dump in dumps.items():
            headers[kind] = next((h for h in dump.headers() if h.timestep == timestep), None)
            if headers[kind] is None:
                raise InputError(f"{dump.path}: no frame at timestep {timestep}")
        atoms = stack.enter_context(DumpFile(atoms_header.path))
        contacts = files.frames(dumps, headers, atoms, atoms_header, fields["positions"].shape[1])
        return assemble(fields, particle_label, contacts)


def first_snapshot(frames: Generator[Frame, None, None], particles: str | Path, timestep: int | None) -> Snapshot:
    """The snapshot of the first of `frames` (already filtered to `timestep`); the rest stay unread."""
    for frame in frames:
        frames.close()
        return frame.snapshot
    raise InputError(f"{particles}: no frame at timestep {timestep}")


def _partner(header: FrameHeader, dump: DumpFile, stream: Iterator[FrameHeader]) -> FrameHeader:
    """The next frame of `dump`, which must have the timestep of the per-atom frame `header`."""
    other = next(stream, None)
    if other is None:
        raise InputError(f"{dump.path}: has no frame for timestep {header.timestep} of {header.path}")
    if other.timestep != header.timestep:
        raise InputError(
            f"{place(dump.path, other.offset)}: frame at timestep {other.timestep}, "
            f"but the matching frame of {header.path} is at timestep {header.timestep}"
        )
    return other


@dataclass(frozen=True)
class _Contacts:
    """Contact fields of one frame (kept rows only), the labeller of their file lines, fields read side by side."""

    fields: dict[str, np.ndarray]
    label: Labeller
    stacked: dict[tuple[str, ...], np.ndarray] = field(default_factory=dict)

    def column(self, names: list[str]) -> np.ndarray:
        """The fields `names` side by side, (rows, len(names)): the array they were read into, if any."""
        given = self.stacked.get(tuple(names))
        return np.column_stack([self.fields[name] for name in names]) if given is None else given


def assemble(fields: dict[str, np.ndarray], particle_label: Labeller, contacts: dict[str, ContactFrame]) -> Snapshot:
    """A validated `Snapshot` from particle fields and the frames of the contact files.

    Parameters
    ----------
    fields : dict
        `Snapshot` keyword arguments of the particles (see `particle_fields`).
    particle_label : Labeller
        Names the file line of a particle row.
    contacts : dict
        ``"pairs"`` and/or ``"walls"``: the `ContactFrame` of each contact file.

    Returns
    -------
    Snapshot
        Validated; a pair file with a ``periodic`` field has had its flags
        checked (`check_periodic_flags`).
    """
    fields = dict(fields)
    ids, d = fields["ids"], fields["positions"].shape[1]
    force, point = [f"f{a}" for a in AXES[:d]], [f"c{a}" for a in AXES[:d]]
    where = Where(particle=particle_label)
    if "pairs" in contacts:
        pairs = _contacts(contacts["pairs"], ["id1", "id2", *force], [*point, "periodic"], (force, point))
        indices = np.empty((pairs.fields["id1"].shape[0], 2), dtype=np.int64)
        for column, name in enumerate(("id1", "id2")):
            indices[:, column] = contact_indices(ids, pairs.fields.pop(name), pairs.label)
        fields.update(
            pairs=indices,
            forces=pairs.column(force),
            contact_points=pairs.column(point) if point[0] in pairs.fields else None,
        )
        where.pair = pairs.label
    else:
        fields.update(pairs=np.zeros((0, 2)), forces=np.zeros((0, d)))
    if "walls" in contacts:
        walls = _contacts(contacts["walls"], ["id1", *force, *point, "wall"], [], (force, point))
        fields.update(
            wall_particles=contact_indices(ids, walls.fields["id1"], walls.label),
            wall_ids=integer_column(walls.fields["wall"], "wall id", walls.label),
            wall_forces=walls.column(force),
            wall_points=walls.column(point),
        )
        where.wall = walls.label
    snapshot = Snapshot(**fields).validate(where)
    if "pairs" in contacts and "periodic" in pairs.fields:
        check_periodic_flags(snapshot, pairs.fields["periodic"], pairs.label)
    return snapshot


def particle_fields(dump: DumpFile, header: FrameHeader) -> dict[str, np.ndarray]:
    """Ids, positions, radii, velocities, box and periodic flags of one per-atom frame.

    Parameters
    ----------
    dump : DumpFile
        The open per-atom dump.
    header : FrameHeader
        One of its frames (``ITEM: ATOMS``).

    Returns
    -------
    dict
        `Snapshot` keyword arguments: ``ids`` (N,), ``positions`` (N, d) m,
        ``radii`` (N,) m, ``velocities`` (N, d) m/s or None, ``box`` (d, 2) m,
        ``periodic`` (d,).
    """
    if header.kind != "ATOMS":
        raise InputError(f"{dump.path}: particles need a per-atom dump (ITEM: ATOMS), got ITEM: {header.kind}")
    if header.count == 0:
        raise InputError(f"{dump.path}: the frame at timestep {header.timestep} has no particles")
    columns = header.columns
    suffix, scaled, unwrapped = next((s for s in POSITION_STYLES if f"x{s[0]}" in columns), POSITION_STYLES[0])
    d = 3 if f"z{suffix}" in columns else 2
    size = "radius" if "radius" in columns or "diameter" not in columns else "diameter"
    velocity = [f"v{a}" for a in AXES[:d]]
    has_velocity = all(v in columns for v in velocity)
    coordinates = [f"{a}{suffix}" for a in AXES[:d]]
    positions, radii = allocate((header.count, d)), allocate(header.count)
    velocities = allocate((header.count, d)) if has_velocity else None
    out = {name: positions[:, k] for k, name in enumerate(coordinates)} | {size: radii}
    out |= {name: velocities[:, k] for k, name in enumerate(velocity)} if has_velocity else {}
    table = dump.read(header, ["id", *coordinates, size, *(velocity if has_velocity else [])], out, integers=["id"])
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
    return {
        "ids": integer_column(table["id"], "id", header.row_label()),
        "positions": positions,
        "radii": radii,
        "velocities": velocities,
        "box": box,
        "periodic": periodic,
    }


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
