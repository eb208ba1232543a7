"""Read the run folder of `forcechains simulate`: its snapshots and its scene.

A run folder holds ``scene.toml`` (a copy of the scene it ran),
``snapshots/depth-0.0300.npz`` files (the `Snapshot` fields plus ``depth``,
``step`` and ``time``), LAMMPS dumps of the same steps, ``forces.csv`` and
restart files. Wall contacts carry their wall's id: -1 bottom, -2 side
walls, -3 punch.

Depths are fractions of the bed height (0.03 is 3% of it), measured from the
punch's first contact with the bed.
"""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .errors import InputError
from .snapshot import Snapshot

SNAPSHOT_GLOB = "snapshots/depth-*.npz"
SCENE_FILE = "scene.toml"
FORCES_FILE = "forces.csv"
WALL_NAMES = {-1: "bottom", -2: "sides", -3: "punch"}

_FIELDS = (
    "ids",
    "positions",
    "radii",
    "pairs",
    "forces",
    "contact_points",
    "wall_particles",
    "wall_ids",
    "wall_forces",
    "wall_points",
    "box",
    "periodic",
    "velocities",
)


def read_run(path: str | Path) -> Iterator[tuple[float, Snapshot]]:
    """Yield ``(depth, snapshot)`` for every snapshot of a run folder, by increasing depth, lazily.

    Parameters
    ----------
    path : str or Path
        A run folder written by `forcechains simulate`.

    Yields
    ------
    depth : float
        Punch depth as a fraction of the bed height (0.1 = 10%).
    snapshot : Snapshot
        Validated; wall contacts with ids -1 (bottom), -2 (sides), -3 (punch).

    Raises
    ------
    InputError
        When the folder has no snapshots or one cannot be read.
    """
    for file in snapshot_files(path):
        yield read_snapshot_file(file)


def snapshot_files(path: str | Path) -> list[Path]:
    """The snapshot files of a run folder in depth order (their names sort by depth).

    Raises
    ------
    InputError
        When the folder has no snapshots.
    """
    folder = Path(path)
    files = sorted(folder.glob(SNAPSHOT_GLOB))
    if not files:
        raise InputError(f"{folder}: no snapshots ({SNAPSHOT_GLOB}); is it a run folder of forcechains simulate?")
    return files


def read_run_scene(path: str | Path) -> dict[str, Any]:
    """The parameters of the scene a run folder was made from (``scene.toml``), as a dict.

    Raises
    ------
    InputError
        When the folder has no readable ``scene.toml``.
    """
    file = Path(path) / SCENE_FILE
    try:
        return tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise InputError(f"{file}: missing; is {path} a run folder of forcechains simulate?") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{file}: not valid TOML: {error}") from None


def read_snapshot_file(file: Path) -> tuple[float, Snapshot]:
    """One snapshot file: (depth as a fraction of the bed height, validated Snapshot)."""
    try:
        with np.load(file) as data:
            fields = {name: data[name] for name in _FIELDS if name in data.files}
            depth = float(data["depth"])
    except (OSError, ValueError, KeyError) as error:
        raise InputError(f"{file}: unreadable snapshot: {error}") from None
    where = f"{file}: "
    try:
        return depth, Snapshot(**fields).validate()
    except InputError as error:
        raise InputError(where + str(error)) from None
    except TypeError as error:
        raise InputError(f"{where}missing snapshot fields: {error}") from None


def read_forces(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The punch force curve of a run folder, from its ``forces.csv``.

    Returns
    -------
    depth, force, time : (M,) ndarray
        Depth (fraction of the bed height), vertical force of the bed on the
        punch (N, positive upwards: the bed pushes the punch back) and time
        (s), one row per logged step; empty arrays when the run has no
        ``forces.csv`` (no punch, or not started).
    """
    file = Path(path) / FORCES_FILE
    if not file.exists():
        return np.zeros(0), np.zeros(0), np.zeros(0)
    with open(file, newline="") as stream:
        rows = list(csv.DictReader(stream))
    try:
        columns = [np.array([float(row[key]) for row in rows]) for key in ("depth", "punch_force_y", "time")]
    except (KeyError, TypeError, ValueError) as error:
        raise InputError(f"{file}: not a forces.csv of forcechains simulate ({error})") from None
    return columns[0], columns[1], columns[2]
