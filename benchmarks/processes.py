"""Fresh processes of the tree being benchmarked: wall time, peak resident memory, ``-X importtime``.

Every child runs with its working directory at `ROOT` and `ROOT` first on ``PYTHONPATH``, so that
``python -m forcechains`` and ``import analysis`` load this tree's packages, not the ones an
editable install of another checkout put on the path (`check_tree` makes sure).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The tree measured: the checkout this file is in."""


@dataclass(frozen=True)
class Finished:
    """One child process that exited 0.

    Attributes
    ----------
    wall : float
        Seconds from start to exit, measured by the process that started it.
    peak_rss : int
        Peak resident set size of the child (``ru_maxrss`` from ``wait4``), bytes.
    stdout, stderr : str
    """

    wall: float
    peak_rss: int
    stdout: str
    stderr: str


def child_environment(root: Path = ROOT, **extra: str) -> dict[str, str]:
    """This process' environment with `root` first on ``PYTHONPATH``, and `extra` set."""
    path = os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH", "")) if p)
    return {**os.environ, "PYTHONPATH": path, **extra}


WRAPPER = r"""
import json, os, subprocess, sys, time
started = time.perf_counter()
child = subprocess.Popen(sys.argv[2:])
_, status, usage = os.wait4(child.pid, 0)
report = {"wall": time.perf_counter() - started, "peak_rss": usage.ru_maxrss * 1024,
          "status": os.waitstatus_to_exitcode(status)}
with open(sys.argv[1], "w") as handle:
    json.dump(report, handle)
"""
"""A small process (``python -I -S``, about 10 MB) that starts, waits for and measures one child.

Linux keeps a process' peak resident size across ``exec``, so a child started straight from the
benchmark would count the benchmark's own resident size (hundreds of MB once it has written the
inputs) as its own; started from this wrapper, it counts at most the wrapper's.
"""


def run(arguments: list[str], root: Path = ROOT, **extra: str) -> Finished:
    """Run ``python ARGUMENTS`` in `root` in a fresh process (through `WRAPPER`); its wall time and peak RSS.

    Parameters
    ----------
    arguments : list of str
        Arguments after the interpreter, e.g. ``["-m", "forcechains", "--help"]``.
    root : Path
        Working directory and first ``PYTHONPATH`` entry.
    **extra : str
        Environment variables to set.

    Raises
    ------
    RuntimeError
        When the child exits with another status than 0 (with its stderr's end).
    """
    with tempfile.TemporaryDirectory(prefix="forcechains-bench-run-") as scratch:
        report = Path(scratch) / "report.json"
        command = [sys.executable, "-I", "-S", "-c", WRAPPER, str(report), sys.executable, *arguments]
        done = subprocess.run(command, cwd=root, env=child_environment(root, **extra), stdin=subprocess.DEVNULL,
                              capture_output=True, text=True, check=True)
        measured = json.loads(report.read_text())
    if measured["status"] != 0:
        raise RuntimeError(f"python {' '.join(arguments)} exited {measured['status']}:\n{done.stderr[-3000:]}")
    return Finished(measured["wall"], measured["peak_rss"], done.stdout, done.stderr)


MARK = "benchmarks.processes: measured from here"
MARKED = f"import sys; print({MARK!r}, file=sys.stderr, flush=True); import {{}}"
"""``python -c`` text that marks stderr, then imports a module: the imports after the mark are its own."""


def imports(stderr: str) -> list[tuple[int, float, str]]:
    """The ``-X importtime`` lines of `stderr` after `MARK` (all of them without a mark).

    Returns
    -------
    list of (int, float, str)
        ``(depth, cumulative seconds, module)`` in print order; depth 0 are the top-level imports.
    """
    lines = stderr.splitlines()
    if MARK in lines:
        lines = lines[lines.index(MARK) + 1 :]
    found = []
    for line in lines:
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        _, cumulative, name = line.removeprefix("import time:").split("|")
        found.append(((len(name) - len(name.lstrip()) - 1) // 2, int(cumulative) * 1e-6, name.strip()))
    return found


def import_seconds(stderr: str) -> float:
    """The sum of the cumulative column of the top-level imports in `stderr` (see `imports`)."""
    return sum(cumulative for depth, cumulative, _ in imports(stderr) if depth == 0)


def check_tree(root: Path = ROOT) -> None:
    """Raise `RuntimeError` unless children in `root` import its ``analysis``, ``forcechains`` and ``workflow``."""
    code = "import analysis, forcechains, workflow; print(analysis.__file__, forcechains.__file__, workflow.__file__)"
    elsewhere = [f for f in run(["-c", code], root).stdout.split() if not Path(f).is_relative_to(root)]
    if elsewhere:
        raise RuntimeError(f"children in {root} import packages of another tree: {elsewhere}")
