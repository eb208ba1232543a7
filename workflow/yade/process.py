"""YADE as a subprocess: which Python runs it, its command line, and what its end says.

The script runs as a module of the Python YADE is built for (the ``#!``
line of ``/usr/bin/yade``; YADE's modules are the folder its launcher puts
on ``sys.path``): no TCP or XMLRPC servers, the usual exit status, one
OpenMP thread (``OMP_NUM_THREADS=1``: a repeatable run). The project's
virtual environment cannot import YADE. A Python error in the script, or
one YADE raises (a ``PyRunner`` error ends in the Python error it caught),
becomes one message (`error_message`); a YADE that ends before the run is
done, killed or not, one that says how to resume (`stopped_message`).
"""

from __future__ import annotations

import os
import re
import signal
from pathlib import Path

from analysis.errors import InputError

from ..runstate import RunState

YADE = Path("/usr/bin/yade")
STDERR_FILE = "stderr.log"
_MODULES = re.compile(r"""^\s*sys\.path\.insert\(\s*\d+\s*,\s*['"]([^'"]+)['"]\s*\)""", re.MULTILINE)
_ERROR = re.compile(r"^\s*([A-Za-z_][\w.]*(?:Error|Exception|Exit)\b.*)$")


def yade_python() -> tuple[str, str]:
    """The Python that runs YADE and YADE's module folder, from the launcher ``/usr/bin/yade``.

    Raises
    ------
    InputError
        When YADE is not installed (or its launcher names neither).
    """
    try:
        text = YADE.read_text(errors="replace")
    except OSError:
        raise InputError(f"YADE is not installed (no {YADE}): apt-get install yade") from None
    shebang, modules = text.splitlines()[0], _MODULES.search(text)
    if not shebang.startswith("#!") or modules is None:
        raise InputError(f"{YADE}: not YADE's launcher (no #! line or no sys.path.insert of its modules)")
    return shebang[2:].strip(), modules.group(1)


def command_line(script: str, restart: str | None) -> list[str]:
    """The command line of the script in the run folder, resuming from `restart` (relative) if given."""
    python, _ = yade_python()
    return [python, script, *(["--resume", restart] if restart else [])]


def environment() -> dict[str, str]:
    """This process's environment with one OpenMP thread."""
    return {**os.environ, "OMP_NUM_THREADS": "1"}


def error_message(folder: Path, returncode: int, where: str) -> str:
    """One message from the last Python error line YADE wrote to ``stderr.log``; `where` says where the run was."""
    path = folder / STDERR_FILE
    lines = path.read_text(errors="replace").splitlines() if path.exists() else []
    errors = [match.group(1).strip() for line in lines if (match := _ERROR.match(line))]
    said = errors[-1] if errors else next((line.strip() for line in reversed(lines) if line.strip()), "no message")
    return f"YADE stopped (exit status {returncode}) {where}: {said}; see {path}"


def stopped_message(folder: Path, state: RunState, returncode: int, where: str) -> str:
    """Why a YADE that ended before the run was done (killed, or exit status 0) is an error, and how to resume."""
    how = f"was killed by {signal.Signals(-returncode).name}" if returncode < 0 else "ended with status 0"
    return (f"YADE {how} {where}, before the end of the run; forcechains simulate --resume {folder} continues "
            f"from {state.restart or 'the start'}")
