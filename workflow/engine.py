"""What both engines' drivers share, and the interface `forcechains simulate` calls them through.

An engine (`workflow.lammps.ENGINE`, `workflow.liggghts.ENGINE`,
`workflow.yade.ENGINE`; by name in `workflow.engines`) turns a scene into a
run folder (`analysis.runs.folder`): it says which contact law it runs the
scene with (`Engine.law`, or refuses it), checks the time step under that
law (`Engine.check`), writes its input script (`Engine.input_writer`: the
scene and the law), and runs or resumes the phases fill, settle, level,
settle, indent with snapshots at each depth. A run derives and checks the law
once (`Engine.checked`) and hands it down to everything that writes the law's
commands. Both drivers
keep ``forces.csv`` (`ForcesLog`), guard the kinetic energy
(`check_energy`, from `initial_energy`), log to ``simulate.log``
(`run_logger`) and show progress bars (`progress_bar`) in the same way; the
engines run as a subprocess (LIGGGHTS, YADE) are followed through their
log (`run_following`).

``forces.csv`` columns: step, time (s), depth (fraction of the bed height),
then for the punch and each fixed wall the force of the bed on it (N, x and
y): minus the sum of its contact forces on the disks.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import subprocess
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from analysis.runs.folder import FORCES_FILE, LOG_FILE, snapshot_path, write_snapshot
from analysis.snapshot import Snapshot

from .contact import ContactLaw
from .fill import fill_positions
from .runstate import RunState
from .scene import Scene
from .stability import Stability, check_stability


class SimulationError(RuntimeError):
    """The simulation went wrong (the engine stopped, lost atoms, NaN, energy blow-up); the message says where."""


@dataclass
class Options:
    """How to run, beyond the scene.

    Attributes
    ----------
    max_dt_ratio : float or None
        Override of the scene's bound on dt / t_c.
    snapshots : bool
        Extract and write snapshots (False only to check, or time, what they cost).
    progress : bool or None
        tqdm progress bars; None shows them on a terminal only.
    ranks : int
        MPI ranks of an engine run as a subprocess (LIGGGHTS); LAMMPS runs on
        the ranks it is started on (``mpiexec -n K``).
    """

    max_dt_ratio: float | None = None
    snapshots: bool = True
    progress: bool | None = None
    ranks: int = 1


@dataclass
class _Derived:
    """What an engine derived from one scene: its law there, and the stability report for each bound asked."""

    scene: Scene
    law: ContactLaw
    reports: dict[float | None, Stability] = field(default_factory=dict)


class Engine(ABC):
    """A DEM engine as `forcechains simulate` uses it.

    Attributes
    ----------
    name : str
        As ``--engine`` takes it.
    input_file : str
        The input script it writes into a run folder (its presence marks the folder as this engine's).
    """

    name: str
    input_file: str
    input_writer: Callable[..., str]
    """The engine's input writer (its ``commands.input_script``): ``input_writer(scene, law, **options)``, the
    options its own, each with a default."""

    _last: _Derived | None = None

    @abstractmethod
    def law(self, scene: Scene) -> ContactLaw:
        """The contact law it runs `scene` with; `analysis.errors.InputError` if it cannot express it.

        Parameters
        ----------
        scene : Scene

        Returns
        -------
        ContactLaw
            `workflow.contact.law_of` of `scene`, where this engine can express it.

        Raises
        ------
        analysis.errors.InputError
            For a law (or an ingredient of the scene) this engine cannot run, in one line.
        """

    def _derived(self, scene: Scene) -> _Derived:
        """`law` of `scene`, derived once: kept, with its stability reports, for the last scene asked about."""
        if self._last is None or self._last.scene is not scene:
            self._last = _Derived(scene, self.law(scene))
        return self._last

    def checked(self, scene: Scene, max_dt_ratio: float | None = None) -> tuple[ContactLaw, Stability]:
        """The law of `scene` here (`law`) and its stability report (`workflow.stability.check_stability`).

        The law is derived once per scene (the same object), the report
        made once per bound: a run after ``forcechains simulate``'s check of
        its scene takes that check's law and report.

        Parameters
        ----------
        scene : Scene
        max_dt_ratio : float, optional
            The largest dt / t_c accepted (``--max-dt-ratio``); None: the
            scene's ``[numerics] max_dt_ratio``.

        Returns
        -------
        law : ContactLaw
        report : Stability
            The time-step bounds under that law, one line each (``lines()``).

        Raises
        ------
        analysis.errors.InputError
            For a law the engine cannot run, or an unsafe time step.
        """
        derived = self._derived(scene)
        if max_dt_ratio not in derived.reports:
            derived.reports[max_dt_ratio] = check_stability(scene, max_dt_ratio, derived.law)
        return derived.law, derived.reports[max_dt_ratio]

    def check(self, scene: Scene, max_dt_ratio: float | None = None) -> Stability:
        """The stability report of `scene` under its law here; `analysis.errors.InputError` when unsafe.

        Parameters
        ----------
        scene : Scene
        max_dt_ratio : float, optional
            As `checked`.

        Returns
        -------
        Stability
            What ``forcechains simulate --dry-run`` prints after the input script.

        Raises
        ------
        analysis.errors.InputError
            As `checked`.
        """
        return self.checked(scene, max_dt_ratio)[1]

    def input_script(self, scene: Scene) -> str:
        """The input script of a whole run of `scene`: its law derived here, once, and handed to `input_writer`.

        Parameters
        ----------
        scene : Scene

        Returns
        -------
        str
            The script (``in.lammps``, ``in.liggghts`` or ``script.yade.py``)
            that ``forcechains simulate --dry-run`` prints.

        Raises
        ------
        analysis.errors.InputError
            As `law`.
        """
        return self.input_writer(scene, self._derived(scene).law)

    @abstractmethod
    def rank(self) -> int:
        """This process's rank (0 writes the files and prints)."""

    def evaluate_state(self, scene: Scene, folder: Path, centres, radii, punch_y: float | None, steps: int) -> Snapshot:
        """The snapshot of disks started at rest at `centres` (m) after `steps` steps, 0: the first evaluation.

        For the same-state cross-check (`forcechains.same_state`): `scene`'s
        law, walls and gravity, the punch face at `punch_y` (m; None: no
        punch), the engine's files in `folder`.

        Parameters
        ----------
        scene : Scene
        folder : Path
            Where the engine writes its files.
        centres : (N, 2) array-like, m
        radii : (N,) array-like, m
        punch_y : float or None, m
        steps : int
            Time steps before the snapshot is taken (0: the first force evaluation).

        Returns
        -------
        Snapshot
            The pair and wall contact forces the engine computed, N.

        Raises
        ------
        NotImplementedError
            For an engine that cannot load a given state.
        """
        raise NotImplementedError(f"{self.name} cannot evaluate a given state")

    @abstractmethod
    def simulate(self, scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
        """Run (or resume) `scene` in run `folder`.

        Parameters
        ----------
        scene : Scene
        folder : Path
            The run folder; created for a fresh run (which it must not hold yet).
        resume : bool
            Continue the run recorded in ``folder/state.json``.
        options : Options, optional

        Returns
        -------
        RunState
            The final state (phase ``done``).

        Raises
        ------
        analysis.errors.InputError
            For a scene the engine cannot run or an unsafe time step.
        SimulationError
            When the engine stops with an error or a guard trips.
        """


class PhaseClock:
    """Counts this process's wall time into ``state.wall_seconds[phase]``, on top of earlier processes'."""

    def __init__(self, state: RunState) -> None:
        self.state = state
        self.current: tuple[str, float, float] | None = None

    def start(self, phase: str) -> None:
        self.current = (phase, time.monotonic(), self.state.wall_seconds.get(phase, 0.0))

    def tick(self) -> None:
        """Bring ``state.wall_seconds`` of the running phase up to now."""
        if self.current is not None:
            phase, started, before = self.current
            self.state.wall_seconds[phase] = before + time.monotonic() - started

    def stop(self) -> None:
        self.tick()
        self.current = None


def end_phase(state: RunState, clock: PhaseClock, scene: Scene, phase: str, step: int, restart: str) -> None:
    """Record that `phase` ended at `step` with restart file `restart` (relative), and move on to the next phase.

    The phase end keeps its step and energy budget (``state.phase_ends``:
    what a run branched from that restart starts with); the next phase of
    ``settle_fill`` is ``settle_level``, then ``indent`` (``done`` without a
    punch), then ``done``; the clock goes on with it. The caller saves the state.
    """
    clock.stop()
    state.phase_ends[phase] = {"step": step, "energy_budget": state.energy_budget}
    following = {"settle_fill": "settle_level", "settle_level": "indent" if scene.punch is not None else "done"}
    state.phase, state.restart, state.step, state.chunks = following.get(phase, "done"), restart, step, 0
    if state.phase != "done":
        clock.start(state.phase)


def depth_steps(scene: Scene) -> list[int]:
    """Steps after the punch start at which each snapshot depth is reached."""
    p = scene.punch
    assert p is not None
    per_step = p.velocity * scene.numerics.timestep
    return [round(d * scene.box.bed_height / per_step) for d in p.depths]


def punch_depth(scene: Scene, step0: int, step: int) -> float:
    """Depth of the punch at `step` (it started at `step0`), as a fraction of the bed height."""
    p = scene.punch
    assert p is not None
    return p.velocity * (step - step0) * scene.numerics.timestep / scene.box.bed_height


def punch_face(scene: Scene, y0: float, step0: int, step: int) -> float:
    """Height of the punch's face at `step`, m: its start `y0` (at step `step0`) less V dt per step since, as the
    LAMMPS region moves it (``v_punch_dy``, `workflow.lammps.commands`); a snapshot depth is reached at the
    nearest whole step (`depth_steps`), so this is where the face is in that snapshot, not the depth's exact
    height."""
    p = scene.punch
    assert p is not None
    return y0 - p.velocity * (step - step0) * scene.numerics.timestep


def check_energy(kinetic: float, state: RunState, step: int, report: list[str]) -> None:
    """Stop a run whose kinetic energy (J) is NaN or above its energy budget (`RunState.energy_budget`).

    Raises
    ------
    SimulationError
        Naming the step and the stability report's lines.
    """
    where = f"at step {step} ({'; '.join(report)})"
    if not math.isfinite(kinetic):
        raise SimulationError(f"kinetic energy is {kinetic} {where}: the integration diverged")
    if kinetic > state.energy_budget:
        raise SimulationError(
            f"kinetic energy {kinetic:.4g} J exceeds the energy budget {state.energy_budget:.4g} J "
            f"(twice the initial energy plus the punch work) {where}: the integration is unstable"
        )


def add_punch_work(state: RunState, scene: Scene, punch_force_y: float, steps: int) -> None:
    """Raise the energy budget by twice the work the punch did (|F_y| v dt per step) over `steps` steps."""
    assert scene.punch is not None
    work = abs(punch_force_y) * scene.punch.velocity * steps * scene.numerics.timestep
    state.energy_budget += 2.0 * work


def initial_energy(scene: Scene, law: ContactLaw) -> float:
    """Potential energy of the initial disks, J, and a ``[fill] state``'s kinetic energy (the grid starts at rest),
    its spins turning disks of `law`'s inertia."""
    centres, radii = fill_positions(scene)
    p = scene.particles
    masses = p.density * p.thickness * math.pi * radii**2
    energy = 0.0 if scene.gravity is None else float(np.sum(masses * centres[:, 1])) * scene.gravity
    packing = scene.fill.positions
    if packing is not None and packing.is_state:
        inertia = law.inertia * masses * radii**2
        energy += float(0.5 * np.sum(masses * np.sum(packing.velocities**2, axis=1) + inertia * packing.spins**2))
    return energy


def log_settled(log: logging.Logger, scene: Scene, phase: str, mean_kinetic: float, seconds: float) -> None:
    """Say how a settle phase ended: below the scene's mean kinetic energy per disk (J), or at its maximum time."""
    settle = scene.settle
    if mean_kinetic < settle.mean_ke:
        log.info("%s: mean kinetic energy %.3g J after %.4g s", phase, mean_kinetic, seconds)
    else:
        log.warning("%s: mean kinetic energy still %.3g J >= %.3g J after the maximum %.4g s; continuing", phase,
                    mean_kinetic, settle.mean_ke, settle.max_time)


def save_snapshot(folder: Path, scene: Scene, depth: float, step: int, snapshot: Snapshot,
                  log: logging.Logger) -> None:
    """Write the run folder's NPZ of the snapshot at `depth` (taken at `step`) and say so in the log."""
    write_snapshot(snapshot_path(folder, depth), snapshot, depth, step, step * scene.numerics.timestep)
    log.info(
        "snapshot at depth %.4f (step %d): %d disks, %d contacts, %d wall contacts",
        depth,
        step,
        snapshot.n_particles,
        len(snapshot.pairs),
        len(snapshot.wall_ids),
    )


class ForcesLog:
    """``forces.csv`` of a run folder: one row per logged step of the indent (see the module docstring)."""

    def __init__(self, folder: Path, walls: list[str]) -> None:
        self.path, self.walls = folder / FORCES_FILE, walls

    def start(self) -> None:
        """Write the header, unless the file exists (a resumed run appends to it)."""
        if not self.path.exists():
            header = ["step", "time", "depth"] + [f"{w}_force_{a}" for w in self.walls for a in "xy"]
            self.path.write_text(",".join(header) + "\n")

    def append(self, step: int, time: float, depth: float, forces: list[tuple[float, float]]) -> None:
        """One row: the force (N, x and y) of the bed on each of `walls`, in order."""
        row = [str(step), repr(time), repr(depth)] + [repr(float(value)) for force in forces for value in force]
        with open(self.path, "a") as stream:
            stream.write(",".join(row) + "\n")

    def truncate(self, step: int) -> None:
        """Drop the rows after `step` (a resumed run repeats them)."""
        if not self.path.exists():
            return
        lines = self.path.read_text().splitlines(keepends=True)
        self.path.write_text("".join(lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= step]))


def run_logger(folder: Path | None, echo_warnings: bool) -> logging.Logger:
    """The logger of a run: everything to ``simulate.log`` in `folder` (None: nowhere), warnings also to stderr."""
    logger = logging.getLogger(f"forcechains.simulate.{folder}")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    if folder is not None:
        to_file = logging.FileHandler(folder / LOG_FILE)
        to_file.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        logger.addHandler(to_file)
        if echo_warnings:
            to_stderr = logging.StreamHandler(sys.stderr)
            to_stderr.setLevel(logging.WARNING)
            to_stderr.setFormatter(logging.Formatter("forcechains simulate: %(levelname)s: %(message)s"))
            logger.addHandler(to_stderr)
    return logger


def close_logger(logger: logging.Logger) -> None:
    """Close and detach every handler of a `run_logger`."""
    for handler in list(logger.handlers):
        handler.close()
        logger.removeHandler(handler)


def progress_bar(options: Options, description: str, total: float, unit: str, shown: bool = True) -> tqdm:
    """A tqdm bar as `options.progress` asks (None: on a terminal only); never shown where `shown` is False."""
    if not shown or options.progress is False:
        disable = True
    else:
        disable = None if options.progress is None else False
    return tqdm(total=total, desc=description, unit=unit, disable=disable, leave=True)


FOLLOW_POLL_SECONDS = 0.2
"""How often `run_following` reads the log of the engine it runs."""


def run_following(cmd: list[str], folder: Path, log: Path, on_line: Callable[[str], None], stderr_file: str,
                  env: dict[str, str] | None = None) -> subprocess.Popen:
    """Run `cmd` in `folder`, calling `on_line` on every line of `log` as it is written; return the ended process.

    The engine runs in a session of its own (a kill takes its ranks too),
    its standard error goes to `stderr_file` in `folder`, its standard
    output nowhere, with environment `env` (None: this process's). If
    `on_line` (or anything else) raises, the process and its ranks are
    killed before the exception goes on.
    """
    log.unlink(missing_ok=True)
    with open(folder / stderr_file, "w") as stderr:
        process = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.DEVNULL, stderr=stderr, start_new_session=True,
                                   env=env)
    try:
        _follow(process, log, on_line)
    except BaseException:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)  # its own session: the engine, or mpirun and its ranks
        process.wait()
        raise
    return process


def _follow(process: subprocess.Popen, log: Path, on_line: Callable[[str], None]) -> None:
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
                on_line(line)
        if finished:
            if pending:
                on_line(pending)
            return
        time.sleep(FOLLOW_POLL_SECONDS)
