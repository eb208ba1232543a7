"""A given state in YADE: the forces of disks at rest, at the first evaluation and after some steps.

The same-state cross-check (`forcechains.crosscheck.same_state`): the run's
own program (`workflow.yade.commands.program`: materials, engines, walls,
the probe) with a ``main`` of its own, which puts the disks of ``state.csv``
at rest (body k is particle id k + 1, the ids the other engines' state runs
give), the fixed walls and the punch face at the given height (at rest, as
LAMMPS' and LIGGGHTS' set-ups see a moving wall), runs the steps with the
punch moving, then observes one step with the punch at rest: the probe
reads that step's contact forces before they move anything. Its CSV files
are read back as a snapshot.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from analysis.runs.foreign import CONTACTS_SUFFIX, PARTICLES_SUFFIX
from analysis.io.csvfile import read_csv
from analysis.snapshot import Snapshot

from ..engine import SimulationError
from ..contact import Viscoelastic
from ..scene import Scene
from . import commands
from .process import STDERR_FILE, environment, error_message, yade_python

SCRIPT = "state.yade.py"
STATE_FILE = "state.csv"
STEM = "state"
MAIN = """

def evaluate_state(steps, punch_y):
    \"\"\"The disks of STATE_FILE at rest, the walls, the punch face at punch_y (None: none); `steps` steps,
    then one observed step with the punch at rest; its state in the CSV interchange (STEM).\"\"\"
    LOG_STREAM.append(open("log.state.yade", "w"))
    new_simulation()
    with open(STATE_FILE) as stream:
        for row in csv.DictReader(stream):
            add_disk(float(row["x"]), float(row["y"]), float(row["radius"]))
    add_walls()
    punch = None
    if punch_y is not None:
        centre, half = 0.5 * WIDTH, 0.5 * PUNCH_WIDTH
        punch = add_wall("punch", (centre, punch_y + 0.5 * PUNCH_HEIGHT, 0.0), (half, 0.5 * PUNCH_HEIGHT, HALF_Z),
                         "walls")
        punch.state.vel = (0.0, -PUNCH_VELOCITY, 0.0)
    run(steps)
    if punch is not None:
        punch.state.vel = (0.0, 0.0, 0.0)
    write_snapshot(STEM, observe())


evaluate_state({steps!r}, {punch_y!r})
"""


def evaluate_state(scene: Scene, law: Viscoelastic, folder: Path, centres: np.ndarray, radii: np.ndarray,
                   punch_y: float | None, steps: int) -> Snapshot:
    """The snapshot of disks started at rest at `centres` after `steps` steps (0: the first evaluation).

    Parameters as `workflow.lammps.state.evaluate_state`; `law` is the scene's (`workflow.yade.law.yade_law`).

    Raises
    ------
    SimulationError
        With YADE's error line.
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / STATE_FILE).write_text("x,y,radius\n" + "".join(
        f"{x!r},{y!r},{r!r}\n" for (x, y), r in zip(np.asarray(centres, dtype=float).tolist(), radii.tolist())))
    python, modules = yade_python()
    punch_y = None if scene.punch is None else punch_y
    (folder / SCRIPT).write_text(f"{commands.program(scene, law, modules=modules)}\nSTATE_FILE, STEM = {STATE_FILE!r}, {STEM!r}"
                                 + MAIN.format(steps=int(steps), punch_y=punch_y))
    with open(folder / STDERR_FILE, "w") as stderr:
        done = subprocess.run([python, SCRIPT], cwd=folder, stdout=subprocess.DEVNULL, stderr=stderr,
                              env=environment())
    if done.returncode != 0:
        raise SimulationError(error_message(folder, done.returncode, f"evaluating the state in {folder}"))
    box = np.array([[0.0, scene.box.width], [0.0, scene.box.fill_height]])
    return read_csv(folder / f"{STEM}{PARTICLES_SUFFIX}", folder / f"{STEM}{CONTACTS_SUFFIX}", box=box,
                    periodic=[False, False])
