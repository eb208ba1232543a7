"""One LAMMPS instance driven through its Python interface, its errors turned into `SimulationError`."""

from __future__ import annotations

import time

import numpy as np

from ..engine import SimulationError
from . import commands
from .mpi import world

ARGUMENTS = ["-log", "none", "-screen", "none", "-nocite"]
"""LAMMPS command-line arguments of every instance: it logs through ``log`` commands only."""


def new_instance(comm):
    """A LAMMPS instance on `comm`, after the MPI library is loaded (`workflow.lammps.mpi`)."""
    world()
    from lammps import lammps  # the wheel's module finds MPI only once `world` has loaded it

    return lammps(comm=comm, cmdargs=ARGUMENTS)


class Session:
    """A LAMMPS instance on every rank of `comm`, and whether its next run needs a full set-up.

    Parameters
    ----------
    comm : mpi4py communicator
    report : list of str
        The stability report's lines, quoted in every error.
    """

    def __init__(self, comm, report: list[str]) -> None:
        self.comm, self.report = comm, report
        self.lmp = new_instance(comm)
        self.fresh = True
        """A fix, region or restart since the last run: the next run needs a set-up (``pre yes``)."""

    def command(self, command: str) -> None:
        """One input command; a LAMMPS error becomes a `SimulationError` naming the step and the command."""
        try:
            self.lmp.command(command)
        except Exception as error:  # LAMMPS raises a bare Exception carrying its ERROR line
            raise SimulationError(
                f"LAMMPS stopped at step {self.step} ({'; '.join(self.report)}): "
                f"{' '.join(str(error).split())} [command: {command}]"
            ) from None

    def commands(self, lines: list[str]) -> None:
        """Input commands; any defining a fix or a region needs a full set-up before the next run."""
        for line in lines:
            self.command(line)
        self.fresh = True

    def run(self, steps: int, pre: bool = False) -> float:
        """``run steps`` (with a set-up if asked or required); return its wall time, s."""
        started = time.monotonic()
        self.command(commands.run_command(steps, pre or self.fresh))
        self.fresh = False
        return time.monotonic() - started

    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    @property
    def natoms(self) -> int:
        return int(self.lmp.get_natoms())

    def scalar(self, compute: str) -> float:
        """A global scalar compute."""
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

        return float(self.lmp.numpy.extract_compute(compute, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))

    def variable(self, name: str) -> float:
        """An equal-style variable, evaluated now (its computes must be current: just after a run)."""
        return float(self.lmp.extract_variable(name))

    def vector(self, compute: str) -> np.ndarray:
        """A global vector compute."""
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

        return np.array(self.lmp.numpy.extract_compute(compute, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR))

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy of all disks, J."""
        names = commands.NAMES
        return self.scalar(names.ke) + self.scalar(names.rot)

    def potential_energy(self, gravity: float | None) -> float:
        """Gravitational energy of all disks above y = 0, J (0 without gravity)."""
        if gravity is None:
            return 0.0
        nlocal = self.lmp.extract_setting("nlocal")
        mass = self.lmp.numpy.extract_atom("rmass")[:nlocal]
        height = self.lmp.numpy.extract_atom("x")[:nlocal, 1]
        return float(self.comm.allreduce(float(np.dot(mass, height)))) * gravity

    def close(self) -> None:
        self.lmp.close()
