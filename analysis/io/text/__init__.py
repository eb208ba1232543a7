"""Text files as arrays: LAMMPS dump frames (`dump`, `header`), their data blocks (`blocks`), CSV tables (`table`).

The readers of `analysis.io` are built on these; nothing here knows a snapshot's fields.
"""
