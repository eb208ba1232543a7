"""A given state in LAMMPS: the forces of disks at rest, after the first evaluation and after some steps.

The same-state cross-check (`forcechains.crosscheck.same_state`) loads one
bed into every engine with zero velocities and compares the forces each
engine computes. Here LAMMPS does it in this process: the disks as a data
file, the scene's interactions (`workflow.lammps.commands`), the punch face
at a given height, ``run steps`` then a set-up (``run 0``: every force from
the full-step velocities), and the snapshot read from LAMMPS' arrays
(`workflow.lammps.extract`).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from analysis.snapshot import Snapshot

from ..scene import Scene
from . import commands
from .commands import LammpsLaw
from .mpi import world
from .session import new_instance


def evaluate_state(scene: Scene, law: LammpsLaw, folder: Path, centres: np.ndarray, radii: np.ndarray,
                   punch_y: float | None, steps: int) -> Snapshot:
    """The snapshot of disks started at rest at `centres` after `steps` steps (0: the first evaluation).

    Parameters
    ----------
    scene : Scene
        Its walls, gravity and time step; its punch, if any, has its face at `punch_y`.
    law : LammpsLaw
        The scene's law (`workflow.lammps.commands.lammps_law`).
    folder : Path
        Where LAMMPS writes its data file and log (created).
    centres, radii : (N, 2) and (N,) float64, m
    punch_y : float or None, m
        The punch face's height (None: no punch).
    steps : int

    Returns
    -------
    Snapshot
        Validated; forces in N, wall ids -1 bottom, -2 sides, -3 punch.
    """
    comm = world().Split(world().Get_rank())  # this rank alone
    from .extract import box_of, local_atoms, local_pairs, local_walls, merge

    folder.mkdir(parents=True, exist_ok=True)
    commands.write_data_file(folder / commands.DATA_FILE, scene, centres, radii)
    lmp = new_instance(comm)
    try:
        with contextlib.chdir(folder):
            lines = [f"log {folder / 'log.lammps'}", *commands.fresh(scene, law)]
            walls = commands.fixed_walls(scene)
            if scene.punch is not None and punch_y is not None:
                lines += commands.punch(scene, repr(punch_y), "0")
                walls = ["punch", *walls]
            for line in lines + [commands.run_command(steps, pre=True), commands.run_command(0, pre=True)]:
                lmp.command(line)
            part = local_atoms(lmp) | local_walls(lmp, walls) | local_pairs(lmp)
            box, periodic = box_of(lmp)
    finally:
        lmp.close()
        comm.Free()
    return merge([part], box, periodic).validate()
