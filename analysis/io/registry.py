"""The readers by format name: `READERS` (``analysis.io.READERS``), what ``forcechains analyze --format`` offers.

Each `Reader` reads two files (particles, contacts) into one `analysis.Snapshot`
and, for formats with frames, iterates them. Every reader takes the same
positional pair ``(particles, contacts)`` and the keyword options its
`Reader.options` lists; the frame iterators also take ``timesteps``
(a collection of int: only those frames). The conformance suite
(``tests/analysis/io/test_conformance.py``) runs every registered reader, so a
reader added here without a route there fails the suite.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from ..snapshot import Snapshot
from .assemble import Frame
from .csvfile import read_csv
from .lammps import iter_lammps_frames, read_lammps
from .liggghts import iter_liggghts_frames, read_liggghts
from .mdanalysis import iter_mdanalysis_frames, read_mdanalysis

@dataclass(frozen=True)
class Reader:
    """One file format: its reader, its frame iterator (None for a one-frame format) and a line about it.

    Attributes
    ----------
    name : str
        The ``--format`` name.
    read : callable
        ``read(particles, contacts, **options) -> Snapshot``.
    frames : callable or None
        ``frames(particles, contacts, timesteps=None, **options) -> iterator of Frame``.
    about : str
        What the format is, in one line.
    """

    name: str
    read: Callable[..., Snapshot]
    frames: Callable[..., Iterator[Frame]] | None
    about: str

    @property
    def options(self) -> tuple[str, ...]:
        """The keyword options of `read`: its parameters after the two files."""
        import inspect  # 30 ms at import, only here: not on every reader's path

        return tuple(inspect.signature(self.read).parameters)[2:]


READERS: dict[str, Reader] = {reader.name: reader for reader in (
    Reader("csv", read_csv, None, "the CSV interchange: particles.csv and contacts.csv (analysis.io.csvfile)"),
    Reader("lammps", read_lammps, iter_lammps_frames,
           "LAMMPS text dumps: a per-atom dump, dump local contacts, wall files (analysis.io.lammps)"),
    Reader("liggghts", read_liggghts, iter_liggghts_frames,
           "LIGGGHTS dumps: a per-atom dump, pair/gran/local and wall/gran/local (analysis.io.liggghts)"),
    Reader("mdanalysis", read_mdanalysis, iter_mdanalysis_frames,
           "a LAMMPS per-atom dump (or Universe) through MDAnalysis, contacts as lammps (analysis.io.mdanalysis)"),
)}
"""Format name -> `Reader`, in the order ``--format`` lists them."""
