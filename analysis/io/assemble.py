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

from collections.abc import Collection, Generator, Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..snapshot import Labeller, Snapshot, Where
from .columns import (
    ColumnMap, ColumnSource, ColumnSpec, DefaultPairColumns, column_source, evaluate, project_wall_columns,
    resolve_fields,
)
from .dump import AXES, DumpFile, FrameHeader, place
from .table import ids_to_indices, integer_column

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
    """Contact fields of one frame (kept rows only) and the labeller of their file lines."""

    fields: dict[str, np.ndarray]
    label: Labeller

    def column(self, names: list[str]) -> np.ndarray:
        """The fields `names` side by side, (rows, len(names))."""
        return np.column_stack([self.fields[name] for name in names])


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
        pairs = _contacts(contacts["pairs"], ["id1", "id2", *force], [*point, "periodic"])
        fields.update(
            pairs=np.stack([_indices(ids, pairs.fields[k], pairs.label) for k in ("id1", "id2")], axis=1),
            forces=pairs.column(force),
            contact_points=pairs.column(point) if point[0] in pairs.fields else None,
        )
        where.pair = pairs.label
    else:
        fields.update(pairs=np.zeros((0, 2)), forces=np.zeros((0, d)))
    if "walls" in contacts:
        walls = _contacts(contacts["walls"], ["id1", *force, *point, "wall"], [])
        fields.update(
            wall_particles=_indices(ids, walls.fields["id1"], walls.label),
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
    names = ["id", *(f"{a}{suffix}" for a in AXES[:d]), size, *(velocity if has_velocity else [])]
    table = dump.read(header, names)
    box, periodic = header.box[:d], header.periodic[:d]
    lengths = box[:, 1] - box[:, 0]
    positions = np.column_stack([table[name] for name in names[1 : 1 + d]])
    if scaled:
        positions = box[:, 0] + positions * lengths
    if unwrapped:
        positions = np.where(periodic, box[:, 0] + np.mod(positions - box[:, 0], lengths), positions)
    return {
        "ids": integer_column(table["id"], "id", header.row_label()),
        "positions": positions,
        "radii": table[size] * 0.5 if size == "diameter" else table[size],
        "velocities": np.column_stack([table[v] for v in velocity]) if has_velocity else None,
        "box": box,
        "periodic": periodic,
    }


def _contacts(frame: ContactFrame, required: list[str], optional: list[str]) -> _Contacts:
    """Contact fields of one frame, the rows of each mapping in turn, rows with ``touching == 0`` dropped.

    The columns of all mappings are parsed in one pass over the frame.
    """
    header = frame.header
    per_mapping = [resolve_fields(mapping, header, required, optional + ["touching"]) for mapping in frame.mappings]
    names = list(dict.fromkeys(c for sources in per_mapping for source in sources.values() for c in source.columns))
    if not names:
        raise InputError(f"{frame.dump.path}: the column mapping names no column of the file, only constants")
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


def _indices(ids: np.ndarray, wanted: np.ndarray, label: Labeller) -> np.ndarray:
    """`ids_to_indices` after refusing ids that LAMMPS rounded to 6 digits."""
    _refuse_rounded_ids(wanted, label)
    return ids_to_indices(ids, integer_column(wanted, "particle id", label), label)


def _refuse_rounded_ids(values: np.ndarray, label: Labeller, digits: int = 6, evidence: int = 20) -> None:
    """InputError when the ids of a contact file were written with ``%g`` (6 significant digits).

    LAMMPS writes ``dump local`` values with ``%g``: id 1234567 becomes
    ``1.23457e+06``, which reads back as another particle's id. Ids of 7 or
    more digits whose trailing digits are all zero give it away once there
    are `evidence` of them (chance of a false alarm below 1e-20).
    """
    large = values[values >= 10.0**digits][:1000]
    if large.size < evidence:
        return
    places = np.floor(np.log10(large)) + 1
    if np.all(np.mod(large, 10.0 ** (places - digits)) == 0):
        row = int(np.flatnonzero(values >= 10.0**digits)[0])
        raise InputError(
            f"{label(row)}: particle id {values[row]:.0f}: the first {large.size} ids of {digits + 1} or more "
            f"digits in this column have only {digits} significant digits, so the file was written with %g "
            "(the LAMMPS default for dump local); "
            "write it with 'dump_modify ID format float %.16g' (or 'modify format float %.16g' in write_dump)"
        )


def check_periodic_flags(snapshot: Snapshot, flags: np.ndarray, label: Labeller) -> None:
    """Check a dump's per-contact periodic flags against the minimum image.

    A contact crosses a periodic boundary exactly when the separation of the
    two centres exceeds half the box length on some periodic axis.

    Parameters
    ----------
    snapshot : Snapshot
        With ``box`` and ``periodic``; positions as the particle file gives them.
    flags : (M,) float64
        1 (crossing) or 0 per pair contact.
    label : Labeller
        Names the file line of a pair contact.

    Raises
    ------
    InputError
        At the first contact whose flag disagrees with the geometry.
    """
    lengths = np.where(snapshot.periodic, snapshot.box[:, 1] - snapshot.box[:, 0], np.inf)
    separation = snapshot.positions[snapshot.pairs[:, 1]] - snapshot.positions[snapshot.pairs[:, 0]]
    crossing = np.any(np.abs(separation) > 0.5 * lengths, axis=1)
    bad = np.flatnonzero(crossing != (flags != 0))
    if bad.size:
        k = bad[0]
        first, second = snapshot.ids[snapshot.pairs[k]]
        geometry = "cross" if crossing[k] else "do not cross"
        raise InputError(
            f"{label(int(k))}: periodic flag {flags[k]:g}, but particles {first} and {second} "
            f"(separation {np.round(separation[k], 9).tolist()} m, periodic box lengths "
            f"{(snapshot.box[:, 1] - snapshot.box[:, 0]).tolist()} m, periodic axes {snapshot.periodic.tolist()}) "
            f"{geometry} a periodic boundary: the particle file, the contact file and the box do not describe one state"
        )
