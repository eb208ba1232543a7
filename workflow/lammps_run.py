"""Run a punch scene in LAMMPS: fill, settle, level, settle, indent, with snapshots.

`simulate` drives LAMMPS through its Python interface on every MPI rank of
``mpiexec -n K`` (rank 0 writes the files). Phases:

1. fill and settle (``settle_fill``): the disks of ``fill.data`` fall under
   gravity, in chunks, until the mean kinetic energy per disk is below the
   scene's threshold (or its maximum time has passed, with a warning);
2. level: delete the disks reaching above the bed height, then settle again
   (``settle_level``);
3. indent: the punch starts on the highest disk under its face and moves
   down at constant speed; at each snapshot depth (the exact step of that
   depth) the state is written (`workflow.snapshots`), and every
   ``log_every`` steps a row of ``forces.csv``.

``forces.csv`` columns: step, time (s), depth (fraction of the bed height),
then for the punch and each fixed wall the force of the bed on it (N, x and
y): minus the sum of its contact forces on the disks.

Restart files are written at each phase end and every ``restart_every``
seconds of wall time; ``state.json`` (`workflow.runstate`) says where to
continue, so a killed run resumes losing at most one restart interval.
Guards stop the run with a `SimulationError` on lost atoms, a NaN kinetic
energy, or a kinetic energy above the run's energy budget.
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from analysis.run_folder import (
    FORCES_FILE,
    LOG_FILE,
    RESTART_DIR,
    SCENE_FILE,
    SNAPSHOT_DIR,
    snapshot_path,
    write_snapshot,
)

from . import lammps_input as li
from .fill import overlap_energy, write_data_file
from .mpi import world
from .runstate import RunState
from .scene import Scene, copy_scene
from .snapshots import write_dump
from .stability import Stability, check_stability

LAMMPS_LOG = "log.lammps"
INPUT_FILE = "in.lammps"
FINAL_DUMP = "final.atoms.dump"
PROBE_RESTART = f"{RESTART_DIR}/probe.restart"


class SimulationError(RuntimeError):
    """The simulation went wrong (lost atoms, NaN, energy blow-up); the message says where."""


@dataclass
class Options:
    """How to run, beyond the scene.

    Attributes
    ----------
    max_dt_ratio : float or None
        Override of the scene's bound on dt / t_c.
    snapshots : bool
        Extract and write snapshots (False only to check that extraction
        does not change the physics).
    progress : bool or None
        tqdm progress bars; None shows them on a terminal only.
    """

    max_dt_ratio: float | None = None
    snapshots: bool = True
    progress: bool | None = None


def prepare_folder(scene: Scene, folder: Path) -> None:
    """Create a fresh run folder: scene copy (and its positions file), ``in.lammps``, ``fill.data``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SNAPSHOT_DIR).mkdir(exist_ok=True)
    (folder / RESTART_DIR).mkdir(exist_ok=True)
    copy_scene(scene, folder / SCENE_FILE)
    (folder / INPUT_FILE).write_text(li.input_script(scene))
    write_data_file(folder / li.DATA_FILE, scene)


def simulate(scene: Scene, folder: Path, resume: bool = False, options: Options | None = None) -> RunState:
    """Run (or resume) ``scene`` in run ``folder``; collective over MPI ranks.

    Parameters
    ----------
    scene : Scene
    folder : Path
        The run folder; for a fresh run it is created (or must hold no run).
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
        When the time step is unsafe for the scene.
    SimulationError
        When LAMMPS fails or a guard trips.
    """
    options = options or Options()
    report = check_stability(scene, options.max_dt_ratio)
    comm = world()
    folder = folder.resolve()
    if comm.Get_rank() == 0 and not resume:
        prepare_folder(scene, folder)
    comm.Barrier()
    state = RunState.load(folder) if resume else RunState()
    driver = _Driver(scene, folder, options, comm, state, report)
    with contextlib.chdir(folder):
        try:
            driver.run(resume)
        finally:
            driver.close()
    return driver.state


class _Driver:
    """One run on one rank; rank 0 also writes the files."""

    def __init__(self, scene: Scene, folder: Path, options: Options, comm, state: RunState, report: Stability):
        from lammps import lammps

        self.scene, self.folder, self.options, self.comm, self.state = scene, folder, options, comm, state
        self.report = report
        self.rank = comm.Get_rank()
        self.log = _logger(folder if self.rank == 0 else None)
        self.lmp = lammps(comm=comm, cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        self.fresh = True
        self.resumed_at: int | None = None
        self.last_restart = time.monotonic()
        self.restart_slot = 0
        self.atom_steps = 0
        self.run_seconds = 0.0
        self.clock: tuple[str, float, float] | None = None

    # -- LAMMPS access -------------------------------------------------------------------------

    def commands(self, commands: list[str]) -> None:
        """Run input commands; any defining a fix or a region needs a full setup before the next run."""
        for command in commands:
            self._lammps(command)
        self.fresh = True

    def _lammps(self, command: str) -> None:
        try:
            self.lmp.command(command)
        except Exception as error:  # LAMMPS raises a bare Exception carrying its ERROR line
            raise SimulationError(
                f"LAMMPS stopped at step {self.step} ({'; '.join(self.report.lines())}): "
                f"{' '.join(str(error).split())} [command: {command}]"
            ) from None

    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    @property
    def natoms(self) -> int:
        return int(self.lmp.get_natoms())

    def scalar(self, compute: str) -> float:
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

        return float(self.lmp.numpy.extract_compute(compute, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))

    def vector(self, compute: str) -> np.ndarray:
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

        return np.array(self.lmp.numpy.extract_compute(compute, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR))

    def run(self, resume: bool) -> None:
        """All phases from the state's phase on."""
        self._lammps(f"log {LAMMPS_LOG}{' append' if resume else ''}")
        s = self.state
        if resume and s.restart is not None:
            self.log.info("resuming %s in phase %s from %s (step %d)", self.folder, s.phase, s.restart, s.step)
            self.commands(li.resume(self.scene, s.restart) + li.interactions(self.scene))
            self._truncate_forces(s.step)
            # a restart written in the indent phase comes after its depth's set-up and snapshot;
            # the one that ends settle_level (punch not placed yet) comes before depth 0's
            self.resumed_at = s.step if s.punch_y0 is not None else None
        else:
            if resume:
                self.log.info("resuming %s: no restart file yet, starting from the fill", self.folder)
            for line in self.report.lines():
                self.log.info("%s", line)
            self.commands(li.header(self.scene) + li.create(self.scene) + li.interactions(self.scene))
            # the elastic energy of a [fill] positions packing's overlaps is released too
            initial = self._potential_energy() + overlap_energy(self.scene)
            s.energy_budget = 2.0 * (initial + self.scalar(li.NAMES.ke) + self.scalar(li.NAMES.rot))
            s.particles = self.natoms
            if self.rank == 0:
                s.save(self.folder)
            self.log.info("filled %d disks (%s)", s.particles, li.DATA_FILE)
        if s.phase == "settle_fill":
            self._settle("settle_fill")
            self.commands(li.level(self.scene))
            self.log.info("levelled at %.4g m: %d disks left", self.scene.box.bed_height, self.natoms)
            s.particles = self.natoms
            self._end_phase("settle_fill", "settle_level")
        if s.phase == "settle_level":
            self._settle("settle_level")
            self._end_phase("settle_level", "indent" if self.scene.punch else "done")
        if s.phase == "indent":
            self._indent()
            self._end_phase("indent", "done")
        self._lammps(f"write_dump all custom {FINAL_DUMP} id radius x y vx vy modify sort id format float %.17g")
        if self.run_seconds > 0:
            self.log.info(
                "LAMMPS ran %.3g atom-steps in %.1f s: %.3g atom-steps/s",
                self.atom_steps,
                self.run_seconds,
                self.atom_steps / self.run_seconds,
            )

    def close(self) -> None:
        self.lmp.close()
        for handler in list(self.log.handlers):
            handler.close()
            self.log.removeHandler(handler)

    # -- running and guarding -----------------------------------------------------------------

    def advance(self, steps: int, pre: bool = False) -> None:
        """Run ``steps`` steps (with a full setup if asked or required), then check the guards."""
        pre = pre or self.fresh
        started = time.monotonic()
        self._lammps(li.run(steps, pre))
        seconds, atom_steps = time.monotonic() - started, steps * self.natoms
        self.run_seconds += seconds
        self.atom_steps += atom_steps
        self.state.run_seconds += seconds
        self.state.atom_steps += atom_steps
        self.fresh = False
        self._guard()

    def _guard(self) -> None:
        kinetic = self.scalar(li.NAMES.ke) + self.scalar(li.NAMES.rot)
        where = f"at step {self.step} ({'; '.join(self.report.lines())})"
        if not math.isfinite(kinetic):
            raise SimulationError(f"kinetic energy is {kinetic} {where}: the integration diverged")
        if kinetic > self.state.energy_budget:
            raise SimulationError(
                f"kinetic energy {kinetic:.4g} J exceeds the energy budget {self.state.energy_budget:.4g} J "
                f"(twice the initial energy plus the punch work) {where}: the integration is unstable"
            )

    def _potential_energy(self) -> float:
        if self.scene.gravity is None:
            return 0.0
        nlocal = self.lmp.extract_setting("nlocal")
        mass = self.lmp.numpy.extract_atom("rmass")[:nlocal]
        height = self.lmp.numpy.extract_atom("x")[:nlocal, 1]
        return float(self.comm.allreduce(float(np.dot(mass, height)))) * self.scene.gravity

    def _settle(self, phase: str) -> None:
        settle, dt, s = self.scene.settle, self.scene.numerics.timestep, self.state
        chunks = max(1, round(settle.max_time / (settle.chunk * dt)))
        self._start_clock(phase)
        with self._bar(phase, total=round(chunks * settle.chunk * dt, 6), unit="s") as bar:
            bar.update(round(s.chunks * settle.chunk * dt, 6))
            mean = math.inf
            while s.chunks < chunks:
                self.advance(settle.chunk, pre=True)
                s.chunks += 1
                mean = (self.scalar(li.NAMES.ke) + self.scalar(li.NAMES.rot)) / self.natoms
                bar.update(round(settle.chunk * dt, 6))
                bar.set_postfix_str(f"N={self.natoms} KE/N={mean:.2e} J")
                if mean < settle.mean_ke:
                    break
                self._periodic_restart()
        if mean < settle.mean_ke:
            self.log.info("%s: mean kinetic energy %.3g J after %.4g s", phase, mean, s.chunks * settle.chunk * dt)
        else:
            self.log.warning(
                "%s: mean kinetic energy still %.3g J >= %.3g J after the maximum %.4g s; continuing",
                phase,
                mean,
                settle.mean_ke,
                settle.max_time,
            )
        self._stop_clock()

    def _indent(self) -> None:
        scene, s = self.scene, self.state
        punch = scene.punch
        assert punch is not None
        self._start_clock("indent")
        if s.punch_y0 is None:
            self.commands(li.thermo_style(["step", f"c_{li.NAMES.top}"]))
            self.advance(0, pre=True)
            s.punch_y0, s.punch_step0 = self.scalar(li.NAMES.top), self.step
            if s.punch_y0 <= 0.0:
                raise SimulationError(f"no disk under the punch face at step {self.step}: widen [punch] width")
            self.log.info("punch starts at y = %.6g m, step %d", s.punch_y0, s.punch_step0)
        self.commands(li.punch(scene, repr(s.punch_y0), str(s.punch_step0)))
        walls = ["punch"] + li.fixed_walls(scene)
        if self.rank == 0 and not (self.folder / FORCES_FILE).exists():
            header = ["step", "time", "depth"] + [f"{w}_force_{a}" for w in walls for a in "xy"]
            (self.folder / FORCES_FILE).write_text(",".join(header) + "\n")
        targets = [s.punch_step0 + n for n in li.depth_steps(scene)]
        with self._bar("indent", total=targets[-1] - s.punch_step0, unit="step") as bar:
            bar.update(self.step - s.punch_step0)
            for depth, target in zip(punch.depths, targets):
                if target < self.step or target == self.resumed_at:
                    continue  # done before the restart (restarts come after a depth's set-up and snapshot)
                stepped = False
                while self.step < target:
                    stepped = True
                    self._periodic_restart()  # before the step, never between a depth and its snapshot
                    since = self.step - s.punch_step0
                    steps = min(punch.log_every - since % punch.log_every, target - self.step)
                    self.advance(steps)
                    bar.update(steps)
                    mean = (self.scalar(li.NAMES.ke) + self.scalar(li.NAMES.rot)) / self.natoms
                    t = self.step * scene.numerics.timestep
                    depth_now = 100 * self._depth()
                    bar.set_postfix_str(f"t={t:.4f} s depth={depth_now:.2f}% N={self.natoms} KE/N={mean:.2e} J")
                    if self.step < target:
                        self._log_forces(walls, steps)
                # The wall forces of the step just run, before the set-up: a set-up sees the
                # moving punch at rest (see li.punch), its forces.csv row would dip.
                since_log = (self.step - s.punch_step0) % punch.log_every or punch.log_every
                if stepped:
                    self._log_forces(walls, since_log)
                # every depth gets its set-up, with or without a snapshot, so both runs are the same
                self.advance(0, pre=True)
                if not stepped:
                    self._log_forces(walls, since_log)
                if self.options.snapshots and not snapshot_path(self.folder, depth).exists():
                    self._snapshot(depth, walls)
        self._stop_clock()

    def _start_clock(self, phase: str) -> None:
        """Count this process's wall time into ``state.wall_seconds[phase]`` (on top of earlier processes')."""
        self.clock = (phase, time.monotonic(), self.state.wall_seconds.get(phase, 0.0))

    def _tick_clock(self) -> None:
        if self.clock is not None:
            phase, started, before = self.clock
            self.state.wall_seconds[phase] = before + time.monotonic() - started

    def _stop_clock(self) -> None:
        self._tick_clock()
        self.clock = None

    def _depth(self) -> float:
        travel = self.scene.punch.velocity * (self.step - self.state.punch_step0) * self.scene.numerics.timestep
        return travel / self.scene.box.bed_height

    def _log_forces(self, walls: list[str], steps: int) -> None:
        forces = [-self.vector(f"{w}_force") for w in walls]
        work = abs(forces[0][1]) * self.scene.punch.velocity * steps * self.scene.numerics.timestep
        self.state.energy_budget += 2.0 * work
        if self.rank == 0:
            t = self.step * self.scene.numerics.timestep
            row = [str(self.step), repr(t), repr(self._depth())] + [repr(float(v)) for f in forces for v in f]
            with open(self.folder / FORCES_FILE, "a") as stream:
                stream.write(",".join(row) + "\n")

    def _truncate_forces(self, step: int) -> None:
        path = self.folder / FORCES_FILE
        if self.rank != 0 or not path.exists():
            return
        lines = path.read_text().splitlines(keepends=True)
        kept = lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= step]
        path.write_text("".join(kept))

    def _snapshot(self, depth: float, walls: list[str]) -> None:
        """Write the snapshot of the current step, just after a set-up; the run is left untouched.

        The set-up (``run 0``) evaluated every force from the positions and
        velocities of this step, and the atoms dump and the walls'
        ``contacts`` arrays hold them. ``compute pair/local`` is not
        read-only for granular pairs: it calls the pair style's
        ``single()``, which rescales the tangential history of sliding
        contacts. So pair and wall contacts are read from a probe, a second
        LAMMPS instance started from a restart file of this step, whose own
        set-up evaluates the same forces. A set-up sees a moving region at
        rest, so the probe's punch leads by one step's travel (`li.punch`):
        its set-up then sees the punch's velocity, and the punch forces
        include their dashpot part, as at a normal step.
        """
        from lammps import lammps

        from .extract import box_of, local_atoms, local_pairs, local_walls, merge

        part = local_atoms(self.lmp)
        self._lammps(f"write_restart {PROBE_RESTART}")  # right after a set-up: moves no atom
        probe = lammps(comm=self.comm, cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        try:
            commands = li.resume(self.scene, PROBE_RESTART) + li.interactions(self.scene)
            lead = self.scene.punch.velocity * self.scene.numerics.timestep
            commands += li.punch(self.scene, repr(self.state.punch_y0), str(self.state.punch_step0), lead=lead)
            for command in commands + [li.run(0, pre=True)]:
                probe.command(command)
            part.update(local_pairs(probe))
            part.update(local_walls(probe, walls))
            for kind in ("atoms", "contacts"):  # LAMMPS' own files of the same evaluation
                write_dump(probe, self.scene, self.folder, depth, kind, self.rank)
            box, periodic = box_of(probe)
        finally:
            probe.close()
        if self.rank == 0:
            (self.folder / PROBE_RESTART).unlink()
        parts = self.comm.gather(part, root=0)
        if self.rank == 0:
            snapshot = merge(parts, box, periodic).validate()
            step = self.step
            write_snapshot(snapshot_path(self.folder, depth), snapshot, depth, step, step * self.scene.numerics.timestep)
            self.log.info(
                "snapshot at depth %.4f (step %d): %d disks, %d contacts, %d wall contacts",
                depth,
                step,
                snapshot.n_particles,
                len(snapshot.pairs),
                len(snapshot.wall_ids),
            )

    # -- restarts ------------------------------------------------------------------------------

    def _restart(self, path: str) -> None:
        """``write_restart``; on several ranks (or a periodic axis) the next run needs a set-up.

        ``write_restart`` migrates atoms to their owners and rebuilds the
        ghosts: on one rank with walls this changes nothing, but otherwise
        the neighbour lists (and the contact history they index) no longer
        match the atoms, and a ``run ... pre no`` would lose contact history.
        """
        self._lammps(f"write_restart {path}")
        if self.restart_moves_atoms:
            self.fresh = True

    @property
    def restart_moves_atoms(self) -> bool:
        """Whether ``write_restart`` can reorder atoms: several ranks, or a periodic axis."""
        return self.comm.Get_size() > 1 or not self.scene.walls.sides

    def _write_restart(self, name: str) -> str:
        path = f"{RESTART_DIR}/{name}.restart"
        self._restart(path)
        self.state.restart, self.state.step = path, self.step
        self._tick_clock()  # a killed run keeps the wall time up to its last restart
        if self.rank == 0:
            self.state.save(self.folder)
        self.comm.Barrier()
        self.last_restart = time.monotonic()
        return path

    def _periodic_restart(self) -> None:
        due = time.monotonic() - self.last_restart >= self.scene.numerics.restart_every
        if self.comm.bcast(due, root=0):
            self.restart_slot = 1 - self.restart_slot
            self._write_restart(f"periodic-{'ab'[self.restart_slot]}")

    def _end_phase(self, phase: str, following: str) -> None:
        self.state.phase, self.state.chunks = following, 0
        self.state.phase_ends[phase] = {"step": self.step, "energy_budget": self.state.energy_budget}
        path = self._write_restart(phase)
        self.log.info("%s done at step %d: %s", phase, self.step, path)

    def _bar(self, phase: str, total: float, unit: str):
        if self.rank != 0 or self.options.progress is False:
            disable = True
        else:
            disable = None if self.options.progress is None else False  # None: only on a terminal
        return tqdm(total=total, desc=f"{self.scene.name} {phase}", unit=unit, disable=disable, leave=True)


def _logger(folder: Path | None) -> logging.Logger:
    """On rank 0 (``folder`` given): everything to ``simulate.log``, warnings also to stderr."""
    logger = logging.getLogger("forcechains.simulate")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    if folder is not None:
        to_file = logging.FileHandler(folder / LOG_FILE)
        to_file.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        to_stderr = logging.StreamHandler(sys.stderr)
        to_stderr.setLevel(logging.WARNING)
        to_stderr.setFormatter(logging.Formatter("forcechains simulate: %(levelname)s: %(message)s"))
        logger.addHandler(to_file)
        logger.addHandler(to_stderr)
    return logger
