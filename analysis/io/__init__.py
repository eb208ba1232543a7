"""Readers, each returning an `analysis.Snapshot`.

One module per file format: `csvfile` (the CSV interchange), `lammps`,
`liggghts` and `mdanalysis` (engine dumps). The engine readers share
`dump` (dump frames: headers and data blocks), `blocks` (a data block
parsed piece by piece into its final arrays), `columns` (which column
holds which contact field), `assemble` (the snapshot of a per-atom frame
and its contact frames) and `checks` (contact ids and periodic flags
against the particles); `table` reads numeric CSV tables.
"""
