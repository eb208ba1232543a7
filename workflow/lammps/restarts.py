"""Restart files of a LAMMPS run: what lets a killed run resume, losing at most one interval.

Restart files are written at each phase end (``restart/<phase>.restart``) and
every ``[numerics] restart_every`` seconds of wall time, alternately into two
slots (``periodic-a``, ``periodic-b``), so that a kill while one is written
leaves the other; ``state.json`` is rewritten only after the file it names is
complete. Wall time is counted per phase over every process that ran it
(`workflow.engine.PhaseClock`).
"""

from __future__ import annotations

import time
from pathlib import Path

from analysis.runs.folder import RESTART_DIR

from ..engine import PhaseClock
from ..runstate import RunState
from ..scene import Scene
from .session import Session


class Restarts:
    """Writes the restart files of one run and records them in its state (collective over the ranks)."""

    def __init__(self, session: Session, scene: Scene, folder: Path, state: RunState, clock: PhaseClock) -> None:
        self.session, self.scene, self.folder, self.state, self.clock = session, scene, folder, state, clock
        self.rank = session.comm.Get_rank()
        self.last = time.monotonic()
        self.slot = 0

    @property
    def moves_atoms(self) -> bool:
        """Whether ``write_restart`` can reorder atoms: several ranks, or a periodic axis.

        ``write_restart`` migrates atoms to their owners and rebuilds the
        ghosts: on one rank with walls this changes nothing, but otherwise
        the neighbour lists (and the contact history they index) no longer
        match the atoms, and a ``run ... pre no`` would lose contact history.
        """
        return self.session.comm.Get_size() > 1 or not self.scene.walls.sides

    def write(self, name: str) -> str:
        """Write ``restart/<name>.restart`` and make it the state's restart file; return its path."""
        path = f"{RESTART_DIR}/{name}.restart"
        self.session.command(f"write_restart {path}")
        if self.moves_atoms:
            self.session.fresh = True
        self.state.restart, self.state.step = path, self.session.step
        self.clock.tick()  # a killed run keeps the wall time up to its last restart
        if self.rank == 0:
            self.state.save(self.folder)
        self.session.comm.Barrier()
        self.last = time.monotonic()
        return path

    def periodic(self) -> None:
        """A restart into the next slot when ``restart_every`` seconds have passed since the last (rank 0's clock)."""
        due = time.monotonic() - self.last >= self.scene.numerics.restart_every
        if self.session.comm.bcast(due, root=0):
            self.slot = 1 - self.slot
            self.write(f"periodic-{'ab'[self.slot]}")

    def end_phase(self, phase: str, following: str) -> str:
        """Record the end of `phase` (its step and energy budget), move to `following`, write its restart."""
        self.state.phase, self.state.chunks = following, 0
        self.state.phase_ends[phase] = {"step": self.session.step, "energy_budget": self.state.energy_budget}
        return self.write(phase)
