"""The header of one frame of a LAMMPS text dump, and the places of its lines (for messages).

`analysis.io.text.dump` parses headers into `FrameHeader`; `analysis.io.text.blocks`
reads the data rows a header points at.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...snapshot import Labeller
from .table import line_of_row

AXES = ("x", "y", "z")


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
    flags : tuple of str or None
        The boundary flags per axis as written (``("pp", "ff", "fm")``);
        None for a header without them.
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
    flags: tuple[str, ...] | None
    kind: str
    columns: tuple[str, ...]
    start: int
    end: int
    offset: int
    count_offset: int

    def row_label(self) -> Labeller:
        """Maps a data row (0-based) to ``"file, line L"`` (reads the file again: messages only)."""
        return lambda row: f"{self.path}, line {line_of_row(self.path, row, line_number(self.path, self.start) - 1)}"


def line_number(path: Path, offset: int) -> int:
    """1-based line number of the line holding byte `offset` (messages only)."""
    with open(path, "rb") as handle:
        return handle.read(offset).count(b"\n") + 1


def place(path: Path, offset: int, lines_after: int = 0) -> str:
    """``"file, line L"`` for the line holding byte `offset`, or `lines_after` lines below it."""
    return f"{path}, line {line_number(path, offset) + lines_after}"
