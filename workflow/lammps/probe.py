"""Snapshots of a LAMMPS run: the state of one step as an NPZ and LAMMPS' own dumps, the run left untouched.

The set-up (``run 0``) before a snapshot evaluated every force from the
positions and velocities of its step, and the atoms dump and the walls'
``contacts`` arrays hold them. ``compute pair/local`` is not read-only for
granular pairs: it calls the pair style's ``single()``, which rescales the
tangential history of sliding contacts. So pair and wall contacts are read
from a probe, a second LAMMPS instance started from a restart file of this
step, whose own set-up evaluates the same forces. A set-up sees a moving
region at rest, so the probe's punch leads by one step's travel
(`workflow.lammps.commands.punch`): its set-up then sees the punch's
velocity, and the punch forces include their dashpot part, as at a normal
step.

``depth-0.0300.atoms.dump`` (per-atom, with the wall contact columns) and
``depth-0.0300.contacts.dump`` (``dump local``: atom ids, normal and
tangential force on the first) are LAMMPS' text dumps of the step whose NPZ
`analysis.runs.folder.write_snapshot` writes, readable by OVITO or
MDAnalysis. Each appears atomically: written under a temporary name, then
renamed.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from analysis.runs.folder import RESTART_DIR, TEMPORARY, snapshot_stem

from ..engine import save_snapshot
from ..runstate import RunState
from ..scene import Scene
from . import commands
from .commands import LammpsLaw
from .session import Session, new_instance

PROBE_RESTART = f"{RESTART_DIR}/probe.restart"


def write_dump(lmp, scene: Scene, folder: Path, depth: float, kind: str, rank: int) -> None:
    """LAMMPS' ``atoms`` (per-atom) or ``contacts`` (local) dump of the current step.

    Must be called on every rank (``write_dump`` is collective), with the
    working directory at the run folder; rank 0 renames the file into place.
    """
    stem = snapshot_stem(depth)
    temporary_stem = stem + TEMPORARY
    atoms, contacts = commands.dumps(scene, temporary_stem)
    lmp.command(atoms if kind == "atoms" else contacts)
    if rank == 0:
        os.replace(folder / f"{temporary_stem}.{kind}.dump", folder / f"{stem}.{kind}.dump")


def take_snapshot(session: Session, scene: Scene, law: LammpsLaw, folder: Path, state: RunState, depth: float,
                  walls: list[str], log: logging.Logger) -> None:
    """Write the snapshot of the current step under the run's `law`, just after a set-up (collective; rank 0
    writes the NPZ)."""
    from .extract import box_of, local_atoms, local_pairs, local_walls, merge  # needs the lammps module, after MPI

    rank = session.comm.Get_rank()
    part = local_atoms(session.lmp)
    session.command(f"write_restart {PROBE_RESTART}")  # right after a set-up: moves no atom
    probe = new_instance(session.comm)
    try:
        lines = commands.restarted(scene, law, PROBE_RESTART, state.walls)
        if scene.punch is not None:  # a compressed bed without a punch has its snapshot at rest
            lead = scene.punch.velocity * scene.numerics.timestep
            lines += commands.punch(scene, repr(state.punch_y0), str(state.punch_step0), lead=lead)
        for line in lines + [commands.run_command(0, pre=True)]:
            probe.command(line)
        part.update(local_pairs(probe))
        part.update(local_walls(probe, walls))
        for kind in ("atoms", "contacts"):  # LAMMPS' own files of the same evaluation
            write_dump(probe, scene, folder, depth, kind, rank)
        box, periodic = box_of(probe)
    finally:
        probe.close()
    if rank == 0:
        (folder / PROBE_RESTART).unlink()
    parts = session.comm.gather(part, root=0)
    if rank == 0:
        save_snapshot(folder, scene, depth, session.step, merge(parts, box, periodic).validate(), log)
