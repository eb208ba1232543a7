"""LAMMPS text dumps: per-atom ``dump custom`` files and ``dump local`` contact files.

Both share one layout, frame after frame::

    ITEM: TIMESTEP              (ITEM: UNITS and ITEM: TIME may come first)
    4000
    ITEM: NUMBER OF ATOMS       (NUMBER OF ENTRIES in a dump local)
    415
    ITEM: BOX BOUNDS pp ff fm   (one lo/hi line per axis; triclinic boxes are refused)
    0 0.146
    ...
    ITEM: ATOMS id type x y z radius ...   (ITEM: ENTRIES c_pl[1] c_pl[2] ... in a dump local)
    <one row per atom or contact>

Particles (``ITEM: ATOMS``), any column order, other columns ignored:

* ``id``; ``radius`` (or ``diameter``), m;
* positions ``x y [z]``, or scaled ``xs ys [zs]``, unwrapped ``xu yu [zu]``
  or scaled unwrapped ``xsu ysu [zsu]`` (first style found in that order).
  Unwrapped positions are wrapped into the box on periodic axes. The data are
  3D exactly when the z column is present (a LAMMPS ``dimension 2`` run
  dumped with ``z`` is then a flat 3D set: use
  `analysis.projection.project_to_plane`);
* velocities ``vx vy [vz]``, m/s, where all are present.

Box bounds come from ``BOX BOUNDS``; an axis is periodic exactly when its
boundary flag is ``pp`` (``f``, ``s``, ``m`` are not periodic). A header
without flags (old LAMMPS) counts as non-periodic.

Contacts (any dump with named columns, ``dump local`` typically): a *column
mapping* says which columns hold each field, because ``dump local`` columns
carry user-chosen names. Fields:

=============  =====================================================  =======
field          meaning                                                needed
=============  =====================================================  =======
``id1``        id of the particle the force acts on                   always
``id2``        id of the other particle                               pairs
``fx fy fz``   force on ``id1`` due to ``id2`` (or the wall), N       always
``cx cy cz``   contact point, m                                       walls
``wall``       wall id, negative (a column or a constant)             walls
``periodic``   1 where the contact crosses a periodic boundary        no
``touching``   rows where this is 0 are not contacts (dropped)        no
=============  =====================================================  =======

(``fz``, ``cz`` only in 3D.) A mapping is written as a string,
``"id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[3],fy=c_pf[2]+c_pf[4]"``, or as a
small TOML file with the same keys (``fx = "c_pf[1]+c_pf[3]"``, or a list
of column names); a ``+`` sums columns (normal plus tangential force, as
``compute pair/local fx fy p1 p2`` of a granular pair style gives them) and a
number is a constant (``wall=-3``: every row of the file touches wall -3).
A field the mapping does not name is read from a column of its own name
(``id1``, ``fx``, ...), where the file has one.

Wall contacts come from a second file and mapping: either a ``dump local``
with a wall-id column or a constant wall id, or the per-atom ``contacts``
array of ``fix wall/gran`` in a per-atom dump
(``id1=id,touching=f_w[1],fx=f_w[2],fy=f_w[3],cx=f_w[5],cy=f_w[6],wall=-1``).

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

Multi-frame files are read lazily, one frame at a time (`iter_lammps_frames`):
the files are memory-mapped and only the frame being read is parsed. The
data block of a frame goes through pyarrow's multithreaded CSV reader with a
space delimiter; blocks it refuses (padded columns from ``dump_modify
format``, a row of another width, text in a number) go to `numpy.loadtxt`,
which reads them or words the error with the file line. SI units throughout
(LAMMPS ``units si``); other unit systems pass through unconverted.
"""

from __future__ import annotations

import mmap
import re
import tomllib
import warnings
from collections.abc import Collection, Generator, Iterator, Mapping
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv

from ..errors import InputError
from ..snapshot import Labeller, Snapshot, Where
from .table import ids_to_indices, integer_column, line_of_row, require_columns

AXES = ("x", "y", "z")
POSITION_STYLES = (("", False, False), ("u", False, True), ("s", True, False), ("su", True, True))
"""(column suffix, scaled, unwrapped), in the order they are looked for."""
FIELDS = ("id1", "id2", "fx", "fy", "fz", "cx", "cy", "cz", "wall", "periodic", "touching")
_TRAILING = "\x00trailing"  # name of the empty field after a row's trailing space
BLOCK_SIZE = 1 << 22  # bytes per pyarrow parsing task: 4 MiB measured fastest on 2 cores


# --------------------------------------------------------------------------- frames


@dataclass(frozen=True)
class FrameHeader:
    """The header of one frame of a dump, and where its data rows are.

    Attributes
    ----------
    path : Path
    timestep : int
    count : int
        Rows announced by ``NUMBER OF ATOMS`` / ``NUMBER OF ENTRIES``.
    box : (3, 2) float64, m
        Lower and upper bound per axis.
    periodic : (3,) bool
        Axes with boundary flags ``pp``.
    kind : str
        ``"ATOMS"``, ``"ENTRIES"`` or the label set by ``dump_modify label``.
    columns : tuple of str
        Column names of the ``ITEM: ATOMS`` / ``ITEM: ENTRIES`` line.
    start, end : int
        Byte range of the data rows.
    offset, count_offset : int
        Byte offsets of the frame's first header line and of its ``NUMBER
        OF`` line (for messages).
    """

    path: Path
    timestep: int
    count: int
    box: np.ndarray
    periodic: np.ndarray
    kind: str
    columns: tuple[str, ...]
    start: int
    end: int
    offset: int
    count_offset: int

    def row_label(self) -> Labeller:
        """Maps a data row (0-based) to ``"file, line L"`` (reads the file again: messages only)."""
        return lambda row: f"{self.path}, line {line_of_row(self.path, row, _line_number(self.path, self.start) - 1)}"


def _line_number(path: Path, offset: int) -> int:
    """1-based line number of the line holding byte `offset` (messages only)."""
    with open(path, "rb") as handle:
        return handle.read(offset).count(b"\n") + 1


def _at(path: Path, offset: int, lines_after: int = 0) -> str:
    """``"file, line L"`` for the line holding byte `offset`, or `lines_after` lines below it."""
    return f"{path}, line {_line_number(path, offset) + lines_after}"


class DumpFile:
    """A LAMMPS text dump, memory-mapped; its frames are scanned lazily.

    Use as a context manager; arrays returned by `read` stay valid after it
    closes.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            with open(self.path, "rb") as handle:
                if handle.seek(0, 2) == 0:
                    raise InputError(f"{self.path}: empty file (expected an 'ITEM: TIMESTEP' header)")
                self._map = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
            self._arrow = pa.memory_map(str(self.path))
        except OSError as error:
            raise InputError(f"{self.path}: cannot read: {error.strerror}") from None

    def __enter__(self) -> "DumpFile":
        return self

    def __exit__(self, *exc) -> None:
        self._map.close()
        self._arrow.close()

    def headers(self) -> Iterator[FrameHeader]:
        """The frame headers in file order, each parsed when reached."""
        position = 0
        while position < len(self._map):
            header = self._parse_header(position)
            yield header
            position = header.end

    def read(self, header: FrameHeader, names: list[str]) -> dict[str, np.ndarray]:
        """The columns `names` of the frame's rows, each a (count,) float64 array.

        Raises
        ------
        InputError
            For a missing column, a row of another width than the header, a
            value that is not a number, or a row count other than announced.
        """
        require_columns(self.path, list(header.columns), names)
        self._arrow.seek(header.start)
        columns = _parse_block(header, self._arrow.read_buffer(header.end - header.start), names)
        rows = columns[names[0]].shape[0]
        if rows != header.count:
            raise InputError(
                f"{_at(self.path, header.count_offset, 1)}: NUMBER OF {header.kind} "
                f"says {header.count} but {rows} rows follow (truncated file?)"
            )
        return columns

    def _next_item(self, position: int) -> int:
        """Byte offset of the next line starting with ``ITEM:`` at or after `position`, else the file size."""
        while (found := self._map.find(b"ITEM:", position)) > 0 and self._map[found - 1] != ord("\n"):
            position = found + 1
        return len(self._map) if found < 0 else found

    def _parse_header(self, position: int) -> FrameHeader:
        items: dict[str, tuple[int, str, list[bytes]]] = {}
        self._map.seek(position)
        while True:
            offset = self._map.tell()
            text = self._map.readline().decode("utf-8", errors="replace").strip()
            if not text.startswith("ITEM:"):
                what = f"got {text[:60]!r}" if text else "the file ends inside the header"
                raise InputError(f"{_at(self.path, offset)}: expected an 'ITEM:' line, {what}")
            name = text[5:].strip()
            key = _item_key(name)
            if key is None:  # the line naming the columns: ATOMS, ENTRIES or a dump_modify label
                break
            values = [self._map.readline() for _ in range(3 if key == "BOX BOUNDS" else 1)]
            if not all(v.strip() for v in values):
                raise InputError(f"{_at(self.path, offset)}: the file ends inside ITEM: {name}")
            items[key] = (offset, name, values)
        kind, *columns = name.split()
        start = self._map.tell()
        return _header(self.path, items, kind, tuple(columns), (position, start, self._next_item(start)), offset)


def _item_key(name: str) -> str | None:
    """The header item `name` is (``"TIMESTEP"``, ``"NUMBER OF"``, ...), None for the column line."""
    if name in ("TIMESTEP", "TIME", "UNITS"):
        return name
    return next((key for key in ("NUMBER OF", "BOX BOUNDS") if name.startswith(key)), None)


def _header(
    path: Path, items: dict, kind: str, columns: tuple[str, ...], offsets: tuple[int, int, int], columns_offset: int
) -> FrameHeader:
    """A `FrameHeader` from the raw header items and the byte offsets (frame, data start, data end)."""
    for key in ("TIMESTEP", "NUMBER OF", "BOX BOUNDS"):
        if key not in items:
            raise InputError(f"{_at(path, columns_offset)}: no 'ITEM: {key}' before 'ITEM: {kind}'")
    count_offset, count_name, count_value = items["NUMBER OF"]
    if count_name != f"NUMBER OF {kind}":
        raise InputError(f"{_at(path, count_offset)}: 'ITEM: {count_name}' but the rows are 'ITEM: {kind}'")
    box_offset, box_name, box_lines = items["BOX BOUNDS"]
    flags = box_name.split()[2:]
    if {"xy", "xz", "yz"} & set(flags):
        raise InputError(f"{_at(path, box_offset)}: triclinic boxes are not supported ({box_name})")
    return FrameHeader(
        path=path,
        timestep=_integer(path, items["TIMESTEP"][0], items["TIMESTEP"][2][0], "timestep"),
        count=_integer(path, count_offset, count_value[0], "row count"),
        box=np.array([_bounds(path, box_offset, k, line) for k, line in enumerate(box_lines)]),
        periodic=np.array([flag == "pp" for flag in flags] if len(flags) == 3 else [False] * 3),
        kind=kind,
        columns=columns,
        start=offsets[1],
        end=offsets[2],
        offset=offsets[0],
        count_offset=count_offset,
    )


def _integer(path: Path, offset: int, line: bytes, what: str) -> int:
    try:
        return int(line)
    except ValueError:
        raise InputError(f"{_at(path, offset, 1)}: {what} must be an integer, got {line.strip()!r}") from None


def _bounds(path: Path, offset: int, axis: int, line: bytes) -> list[float]:
    fields = line.split()
    try:
        return [float(fields[0]), float(fields[1])]
    except (ValueError, IndexError):
        raise InputError(
            f"{_at(path, offset, 1 + axis)}: box bounds of {AXES[axis]} must be two numbers, got {line.strip()!r}"
        ) from None


def _parse_block(header: FrameHeader, block: pa.Buffer, names: list[str]) -> dict[str, np.ndarray]:
    """Columns `names` of the rows in `block` (zero-copy over the mapped file), float64: pyarrow, else numpy."""
    first = block.slice(0, min(4096, block.size)).to_pybytes().partition(b"\n")[0]
    column_names = list(header.columns) + ([_TRAILING] if first.endswith(b" ") else [])
    try:
        return _parse_block_arrow(block, column_names, names)
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return _parse_block_numpy(header, block.to_pybytes(), names)


def _parse_block_arrow(block: pa.Buffer, column_names: list[str], names: list[str]) -> dict[str, np.ndarray]:
    table = pa_csv.read_csv(
        pa.BufferReader(block),
        read_options=pa_csv.ReadOptions(column_names=column_names, block_size=BLOCK_SIZE),
        parse_options=pa_csv.ParseOptions(delimiter=" "),
        convert_options=pa_csv.ConvertOptions(
            include_columns=names,
            column_types={name: pa.float64() for name in names},
            null_values=[],
            strings_can_be_null=False,
        ),
    )
    return {name: table.column(name).to_numpy() for name in names}


def _parse_block_numpy(header: FrameHeader, block: bytes, names: list[str]) -> dict[str, np.ndarray]:
    lines = block.decode("utf-8", errors="replace").splitlines()
    first_line = _line_number(header.path, header.start)
    width = len(header.columns)
    for k, line in enumerate(lines):
        count = len(line.split())
        if count and count != width:
            raise InputError(
                f"{header.path}, line {first_line + k}: {count} values but ITEM: {header.kind} names {width} columns"
            )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(lines, usecols=[header.columns.index(n) for n in names], ndmin=2, comments=None)
    except ValueError as error:
        row = re.search(r"at row (\d+)", str(error))
        place = header.row_label()(int(row.group(1))) if row else str(header.path)
        reason = re.sub(r"\s*at row \d+(, column \d+)?\.?", "", str(error)).split(";")[0]
        raise InputError(f"{place}: {reason}") from None
    return dict(zip(names, data.reshape(-1, len(names)).T))


# --------------------------------------------------------------------------- column mappings


@dataclass(frozen=True)
class Source:
    """A contact field as ``scale * (sum of columns) + offset``; no columns: the constant `offset`."""

    columns: tuple[str, ...] = ()
    scale: float = 1.0
    offset: float = 0.0


class ColumnSource(Protocol):
    """Anything that tells, for a frame header, where each contact field comes from."""

    def resolve(self, header: FrameHeader) -> dict[str, Source]: ...


@dataclass(frozen=True)
class ColumnMap:
    """A named column mapping of a contact file (see the module docstring).

    Attributes
    ----------
    fields : dict of str to Source
        Fields not in it are read from the column of their own name, where
        the file has one.
    """

    fields: Mapping[str, Source]

    def resolve(self, header: FrameHeader) -> dict[str, Source]:
        """Each field's source: the mapping's, else a column of `header` with the field's name."""
        return {name: Source((name,)) for name in FIELDS if name in header.columns} | dict(self.fields)


ColumnSpec = str | Path | Mapping[str, object] | ColumnSource | None
"""A column mapping as the readers accept it: string, TOML path, dict, `ColumnMap` or other `ColumnSource`."""


def parse_columns(spec: str | Path | Mapping[str, object] | ColumnMap | None) -> ColumnMap:
    """A `ColumnMap` from a ``--columns`` string, a TOML file, a dict, or None (names as they are).

    A string ending in ``.toml`` (or a Path) is a file; any other string is
    ``field=column[+column...],field=number,...``.

    Raises
    ------
    InputError
        For an unknown field, an empty value or an unreadable TOML file.
    """
    if spec is None:
        return ColumnMap({})
    if isinstance(spec, ColumnMap):
        return spec
    if isinstance(spec, Path) or (isinstance(spec, str) and spec.endswith(".toml")):
        try:
            with open(spec, "rb") as handle:
                spec = tomllib.load(handle)
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise InputError(f"{spec}: cannot read the column mapping: {error}") from None
    elif isinstance(spec, str):
        entries = [entry.partition("=") for entry in spec.split(",") if entry.strip()]
        bad = [key for key, eq, _ in entries if not eq]
        if bad:
            raise InputError(f"column mapping: expected field=column, got {bad[0].strip()!r}")
        spec = {key.strip(): value.strip() for key, _, value in entries}
    return ColumnMap({field: _source(field, value) for field, value in spec.items()})


def _source(field: str, value: object) -> Source:
    if field not in FIELDS:
        raise InputError(f"column mapping: unknown field {field!r} (fields: {', '.join(FIELDS)})")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Source(offset=float(value))
    columns = [c.strip() for c in (value.split("+") if isinstance(value, str) else map(str, value))]
    if not columns or not all(columns):
        raise InputError(f"column mapping: no column given for {field!r}")
    if len(columns) == 1 and _is_number(columns[0]):
        return Source(offset=float(columns[0]))
    return Source(tuple(columns))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _fields(
    dump: DumpFile, header: FrameHeader, columns: ColumnSource, required: list[str], optional: list[str]
) -> dict[str, np.ndarray]:
    """The contact fields of one frame, float64 arrays of the frame's rows."""
    sources = columns.resolve(header)
    missing = [name for name in required if name not in sources]
    if missing:
        raise InputError(
            f"{dump.path}: the column mapping gives no {', '.join(missing)} "
            f"(ITEM: {header.kind} has: {' '.join(header.columns)}); pass a mapping, e.g. "
            f"'{','.join(f'{m}=COLUMN' for m in missing)}'"
        )
    wanted = {name: sources[name] for name in required + optional if name in sources}
    names = list(dict.fromkeys(c for source in wanted.values() for c in source.columns))
    if not names:
        raise InputError(f"{dump.path}: the column mapping names no column of the file, only constants")
    table = dump.read(header, names)
    return {name: _evaluate(source, table, header.count) for name, source in wanted.items()}


def _evaluate(source: Source, table: dict[str, np.ndarray], rows: int) -> np.ndarray:
    """``scale * sum(columns) + offset`` over `rows` rows."""
    if not source.columns:
        return np.full(rows, source.offset)
    total = sum((table[c] for c in source.columns[1:]), table[source.columns[0]])
    return total if (source.scale, source.offset) == (1.0, 0.0) else total * source.scale + source.offset


# --------------------------------------------------------------------------- snapshots


class Frame(NamedTuple):
    """One frame of a multi-frame dump: its timestep and its validated `Snapshot`."""

    timestep: int
    snapshot: Snapshot


def iter_lammps_frames(
    particles: str | Path,
    contacts: str | Path | None = None,
    columns: ColumnSpec = None,
    walls: str | Path | None = None,
    wall_columns: ColumnSpec = None,
    timesteps: Collection[int] | None = None,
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
        Column mapping of `contacts` (module docstring); None: fields read
        from columns of their own names.
    walls : path, optional
        Wall contacts, with the same timesteps.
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
        Naming the file, the line and the problem (see `DumpFile.read`,
        `Snapshot.validate`), or frames of the files that do not match.
    """
    pair_map, wall_map = _column_source(columns), _column_source(wall_columns)
    with ExitStack() as stack:
        atoms = stack.enter_context(DumpFile(particles))
        files = ((contacts, "pairs"), (walls, "walls"))
        others = [(stack.enter_context(DumpFile(path)), kind) for path, kind in files if path is not None]
        streams = [dump.headers() for dump, _ in others]
        for header in atoms.headers():
            partners = [_partner(header, dump, stream) for (dump, _), stream in zip(others, streams)]
            if timesteps is not None and header.timestep not in timesteps:
                continue
            parts = {kind: (dump, partner) for (dump, kind), partner in zip(others, partners)}
            snapshot = assemble(particle_fields(atoms, header), header.row_label(), parts, pair_map, wall_map)
            yield Frame(header.timestep, snapshot)


def read_lammps(
    particles: str | Path,
    contacts: str | Path | None = None,
    columns: ColumnSpec = None,
    walls: str | Path | None = None,
    wall_columns: ColumnSpec = None,
    timestep: int | None = None,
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


def with_contacts(
    fields: dict[str, np.ndarray],
    particle_label: Labeller,
    timestep: int,
    contacts: str | Path | None = None,
    columns: ColumnSpec = None,
    walls: str | Path | None = None,
    wall_columns: ColumnSpec = None,
) -> Snapshot:
    """A validated `Snapshot` of particles read elsewhere, with the contacts at `timestep`.

    Parameters
    ----------
    fields : dict
        `Snapshot` keyword arguments of the particles (see `particle_fields`).
    particle_label : Labeller
        Names the place of a particle row in its source.
    timestep : int
        The frame of the contact files to use (the first with this timestep).
    contacts, columns, walls, wall_columns
        As in `iter_lammps_frames`.

    Returns
    -------
    Snapshot

    Raises
    ------
    InputError
        As `iter_lammps_frames`, or when a contact file has no frame at `timestep`.
    """
    with ExitStack() as stack:
        parts = {}
        for path, kind in ((contacts, "pairs"), (walls, "walls")):
            if path is not None:
                dump = stack.enter_context(DumpFile(path))
                header = next((h for h in dump.headers() if h.timestep == timestep), None)
                if header is None:
                    raise InputError(f"{path}: no frame at timestep {timestep}")
                parts[kind] = (dump, header)
        return assemble(fields, particle_label, parts, _column_source(columns), _column_source(wall_columns))


def _column_source(spec: ColumnSpec) -> ColumnSource:
    return parse_columns(spec) if spec is None or isinstance(spec, (str, Path, Mapping)) else spec


def first_snapshot(frames: Generator[Frame, None, None], particles: str | Path, timestep: int | None) -> Snapshot:
    """The snapshot of the first of `frames` (already filtered to `timestep`); the rest stay unread."""
    for frame in frames:
        frames.close()
        return frame.snapshot
    raise InputError(f"{particles}: no frame at timestep {timestep}")


def _partner(header: FrameHeader, dump: DumpFile, stream: Iterator[FrameHeader]) -> FrameHeader:
    other = next(stream, None)
    if other is None:
        raise InputError(f"{dump.path}: has no frame for timestep {header.timestep} of {header.path}")
    if other.timestep != header.timestep:
        raise InputError(
            f"{_at(dump.path, other.offset)}: frame at timestep {other.timestep}, "
            f"but the matching frame of {header.path} is at timestep {header.timestep}"
        )
    return other


@dataclass(frozen=True)
class _Contacts:
    """Contact fields of one frame (kept rows only) and the labeller of their file lines."""

    fields: dict[str, np.ndarray]
    label: Labeller

    def column(self, names: list[str]) -> np.ndarray:
        return np.column_stack([self.fields[name] for name in names])


def assemble(
    fields: dict[str, np.ndarray], particle_label: Labeller, parts: dict, pair_map: ColumnSource, wall_map: ColumnSource
) -> Snapshot:
    """A validated `Snapshot` from particle fields and the frames of the contact files.

    Parameters
    ----------
    fields : dict
        `Snapshot` keyword arguments of the particles (see `particle_fields`).
    particle_label : Labeller
        Names the file line of a particle row.
    parts : dict
        ``"pairs"`` and/or ``"walls"``: ``(DumpFile, FrameHeader)`` of the
        matching frame of each contact file.
    pair_map, wall_map : ColumnSource
        Column mappings of the pair and wall files.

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
    if "pairs" in parts:
        pairs = _contacts(*parts["pairs"], pair_map, ["id1", "id2", *force], [*point, "periodic"])
        fields.update(
            pairs=np.stack([_indices(ids, pairs.fields[k], pairs.label) for k in ("id1", "id2")], axis=1),
            forces=pairs.column(force),
            contact_points=pairs.column(point) if point[0] in pairs.fields else None,
        )
        where.pair = pairs.label
    else:
        fields.update(pairs=np.zeros((0, 2)), forces=np.zeros((0, d)))
    if "walls" in parts:
        walls = _contacts(*parts["walls"], wall_map, ["id1", *force, *point, "wall"], [])
        fields.update(
            wall_particles=_indices(ids, walls.fields["id1"], walls.label),
            wall_ids=integer_column(walls.fields["wall"], "wall id", walls.label),
            wall_forces=walls.column(force),
            wall_points=walls.column(point),
        )
        where.wall = walls.label
    snapshot = Snapshot(**fields).validate(where)
    if "pairs" in parts and "periodic" in pairs.fields:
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


def _contacts(
    dump: DumpFile, header: FrameHeader, columns: ColumnSource, required: list[str], optional: list[str]
) -> _Contacts:
    """Contact fields of one frame, rows with ``touching == 0`` dropped."""
    fields = _fields(dump, header, columns, required, optional + ["touching"])
    label = header.row_label()
    if "touching" not in fields:
        return _Contacts(fields, label)
    rows = np.flatnonzero(fields.pop("touching") != 0)
    return _Contacts({name: values[rows] for name, values in fields.items()}, lambda k: label(int(rows[k])))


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

