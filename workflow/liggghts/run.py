"""Run a punch scene in LIGGGHTS: a subprocess on ``in.liggghts``, followed through its log.

`simulate` writes the run folder (`prepare_folder`), starts LIGGGHTS there
(`workflow.liggghts.process`) and follows its log (`workflow.liggghts.follower`).
The run folder then holds what a LAMMPS run folder holds (``scene.toml``,
``snapshots/depth-*.npz`` with the LIGGGHTS dumps beside them,
``forces.csv``, ``state.json``, ``restart/``), plus ``in.liggghts``,
``fill.data``, ``punch.stl`` and the logs.

Resume: restart files are written at the end of each phase; `simulate`
with ``resume=True`` writes ``in.resume.liggghts``, which continues from the
last of them (the indent from its beginning, skipping the snapshots already
written). A killed run thus loses at most the phase it was in.
"""

from __future__ import annotations

import time
from pathlib import Path

from analysis.errors import InputError
from analysis.runs.folder import RESTART_DIR, SCENE_FILE, SNAPSHOT_DIR, STATE_FILE, snapshot_path

from ..contact import WaltonBraun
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
from . import commands, data
from .follower import Follower
from .models import LiggghtsLaw, liggghts_law
from .process import STDERR_FILE, command_line, error_message
from .state import evaluate_state

INPUT_FILE = ENGINES["liggghts"].input_file
RESUME_FILE = "in.resume.liggghts"
LIGGGHTS_LOG = "log.liggghts"
RESUME_LOG_FILE = "log.resume.liggghts"
FORCED_RESTART_GLOB = "restart_forced_liggghts_*.data"
"""The restart LIGGGHTS writes by itself when it is sent SIGTERM (then it exits with status 0)."""


def prepare_folder(scene: Scene, law: LiggghtsLaw, folder: Path, snapshots: bool = True) -> None:
    """A fresh run folder: scene copy, ``in.liggghts`` (without snapshots if asked), ``fill.data``, ``punch.stl``.

    The scene copy comes with its ``[fill] positions`` file (`workflow.scene_file.copy_scene`).
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    copy_scene(scene, folder / SCENE_FILE)
    skipped = set() if snapshots or scene.punch is None else set(scene.punch.depths)
    (folder / INPUT_FILE).write_text(commands.input_script(scene, law, done=skipped))
    data.write_data_file(folder / data.DATA_FILE, scene)
    if scene.punch is not None:
        data.write_punch_stl(folder / data.PUNCH_STL, scene)


def simulate(scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
    """Run (or resume) `scene` with LIGGGHTS in run `folder`.

    ``[contact] model`` must be ``"matched"``, ``"viscoelastic"`` or ``"walton-braun"``.

    As `workflow.engine.Engine.simulate`; raises `analysis.errors.InputError`
    also for a Walton-Braun scene on more than one rank, or when LIGGGHTS is
    missing.
    """
    options = options or Options()
    law, stability = ENGINE.checked(scene, options.max_dt_ratio)
    if isinstance(law, WaltonBraun) and options.ranks > 1:
        raise InputError(
            f'--ranks {options.ranks}: model = "walton-braun" runs on one rank: LIGGGHTS 3.8 negates a '
            "contact's deltaMax when another rank stores the pair, which resets it to the loading line"
        )
    report = stability.lines()
    folder = folder.resolve()
    if resume:
        state = RunState.load(folder)
        if state.phase == "done":
            return state
        done = {d for d in (scene.punch.depths if scene.punch else ()) if snapshot_path(folder, d).exists()}
        if state.restart is None:
            script, log = INPUT_FILE, LIGGGHTS_LOG
        else:
            punch_start = None if state.punch_y0 is None else (state.punch_y0, state.punch_step0)
            (folder / RESUME_FILE).write_text(commands.resume_script(scene, law, state.phase, punch_start, done))
            script, log = RESUME_FILE, RESUME_LOG_FILE
        if state.phase == "indent" and state.punch_step0 is not None:  # a resumed indent starts over
            ForcesLog(folder, []).truncate(state.punch_step0)
    else:
        if (folder / STATE_FILE).exists():
            raise InputError(f"{folder} already holds a run: resume it, or choose another folder")
        prepare_folder(scene, law, folder, options.snapshots)
        budget = 2.0 * (initial_energy(scene, law) + overlap_energy(scene, law))  # overlaps of [fill] positions too
        state = RunState(energy_budget=budget, particles=scene.particles.count)
        state.save(folder)
        script, log = INPUT_FILE, LIGGGHTS_LOG
    _run(scene, folder, state, options, report, command_line(script, log, options.ranks), folder / log)
    return state


def _run(scene: Scene, folder: Path, state: RunState, options: Options, report: list[str], cmd: list[str],
         log: Path) -> None:
    """Run LIGGGHTS and follow its log; a failure is logged and raised as `SimulationError`."""
    logger = run_logger(folder, echo_warnings=False)
    follower = Follower(scene, folder, state, options, report, logger)
    for line in report:
        logger.info("%s", line)
    logger.info("running %s in %s", " ".join(cmd), folder)
    started = time.monotonic()
    try:
        process = run_following(cmd, folder, log, follower.line, STDERR_FILE)
        if process.returncode != 0:
            raise SimulationError(error_message(folder, log, process.returncode, f"step {state.step} ({'; '.join(report)})"))
        if follower.loop_seconds > 0:
            logger.info(
                "LIGGGHTS ran %.3g atom-steps in %.1f s of loop time (%.1f s wall): %.3g atom-steps/s",
                follower.atom_steps,
                follower.loop_seconds,
                time.monotonic() - started,
                follower.atom_steps / follower.loop_seconds,
            )
        state.atom_steps += int(follower.atom_steps)
        state.run_seconds += follower.loop_seconds
        state.save(folder)
        if state.phase != "done":
            raise SimulationError(stopped_message(folder, state))
    except SimulationError as error:
        logger.error("%s", error)
        raise
    finally:
        follower.close()
        close_logger(logger)


def stopped_message(folder: Path, state: RunState) -> str:
    """Why a LIGGGHTS process that exited with status 0 before the end of its run is an error, and what to do.

    LIGGGHTS 3.8 traps SIGTERM: it writes
    ``restart_forced_liggghts_<pid>.data`` and exits with status 0, so a
    killed run would otherwise look finished.
    """
    forced = sorted(path.name for path in folder.glob(FORCED_RESTART_GLOB))
    where = f"in phase {state.phase} after step {state.step}"
    left = (f"; LIGGGHTS' own {', '.join(forced)} is not used (it lacks the driver's state)" if forced else "")
    start = state.restart or "the start"
    return (f"LIGGGHTS stopped {where} with status 0 before the end of the run (was it sent SIGTERM?){left}; "
            f"forcechains simulate --resume {folder} continues from {start}")


class LiggghtsEngine(Engine):
    """Debian's LIGGGHTS 3.8, as a subprocess (`workflow.liggghts.process`)."""

    input_file, name = INPUT_FILE, "liggghts"
    input_writer = staticmethod(commands.input_script)

    def law(self, scene: Scene) -> LiggghtsLaw:
        """The matched, viscoelastic or Walton-Braun law (`workflow.liggghts.models.liggghts_law` refuses the others)."""
        return liggghts_law(scene)

    def rank(self) -> int:
        return 0  # a subprocess: this process is its only driver

    def evaluate_state(self, scene: Scene, folder: Path, centres, radii, punch_y: float | None, steps: int):
        """`workflow.liggghts.state.evaluate_state`, a LIGGGHTS subprocess in `folder`, under the scene's law here."""
        return evaluate_state(scene, self._derived(scene).law, folder, centres, radii, punch_y, steps)

    def simulate(self, scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
        return simulate(scene, folder, resume, options)


ENGINE = LiggghtsEngine()
