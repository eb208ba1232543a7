"""Run a punch scene in LAMMPS through its Python interface, on every MPI rank of ``mpiexec -n K``.

`simulate` takes the scene's law and its stability report once
(`workflow.engine.Engine.checked`), prepares the run folder (the scene copy,
``in.lammps``, ``fill.data``), then drives the phases
(`workflow.lammps.driver`) on every rank, the law handed down; rank 0 writes
the files. Restart files are written at each phase end and every
``restart_every`` seconds of wall time; ``state.json`` (`workflow.runstate`)
says where to continue, so a killed run resumes losing at most one restart
interval. Guards stop the run with a `workflow.engine.SimulationError` on
lost atoms, a NaN kinetic energy, or a kinetic energy above the run's
energy budget.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from analysis.runs.folder import RESTART_DIR, SCENE_FILE, SNAPSHOT_DIR

from ..contact import ContactLaw
from ..engine import Engine, Options
from ..engines import ENGINES
from ..runstate import RunState
from ..scene import Scene
from ..scene_file import copy_scene
from . import commands
from .driver import Driver
from .mpi import world
from .state import evaluate_state

INPUT_FILE = ENGINES["lammps"].input_file


def prepare_folder(scene: Scene, folder: Path, law: ContactLaw | None = None) -> None:
    """Create a fresh run folder: scene copy (and its positions file), ``in.lammps``, ``fill.data``.

    `law` is the run's (`commands.lammps_law`); None derives it here, for a folder prepared on its own.
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    copy_scene(scene, folder / SCENE_FILE)
    (folder / INPUT_FILE).write_text(commands.input_script(scene, ENGINE.law(scene) if law is None else law))
    commands.write_data_file(folder / commands.DATA_FILE, scene)


def simulate(scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
    """Run (or resume) ``scene`` in run ``folder``, collectively over the MPI ranks (`workflow.engine.Engine.simulate`).

    Raises `analysis.errors.InputError` when the time step is unsafe, and
    `workflow.engine.SimulationError` when LAMMPS fails or a guard trips.
    """
    options = options or Options()
    law, report = ENGINE.checked(scene, options.max_dt_ratio)
    comm = world()
    folder = folder.resolve()
    if comm.Get_rank() == 0 and not resume:
        prepare_folder(scene, folder, law)
    comm.Barrier()
    state = RunState.load(folder) if resume else RunState()
    driver = Driver(scene, law, folder, options, comm, state, report.lines())
    with contextlib.chdir(folder):
        try:
            driver.run(resume)
        finally:
            driver.close()
    return driver.state


class LammpsEngine(Engine):
    """LAMMPS (GRANULAR package) in this process, on the MPI ranks it was started on."""

    name = "lammps"
    input_file = INPUT_FILE
    input_writer = staticmethod(commands.input_script)

    def law(self, scene: Scene) -> ContactLaw:
        """Every law of `workflow.contact` but Walton-Braun (`workflow.lammps.commands.lammps_law`)."""
        return commands.lammps_law(scene)

    def rank(self) -> int:
        return world().Get_rank()

    def evaluate_state(self, scene: Scene, folder: Path, centres, radii, punch_y: float | None, steps: int):
        """`workflow.lammps.state.evaluate_state`, in this process, under the scene's law here."""
        return evaluate_state(scene, self._derived(scene).law, folder, centres, radii, punch_y, steps)

    def simulate(self, scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
        return simulate(scene, folder, resume, options)


ENGINE = LammpsEngine()
