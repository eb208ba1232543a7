"""Write one snapshot into a run folder: NPZ for `analysis`, LAMMPS dumps for other tools.

``snapshots/depth-0.0300.npz`` holds the `analysis.Snapshot` fields (those
that are not None) plus ``depth`` (fraction of the bed height), ``step`` and
``time``; ``depth-0.0300.atoms.dump`` (per-atom, with the wall contact
columns) and ``depth-0.0300.contacts.dump`` (``dump local``: atom ids, normal
and tangential force on the first) are LAMMPS' own text dumps of the same
step, readable by OVITO or MDAnalysis. Every file appears atomically: it is
written under a temporary name, then renamed.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from analysis.snapshot import Snapshot

from . import lammps_input
from .scene import Scene

TEMPORARY = ".tmp"


def snapshot_path(folder: Path, depth: float) -> Path:
    """The NPZ file of the snapshot at ``depth`` in run ``folder``."""
    return folder / f"{lammps_input.snapshot_stem(depth)}.npz"


def write_npz(path: Path, snapshot: Snapshot, depth: float, step: int, time: float) -> None:
    """Write ``snapshot`` and its depth, step and time as NPZ, atomically."""
    fields = {f.name: getattr(snapshot, f.name) for f in dataclasses.fields(snapshot)}
    arrays = {name: value for name, value in fields.items() if value is not None}
    temporary = path.with_name(path.name + TEMPORARY)
    with open(temporary, "wb") as stream:
        np.savez(stream, depth=depth, step=step, time=time, **arrays)
    os.replace(temporary, path)


def write_dump(lmp, scene: Scene, folder: Path, depth: float, kind: str, rank: int) -> None:
    """LAMMPS' ``atoms`` (per-atom) or ``contacts`` (local) dump of the current step.

    Must be called on every rank (``write_dump`` is collective), with the
    working directory at the run folder; rank 0 renames the file into place.
    """
    stem = lammps_input.snapshot_stem(depth)
    temporary_stem = stem + TEMPORARY
    atoms, contacts = lammps_input.dumps(scene, temporary_stem)
    lmp.command(atoms if kind == "atoms" else contacts)
    if rank == 0:
        os.replace(folder / f"{temporary_stem}.{kind}.dump", folder / f"{stem}.{kind}.dump")
