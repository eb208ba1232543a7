"""Benchmark: `forcechains simulate` against the plain LAMMPS executable on the same input.

    python -m benchmarks.workflow_bench inputs/punch-default.toml --ranks 1 2

`run` returns the same as Markdown lines; `rows` the table's row of ``make bench``
(``benchmarks/run.py``): one rank, one run.

For each rank count, runs the scene twice in a scratch folder: once with
``python -m forcechains simulate`` of this tree (`benchmarks.processes`: Python
driver, snapshots, guards, logs) and once
with the wheel's ``lmp -in in.lammps`` (the same phases as one input script),
and reports atom-steps per second of each, from the ``Loop time`` lines of
their ``log.lammps`` (steps x atoms summed over runs, over the wall time of
the whole process), and the driver's overhead.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks import processes
from benchmarks.table import Row
from workflow.lammps.driver import LAMMPS_LOG
from workflow.lammps.run import INPUT_FILE, prepare_folder
from workflow.scene_file import read_scene

LOOP = re.compile(r"Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms")
BIN = Path(sys.executable).parent


def atom_steps(log: Path) -> int:
    """Sum of steps x atoms over the runs recorded in a LAMMPS log."""
    return sum(int(steps) * int(atoms) for steps, atoms in LOOP.findall(log.read_text()))


def _mpi(ranks: int, command: list[str]) -> list[str]:
    return command if ranks == 1 else [str(BIN / "mpiexec"), "-n", str(ranks), *command]


def _timed(command: list[str], cwd: Path) -> float:
    started = time.monotonic()
    subprocess.run(command, cwd=cwd, env=processes.child_environment(), check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.monotonic() - started


def bench(scene_file: Path, ranks: int, scratch: Path) -> dict[str, float]:
    """Atom-steps/s of the driver and of plain LAMMPS on ``ranks`` ranks."""
    driver_run, plain_run = scratch / f"driver-{ranks}", scratch / f"plain-{ranks}"
    simulate = [sys.executable, "-m", "forcechains", "simulate", str(scene_file), "--out", str(driver_run)]
    driver_seconds = _timed(_mpi(ranks, simulate), scratch)
    prepare_folder(read_scene(scene_file), plain_run)
    plain = [str(BIN / "lmp"), "-in", INPUT_FILE, "-log", LAMMPS_LOG, "-screen", "none"]
    plain_seconds = _timed(_mpi(ranks, plain), plain_run)
    driver_rate = atom_steps(driver_run / LAMMPS_LOG) / driver_seconds
    plain_rate = atom_steps(plain_run / LAMMPS_LOG) / plain_seconds
    return {
        "ranks": ranks,
        "driver": driver_rate,
        "plain": plain_rate,
        "overhead": plain_rate / driver_rate - 1.0,
        "driver_seconds": driver_seconds,
        "plain_seconds": plain_seconds,
    }


def run(scene_file: Path = Path("inputs/punch-tiny.toml"), ranks: tuple[int, ...] = (1, 2)) -> list[str]:
    """Benchmark ``scene_file`` on each rank count; return Markdown lines."""
    lines = [
        f"## LAMMPS workflow ({scene_file.name})",
        "",
        "| ranks | simulate atom-steps/s | plain lmp atom-steps/s | overhead | wall s (simulate / lmp) |",
        "|---:|---:|---:|---:|---:|",
    ]
    scratch = Path(tempfile.mkdtemp(prefix="forcechains-bench-"))
    try:
        for count in ranks:
            r = bench(scene_file.resolve(), count, scratch)
            lines.append(
                f"| {count} | {r['driver']:.3g} | {r['plain']:.3g} | {100 * r['overhead']:.1f}% "
                f"| {r['driver_seconds']:.1f} / {r['plain_seconds']:.1f} |"
            )
    finally:
        shutil.rmtree(scratch)
    return lines + [""]


def rows(scene_file: Path = Path("inputs/punch-tiny.toml")) -> list[Row]:
    """The row of ``make bench``: the driver's atom-steps/s over plain LAMMPS', one rank, one run."""
    with tempfile.TemporaryDirectory(prefix="forcechains-bench-") as scratch:
        r = bench(scene_file.resolve(), 1, Path(scratch))
    return [Row(f"workflow.{scene_file.stem}.ranks1", f"workflow: `simulate` atom-steps/s over plain `lmp`'s "
                f"({scene_file.name}, 1 rank, 1 run)", "x", [r["driver"] / r["plain"]], better="higher")]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.workflow_bench", description=__doc__.splitlines()[0])
    parser.add_argument("scene", type=Path, nargs="?", default=Path("inputs/punch-tiny.toml"))
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    print("\n".join(run(args.scene, tuple(args.ranks))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
