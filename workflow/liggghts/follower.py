"""What a LIGGGHTS run's log says, line by line: progress, guards, phase ends, snapshots, forces.

* thermo rows drive the progress bars (tqdm) and the energy guard
  (`workflow.engine.check_energy`);
* ``forcechains:`` markers (`workflow.liggghts.data.MARKER`) record phase
  ends in ``state.json`` (`workflow.runstate`: the step, the energy budget
  and the wall time of each phase, as LAMMPS runs do) and trigger the conversion
  of each depth's dumps into the NPZ snapshot `analysis.read_run` reads
  (`workflow.liggghts.snapshots`);
* indent thermo rows become ``forces.csv`` (`workflow.engine.ForcesLog`:
  the force of the bed on the punch, the bottom and the side walls, N);
* ``Loop time`` lines count the atom-steps and LIGGGHTS' own run time.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from analysis.runs.folder import RESTART_DIR, snapshot_path, snapshot_stem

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
from .commands import thermo_columns
from .data import MARKER
from .snapshots import read_snapshot

_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms")


@dataclass
class _Bar:
    """The progress bar of the current phase."""

    phase: str
    bar: tqdm
    start: int


class Follower:
    """Interprets the lines of one LIGGGHTS log of a run (`line`), keeping its state and files up to date."""

    def __init__(self, scene: Scene, folder: Path, state: RunState, options: Options, report: list[str],
                 log: logging.Logger) -> None:
        self.scene, self.folder, self.state, self.options, self.report, self.log = (
            scene, folder, state, options, report, log)
        self.columns: list[str] = []
        self.bar: _Bar | None = None
        self.last_forces_step: int | None = None
        self.settling: tuple[float, float] | None = None
        """The mean kinetic energy per disk (J) of the last thermo row of a settle phase, and its time in it (s)."""
        self.atom_steps = 0.0
        self.loop_seconds = 0.0
        self.clock = PhaseClock(state)  # a resumed phase starts over from its restart
        self.clock.start(state.phase)
        walls = ["punch"] + [wall for wall, on in (("bottom", scene.walls.bottom), ("sides", scene.walls.sides)) if on]
        self.forces = ForcesLog(folder, walls)

    def line(self, line: str) -> None:
        """Act on one line of the log."""
        words = line.split()
        if not words:
            return
        if words[0] == "Step":  # LIGGGHTS truncates the names: take them from the script
            self.columns = thermo_columns(self.scene, indent="punchmes" in words, bed="all" if "Atoms" in words else "bed")
            if len(self.columns) != len(words):
                self.columns = []
        elif words[0] == MARKER:
            self._marker(words[1:])
        elif self.columns and len(words) == len(self.columns) and _numeric(words):
            self._thermo(dict(zip(self.columns, (float(w) for w in words))), indent="f_punchmesh[1]" in self.columns)
        elif (match := _LOOP.search(line)) is not None:
            self.loop_seconds += float(match.group(1))
            self.atom_steps += int(match.group(2)) * int(match.group(3))

    def close(self) -> None:
        """Close the progress bar of the phase that was running."""
        if self.bar is not None:
            self.bar.bar.close()
            self.bar = None

    def _marker(self, words: list[str]) -> None:
        s = self.state
        if words[0] == "phase" and words[2] == "done":
            phase, step = words[1], int(words[3])
            if phase != "indent" and self.settling is not None:
                log_settled(self.log, self.scene, phase, *self.settling)
                self.settling = None
            end_phase(s, self.clock, self.scene, phase, step, f"{RESTART_DIR}/{phase}.restart")
            s.save(self.folder)
            self.log.info("%s done at step %d: %s", phase, step, s.restart)
            self.close()
        elif words[0] == "punch":
            s.punch_y0, s.punch_step0 = float(words[1]), int(float(words[2]))
            s.save(self.folder)
            self.log.info("punch starts at y = %.6g m, step %d", s.punch_y0, s.punch_step0)
        elif words[0] == "snapshot":
            self._snapshot(float(words[1]))

    def _thermo(self, row: dict[str, float], indent: bool) -> None:
        step, s = int(row["step"]), self.state
        check_energy(row["c_ke"] + row["c_rot"], s, step, self.report)
        s.particles = int(row["atoms"] if "atoms" in row else row["v_disks"])  # v_disks: the bed, parked disks aside
        phase = "indent" if indent else s.phase
        if self.bar is None or self.bar.phase != phase:
            self._open_bar(phase, step)
        bar = self.bar
        if phase == "indent":
            bar.bar.update(step - s.punch_step0 - bar.bar.n)
            depth = 100 * punch_depth(self.scene, s.punch_step0, step)
            t = step * self.scene.numerics.timestep
            bar.bar.set_postfix_str(f"t={t:.4f} s depth={depth:.2f}% N={s.particles} KE/N={row['v_ke_mean']:.2e} J")
            self._forces(step, row)
        else:
            settled_for = (step - bar.start) * self.scene.numerics.timestep
            self.settling = (row["v_ke_mean"], settled_for)
            bar.bar.update(round(settled_for, 6) - bar.bar.n)
            bar.bar.set_postfix_str(f"N={s.particles} KE/N={row['v_ke_mean']:.2e} J")

    def _open_bar(self, phase: str, step: int) -> None:
        self.close()
        if phase == "indent":
            total, unit = depth_steps(self.scene)[-1], "step"
        else:
            total, unit = self.scene.settle.max_time, "s"
        self.bar = _Bar(phase, progress_bar(self.options, f"{self.scene.name} {phase}", total, unit), step)

    def _forces(self, step: int, row: dict[str, float]) -> None:
        """A row of ``forces.csv``: the force of the bed on each wall (the mesh's, minus the disks' on the planes)."""
        if step == self.last_forces_step:
            return
        self.forces.start()
        punch = (row["f_punchmesh[1]"], row["f_punchmesh[2]"])
        forces = [punch]
        if self.scene.walls.bottom:
            forces.append((-row["c_bottom_force[1]"], -row["c_bottom_force[2]"]))
        if self.scene.walls.sides:
            forces.append(
                (-row["c_left_force[1]"] - row["c_right_force[1]"], -row["c_left_force[2]"] - row["c_right_force[2]"])
            )
        if self.last_forces_step is not None:
            add_punch_work(self.state, self.scene, punch[1], step - self.last_forces_step)
        self.last_forces_step = step
        depth = punch_depth(self.scene, self.state.punch_step0, step)
        self.forces.append(step, step * self.scene.numerics.timestep, depth, forces)

    def _snapshot(self, depth: float) -> None:
        if snapshot_path(self.folder, depth).exists():
            return
        step, snapshot = read_snapshot(self.scene, self.folder / snapshot_stem(depth))
        save_snapshot(self.folder, self.scene, depth, step, snapshot, self.log)


def _numeric(words: list[str]) -> bool:
    try:
        [float(w) for w in words]
    except ValueError:
        return False
    return True
