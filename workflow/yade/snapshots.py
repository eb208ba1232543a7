"""The script's CSV files of a depth -> `analysis.Snapshot` -> the run folder's NPZ.

At each depth the script writes the observed step's state in the CSV
interchange, its files named as a foreign run's (`analysis.runs.foreign`):
they are read with the generic reader (`analysis.io.csvfile.read_csv`), in
the scene's box, so that the NPZ snapshot is exactly what reading the CSV
files gives.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.runs.foreign import CONTACTS_SUFFIX, PARTICLES_SUFFIX
from analysis.io.csvfile import read_csv
from analysis.runs.folder import snapshot_stem
from analysis.snapshot import Snapshot

from ..scene import Scene


def snapshot_files(folder: Path, depth: float) -> tuple[Path, Path]:
    """The particles and contacts CSV files of the snapshot at `depth` in run `folder`."""
    stem = folder / snapshot_stem(depth)
    return stem.with_name(stem.name + PARTICLES_SUFFIX), stem.with_name(stem.name + CONTACTS_SUFFIX)


def read_snapshot(scene: Scene, folder: Path, depth: float) -> Snapshot:
    """The validated snapshot of the CSV files at `depth`, in the box [0, width] x [0, fill_height] (no periodic axis)."""
    box = np.array([[0.0, scene.box.width], [0.0, scene.box.fill_height]])
    return read_csv(*snapshot_files(folder, depth), box=box, periodic=[False, False])
