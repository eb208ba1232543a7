"""A run folder as one typed object: `Run(path)`, for a run of ours or a foreign one (`analysis.runs.foreign`).

    run = forcechains.Run("runs/punch-default")
    run.scene          # the typed workflow.scene.Scene (None for a foreign run: see run.table)
    run.thickness      # m: the disk thickness of eq. (1)'s volumes, the one answer every consumer uses
    run.depths         # [0.0, 0.01, ...]: the snapshot depths, fractions of the bed height
    run.snapshots[0.05]  # the Snapshot at 5% depth (read when asked for, with the run's thickness)
    run.analyses       # depth -> the analysis document of RUN/analysis/ (forcechains analyze RUN)
    run.forces         # (depth, punch force y N, time s) arrays of forces.csv
    run.tracks         # the tables of RUN/tracks/ (forcechains track RUN), by file name

Everything is read from the folder when first asked for, and kept.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from analysis.runs.folder import (
    SCENE_FILE,
    TRACK_TABLES,
    TRACKS_DIR,
    read_forces,
    read_run_analyses,
    read_run_scene,
    read_snapshot_file,
    run_thickness,
    snapshot_files,
)
from analysis.runs.foreign import is_foreign
from analysis.runs.tracks import read_track_table
from analysis.snapshot import Snapshot
from workflow.scene import Scene
from workflow.scene_file import read_scene

DEPTH_NAME = re.compile(r"^depth-(\d+\.\d{4})\.")
"""A snapshot file's name: its depth with 4 decimals (``depth-0.0300.npz``, ``depth-0.0300.particles.csv``)."""


class Snapshots(Mapping[float, Snapshot]):
    """A run's snapshots by depth (fraction of the bed height), each read when asked for (not kept)."""

    def __init__(self, files: dict[float, Path], thickness: float | None) -> None:
        self._files, self._thickness = files, thickness

    def __getitem__(self, depth: float) -> Snapshot:
        return read_snapshot_file(self._files[round(depth, 6)], self._thickness)[1]

    def __iter__(self) -> Iterator[float]:
        return iter(self._files)

    def __len__(self) -> int:
        return len(self._files)


class Run:
    """A run folder of ``forcechains simulate`` (or a foreign run folder), read lazily.

    Each attribute is read from the folder when first asked for, and kept:
    `scene` (the typed `workflow.scene.Scene`, None for a foreign run),
    `table` (the scene as TOML tables), `thickness` (m), `bed_height` (m),
    `depths` (fractions of the bed height), `snapshots` (depth -> `Snapshot`),
    `analyses` (depth -> the document of ``forcechains analyze RUN``),
    `forces` (``forces.csv``) and `tracks` (the tables of ``forcechains
    track RUN``).

    Parameters
    ----------
    path : str or Path
        The run folder (``forcechains simulate SCENE --out RUN``), or a
        foreign run folder (``run.toml`` and CSV snapshots,
        `analysis.runs.foreign`).

    Raises
    ------
    analysis.InputError
        When a part asked for cannot be read (the message names the file);
        nothing is read, so nothing is raised, when the object is made.

    See Also
    --------
    analysis.read_run : the snapshots alone, as ``(depth, snapshot)`` pairs.

    Examples
    --------
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from analysis.io.csvfile import write_csv
    >>> from analysis.testing import random_packing
    >>> folder = Path("other-code-run")
    >>> folder.mkdir()
    >>> _ = (folder / "run.toml").write_text("thickness = 0.001")
    >>> for depth, seed in ((0.0, 1), (0.01, 2)):
    ...     packing = random_packing(np.random.default_rng(seed), 8, 8, touching=True)
    ...     write_csv(packing, folder / f"depth-{depth:.4f}.particles.csv",
    ...               folder / f"depth-{depth:.4f}.contacts.csv")
    >>> import forcechains
    >>> run = forcechains.Run(folder)
    >>> run
    Run('other-code-run')
    >>> run.depths, run.thickness, run.scene is None
    ([0.0, 0.01], 0.001, True)
    >>> snapshot = run.snapshots[0.01]
    >>> snapshot.n_particles, snapshot.thickness
    (64, 0.001)
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"

    @cached_property
    def scene(self) -> Scene | None:
        """The typed scene of ``scene.toml``; None for a foreign run (its ``run.toml``: `table`)."""
        return None if is_foreign(self.path) else read_scene(self.path / SCENE_FILE)

    @cached_property
    def table(self) -> dict[str, Any]:
        """The scene as TOML tables (a foreign run's from its ``run.toml``: `analysis.runs.foreign.foreign_scene`)."""
        return read_run_scene(self.path)

    @cached_property
    def thickness(self) -> float | None:
        """The disk thickness, m (``[particles] thickness``; a foreign run's ``thickness``)."""
        return run_thickness(self.path)

    @cached_property
    def bed_height(self) -> float:
        """The bed height, m: what depths are fractions of."""
        return float(self.table["box"]["bed_height"])

    @cached_property
    def snapshots(self) -> Snapshots:
        """Depth -> `Snapshot`, each read (with `thickness`) when asked for."""
        files = {float(DEPTH_NAME.match(file.name).group(1)): file for file in snapshot_files(self.path)}
        return Snapshots(files, self.thickness)

    @property
    def depths(self) -> list[float]:
        """The snapshot depths, fractions of the bed height, in order."""
        return list(self.snapshots)

    @cached_property
    def analyses(self) -> dict[float, dict]:
        """Depth -> the analysis document of ``RUN/analysis/`` (run ``forcechains analyze RUN`` first)."""
        return {round(document["depth"], 6): document for document in read_run_analyses(self.path)}

    @cached_property
    def forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``forces.csv``: depth (fraction), vertical force of the bed on the punch (N, up), time (s)."""
        return read_forces(self.path)

    @cached_property
    def tracks(self) -> dict[str, dict[str, np.ndarray]]:
        """The tables of ``RUN/tracks/`` by file name (run ``forcechains track RUN`` first); {} without tracks."""
        folder = self.path / TRACKS_DIR
        return {name: read_track_table(self.path, name) for name in TRACK_TABLES if (folder / name).exists()}
