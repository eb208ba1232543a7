"""Numeric text tables with a header line, read at C speed with clear errors."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError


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


def _first_line_with_fields(path: Path, count: int, delimiter: str = ",") -> int:
    """1-based number of the first data line with exactly `count` fields (error path only)."""
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            if number > 1 and line.strip() and len(line.split(delimiter)) == count:
                return number
    return 0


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


def read_columns(path: Path, columns: list[int], width: int, delimiter: str = ",") -> np.ndarray:
    """Read the given columns of all data rows as float64, shape (rows, len(columns)).

    `width` is the header's column count: every row must have that many.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data": zero rows is valid
            data = np.loadtxt(path, delimiter=delimiter, skiprows=1, usecols=columns, ndmin=2, comments=None)
        if data.size:
            _check_width(path, width, delimiter)
    except ValueError as error:
        raise InputError(_explain(path, str(error))) from None
    return data.reshape(-1, len(columns))


def _check_width(path: Path, width: int, delimiter: str) -> None:
    """numpy reads the chosen columns only; a row of another width is still an error."""
    row_width = np.loadtxt(path, delimiter=delimiter, skiprows=1, max_rows=1, dtype=str, comments=None, ndmin=1).size
    if row_width != width:
        raise InputError(f"{path}, line {line_of_row(path, 0)}: {row_width} values but the header names {width} columns")


def _explain(path: Path, message: str) -> str:
    row = re.search(r"at row (\d+)", message)
    if not row:
        return f"{path}: {message}"
    short = re.search(r"invalid column index \d+ at row \d+ with (\d+) columns", message)
    if short:
        line = _first_line_with_fields(path, int(short.group(1)))
        return f"{path}, line {line}: only {short.group(1)} values, fewer than the header's columns"
    line = line_of_row(path, int(row.group(1)))
    text = re.sub(r"\s*at row \d+(, column \d+)?\.?", "", message).split(";")[0]
    return f"{path}, line {line}: {text}"


def integer_ids(path: Path, values: np.ndarray, name: str) -> np.ndarray:
    """Integer ids from a float column, rejecting NaN and fractions with the line."""
    bad = np.flatnonzero(~np.isfinite(values) | (values != np.round(values)))
    if bad.size:
        raise InputError(f"{path}, line {line_of_row(path, int(bad[0]))}: {name} must be an integer, got {values[bad[0]]!r}")
    return values.astype(np.int64)
