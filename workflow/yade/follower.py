"""What a YADE run's log says, line by line (``forcechains: <event> <values>``, `workflow.yade.data.MARKER`).

* ``thermo PHASE STEP DISKS KINETIC MEAN`` (each settle chunk, each observed
  indent step) drives the progress bars and the energy guard
  (`workflow.engine.check_energy`; the kinetic energy in J);
* ``forces STEP FX FY ...`` becomes a row of ``forces.csv``
  (`workflow.engine.ForcesLog`: the force of the bed on the punch, the
  bottom and the side walls, N) and raises the energy budget by the punch work;
* ``resumed PHASE STEP FILE`` and ``filled N`` are logged; ``levelled N`` and
  ``punch Y0 STEP0`` are recorded in ``state.json``;
* ``snapshot DEPTH STEP``: the script's CSV files of that depth become the
  run folder's NPZ snapshot (`workflow.yade.snapshots`);
* ``ran ATOM_STEPS SECONDS`` counts the work since the last restart;
* ``restart STEP FILE`` (a restart written) and ``phase PHASE done STEP``
  (after the phase's restart) move ``state.json`` on (`workflow.runstate`:
  the restart, its step, the phase ends and their wall times, as the other
  engines keep them).
"""

from __future__ import annotations

import logging
from pathlib import Path

from tqdm import tqdm

from ..engine import (
    ForcesLog,
    Options,
    PhaseClock,
    add_punch_work,
    check_energy,
    depth_steps,
    end_phase,
    log_settled,
    progress_bar,
    punch_depth,
    save_snapshot,
)
from ..runstate import RunState
from ..scene import Scene
from .data import FILL_FILE, MARKER
from .snapshots import read_snapshot


class Follower:
    """Interprets the lines of one YADE log of a run (`line`), keeping its state and files up to date.

    Attributes
    ----------
    step : int
        The last step a line named (for messages).
    atom_steps : int
        Disks x steps this log reported.
    seconds : float
        Wall seconds of YADE's ``O.run`` for them, s.
    """

    def __init__(self, scene: Scene, folder: Path, state: RunState, options: Options, report: list[str],
                 log: logging.Logger) -> None:
        self.scene, self.folder, self.state, self.options, self.report, self.log = (
            scene, folder, state, options, report, log)
        self.step = state.step
        self.atom_steps, self.seconds = 0, 0.0
        self.bar: tuple[str, tqdm, int] | None = None
        """The progress bar of the running phase: phase, bar, its first step."""
        self.settling: tuple[float, float] | None = None
        """The mean kinetic energy per disk (J) of the last thermo line of a settle phase, and its time in it (s)."""
        self.last_forces_step: int | None = None
        self.clock = PhaseClock(state)  # a resumed phase starts over from its restart
        self.clock.start(state.phase)
        walls = ["punch"] + [wall for wall, on in (("bottom", scene.walls.bottom), ("sides", scene.walls.sides)) if on]
        self.forces = ForcesLog(folder, walls)

    def line(self, line: str) -> None:
        """Act on one line of the log."""
        words = line.split()
        if len(words) < 2 or words[0] != MARKER:
            return
        event, values = words[1], words[2:]
        if event == "thermo":
            self._thermo(values[0], int(values[1]), int(values[2]), float(values[3]), float(values[4]))
        elif event == "forces":
            self._forces(int(values[0]), [float(v) for v in values[1:]])
        elif event == "resumed":
            self.log.info("resuming phase %s at step %s from %s", values[0], values[1], values[2])
        elif event == "filled":
            self.log.info("filled %d disks (%s)", int(values[0]), FILL_FILE)
        elif event == "levelled":
            self.state.particles = int(values[0])
            self.log.info("levelled at %.4g m: %d disks left", self.scene.box.bed_height, self.state.particles)
        elif event == "punch":
            self.state.punch_y0, self.state.punch_step0 = float(values[0]), int(values[1])
            self.log.info("punch starts at y = %.6g m, step %d", self.state.punch_y0, self.state.punch_step0)
        elif event == "snapshot":
            depth, step = float(values[0]), int(values[1])
            save_snapshot(self.folder, self.scene, depth, step, read_snapshot(self.scene, self.folder, depth), self.log)
        elif event == "ran":
            self.atom_steps += int(values[0])
            self.seconds += float(values[1])
            self.state.atom_steps += int(values[0])
            self.state.run_seconds += float(values[1])
        elif event == "restart":
            self._restart(int(values[0]), values[1])
        elif event == "phase":
            self._phase_done(values[0], int(values[2]))

    def close(self) -> None:
        """Close the progress bar of the phase that was running."""
        if self.bar is not None:
            self.bar[1].close()
            self.bar = None

    def _thermo(self, phase: str, step: int, disks: int, kinetic: float, mean: float) -> None:
        self.step = step
        check_energy(kinetic, self.state, step, self.report)
        self.state.particles = disks
        if self.bar is None or self.bar[0] != phase:
            self.close()
            total, unit = (depth_steps(self.scene)[-1], "step") if phase == "indent" else (self.scene.settle.max_time, "s")
            self.bar = (phase, progress_bar(self.options, f"{self.scene.name} {phase}", total, unit), step)
        _, bar, start = self.bar
        if phase == "indent":
            bar.update(step - self.state.punch_step0 - bar.n)
            depth = 100 * punch_depth(self.scene, self.state.punch_step0, step)
            t = step * self.scene.numerics.timestep
            bar.set_postfix_str(f"t={t:.4f} s depth={depth:.2f}% N={disks} KE/N={mean:.2e} J")
        else:
            settled_for = (step - start + self.scene.settle.chunk) * self.scene.numerics.timestep
            self.settling = (mean, settled_for)
            bar.update(round(settled_for, 6) - bar.n)
            bar.set_postfix_str(f"N={disks} KE/N={mean:.2e} J")

    def _forces(self, step: int, values: list[float]) -> None:
        """A row of ``forces.csv``, and the punch work since the last one."""
        self.forces.start()
        if self.last_forces_step is not None:
            add_punch_work(self.state, self.scene, values[1], step - self.last_forces_step)
        self.last_forces_step = step
        depth = punch_depth(self.scene, self.state.punch_step0, step)
        forces = list(zip(values[0::2], values[1::2]))
        self.forces.append(step, step * self.scene.numerics.timestep, depth, forces)

    def _restart(self, step: int, restart: str) -> None:
        self.state.restart, self.state.step = restart, step
        self.clock.tick()
        self.state.save(self.folder)
        self.log.info("restart at step %d: %s", step, restart)

    def _phase_done(self, phase: str, step: int) -> None:
        """The state after `phase` (its restart is the one just written): the next phase, or done."""
        s = self.state
        if phase != "indent" and self.settling is not None:
            log_settled(self.log, self.scene, phase, *self.settling)
            self.settling = None
        assert s.restart is not None  # the restart marker comes first
        end_phase(s, self.clock, self.scene, phase, step, s.restart)
        s.save(self.folder)
        self.log.info("%s done at step %d: %s", phase, step, s.restart)
        self.close()
