"""Numeric CSV tables with a header line, read at C speed, with errors that name the line."""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...errors import InputError
from ...snapshot import Labeller

if TYPE_CHECKING:
    import pyarrow as pa


def line_of_row(path: Path, row: int, header_lines: int = 1) -> int:
    """1-based line number of data row `row` (0-based), skipping blank lines as numpy does.

    Only called to word an error message, so it may read the file again.
    """
    with open(path, encoding="utf-8", errors="replace") as handle:
        seen = -1
        for number, line in enumerate(handle, start=1):
            if number <= header_lines or not line.strip():
                continue
            seen += 1
            if seen == row:
                return number
    return header_lines + row + 1


def read_header(path: Path, delimiter: str = ",") -> list[str]:
    """Column names of the first line.

    Raises
    ------
    InputError
        If the file is missing or empty.
    """
    try:
        with open(path, encoding="utf-8") as handle:
            first = handle.readline()
    except OSError as error:
        raise InputError(f"{path}: cannot read: {error.strerror}") from None
    if not first.strip():
        raise InputError(f"{path}: empty file (expected a header line)")
    return [name.strip() for name in first.split(delimiter)]


def require_columns(path: Path, header: list[str], names: list[str]) -> list[int]:
    """Positions of `names` in `header`; InputError naming what is missing."""
    missing = [name for name in names if name not in header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)} (header has: {','.join(header)})")
    return [header.index(name) for name in names]


def read_columns(path: Path, header: list[str], names: list[str], delimiter: str = ",") -> np.ndarray:
    """The columns `names` of all data rows as float64, shape (rows, len(names)).

    The fast route is pyarrow's multithreaded CSV reader. Whatever it
    refuses (a row of another width than the header, text in a number,
    padding it does not accept) goes to `numpy.loadtxt`, which either reads
    the file or words the error with its line. Blank lines are skipped.

    Raises
    ------
    InputError
        Naming the missing columns, or the line and the problem.
    """
    import pyarrow as pa  # on first use: a command that reads no text does not load it
    positions = require_columns(path, header, names)
    try:
        table = _arrow_table(path, header, names, delimiter, null_values=[])
        return np.column_stack([table.column(name).to_numpy() for name in names]).reshape(-1, len(names))
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return _read_columns_numpy(path, positions, len(header), delimiter)


def _arrow_table(path: Path, header: list[str], names: list[str], delimiter: str, null_values: list[str]) -> pa.Table:
    """The columns `names` as float64 through pyarrow's CSV reader; cells equal to one of `null_values` are null.

    Raises
    ------
    pyarrow.ArrowInvalid, pyarrow.ArrowTypeError
        What pyarrow refuses (the callers fall back to NumPy, which words the error).
    """
    import pyarrow as pa  # on first use: a command that reads no text does not load it
    import pyarrow.csv as pa_csv
    return pa_csv.read_csv(
        path,
        read_options=pa_csv.ReadOptions(column_names=header, skip_rows=1),
        parse_options=pa_csv.ParseOptions(delimiter=delimiter),
        convert_options=pa_csv.ConvertOptions(
            include_columns=names,
            column_types={name: pa.float64() for name in names},
            null_values=null_values,
            strings_can_be_null=False,
        ),
    )


def read_columns_with_empty(
    path: Path, header: list[str], names: list[str], may_be_empty: list[str], delimiter: str = ","
) -> tuple[np.ndarray, np.ndarray]:
    """`read_columns`, where a cell of the columns `may_be_empty` may also be empty (or white space).

    Returns
    -------
    values : (rows, len(names)) float64
        NaN in the empty cells.
    empty : (rows, len(may_be_empty)) bool
        The empty cells of the columns `may_be_empty`.

    Raises
    ------
    InputError
        As `read_columns` for the other columns; naming the line of a cell of
        `may_be_empty` that is neither empty nor a number.
    """
    import pyarrow as pa  # on first use: a command that reads no text does not load it
    require_columns(path, header, names)
    others = [name for name in names if name not in may_be_empty]
    try:
        table = _arrow_table(path, header, names, delimiter, null_values=[""])
        if any(table.column(name).null_count for name in others):
            raise pa.ArrowInvalid("an empty cell where a value is required")
        columns = {name: table.column(name).to_numpy(zero_copy_only=False) for name in names}
        empty = {name: table.column(name).is_null().to_numpy(zero_copy_only=False) for name in may_be_empty}
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # the numpy route words the error, or reads the file
        columns = dict(zip(others, read_columns(path, header, others, delimiter).T))
        cells, blank = _cells_or_empty(path, [header.index(name) for name in may_be_empty], delimiter)
        columns |= dict(zip(may_be_empty, cells.T))
        empty = dict(zip(may_be_empty, blank.T))
    rows = next(iter(columns.values())).shape[0]
    return (np.column_stack([columns[name] for name in names]).reshape(rows, len(names)),
            np.column_stack([empty[name] for name in may_be_empty]).reshape(rows, len(may_be_empty)))


def _cells_or_empty(path: Path, positions: list[int], delimiter: str) -> tuple[np.ndarray, np.ndarray]:
    """The cells at `positions` of every non-blank data line: float64 (NaN where empty) and the empty mask."""
    values, empty = [], []
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            if number == 1 or not line.strip():
                continue
            fields = line.rstrip("\n").split(delimiter)
            cells = [fields[k].strip() for k in positions]
            empty.append([not cell for cell in cells])
            try:
                values.append([float(cell) if cell else np.nan for cell in cells])
            except ValueError:
                text = next(cell for cell in cells if cell and not is_number(cell))
                raise InputError(f"{path}, line {number}: could not convert string {text!r} to float64") from None
    shape = (-1, len(positions))
    return np.array(values, dtype=np.float64).reshape(shape), np.array(empty, dtype=bool).reshape(shape)


def is_number(text: str) -> bool:
    """Whether `text` reads as a float (``float(text)`` succeeds)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_columns_numpy(path: Path, columns: list[int], width: int, delimiter: str) -> np.ndarray:
    wrong = _first_line_with_other_width(path, width, delimiter)
    if wrong:
        line, count = wrong
        raise InputError(f"{path}, line {line}: {count} values but the header names {width} columns")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data": zero rows is valid
            data = np.loadtxt(path, delimiter=delimiter, skiprows=1, usecols=columns, ndmin=2, comments=None)
    except ValueError as error:
        raise InputError(_explain(path, str(error))) from None
    return data.reshape(-1, len(columns))


def _first_line_with_other_width(path: Path, width: int, delimiter: str) -> tuple[int, int] | None:
    """(line, field count) of the first non-blank data line without `width` fields (error path only)."""
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            count = len(line.split(delimiter))
            if number > 1 and line.strip() and count != width:
                return number, count
    return None


def _explain(path: Path, message: str) -> str:
    row = re.search(r"at row (\d+)", message)
    if not row:
        return f"{path}: {message}"
    line = line_of_row(path, int(row.group(1)))
    text = re.sub(r"\s*at row \d+(, column \d+)?\.?", "", message).split(";")[0]
    return f"{path}, line {line}: {text}"


def integer_column(values: np.ndarray, what: str, label: Labeller) -> np.ndarray:
    """Integers from a float column; InputError (placed by `label`) at the first NaN or fraction.

    An integer column (the dump reader's fast route, `analysis.io.text.blocks`) is returned as int64 as it is.
    """
    if values.dtype.kind in "iu":
        return values.astype(np.int64, copy=False)
    bad = np.flatnonzero(~np.isfinite(values) | (values != np.round(values)))
    if bad.size:
        raise InputError(f"{label(int(bad[0]))}: {what} must be an integer, got {values[bad[0]]!r}")
    return values.astype(np.int64)


def ids_to_indices(ids: np.ndarray, wanted: np.ndarray, label: Labeller) -> np.ndarray:
    """Indices into `ids` of the integer ids `wanted`; InputError at the first unknown one.

    A lookup table when the ids are dense (LAMMPS numbers atoms 1..N),
    binary search otherwise.
    """
    high = ids.max()
    if ids.min() >= 0 and high < 4 * ids.size + 1024:
        table = np.full(high + 2, -1, dtype=np.int64)
        table[ids] = np.arange(ids.size)
        found = table[np.where((wanted >= 0) & (wanted <= high), wanted, high + 1)]
    else:
        order = np.argsort(ids, kind="stable")
        position = np.searchsorted(ids[order], wanted).clip(max=ids.size - 1)
        found = np.where(ids[order][position] == wanted, order[position], -1)
    unknown = np.flatnonzero(found < 0)
    if unknown.size:
        k = int(unknown[0])
        raise InputError(f"{label(k)}: particle id {wanted[k]} is not in the particle file")
    return found


def file_lines(path: Path, rows: np.ndarray | None = None) -> Labeller:
    """A labeller naming the line of data row k (or of row ``rows[k]``) of a CSV file."""
    return lambda k: f"{path}, line {line_of_row(path, int(k if rows is None else rows[k]))}"
