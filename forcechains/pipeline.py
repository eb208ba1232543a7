"""Simulate (or resume) a scene into a run folder, then analyse it, and optionally report: the one route for all.

Each step is a ``forcechains`` subprocess, because LIGGGHTS ends its process
on an error and LAMMPS on several ranks runs under ``mpiexec``: the
simulation is ``forcechains simulate`` (``mpiexec -n K`` for LAMMPS on K
ranks, ``--ranks K`` for LIGGGHTS), skipped when the run is done and
resumed when it has begun (``state.json``); then ``forcechains analyze RUN``
and, if asked, ``forcechains track RUN`` (when the run has two snapshots or
more) and ``forcechains report RUN``. `forcechains run`, `make run`,
`forcechains.crosscheck` and `forcechains.study` all go through
`run_pipeline`.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from analysis.runs.folder import SNAPSHOT_GLOB, read_state

DONE, REFUSED, FAILED = "done", "refused", "failed"


@dataclass(frozen=True)
class Outcome:
    """How a pipeline ended: ``status`` is ``done``, ``refused`` (bad input or a guard, exit 2) or ``failed``.

    ``message`` says why (the last error line).
    """

    status: str
    message: str = ""


def forcechains_command(*arguments: str, ranks: int = 1) -> list[str]:
    """The command line of ``forcechains ARGUMENTS`` in this Python, under ``mpiexec -n ranks`` if ranks > 1."""
    command = [sys.executable, "-m", "forcechains", *arguments]
    if ranks > 1:
        command = [str(Path(sys.executable).parent / "mpiexec"), "-n", str(ranks), *command]
    return command


def simulate_options(max_dt_ratio: float | None, snapshots: bool) -> tuple[str, ...]:
    """The ``forcechains simulate`` flags of a run's guard bound and snapshots (``--max-dt-ratio``, ``--no-snapshots``)."""
    return (("--max-dt-ratio", repr(max_dt_ratio)) if max_dt_ratio is not None else ()) \
        + (() if snapshots else ("--no-snapshots",))


def simulate_arguments(folder: Path, scene: Path | None, engine: str, ranks: int,
                       extra: tuple[str, ...] = ()) -> list[str] | None:
    """The ``forcechains simulate`` arguments that bring `folder` to its end; None if it is done.

    A folder with a ``state.json`` is resumed (its scene and engine are its
    own); otherwise `scene` is run into it with `engine`.
    """
    state = read_state(folder)
    if state is not None and state.get("phase") == "done":
        return None
    if state is not None:
        arguments = ["simulate", "--resume", str(folder)]
    elif scene is None:
        raise ValueError(f"{folder} holds no run and no scene was given")
    else:
        arguments = ["simulate", str(scene), "--out", str(folder), "--engine", engine]
    if engine == "liggghts" and ranks > 1:
        arguments += ["--ranks", str(ranks)]
    return arguments + list(extra)


def run_pipeline(
    folder: Path,
    scene: Path | None = None,
    *,
    engine: str = "lammps",
    ranks: int = 1,
    simulate_extra: tuple[str, ...] = (),
    analyse: bool = True,
    track: bool = False,
    report: bool = False,
    log: TextIO | None = None,
    environment: dict[str, str] | None = None,
) -> Outcome:
    """Simulate or resume `folder` (from `scene`), analyse it, report it; stop at the first step that fails.

    Parameters
    ----------
    folder : Path
        The run folder.
    scene : Path, optional
        The scene file of a run not begun yet.
    engine : {"lammps", "liggghts", "yade"}
        For a run not begun yet (a resumed one keeps its own).
    ranks : int
        MPI ranks of the simulation.
    simulate_extra : tuple of str
        More ``forcechains simulate`` arguments (``--max-dt-ratio``, ``--no-snapshots``).
    analyse, track, report : bool
        Run ``forcechains analyze``, ``forcechains track`` (with `analyse`,
        skipped when the run has fewer than two snapshots: nothing to
        track) and ``forcechains report`` after the simulation.
    log : text stream, optional
        Where each command and its output go (default: this process's stdout and stderr).
    environment : dict, optional
        The subprocesses' environment (default: this process's).
    """
    steps = []  # (command, whether to run it, asked when its turn comes)
    simulate = simulate_arguments(folder, scene, engine, ranks, simulate_extra)
    if simulate is not None:
        steps.append((forcechains_command(*simulate, ranks=ranks if engine == "lammps" else 1), None))
    if analyse:
        steps.append((forcechains_command("analyze", str(folder)), None))
    if analyse and track:
        steps.append((forcechains_command("track", str(folder)), lambda: len(list(folder.glob(SNAPSHOT_GLOB))) >= 2))
    if report:
        steps.append((forcechains_command("report", str(folder)), None))
    for command, wanted in steps:
        if wanted is not None and not wanted():
            continue
        if log is not None:
            log.write(f"$ forcechains {' '.join(command[command.index('forcechains') + 1:])}\n")
            log.flush()
        done = subprocess.run(command, stdout=log, stderr=subprocess.PIPE if log is not None else None, text=True,
                              env=environment)
        if log is not None:
            log.write(done.stderr)
        if done.returncode != 0:
            text = done.stderr or ""
            lines = [line for line in text.splitlines() if "error" in line.lower()] or text.splitlines()
            status = REFUSED if done.returncode == 2 else FAILED
            return Outcome(status, lines[-1] if lines else f"exit status {done.returncode}")
    return Outcome(DONE)
