"""What every study plan is made of: the base scene read from its file, variants of it, and the runs of them.

A study reads one base scene (`read_scene_data`, the one loader of the
studies), makes variants of it (`with_depths`, the fill `seeds`) and names
each simulation a `PlannedRun`: a scene variant in a folder of the study's work
directory, filled from scratch or branched from another run's restart file.
`forcechains.study.runner` runs them.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from analysis.errors import InputError

BASE = "base"
"""Folder name of the run every branch of a study starts from (by default)."""


@dataclass(frozen=True)
class PlannedRun:
    """One simulation: a scene variant in its own folder of the study's work directory.

    Attributes
    ----------
    folder : str
        Folder under the work directory (unique per simulation), a name or
        a relative path (``seed-1/base``): the run's scene file, log and
        outcome are kept beside it (`forcechains.study.runner`).
    data : dict
        The scene, as `tomllib` parses it.
    branch : str or None
        Phase of the base run whose restart file it starts from; None for a
        fresh run from the fill.
    snapshots : bool
        Write snapshots (False: time the run without them).
    max_dt_ratio : float or None
        Override of the time-step guard (a run forced past it).
    cost : float
        Estimated cost relative to the base run's indentation, to start the
        longest runs first.
    engine : {"lammps", "liggghts"}
        The engine of a run not branched.
    parent : str
        Folder of the run a branch starts from (the base run by default).
    rank : int
        Runs of a lower rank start first (the first seed of every factor, or
        of the spacing study, before any second one), then the costliest.
    """

    folder: str
    data: dict[str, Any] = field(compare=False, hash=False)
    branch: str | None = None
    snapshots: bool = True
    max_dt_ratio: float | None = None
    cost: float = 1.0
    engine: str = "lammps"
    parent: str = BASE
    rank: int = 0


def read_scene_data(path: Path) -> dict[str, Any]:
    """A base scene file as `tomllib` parses it; each plan checks what it needs of it.

    Raises
    ------
    InputError
        ``PATH: no such scene file`` or ``PATH: not valid TOML: ...`` (the
        messages of `workflow.scene_file.read_scene`).
    """
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such scene file") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None


def with_depths(data: dict[str, Any], final_depth: float, interval: float) -> dict[str, Any]:
    """The scene with snapshot depths 0, interval, 2 interval, ... up to ``final_depth``."""
    count = round(final_depth / interval)
    if count < 1 or not math.isclose(count * interval, final_depth, rel_tol=1e-9):
        raise InputError(f"final depth {final_depth} is not a multiple of the snapshot interval {interval}")
    variant = copy.deepcopy(data)
    variant["punch"]["depths"] = [round(k * interval, 10) for k in range(count + 1)]
    return variant


def seeds(data: dict[str, Any], count: int) -> range:
    """The fill seeds of a study: the scene's (1 if it names none), then the next ``count - 1``."""
    first = int(data.get("scene", {}).get("seed", 1))
    return range(first, first + count)


def matched(data: dict[str, Any]) -> dict[str, Any]:
    """The scene on the engine-matched elastic law (``[contact] model = "matched"``, which LAMMPS and LIGGGHTS
    both run, `workflow.contact`): Table I's kn, kt, restitution and frictions, rolling friction only."""
    variant = copy.deepcopy(data)
    contact = variant["contact"]
    variant["contact"] = {
        "model": "matched", "kn": contact["kn"], "kt": contact["kt"], "restitution": contact["restitution"],
        "friction": contact["friction"], "wall_friction": contact["wall_friction"],
    }
    variant["rolling"] = {"friction": data["rolling"]["friction"]}
    return variant
