"""The phases of a LAMMPS run on one rank: fill and settle, level, settle, indent with snapshots.

1. fill and settle (``settle_fill``): the disks of ``fill.data`` fall under
   gravity, in chunks, until the mean kinetic energy per disk is below the
   scene's threshold (or its maximum time has passed, with a warning);
2. level: delete the disks reaching above the bed height, then settle again
   (``settle_level``);
3. compress (``[compress]`` only): a lid on the highest disk, lid and side
   walls under a servo until each carries the target stress
   (`workflow.lammps.commands.compress_start`); without a punch the
   compressed bed is the snapshot at depth 0;
4. indent: the punch starts on the highest disk under its face (after a
   compression: at the lid's face, through its opening) and moves
   down at constant speed; at each snapshot depth (the exact step of that
   depth) the state is written (`workflow.lammps.probe`), and every
   ``log_every`` steps a row of ``forces.csv`` (`workflow.engine.ForcesLog`).

Every run is followed by the energy guard (`workflow.engine.check_energy`);
restarts and phase clocks are `workflow.lammps.restarts`.
"""

from __future__ import annotations

import math
from pathlib import Path

from analysis.runs.folder import snapshot_path

from ..engine import (
    ForcesLog,
    Options,
    PhaseClock,
    SimulationError,
    add_punch_work,
    check_energy,
    close_logger,
    depth_steps,
    log_settled,
    progress_bar,
    punch_depth,
    run_logger,
)
from ..fill import overlap_energy
from ..runstate import RunState, following_phase
from ..scene import Scene
from . import commands
from .commands import LammpsLaw
from .probe import take_snapshot
from .restarts import Restarts
from .session import Session

LAMMPS_LOG = "log.lammps"
FINAL_DUMP = "final.atoms.dump"


class Driver:
    """One run of `scene` under `law` on one rank of the communicator; rank 0 also writes the files."""

    def __init__(self, scene: Scene, law: LammpsLaw, folder: Path, options: Options, comm, state: RunState,
                 report: list[str]):
        self.scene, self.law, self.folder, self.options, self.state = scene, law, folder, options, state
        self.report = report
        self.rank = comm.Get_rank()
        self.log = run_logger(folder if self.rank == 0 else None, echo_warnings=True)
        self.session = Session(comm, report)
        self.clock = PhaseClock(state)
        self.restarts = Restarts(self.session, scene, folder, state, self.clock)
        self.resumed_at: int | None = None
        self.atom_steps = 0
        self.run_seconds = 0.0

    def run(self, resume: bool) -> None:
        """All phases from the state's phase on."""
        session, s = self.session, self.state
        session.command(f"log {LAMMPS_LOG}{' append' if resume else ''}")
        if resume and s.restart is not None:
            self.log.info("resuming %s in phase %s from %s (step %d)", self.folder, s.phase, s.restart, s.step)
            session.commands(commands.restarted(self.scene, self.law, s.restart, s.walls))
            if self.rank == 0:
                ForcesLog(self.folder, []).truncate(s.step)
            # a restart written in the indent phase comes after its depth's set-up and snapshot;
            # the one that ends settle_level (punch not placed yet) comes before depth 0's
            self.resumed_at = s.step if s.punch_y0 is not None else None
        else:
            if resume:
                self.log.info("resuming %s: no restart file yet, starting from the fill", self.folder)
            self._fill()
        if s.phase == "settle_fill":
            self._settle("settle_fill")
            session.commands(commands.level(self.scene))
            self.log.info("levelled at %.4g m: %d disks left", self.scene.box.bed_height, session.natoms)
            s.particles = session.natoms
            self._end_phase("settle_fill", "settle_level")
        if s.phase == "settle_level":
            self._settle("settle_level")
            self._end_phase("settle_level", following_phase("settle_level", self.scene))
        if s.phase == "compress":
            self._compress()
            self._end_phase("compress", following_phase("compress", self.scene))
        if s.phase == "indent":
            self._indent()
            self._end_phase("indent", "done")
        session.command(f"write_dump all custom {FINAL_DUMP} id radius x y vx vy modify sort id format float %.17g")
        if self.run_seconds > 0:
            self.log.info(
                "LAMMPS ran %.3g atom-steps in %.1f s: %.3g atom-steps/s",
                self.atom_steps,
                self.run_seconds,
                self.atom_steps / self.run_seconds,
            )

    def close(self) -> None:
        self.session.close()
        close_logger(self.log)

    def _fill(self) -> None:
        """Read the disks of the fill; set the energy budget from their energy."""
        session, s = self.session, self.state
        for line in self.report:
            self.log.info("%s", line)
        session.commands(commands.fresh(self.scene, self.law))
        # the elastic energy of a [fill] positions packing's overlaps is released too
        initial = session.potential_energy(self.scene.gravity) + overlap_energy(self.scene, self.law)
        names = commands.NAMES
        s.energy_budget = 2.0 * (initial + session.scalar(names.ke) + session.scalar(names.rot))
        s.particles = session.natoms
        packing = self.scene.fill.positions
        if packing is not None and packing.is_state:  # an exported bed continues from the indent
            s.phase = "indent" if self.scene.punch is not None else "done"
            if packing.punch_face is not None:
                s.punch_y0, s.punch_step0 = packing.punch_face, session.step
        if self.rank == 0:
            s.save(self.folder)
        self.log.info("filled %d disks (%s)%s", s.particles, commands.DATA_FILE,
                      f"; the state of {packing.path}, from the indent" if packing is not None and packing.is_state
                      else "")

    def advance(self, steps: int, pre: bool = False) -> None:
        """Run ``steps`` steps (with a full set-up if asked or required), count them, check the guard."""
        seconds = self.session.run(steps, pre)
        atom_steps = steps * self.session.natoms
        self.run_seconds += seconds
        self.atom_steps += atom_steps
        self.state.run_seconds += seconds
        self.state.atom_steps += atom_steps
        check_energy(self.session.kinetic_energy(), self.state, self.session.step, self.report)

    def _mean_kinetic(self) -> float:
        return self.session.kinetic_energy() / self.session.natoms

    def _settle(self, phase: str) -> None:
        settle, dt, s = self.scene.settle, self.scene.numerics.timestep, self.state
        chunks = max(1, round(settle.max_time / (settle.chunk * dt)))
        self.clock.start(phase)
        self.session.commands(commands.settle_start(self.scene, phase))
        with self._bar(phase, total=round(chunks * settle.chunk * dt, 6), unit="s") as bar:
            bar.update(round(s.chunks * settle.chunk * dt, 6))
            mean = math.inf
            while s.chunks < chunks:
                self.advance(settle.chunk, pre=True)
                s.chunks += 1
                mean = self._mean_kinetic()
                bar.update(round(settle.chunk * dt, 6))
                bar.set_postfix_str(f"N={self.session.natoms} KE/N={mean:.2e} J")
                if mean < settle.mean_ke:
                    break
                self.restarts.periodic()
        self.session.commands(commands.settle_end(self.scene, phase))
        log_settled(self.log, self.scene, phase, mean, s.chunks * settle.chunk * dt)
        self.clock.stop()

    def _compress(self) -> None:
        """``[compress]``: the servo chunk by chunk (`workflow.lammps.commands.compress_servo`) until every wall
        carries the target stress and the bed is at rest, or ``max_time``; then the walls stay (state.json)."""
        scene, s, session = self.scene, self.state, self.session
        compress, chunk, dt = scene.compress, scene.settle.chunk, scene.numerics.timestep
        chunks = max(1, round(compress.max_time / (chunk * dt)))
        self.clock.start("compress")
        session.commands(commands.compress_start(scene))
        sigmas, converged = {}, False
        with self._bar("compress", total=round(chunks * chunk * dt, 6), unit="s") as bar:
            for done in range(1, chunks + 1):
                session.commands(commands.compress_servo(scene))
                speeds = {wall: abs(session.variable(f"{wall}_v")) for wall, _ in commands.COMPRESS_WALLS}
                self.advance(chunk, pre=True)
                sigmas = {wall: session.variable(f"sigma_{wall}") for wall, _ in commands.COMPRESS_WALLS}
                lengths = {"left": session.variable("bed_height"), "right": session.variable("bed_height"),
                           "lid": session.variable("bed_width")}
                work = sum(abs(sigmas[w]) * lengths[w] * scene.particles.thickness * speeds[w] for w in sigmas)
                s.energy_budget += 2.0 * work * chunk * dt
                bar.update(round(chunk * dt, 6))
                bar.set_postfix_str(" ".join(f"{w}={v:.4g}" for w, v in sigmas.items()) + " Pa")
                converged = session.variable("compressed") > 0
                if converged:
                    break
        session.commands(commands.compress_hold(scene))
        s.walls = {wall: [0.0 if wall == "left" else scene.box.width if wall == "right" else session.variable("lid_y0"),
                          session.variable(f"{wall}_d")] for wall, _ in commands.COMPRESS_WALLS}
        left, right, lid = (sum(s.walls[w]) for w, _ in commands.COMPRESS_WALLS)
        stresses = ", ".join(f"{wall} {value:.6g}" for wall, value in sigmas.items())
        message = (f"compress: wall stresses {stresses} Pa (target {compress.pressure:.6g}) after {done * chunk * dt:.4g} "
                   f"s; walls at x = {left:.6g}, {right:.6g} m, lid at y = {lid:.6g} m")
        if converged:
            self.log.info("%s", message)
        else:
            self.log.warning("%s: not within %g of the target at rest after the maximum %.4g s; continuing", message,
                             compress.tolerance, compress.max_time)
        if scene.punch is not None:
            s.punch_y0, s.punch_step0 = lid, session.step  # the punch starts at the lid's face
        elif self.options.snapshots:
            self.advance(0, pre=True)
            take_snapshot(session, scene, self.law, self.folder, s, 0.0, commands.fixed_walls(scene), self.log)
        self.clock.stop()

    def _place_punch(self) -> None:
        """Find the first contact height (the top of the highest disk under the face) and the step."""
        session, s = self.session, self.state
        session.commands(commands.thermo_style(["step", f"c_{commands.NAMES.top}"]))
        self.advance(0, pre=True)
        s.punch_y0, s.punch_step0 = session.scalar(commands.NAMES.top), session.step
        if s.punch_y0 <= 0.0:
            raise SimulationError(f"no disk under the punch face at step {session.step}: widen [punch] width")
        self.log.info("punch starts at y = %.6g m, step %d", s.punch_y0, s.punch_step0)

    def _indent(self) -> None:
        scene, s, session = self.scene, self.state, self.session
        punch = scene.punch
        assert punch is not None
        self.clock.start("indent")
        if s.punch_y0 is None:
            self._place_punch()
        session.commands(commands.punch(scene, repr(s.punch_y0), str(s.punch_step0)))
        walls = ["punch"] + commands.fixed_walls(scene)
        forces = ForcesLog(self.folder, walls)
        if self.rank == 0:
            forces.start()
        targets = [s.punch_step0 + n for n in depth_steps(scene)]
        with self._bar("indent", total=targets[-1] - s.punch_step0, unit="step") as bar:
            bar.update(session.step - s.punch_step0)
            for depth, target in zip(punch.depths, targets):
                if target < session.step or target == self.resumed_at:
                    continue  # done before the restart (restarts come after a depth's set-up and snapshot)
                stepped = False
                while session.step < target:
                    stepped = True
                    self.restarts.periodic()  # before the step, never between a depth and its snapshot
                    since = session.step - s.punch_step0
                    steps = min(punch.log_every - since % punch.log_every, target - session.step)
                    self.advance(steps)
                    bar.update(steps)
                    t = session.step * scene.numerics.timestep
                    depth_now = 100 * punch_depth(scene, s.punch_step0, session.step)
                    bar.set_postfix_str(
                        f"t={t:.4f} s depth={depth_now:.2f}% N={session.natoms} KE/N={self._mean_kinetic():.2e} J"
                    )
                    if session.step < target:
                        self._log_forces(forces, steps)
                # The wall forces of the step just run, before the set-up: a set-up sees the
                # moving punch at rest (see commands.punch), its forces.csv row would dip.
                since_log = (session.step - s.punch_step0) % punch.log_every or punch.log_every
                if stepped:
                    self._log_forces(forces, since_log)
                # every depth gets its set-up, with or without a snapshot, so both runs are the same
                self.advance(0, pre=True)
                if not stepped:
                    self._log_forces(forces, since_log)
                if self.options.snapshots and not snapshot_path(self.folder, depth).exists():
                    take_snapshot(session, scene, self.law, self.folder, s, depth, walls, self.log)
        self.clock.stop()

    def _log_forces(self, forces: ForcesLog, steps: int) -> None:
        """A row of ``forces.csv`` (rank 0) and the punch's work over the last `steps` steps."""
        session, scene = self.session, self.scene
        values = [-session.vector(f"{wall}_force") for wall in forces.walls]
        add_punch_work(self.state, scene, values[0][1], steps)
        if self.rank == 0:
            step = session.step
            depth = punch_depth(scene, self.state.punch_step0, step)
            forces.append(step, step * scene.numerics.timestep, depth, [tuple(value) for value in values])

    def _end_phase(self, phase: str, following: str) -> None:
        path = self.restarts.end_phase(phase, following)
        self.log.info("%s done at step %d: %s", phase, self.session.step, path)

    def _bar(self, phase: str, total: float, unit: str):
        return progress_bar(self.options, f"{self.scene.name} {phase}", total, unit, shown=self.rank == 0)
