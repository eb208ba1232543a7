"""Readers, each returning an `analysis.Snapshot`; `READERS` names them (`analysis.io.registry`).

One module per file format: `csvfile` (the CSV interchange), `lammps`,
`liggghts` and `mdanalysis` (engine dumps). The engine readers share
`columns` (which column holds which contact field), `assemble` (the
snapshot of a per-atom frame and its contact frames) and `checks` (contact
ids and periodic flags against the particles); `text/` parses the files
themselves: `text.header` (a frame's header), `text.dump` (dump frames),
`text.blocks` (a data block parsed piece by piece into its final arrays),
`text.table` (numeric CSV tables).
"""

from .registry import READERS, Reader

__all__ = ["READERS", "Reader"]
