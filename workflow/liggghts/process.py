"""LIGGGHTS as a subprocess: its command line, and a log followed line by line as it grows.

LIGGGHTS ends the process on any error (``exit()``), so it never runs inside
Python: it runs as ``stdbuf -oL liggghts -in SCRIPT -screen screen.log -log
LOG`` in the run folder (under Debian's ``mpirun -np K`` for K ranks), in a
session of its own so that a kill takes its ranks too, and its log is read
as it grows (`workflow.engine.run_following`). Any ``ERROR`` line becomes one message (`error_message`).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from analysis.errors import InputError

LIGGGHTS = "liggghts"
MPIRUN = "/usr/bin/mpirun"
"""Debian's OpenMPI launcher, which the Debian ``liggghts`` is built against (not the venv's MPICH)."""
SCREEN_FILE = "screen.log"
STDERR_FILE = "stderr.log"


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


def command_line(script: str, log: str, ranks: int) -> list[str]:
    """The command line of a LIGGGHTS run of `script` in the run folder.

    ``-screen none`` would crash reading the STL, so the screen goes to a file.
    """
    run = ["stdbuf", "-oL", liggghts_path(), "-in", script, "-screen", SCREEN_FILE, "-log", log]
    if ranks == 1:
        return run
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [MPIRUN, *root, "-np", str(ranks), *run]


def error_message(folder: Path, log: Path, returncode: int, where: str) -> str:
    """One message from LIGGGHTS' ERROR line (screen file, log, or stderr) and the last command before it.

    `where` says where the run was (step, stability report).
    """
    files = (folder / SCREEN_FILE, log, folder / STDERR_FILE)
    for text in [path.read_text(errors="replace") for path in files if path.exists()]:
        lines = text.splitlines()
        for k, line in enumerate(lines):
            if "ERROR" in line:
                message = re.sub(r"\s*\(\./src/[^)]*\)\s*$", "", line.split("ERROR", 1)[1].lstrip(": "))
                before = [entry for entry in lines[:k] if entry.strip() and not entry.startswith((" ", "WARNING"))]
                last = f" [after: {before[-1].strip()}]" if before else ""
                return (
                    f"LIGGGHTS stopped (exit status {returncode}) near {where}: {message}{last}; "
                    f"see {folder / SCREEN_FILE}"
                )
    return (
        f"LIGGGHTS stopped with exit status {returncode} and no ERROR line; "
        f"see {folder / SCREEN_FILE} and {folder / STDERR_FILE}"
    )
