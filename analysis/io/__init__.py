"""Readers, each returning an `analysis.Snapshot`.

One module per file format: `csvfile` (the CSV interchange), `lammps`,
`liggghts` and `mdanalysis` (engine dumps). The engine readers share
`dump` (dump frames: headers and data blocks), `columns` (which column
holds which contact field) and `assemble` (the snapshot of a per-atom frame
and its contact frames); `table` reads numeric CSV tables.
"""
