"""Run a punch scene in YADE: a subprocess on ``script.yade.py``, followed through its log.

`simulate` writes the run folder (`prepare_folder`), starts the script
there (`workflow.yade.process`) and follows its log (`workflow.yade.follower`).
The run folder then holds what the other engines' run folders hold
(``scene.toml``, ``snapshots/depth-*.npz`` with the script's CSV files of the
same state beside them, ``forces.csv``, ``state.json``, ``restart/``,
``simulate.log``), plus ``script.yade.py``, ``fill.csv``, ``log.yade`` and
``stderr.log``.

Resume: the script writes a restart file (``O.save``: bodies, contacts with
their shear history, engines, the step, and its own state in ``O.tags``)
at the end of each phase and after each snapshot; `simulate` with
``resume=True`` runs it with ``--resume`` from the last one ``state.json``
names, so a killed run loses at most the steps since its last phase end or
snapshot.
"""

from __future__ import annotations

import time
from pathlib import Path

from analysis.errors import InputError
from analysis.runs.folder import RESTART_DIR, SCENE_FILE, SNAPSHOT_DIR, STATE_FILE

from ..contact import Viscoelastic
from ..engine import (
    Engine,
    ForcesLog,
    Options,
    SimulationError,
    close_logger,
    initial_energy,
    run_following,
    run_logger,
)
from ..engines import ENGINES
from ..fill import overlap_energy
from ..runstate import RunState
from ..scene import Scene
from ..scene_file import copy_scene
from . import commands
from .data import FILL_FILE, LOG_FILE, RESUME_LOG_FILE, write_fill
from .follower import Follower
from .law import yade_law
from .process import STDERR_FILE, command_line, environment, error_message, stopped_message
from .state import evaluate_state

INPUT_FILE = ENGINES["yade"].input_file


def prepare_folder(scene: Scene, law: Viscoelastic, folder: Path) -> None:
    """A fresh run folder: the scene copy (with its ``[fill] positions`` file), ``script.yade.py``, ``fill.csv``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    copy_scene(scene, folder / SCENE_FILE)
    (folder / INPUT_FILE).write_text(commands.input_script(scene, law))
    write_fill(folder / FILL_FILE, scene)


def simulate(scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
    """Run (or resume) `scene` with YADE in run `folder`.

    As `workflow.engine.Engine.simulate`; ``[contact] model`` must be
    ``"viscoelastic"`` (`workflow.yade.law.yade_law` says what else is
    refused); raises `analysis.errors.InputError` also for more than one rank,
    or when YADE is missing. Every snapshot is written (``options.snapshots``
    is for LAMMPS: here reading them leaves the trajectory as it is).
    """
    options = options or Options()
    law, stability = ENGINE.checked(scene, options.max_dt_ratio)
    if options.ranks > 1:
        raise InputError(f"--ranks {options.ranks}: YADE runs on one thread here (--ranks is for LIGGGHTS)")
    report = stability.lines()
    folder = folder.resolve()
    if resume:
        state = RunState.load(folder)
        if state.phase == "done":
            return state
        ForcesLog(folder, []).truncate(state.step)  # the rows after the restart are run again
    else:
        if (folder / STATE_FILE).exists():
            raise InputError(f"{folder} already holds a run: resume it, or choose another folder")
        prepare_folder(scene, law, folder)
        budget = 2.0 * (initial_energy(scene, law) + overlap_energy(scene, law))  # overlaps of [fill] positions too
        state = RunState(energy_budget=budget, particles=scene.particles.count)
        state.save(folder)
    log = RESUME_LOG_FILE if state.restart else LOG_FILE
    _run(scene, folder, state, options, report, command_line(INPUT_FILE, state.restart), folder / log)
    return state


def _run(scene: Scene, folder: Path, state: RunState, options: Options, report: list[str], cmd: list[str],
         log: Path) -> None:
    """Run the script and follow its log; a failure is logged and raised as one `SimulationError`."""
    logger = run_logger(folder, echo_warnings=False)
    follower = Follower(scene, folder, state, options, report, logger)
    for line in report:
        logger.info("%s", line)
    logger.info("running %s in %s", " ".join(cmd), folder)
    started = time.monotonic()
    try:
        process = run_following(cmd, folder, log, follower.line, STDERR_FILE, environment())
        where = f"in phase {state.phase} after step {follower.step}"
        if process.returncode > 0:
            raise SimulationError(error_message(folder, process.returncode, f"{where} ({'; '.join(report)})"))
        if state.phase != "done":
            raise SimulationError(stopped_message(folder, state, process.returncode, where))
        if follower.seconds > 0:
            logger.info(
                "YADE ran %.3g atom-steps in %.1f s of stepping (%.1f s wall): %.3g atom-steps/s",
                follower.atom_steps,
                follower.seconds,
                time.monotonic() - started,
                follower.atom_steps / follower.seconds,
            )
    except SimulationError as error:
        logger.error("%s", error)
        raise
    finally:
        state.save(folder)
        follower.close()
        close_logger(logger)


class YadeEngine(Engine):
    """Debian's YADE 2023.02, its Python module run as a subprocess (`workflow.yade.process`)."""

    input_file, name = INPUT_FILE, "yade"
    input_writer = staticmethod(commands.input_script)

    def law(self, scene: Scene) -> Viscoelastic:
        """The viscoelastic law (`workflow.yade.law.yade_law` refuses every other scene)."""
        return yade_law(scene)

    def rank(self) -> int:
        return 0  # a subprocess: this process is its only driver

    def evaluate_state(self, scene: Scene, folder: Path, centres, radii, punch_y: float | None, steps: int):
        """`workflow.yade.state.evaluate_state`, a YADE subprocess in `folder`, under the scene's law here."""
        return evaluate_state(scene, self._derived(scene).law, folder, centres, radii, punch_y, steps)

    def simulate(self, scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
        return simulate(scene, folder, resume, options)


ENGINE = YadeEngine()
