"""A given state in LIGGGHTS: the forces of disks at rest, after the first evaluation and after some steps.

The same-state cross-check (`forcechains.crosscheck.same_state`): the disks
as a data file (`workflow.liggghts.data`), the run's own commands for the
law, walls and punch (`workflow.liggghts.commands`) with the punch face at a
given height, ``run steps`` then a set-up (``run 0``: every force from the
full-step velocities), and the snapshot dumps read back
(`workflow.liggghts.snapshots.read_snapshot`).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from analysis.runs.folder import RESTART_DIR
from analysis.snapshot import Snapshot

from ..engine import SimulationError
from ..scene import Scene
from . import commands, data
from .models import LiggghtsLaw
from .process import command_line, error_message
from .snapshots import read_snapshot

SCRIPT = "in.state.liggghts"
LOG = "log.state.liggghts"
STEM = "state"


def evaluate_state(scene: Scene, law: LiggghtsLaw, folder: Path, centres: np.ndarray, radii: np.ndarray,
                   punch_y: float | None, steps: int) -> Snapshot:
    """The snapshot of disks started at rest at `centres` after `steps` steps (0: the first evaluation).

    Parameters as `workflow.lammps.state.evaluate_state`; `law` is the scene's (`workflow.liggghts.models.liggghts_law`).

    Raises
    ------
    SimulationError
        With LIGGGHTS' ERROR line.
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    data.write_data_file(folder / data.DATA_FILE, scene, centres, radii)
    lines = commands.fresh(scene, law)
    if scene.punch is not None and punch_y is not None:
        data.write_punch_stl(folder / data.PUNCH_STL, scene)
        lines += [f"variable punch_y0 equal {punch_y!r}", *commands.punch(scene, law, "${punch_y0}")]
    lines += [f"run {steps}", "run 0", *commands.dumps(scene, STEM)]
    (folder / SCRIPT).write_text("\n".join(lines) + "\n")
    done = subprocess.run(command_line(SCRIPT, LOG, 1), cwd=folder, capture_output=True, text=True)
    if done.returncode != 0 or not (folder / f"{STEM}.atoms.dump").exists():
        raise SimulationError(error_message(folder, folder / LOG, done.returncode, f"the state of {folder}"))
    return read_snapshot(scene, folder / STEM)[1]
