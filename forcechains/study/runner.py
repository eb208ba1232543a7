"""Run the simulations of a study plan: branches from the base run, several at a time.

Every study (`forcechains.study.speed`, `.factors`, `.spacing`) goes through
here. Each `PlannedRun` of a plan gets a folder ``WORK/<run.folder>`` and is one
``forcechains simulate`` process on one core (then ``forcechains analyze``;
`forcechains.pipeline`), so that `workers` runs share the machine and each
one's wall time is that of one core. A branched run starts from a restart
file of the run it names as its parent (`branch`); it waits until that run is
done. A run filled from scratch gets its scene file in ``scenes/`` beside its
folder.

Nothing is lost on a crash: a run's outcome is kept in
``WORK/<run.folder>.outcome.json`` once it is known (done, refused by a
guard, or failed), and a run interrupted half-way resumes from its
restart files. Delete a run's folder and outcome file to redo it.
"""

from __future__ import annotations

import json
import os
import shutil
import threading
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import tomli_w
from tqdm import tqdm

from analysis.errors import InputError
from analysis.runs.folder import RESTART_DIR, SCENE_FILE, SNAPSHOT_DIR, STATE_FILE, write_atomically
from workflow.runstate import RunState, following_phase
from workflow.scene_file import read_scene

from ..pipeline import Outcome, run_pipeline, simulate_options
from .scenes import PlannedRun

OUTCOME_SUFFIX = ".outcome.json"


def write_scene(path: Path, data: dict, comment: str) -> Path:
    """Write a scene as TOML with a leading comment, atomically; return the path."""
    write_atomically(path, "".join(f"# {line}\n" for line in comment.splitlines()) + tomli_w.dumps(data))
    return path


def branch(base: Path, phase: str, data: dict, folder: Path) -> None:
    """Make ``folder`` a run that continues the base run from the end of ``phase`` with scene ``data``.

    The new run starts from ``base``'s restart file of that phase (the same
    disks, positions, velocities and contact history), at the step and with
    the energy budget the base run had then (`RunState.phase_ends`); its
    scene may change any setting that LAMMPS takes after a restart (springs,
    friction, time step, snapshot depths, ingredients). It is resumed with
    ``forcechains simulate --resume folder``.

    Raises
    ------
    InputError
        When the base run has not finished ``phase``.
    """
    state = RunState.load(base)
    end = state.phase_ends.get(phase)
    restart = base / RESTART_DIR / f"{phase}.restart"
    if end is None or not restart.exists():
        raise InputError(f"{base}: has not finished phase {phase} (no {restart.name} in its state)")
    (folder / RESTART_DIR).mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    shutil.copyfile(restart, folder / RESTART_DIR / restart.name)
    write_scene(folder / SCENE_FILE, data, f"study branch of {base.name} at the end of {phase}")
    following = following_phase(phase, read_scene(folder / SCENE_FILE))
    RunState(
        phase=following,
        restart=f"{RESTART_DIR}/{restart.name}",
        step=end["step"],
        energy_budget=end["energy_budget"],
        particles=state.particles,
    ).save(folder)


def _outcome_file(work: Path, run: PlannedRun) -> Path:
    return work / f"{run.folder}{OUTCOME_SUFFIX}"


def read_outcome(work: Path, run: PlannedRun) -> Outcome | None:
    """The recorded outcome of a run, None when it has not ended yet."""
    file = _outcome_file(work, run)
    return Outcome(**json.loads(file.read_text())) if file.exists() else None


def recorded(runs: list[PlannedRun], work: Path) -> dict[str, Outcome]:
    """The recorded outcomes of those of ``runs`` that have ended, by folder name; none is started."""
    outcomes = {run.folder: read_outcome(work, run) for run in runs}
    return {folder: outcome for folder, outcome in outcomes.items() if outcome is not None}


def execute(run: PlannedRun, work: Path) -> Outcome:
    """Simulate (fresh, branched or resumed) and analyse one run; record and return its outcome."""
    known = read_outcome(work, run)
    if known is not None:
        return known
    folder = work / run.folder
    folder.parent.mkdir(parents=True, exist_ok=True)
    scene = None
    if not (folder / STATE_FILE).exists():
        if run.branch is not None:
            branch(work / run.parent, run.branch, run.data, folder)
        else:
            scene = write_scene(folder.parent / "scenes" / f"{folder.name}.toml", run.data, f"study run {folder.name}")
    extra = simulate_options(run.max_dt_ratio, run.snapshots)
    environment = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    with open(work / f"{run.folder}.log", "a") as log:
        outcome = run_pipeline(folder, scene, engine=run.engine, simulate_extra=extra, analyse=run.snapshots,
                               log=log, environment=environment)
    return _record(work, run, outcome)


def _record(work: Path, run: PlannedRun, outcome: Outcome) -> Outcome:
    write_atomically(_outcome_file(work, run), json.dumps(asdict(outcome)) + "\n")
    return outcome


def run_all(runs: list[PlannedRun], work: Path, workers: int = 2, progress: bool | None = None,
            call: Callable[..., Outcome] | None = None) -> dict[str, Outcome]:
    """Run every run of ``runs``, ``workers`` at a time: of the ready runs, the lowest rank, then the costliest.

    Branched runs wait for the run they start from (their ``parent``, which
    ``runs`` must hold); if it does not finish, they fail with its message.
    ``call(execute, run, work)`` runs each one: here by default, or as a task
    of a Dask cluster (`forcechains.cluster.task_runner`; ``work`` is then
    sent as an absolute path).

    Returns
    -------
    dict
        The outcome of each run, by folder name.
    """
    if call is None:
        def call(function: Callable[..., Outcome], *arguments) -> Outcome:
            return function(*arguments)
    else:
        work = work.resolve()  # for the cluster's workers, wherever they run
    folders = {run.folder for run in runs}
    if any(run.branch and run.parent not in folders for run in runs):
        raise ValueError("branched runs need the run they start from among the runs")
    work.mkdir(parents=True, exist_ok=True)
    pending = list(runs)
    outcomes: dict[str, Outcome] = {}
    running: set[str] = set()
    condition = threading.Condition()
    bar = tqdm(total=len(runs), desc="study", unit="run", disable=None if progress is None else not progress)

    def ready(run: PlannedRun) -> bool:
        return run.branch is None or run.parent in outcomes

    def worker() -> None:
        while True:
            with condition:
                while pending and not any(ready(run) for run in pending):
                    condition.wait()
                if not pending:
                    return
                run = max((run for run in pending if ready(run)), key=lambda run: (-run.rank, run.cost))
                pending.remove(run)
                running.add(run.folder)
                bar.set_postfix_str(", ".join(sorted(running)))
            parent = outcomes.get(run.parent)
            if run.branch is not None and parent.status != "done":
                outcome = Outcome("failed", f"{run.parent} did not finish: {parent.message}")
            else:
                try:
                    outcome = call(execute, run, work)
                except InputError as error:
                    outcome = _record(work, run, Outcome("failed", str(error)))
                except Exception as error:  # a defect of ours: reported in the table, not recorded
                    outcome = Outcome("failed", f"{type(error).__name__}: {error}")
            with condition:
                outcomes[run.folder] = outcome
                running.discard(run.folder)
                bar.update(1)
                condition.notify_all()

    threads = [threading.Thread(target=worker, daemon=True) for _ in range(max(1, workers))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    bar.close()
    return outcomes
