"""LAMMPS text dumps, frame by frame: headers, and data blocks as float64 columns.

LAMMPS and LIGGGHTS write per-atom ``dump custom`` files and ``dump local``
files in one layout, frame after frame::

    ITEM: TIMESTEP              (ITEM: UNITS and ITEM: TIME may come first)
    4000
    ITEM: NUMBER OF ATOMS       (NUMBER OF ENTRIES in a dump local)
    415
    ITEM: BOX BOUNDS pp ff fm   (one lo/hi line per axis; triclinic boxes are refused)
    0 0.146
    ...
    ITEM: ATOMS id type x y z radius ...   (ITEM: ENTRIES c_pl[1] c_pl[2] ... in a dump local)
    <one row per atom or contact>

Box bounds come from ``BOX BOUNDS``; an axis is periodic exactly when its
boundary flag is ``pp`` (``f``, ``s``, ``m`` are not periodic). A header
without flags (old LAMMPS) counts as non-periodic.

`DumpFile` memory-maps the file and scans its frames lazily: only the frame
being read is parsed, piece by piece into its final arrays
(`analysis.io.text.blocks`), and the pages of the file it went through are
released from the resident set after a scan or a parse.
"""

from __future__ import annotations

import mmap
from collections.abc import Collection, Iterator
from pathlib import Path

import numpy as np

from ...errors import InputError
from .blocks import read_block, release_pages
from .header import AXES, FrameHeader, place
from .table import require_columns

class DumpFile:
    """A LAMMPS text dump, memory-mapped; its frames are scanned lazily.

    Use as a context manager; arrays returned by `read` stay valid after it
    closes.

    Raises
    ------
    InputError
        When the file cannot be read or is empty.
    """

    def __init__(self, path: str | Path) -> None:
        import pyarrow as pa  # on first use: a command that reads no text does not load it
        self.path = Path(path)
        try:
            with open(self.path, "rb") as handle:
                if handle.seek(0, 2) == 0:
                    raise InputError(f"{self.path}: empty file (expected an 'ITEM: TIMESTEP' header)")
                self._map = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
            self._buffer = pa.py_buffer(self._map)
        except OSError as error:
            raise InputError(f"{self.path}: cannot read: {error.strerror}") from None

    def __enter__(self) -> "DumpFile":
        return self

    def __exit__(self, *exc) -> None:
        self._buffer = None
        try:
            self._map.close()
        except BufferError:  # a pyarrow buffer still over the file: the mapping goes with the last one
            pass

    def headers(self) -> Iterator[FrameHeader]:
        """The frame headers in file order, each parsed when reached."""
        position = 0
        while position < len(self._map):
            header = self._parse_header(position)
            yield header
            position = header.end

    def read(
        self, header: FrameHeader, names: list[str], out: dict[str, np.ndarray] | None = None,
        integers: Collection[str] = (),
    ) -> dict[str, np.ndarray]:
        """The columns `names` of the frame's rows, each a (count,) array, float64 unless read as integers.

        Parameters
        ----------
        header : FrameHeader
            One of this file's frames.
        names : list of str
            Columns to read.
        out : dict of str to (count,) float64 array, optional
            Arrays (or views) to read some of the columns into; returned as they are.
        integers : collection of str
            Columns not in `out` to return as int64 where every value is an
            integer literal (else float64, see `analysis.io.text.blocks`).

        Raises
        ------
        InputError
            For a missing column, a row of another width than the header, a
            value that is not a number, or a row count other than announced.
        """
        require_columns(self.path, list(header.columns), names)
        columns, rows = read_block(self._map, self._buffer, header, names, out, integers)
        if rows != header.count:
            raise InputError(
                f"{place(self.path, header.count_offset, 1)}: NUMBER OF {header.kind} "
                f"says {header.count} but {rows} rows follow (truncated file?)"
            )
        return columns

    def _next_item(self, position: int) -> int:
        """Byte offset of the next line starting with ``ITEM:`` at or after `position`, else the file size."""
        data = self._map
        while (found := data.find(b"I", position)) >= 0:  # one byte is found at memchr speed, "ITEM:" is not
            if data[found : found + 5] == b"ITEM:" and (found == 0 or data[found - 1] == ord("\n")):
                break
            position = found + 1
        release_pages(data)
        return len(data) if found < 0 else found

    def _parse_header(self, position: int) -> FrameHeader:
        """The header of the frame whose first line starts at byte `position`."""
        items: dict[str, tuple[int, str, list[bytes]]] = {}
        self._map.seek(position)
        while True:
            offset = self._map.tell()
            text = self._map.readline().decode("utf-8", errors="replace").strip()
            if not text.startswith("ITEM:"):
                what = f"got {text[:60]!r}" if text else "the file ends inside the header"
                raise InputError(f"{place(self.path, offset)}: expected an 'ITEM:' line, {what}")
            name = text[5:].strip()
            key = _item_key(name)
            if key is None:  # the line naming the columns: ATOMS, ENTRIES or a dump_modify label
                break
            values = [self._map.readline() for _ in range(3 if key == "BOX BOUNDS" else 1)]
            if not all(value.strip() for value in values):
                raise InputError(f"{place(self.path, offset)}: the file ends inside ITEM: {name}")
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
            raise InputError(f"{place(path, columns_offset)}: no 'ITEM: {key}' before 'ITEM: {kind}'")
    count_offset, count_name, count_value = items["NUMBER OF"]
    if count_name != f"NUMBER OF {kind}":
        raise InputError(f"{place(path, count_offset)}: 'ITEM: {count_name}' but the rows are 'ITEM: {kind}'")
    box_offset, box_name, box_lines = items["BOX BOUNDS"]
    flags = box_name.split()[2:]
    if {"xy", "xz", "yz"} & set(flags):
        raise InputError(f"{place(path, box_offset)}: triclinic boxes are not supported ({box_name})")
    return FrameHeader(
        path=path,
        timestep=_integer(path, items["TIMESTEP"][0], items["TIMESTEP"][2][0], "timestep"),
        count=_integer(path, count_offset, count_value[0], "row count"),
        box=np.array([_bounds(path, box_offset, axis, line) for axis, line in enumerate(box_lines)]),
        periodic=np.array([flag == "pp" for flag in flags] if len(flags) == 3 else [False] * 3),
        flags=tuple(flags) if len(flags) == 3 else None,
        kind=kind,
        columns=columns,
        start=offsets[1],
        end=offsets[2],
        offset=offsets[0],
        count_offset=count_offset,
    )


def _integer(path: Path, offset: int, line: bytes, what: str) -> int:
    """The integer on the line after the header item at byte `offset`."""
    try:
        return int(line)
    except ValueError:
        raise InputError(f"{place(path, offset, 1)}: {what} must be an integer, got {line.strip()!r}") from None


def _bounds(path: Path, offset: int, axis: int, line: bytes) -> list[float]:
    """Lower and upper bound (m) of `axis` from its ``BOX BOUNDS`` line."""
    fields = line.split()
    try:
        return [float(fields[0]), float(fields[1])]
    except (ValueError, IndexError):
        raise InputError(
            f"{place(path, offset, 1 + axis)}: box bounds of {AXES[axis]} must be two numbers, got {line.strip()!r}"
        ) from None


def first_frame(path: str | Path) -> tuple[FrameHeader, dict[str, np.ndarray]]:
    """The header and every column of the first frame of a dump.

    Returns
    -------
    header : FrameHeader
    columns : dict of str to (count,) float64
        By the names of the ``ITEM: ATOMS`` / ``ITEM: ENTRIES`` line, in its order.

    Raises
    ------
    InputError
        As `DumpFile.read`.
    """
    with DumpFile(path) as dump:
        header = next(dump.headers())
        return header, dump.read(header, list(header.columns))
