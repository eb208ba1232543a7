"""Where a run stands, kept in ``state.json`` of its folder so that it can resume.

The state names the phase, the restart file to continue from and what the
driver must know beyond LAMMPS' restart: settle chunks done, the energy
budget of the stability guard, the punch's start. It is rewritten
atomically, only after the restart file it names is complete.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from analysis.errors import InputError
from analysis.runs.folder import STATE_FILE, write_atomically

from .scene import Scene

PHASES = ("settle_fill", "settle_level", "compress", "indent", "done")


def following_phase(phase: str, scene: Scene) -> str:
    """The phase after `phase` in a run of `scene`: the compression only with ``[compress]``, the indent only
    with a ``[punch]``."""
    runs = [p for p in PHASES if (p != "compress" or scene.compress is not None) and (p != "indent" or scene.punch)]
    return runs[runs.index(phase) + 1]


@dataclass
class RunState:
    """Progress of one run.

    Attributes
    ----------
    phase : str
        One of `PHASES`: the phase to run (or continue) next.
    restart : str or None
        Restart file, relative to the run folder, that the phase continues from.
    step : int
        Step of that restart file.
    chunks : int
        Settle chunks already run in the current settle phase.
    energy_budget : float, J
        Kinetic energy the run can never exceed: twice the initial
        potential plus kinetic energy plus the punch work so far.
    punch_y0, punch_step0 : float, int
        Height of the punch face at first contact and the step the punch started.
    particles : int
        Number of disks (after levelling).
    wall_seconds : dict
        Wall time spent in each phase, s.
    atom_steps : int
        Disks times steps run by LAMMPS so far, over every resume (the
        cost measure of `forcechains study`).
    run_seconds : float
        Wall time LAMMPS spent in ``run`` commands for those atom-steps, s.
    walls : dict or None
        After ``[compress]``: each moved wall's position when the compression
        began and its displacement since, m (``{"left": [x0, dx], "right":
        [x1, dx], "lid": [y0, dy]}``); None before, and without ``[compress]``.
    phase_ends : dict
        For each finished phase, the ``step`` it ended at and the
        ``energy_budget`` then (J): what a run branched from that phase's
        restart file starts with (`forcechains.study`).
    """

    phase: str = "settle_fill"
    restart: str | None = None
    step: int = 0
    chunks: int = 0
    energy_budget: float = 0.0
    punch_y0: float | None = None
    punch_step0: int | None = None
    particles: int = 0
    wall_seconds: dict[str, float] = field(default_factory=dict)
    atom_steps: int = 0
    run_seconds: float = 0.0
    phase_ends: dict[str, dict] = field(default_factory=dict)
    walls: dict[str, list[float]] | None = None

    def save(self, folder: Path) -> None:
        """Write ``state.json`` atomically."""
        write_atomically(folder / STATE_FILE, json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def load(cls, folder: Path) -> "RunState":
        """Read ``state.json`` of a run folder.

        Raises
        ------
        InputError
            When the folder is not a run folder of this project.
        """
        path = folder / STATE_FILE
        try:
            state = cls(**json.loads(path.read_text()))
        except FileNotFoundError:
            raise InputError(f"{folder}: not a run folder (no {STATE_FILE})") from None
        except (json.JSONDecodeError, TypeError) as error:
            raise InputError(f"{path}: unreadable run state: {error}") from None
        if state.phase not in PHASES:
            raise InputError(f"{path}: unknown phase {state.phase!r}")
        return state
