"""LAMMPS' own dumps of a snapshot step, beside the run folder's NPZ (`analysis.run_folder`).

``depth-0.0300.atoms.dump`` (per-atom, with the wall contact columns) and
``depth-0.0300.contacts.dump`` (``dump local``: atom ids, normal and
tangential force on the first) are LAMMPS' text dumps of the step whose
NPZ `analysis.run_folder.write_snapshot` writes, readable by OVITO or
MDAnalysis. Each appears atomically: written under a temporary name, then
renamed.
"""

from __future__ import annotations

import os
from pathlib import Path

from analysis.run_folder import TEMPORARY, snapshot_stem

from . import lammps_input
from .scene import Scene


def write_dump(lmp, scene: Scene, folder: Path, depth: float, kind: str, rank: int) -> None:
    """LAMMPS' ``atoms`` (per-atom) or ``contacts`` (local) dump of the current step.

    Must be called on every rank (``write_dump`` is collective), with the
    working directory at the run folder; rank 0 renames the file into place.
    """
    stem = snapshot_stem(depth)
    temporary_stem = stem + TEMPORARY
    atoms, contacts = lammps_input.dumps(scene, temporary_stem)
    lmp.command(atoms if kind == "atoms" else contacts)
    if rank == 0:
        os.replace(folder / f"{temporary_stem}.{kind}.dump", folder / f"{stem}.{kind}.dump")
