"""LIGGGHTS as a subprocess: its command line, and a log followed line by line as it grows.

LIGGGHTS ends the process on any error (``exit()``), so it never runs inside
Python: it runs as ``stdbuf -oL liggghts -in SCRIPT -screen screen.log -log
LOG`` in the run folder (under Debian's ``mpirun -np K`` for K ranks), in a
session of its own so that a kill takes its ranks too, and its log is read
as it grows. Any ``ERROR`` line becomes one message (`error_message`).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

from analysis.errors import InputError

LIGGGHTS = "liggghts"
MPIRUN = "/usr/bin/mpirun"
"""Debian's OpenMPI launcher, which the Debian ``liggghts`` is built against (not the venv's MPICH)."""
SCREEN_FILE = "screen.log"
STDERR_FILE = "stderr.log"
POLL_SECONDS = 0.2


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


def run_following(cmd: list[str], folder: Path, log: Path, on_line: Callable[[str], None]) -> subprocess.Popen:
    """Run `cmd` in `folder`, calling `on_line` on every line of `log` as it is written; return the ended process.

    If `on_line` (or anything else) raises, the process and its ranks are
    killed before the exception goes on.
    """
    log.unlink(missing_ok=True)
    with open(folder / STDERR_FILE, "w") as stderr:
        process = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.DEVNULL, stderr=stderr, start_new_session=True)
    try:
        _follow(process, log, on_line)
    except BaseException:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)  # its own session: LIGGGHTS, or mpirun and its ranks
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
        time.sleep(POLL_SECONDS)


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
