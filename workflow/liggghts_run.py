"""Run a punch scene in LIGGGHTS: a subprocess on ``in.liggghts``, followed through its log.

LIGGGHTS ends the process on any error (``exit()``), so it never runs inside
Python: `simulate` writes the run folder (`prepare_folder`), starts
``stdbuf -oL liggghts -in in.liggghts -screen screen.log -log
log.liggghts`` there (under ``mpirun -np K`` for K ranks), and reads the log
as it grows:

* thermo rows drive the progress bars (tqdm) and the stability guard (NaN
  or a kinetic energy above the run's budget stops the run);
* ``forcechains:`` markers (`workflow.liggghts_input.MARKER`) record phase
  ends in ``state.json`` (`workflow.runstate`) and trigger the conversion
  of each depth's dumps into the NPZ snapshot `analysis.read_run` reads
  (`workflow.liggghts_snapshots`);
* indent thermo rows become ``forces.csv`` (as in the LAMMPS route: step,
  time, depth, then the force of the bed on the punch, the bottom and the
  side walls, N).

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

import logging
import math
import os
import re
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from analysis.errors import InputError
from analysis.run_folder import (
    FORCES_FILE,
    LOG_FILE,
    RESTART_DIR,
    SCENE_FILE,
    SNAPSHOT_DIR,
    STATE_FILE,
    snapshot_path,
    snapshot_stem,
    write_snapshot,
)

from . import liggghts_input as gi
from .fill import fill_positions, overlap_energy
from .liggghts_model import Matched, check_stability
from .liggghts_snapshots import read_snapshot
from .runstate import RunState
from .scene import Scene, copy_scene

LIGGGHTS = "liggghts"
MPIRUN = "/usr/bin/mpirun"
"""Debian's OpenMPI launcher, which the Debian ``liggghts`` is built against (not the venv's MPICH)."""
INPUT_FILE = "in.liggghts"
RESUME_FILE = "in.resume.liggghts"
SCREEN_FILE = "screen.log"
STDERR_FILE = "stderr.log"
LIGGGHTS_LOG = "log.liggghts"
RESUME_LOG_FILE = "log.resume.liggghts"
POLL_SECONDS = 0.2
NEXT_PHASE = {"settle_fill": "settle_level", "settle_level": "indent", "indent": "done"}
_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms")


class SimulationError(RuntimeError):
    """LIGGGHTS stopped with an error, or a guard tripped; the message says where."""


@dataclass
class Options:
    """How to run, beyond the scene.

    Attributes
    ----------
    max_dt_ratio : float or None
        Override of the scene's bound on dt / t_c.
    progress : bool or None
        tqdm progress bars; None shows them on a terminal only.
    ranks : int
        MPI ranks (``mpirun -np``); 1 runs LIGGGHTS directly.
    snapshots : bool
        Write snapshots (False only to check that they do not change the physics).
    """

    max_dt_ratio: float | None = None
    progress: bool | None = None
    ranks: int = 1
    snapshots: bool = True


def liggghts_path() -> str:
    """The LIGGGHTS executable.

    Raises
    ------
    InputError
        When ``liggghts`` is not on the PATH.
    """
    found = shutil.which(LIGGGHTS)
    if found is None:
        raise InputError("LIGGGHTS is not installed (no 'liggghts' on the PATH): apt-get install liggghts")
    return found


def command(script: str, log: str, ranks: int) -> list[str]:
    """The command line of a LIGGGHTS run of `script` in the run folder.

    ``-screen none`` would crash reading the STL, so the screen goes to a file.
    """
    run = ["stdbuf", "-oL", liggghts_path(), "-in", script, "-screen", SCREEN_FILE, "-log", log]
    if ranks == 1:
        return run
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [MPIRUN, *root, "-np", str(ranks), *run]


def prepare_folder(scene: Scene, matched: Matched, folder: Path, snapshots: bool = True) -> None:
    """A fresh run folder: scene copy, ``in.liggghts`` (without snapshots if asked), ``fill.data``, ``punch.stl``.

    The scene copy comes with its ``[fill] positions`` file (`workflow.scene.copy_scene`).
    """
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    copy_scene(scene, folder / SCENE_FILE)
    skipped = set() if snapshots or scene.punch is None else set(scene.punch.depths)
    (folder / INPUT_FILE).write_text(gi.input_script(scene, matched, skipped))
    gi.write_data_file(folder / gi.DATA_FILE, scene)
    if scene.punch is not None:
        gi.write_punch_stl(folder / gi.PUNCH_STL, scene)


def initial_energy(scene: Scene) -> float:
    """Potential energy of the fill grid, J (it starts at rest)."""
    if scene.gravity is None:
        return 0.0
    centres, radii = fill_positions(scene)
    p = scene.particles
    return float(np.sum(p.density * p.thickness * math.pi * radii**2 * centres[:, 1])) * scene.gravity


def simulate(scene: Scene, matched: Matched, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
    """Run (or resume) `scene` with LIGGGHTS in run `folder`.

    Parameters
    ----------
    scene, matched : Scene, Matched
        From `workflow.liggghts_model.read_matched_scene`.
    folder : Path
        The run folder; created for a fresh run.
    resume : bool
        Continue the run recorded in ``folder/state.json``.
    options : Options, optional

    Returns
    -------
    RunState
        The final state (phase ``done``).

    Raises
    ------
    InputError
        For an unsafe time step, or when LIGGGHTS is missing.
    SimulationError
        When LIGGGHTS stops with an error or a guard trips.
    """
    options = options or Options()
    report = check_stability(scene, matched, options.max_dt_ratio)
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
            (folder / RESUME_FILE).write_text(gi.resume_script(scene, matched, state.phase, punch_start, done))
            script, log = RESUME_FILE, RESUME_LOG_FILE
        _truncate_forces(folder, state.punch_step0 if state.phase == "indent" else None)
    else:
        if (folder / STATE_FILE).exists():
            raise InputError(f"{folder} already holds a run: resume it, or choose another folder")
        prepare_folder(scene, matched, folder, options.snapshots)
        budget = 2.0 * (initial_energy(scene) + overlap_energy(scene))  # overlaps of [fill] positions are released
        state = RunState(energy_budget=budget, particles=scene.particles.count)
        state.save(folder)
        script, log = INPUT_FILE, LIGGGHTS_LOG
    follower = _Follower(scene, folder, state, options, report.lines())
    follower.run(command(script, log, options.ranks), folder / log)
    return state


@dataclass
class _Bar:
    """The progress bar of the current phase."""

    phase: str
    bar: tqdm
    start: int


@dataclass
class _Follower:
    """Runs LIGGGHTS and follows its log: progress, guards, markers, snapshots, forces."""

    scene: Scene
    folder: Path
    state: RunState
    options: Options
    report: list[str]
    columns: list[str] = field(default_factory=list)
    bar: _Bar | None = None
    last_forces_step: int | None = None
    atom_steps: float = 0.0
    loop_seconds: float = 0.0

    def __post_init__(self) -> None:
        self.log = _logger(self.folder)

    def run(self, cmd: list[str], log: Path) -> None:
        for line in self.report:
            self.log.info("%s", line)
        self.log.info("running %s in %s", " ".join(cmd), self.folder)
        log.unlink(missing_ok=True)
        started = time.monotonic()
        with open(self.folder / STDERR_FILE, "w") as stderr:
            process = subprocess.Popen(cmd, cwd=self.folder, stdout=subprocess.DEVNULL, stderr=stderr, start_new_session=True)
        try:
            self._follow(process, log)
            if process.returncode != 0:
                raise SimulationError(self._error(process, log))
            if self.loop_seconds > 0:
                self.log.info(
                    "LIGGGHTS ran %.3g atom-steps in %.1f s of loop time (%.1f s wall): %.3g atom-steps/s",
                    self.atom_steps,
                    self.loop_seconds,
                    time.monotonic() - started,
                    self.atom_steps / self.loop_seconds,
                )
        except BaseException as error:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)  # its own session: LIGGGHTS, or mpirun and its ranks
            process.wait()
            if not isinstance(error, SimulationError):
                raise
            self.log.error("%s", error)
            raise
        finally:
            self._close_bar()
            for handler in list(self.log.handlers):
                handler.close()
                self.log.removeHandler(handler)

    def _follow(self, process: subprocess.Popen, log: Path) -> None:
        offset, pending = 0, ""
        while True:
            finished = process.poll() is not None
            if log.exists():
                with open(log, errors="replace") as stream:
                    stream.seek(offset)
                    text = stream.read()
                    offset = stream.tell()
                pending += text
                *lines, pending = pending.split("\n")
                for line in lines:
                    self._line(line)
            if finished:
                if pending:
                    self._line(pending)
                return
            time.sleep(POLL_SECONDS)

    # -- one log line --------------------------------------------------------------------------

    def _line(self, line: str) -> None:
        words = line.split()
        if not words:
            return
        if words[0] == "Step":  # LIGGGHTS truncates the names: take them from the script
            self.columns = gi.thermo_columns(self.scene, indent="punchmes" in words)
            if len(self.columns) != len(words):
                self.columns = []
        elif words[0] == gi.MARKER:
            self._marker(words[1:])
        elif self.columns and len(words) == len(self.columns) and _numeric(words):
            self._thermo(dict(zip(self.columns, (float(w) for w in words))), indent="f_punchmesh[1]" in self.columns)
        elif (match := _LOOP.search(line)) is not None:
            self.loop_seconds += float(match.group(1))
            self.atom_steps += int(match.group(2)) * int(match.group(3))

    def _marker(self, words: list[str]) -> None:
        s = self.state
        if words[0] == "phase" and words[2] == "done":
            phase, step = words[1], int(words[3])
            s.phase, s.restart, s.step, s.chunks = NEXT_PHASE[phase], f"{RESTART_DIR}/{phase}.restart", step, 0
            if phase == "indent" or (phase == "settle_level" and self.scene.punch is None):
                s.phase = "done"
            s.save(self.folder)
            self.log.info("%s done at step %d: %s", phase, step, s.restart)
            self._close_bar()
        elif words[0] == "punch":
            s.punch_y0, s.punch_step0 = float(words[1]), int(float(words[2]))
            s.save(self.folder)
            self.log.info("punch starts at y = %.6g m, step %d", s.punch_y0, s.punch_step0)
        elif words[0] == "snapshot":
            self._snapshot(float(words[1]))

    def _thermo(self, row: dict[str, float], indent: bool) -> None:
        step, s = int(row["step"]), self.state
        kinetic = row["c_ke"] + row["c_rot"]
        dt = self.scene.numerics.timestep
        if not math.isfinite(kinetic):
            raise SimulationError(
                f"kinetic energy is {kinetic} at step {step} ({'; '.join(self.report)}): the integration diverged"
            )
        if kinetic > s.energy_budget:
            raise SimulationError(
                f"kinetic energy {kinetic:.4g} J exceeds the energy budget {s.energy_budget:.4g} J (twice the initial "
                f"energy plus the punch work) at step {step} ({'; '.join(self.report)}): the integration is unstable"
            )
        s.particles = int(row["atoms"])
        phase = "indent" if indent else s.phase
        if self.bar is None or self.bar.phase != phase:
            self._open_bar(phase, step)
        bar = self.bar
        if phase == "indent":
            done = step - s.punch_step0
            bar.bar.update(done - bar.bar.n)
            depth = 100 * self._depth(step)
            bar.bar.set_postfix_str(f"t={step * dt:.4f} s depth={depth:.2f}% N={s.particles} KE/N={row['v_ke_mean']:.2e} J")
            self._forces(step, row)
        else:
            bar.bar.update(round((step - bar.start) * dt, 6) - bar.bar.n)
            bar.bar.set_postfix_str(f"N={s.particles} KE/N={row['v_ke_mean']:.2e} J")

    # -- progress ------------------------------------------------------------------------------

    def _open_bar(self, phase: str, step: int) -> None:
        self._close_bar()
        if phase == "indent":
            total = gi.depth_steps(self.scene)[-1]
            unit = "step"
        else:
            total, unit = self.scene.settle.max_time, "s"
        disable = True if self.options.progress is False else (None if self.options.progress is None else False)
        bar = tqdm(total=total, desc=f"{self.scene.name} {phase}", unit=unit, disable=disable, leave=True)
        self.bar = _Bar(phase, bar, step)

    def _close_bar(self) -> None:
        if self.bar is not None:
            self.bar.bar.close()
            self.bar = None

    # -- outputs -------------------------------------------------------------------------------

    def _depth(self, step: int) -> float:
        p = self.scene.punch
        return p.velocity * (step - self.state.punch_step0) * self.scene.numerics.timestep / self.scene.box.bed_height

    def _forces(self, step: int, row: dict[str, float]) -> None:
        """A row of ``forces.csv``: the force of the bed on each wall (the mesh's, minus the disks' on the planes)."""
        if step == self.last_forces_step:
            return
        path = self.folder / FORCES_FILE
        walls = ["punch"] + (["bottom"] if self.scene.walls.bottom else []) + (["sides"] if self.scene.walls.sides else [])
        if not path.exists():
            header = ["step", "time", "depth"] + [f"{w}_force_{a}" for w in walls for a in "xy"]
            path.write_text(",".join(header) + "\n")
        punch = (row["f_punchmesh[1]"], row["f_punchmesh[2]"])
        forces = [punch]
        if self.scene.walls.bottom:
            forces.append((-row["c_bottom_force[1]"], -row["c_bottom_force[2]"]))
        if self.scene.walls.sides:
            forces.append(
                (-row["c_left_force[1]"] - row["c_right_force[1]"], -row["c_left_force[2]"] - row["c_right_force[2]"])
            )
        if self.last_forces_step is not None:
            work = abs(punch[1]) * self.scene.punch.velocity * (step - self.last_forces_step) * self.scene.numerics.timestep
            self.state.energy_budget += 2.0 * work
        self.last_forces_step = step
        values = [str(step), repr(step * self.scene.numerics.timestep), repr(self._depth(step))]
        values += [repr(float(v)) for force in forces for v in force]
        with open(path, "a") as stream:
            stream.write(",".join(values) + "\n")

    def _snapshot(self, depth: float) -> None:
        path = snapshot_path(self.folder, depth)
        if path.exists():
            return
        step, snapshot = read_snapshot(self.scene, self.folder / snapshot_stem(depth))
        write_snapshot(path, snapshot, depth, step, step * self.scene.numerics.timestep)
        self.log.info(
            "snapshot at depth %.4f (step %d): %d disks, %d contacts, %d wall contacts",
            depth,
            step,
            snapshot.n_particles,
            len(snapshot.pairs),
            len(snapshot.wall_ids),
        )

    def _error(self, process: subprocess.Popen, log: Path) -> str:
        """One message from LIGGGHTS' ERROR line (screen file, log, or stderr) and the last command."""
        files = (self.folder / SCREEN_FILE, log, self.folder / STDERR_FILE)
        for text in [p.read_text(errors="replace") for p in files if p.exists()]:
            lines = text.splitlines()
            for k, line in enumerate(lines):
                if "ERROR" in line:
                    message = re.sub(r"\s*\(\./src/[^)]*\)\s*$", "", line.split("ERROR", 1)[1].lstrip(": "))
                    commands = [l for l in lines[:k] if l.strip() and not l.startswith((" ", "WARNING"))]
                    last = f" [after: {commands[-1].strip()}]" if commands else ""
                    return (
                        f"LIGGGHTS stopped (exit status {process.returncode}) near step {self.state.step} "
                        f"({'; '.join(self.report)}): {message}{last}; see {self.folder / SCREEN_FILE}"
                    )
        return (
            f"LIGGGHTS stopped with exit status {process.returncode} and no ERROR line; "
            f"see {self.folder / SCREEN_FILE} and {self.folder / STDERR_FILE}"
        )


def _numeric(words: list[str]) -> bool:
    try:
        [float(w) for w in words]
    except ValueError:
        return False
    return True


def _truncate_forces(folder: Path, step0: int | None) -> None:
    """A resumed indent starts over: drop the ``forces.csv`` rows after its start."""
    path = folder / FORCES_FILE
    if step0 is None or not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= step0]))


def _logger(folder: Path) -> logging.Logger:
    """A logger writing to ``simulate.log`` in the run folder."""
    logger = logging.getLogger(f"forcechains.liggghts.{folder}")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    handler = logging.FileHandler(folder / LOG_FILE)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    logger.addHandler(handler)
    return logger
