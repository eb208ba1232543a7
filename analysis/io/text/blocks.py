"""The data block of a dump frame, parsed piece by piece straight into its final arrays.

A frame's rows (`analysis.io.text.header.FrameHeader` ``start`` to ``end`` in the
memory-mapped file) go through pyarrow's CSV reader with a space delimiter
`CHUNK_BYTES` of text at a time (less on several threads, `_read_arrow`),
each piece cut at a line end, its tables in pyarrow's system-allocator pool
(its default, mimalloc, kept 17 MB of freed pieces resident after a
400k-particle read). The wanted columns of each piece are copied into
arrays of the announced row count,
given by the caller (a column of a ``(rows, d)`` array, say) or allocated
here, and the piece's table is dropped; the file pages read are released
from the process (``MADV_DONTNEED``: the page cache keeps them, the resident
size does not), so that reading costs the final arrays plus one piece.

Columns asked for as integers are parsed as int64 when every value of the
block is an integer literal; otherwise the block is read again with them as
float64 (the caller checks and converts those, `analysis.io.text.table.integer_column`).
Blocks pyarrow refuses (padded columns from ``dump_modify format``, a row of
another width, text in a number) go to `numpy.loadtxt`, which reads them or
words the error with the file line.
"""

from __future__ import annotations

import mmap
import re
import warnings
from collections.abc import Collection, Iterator
from typing import TYPE_CHECKING

import numpy as np

from ...errors import InputError
from .header import FrameHeader, line_number

if TYPE_CHECKING:
    import pyarrow as pa

TRAILING_COLUMN = "\x00trailing"
"""Name of the empty field after a row's trailing space (LAMMPS ends each row with one)."""
BLOCK_SIZE = 1 << 20
"""Bytes per pyarrow parsing batch."""
CHUNK_BYTES = 1 << 23
"""Bytes of text per pyarrow call on one thread: the parse buffers a reading holds at once (on several threads:
two blocks per call, one per thread, at most this)."""
_RELEASE = getattr(mmap, "MADV_DONTNEED", None)


def allocate(shape: int | tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """`numpy.empty` with its pages touched at once: faulting them in row by row while parsing costs more CPU."""
    array = np.empty(shape, dtype)
    array.fill(0)
    return array


def read_block(
    data: mmap.mmap, buffer: pa.Buffer, header: FrameHeader, names: list[str], out: dict[str, np.ndarray] | None = None,
    integers: Collection[str] = (),
) -> tuple[dict[str, np.ndarray], int]:
    """The columns `names` of the frame's rows, and the number of rows the block has.

    Parameters
    ----------
    data : mmap.mmap
        The whole dump file, mapped.
    buffer : pyarrow.Buffer
        Over `data` (``pyarrow.py_buffer(data)``), sliced for pyarrow without copies.
    header : FrameHeader
        The frame; its ``start`` to ``end`` bytes are the rows.
    names : list of str
        Columns of ``header.columns`` to read.
    out : dict of str to (header.count,) float64 array, optional
        Where to put some of the columns (views are fine, e.g. ``positions[:, 0]``).
    integers : collection of str
        Columns of `names` not in `out` to give as int64 where the block
        holds integer literals only.

    Returns
    -------
    columns : dict of str to (header.count,) array
        The arrays of `out`, filled, and new ones for the other names:
        float64, or int64 for `integers` read as such. Only meaningful when
        `rows` equals ``header.count``.
    rows : int
        Rows found in the block.

    Raises
    ------
    InputError
        For a row of another width than the header, or a value that is not a number.
    """
    import pyarrow as pa  # on first use: a command that reads no text does not load it
    out = dict(out or {})
    for attempt in (tuple(integers), ()):
        columns = {name: out.get(name, allocate(header.count, np.int64 if name in attempt else np.float64))
                   for name in names}
        try:
            return columns, _read_arrow(data, buffer, header, names, columns, set(attempt))
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            if not attempt:
                break
    columns = _parse_block_numpy(header, data[header.start : header.end], names)
    for name, values in columns.items():
        if name in out and values.shape == out[name].shape:
            out[name][:] = values
    return {name: out.get(name, values) for name, values in columns.items()}, next(iter(columns.values())).shape[0]


def _read_arrow(data: mmap.mmap, buffer: pa.Buffer, header: FrameHeader, names: list[str],
                columns: dict[str, np.ndarray], integers: set[str]) -> int:
    """The fast route: every piece through pyarrow into `columns`; the number of rows (also beyond the count).

    With more than one thread in pyarrow's pool (the cores, or
    ``OMP_NUM_THREADS``) each piece is two of its blocks, parsed on two
    threads: on 2 free cores a 2M-particle read takes 1.8 s instead of 2.4
    s, for about 10 MB more at its peak at 400k particles (two blocks,
    where pieces of `CHUNK_BYTES` on threads held 17 MB more). On one thread
    a piece is `CHUNK_BYTES`: pieces of two blocks took 3.0 s there.
    """
    import pyarrow as pa  # on first use: a command that reads no text does not load it
    import pyarrow.csv as pa_csv
    first = data[header.start : min(header.start + 4096, header.end)].partition(b"\n")[0]
    threads = pa.cpu_count() > 1
    size = min(CHUNK_BYTES, 2 * BLOCK_SIZE) if threads else CHUNK_BYTES
    read_options = pa_csv.ReadOptions(
        column_names=list(header.columns) + ([TRAILING_COLUMN] if first.endswith(b" ") else []), block_size=BLOCK_SIZE,
        use_threads=threads,
    )
    convert_options = pa_csv.ConvertOptions(
        include_columns=names,
        column_types={name: pa.int64() if name in integers else pa.float64() for name in names},
        null_values=[],
        strings_can_be_null=False,
    )
    rows, pool = 0, pa.system_memory_pool()
    for start, stop in _pieces(data, header.start, header.end, size):
        table = pa_csv.read_csv(pa.BufferReader(buffer.slice(start, stop - start)), read_options=read_options,
                                parse_options=pa_csv.ParseOptions(delimiter=" "), convert_options=convert_options,
                                memory_pool=pool)
        for name in names:
            _store(table.column(name), columns[name], rows)
        rows += table.num_rows
        del table
        _release_pages(data, start, stop)
    pool.release_unused()
    return rows


def _pieces(data: mmap.mmap, start: int, end: int, size: int) -> Iterator[tuple[int, int]]:
    """Byte ranges of at most about `size` covering ``start:end``, each ending at a line end (or `end`)."""
    while start < end:
        stop = end if end - start <= size else data.rfind(b"\n", start, start + size) + 1
        if stop <= start:  # a line longer than a piece
            stop = min(end, data.find(b"\n", start + size) + 1 or end)
        yield start, stop
        start = stop


def _store(column: pa.ChunkedArray, target: np.ndarray, row: int) -> None:
    """Copy `column` into ``target[row:]``, as far as it reaches (rows beyond it are only counted)."""
    for chunk in column.chunks:
        if row >= target.shape[0]:
            return
        values = chunk.to_numpy()[: target.shape[0] - row]
        target[row : row + values.shape[0]] = values
        row += len(chunk)


def _release_pages(data: mmap.mmap, start: int, stop: int) -> None:
    """Drop the mapped pages of ``start:stop`` from the resident set (they stay in the page cache)."""
    if _RELEASE is None:
        return
    first = start - start % mmap.PAGESIZE
    data.madvise(_RELEASE, first, stop - first)


def release_pages(data: mmap.mmap) -> None:
    """Drop every mapped page of `data` from the resident set (after a scan of the file)."""
    if _RELEASE is not None and len(data):
        data.madvise(_RELEASE)


def _parse_block_numpy(header: FrameHeader, block: bytes, names: list[str]) -> dict[str, np.ndarray]:
    """What pyarrow refuses: `numpy.loadtxt`, or an InputError naming the line and the problem."""
    lines = block.decode("utf-8", errors="replace").splitlines()
    first_line = line_number(header.path, header.start)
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
        where = header.row_label()(int(row.group(1))) if row else str(header.path)
        reason = re.sub(r"\s*at row \d+(, column \d+)?\.?", "", str(error)).split(";")[0]
        raise InputError(f"{where}: {reason}") from None
    return dict(zip(names, data.reshape(-1, len(names)).T))
