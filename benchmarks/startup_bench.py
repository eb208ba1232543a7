"""Start-up: ``--help`` of the command and of each subcommand, and the import time of each module.

    python -m benchmarks.startup_bench [--runs 5]

Each measurement is a fresh process of this tree (`benchmarks.processes`), the commands taken in
turn round after round, so that a change in the machine's load hits all of them; reported are
medians. The import time of a module is the sum of the cumulative column of the top-level
imports that ``python -X importtime -c "import MODULE"`` prints after the interpreter's own
start-up. The same runs tell which of `FORBIDDEN` ``import analysis`` loads.
"""

from __future__ import annotations

import argparse

from benchmarks import processes
from benchmarks.table import Row, markdown

FORBIDDEN = ("matplotlib", "scipy.stats", "lammps", "mpi4py", "dask")
"""Modules that ``import analysis`` and ``forcechains analyze`` must not load (the issue's list)."""


def subcommands() -> list[tuple[str, str]]:
    """``(subcommand, module)`` of every ``forcechains`` subcommand, in the CLI's order."""
    from forcechains.cli import SUBCOMMANDS

    return [(module.NAME, module.__name__) for module in SUBCOMMANDS]


def forbidden_imports(stderr: str) -> str:
    """The modules of `FORBIDDEN` (or their submodules) that an ``-X importtime`` stderr shows loaded; "none"."""
    loaded = {name for _, _, name in processes.imports(stderr)}
    found = [m for m in FORBIDDEN if any(name == m or name.startswith(m + ".") for name in loaded)]
    return ", ".join(found) or "none"


def measure(runs: int = 5) -> list[Row]:
    """Rows: ``--help`` wall times, import times, the forbidden imports of ``import analysis``."""
    commands = [("", "python -m forcechains --help")] + [
        (name, f"python -m forcechains {name} --help") for name, _ in subcommands()]
    modules = {"analysis": ""} | {module: f" (`{name}`)" for name, module in subcommands()}
    walls: dict[str, list[float]] = {label: [] for _, label in commands}
    seconds: dict[str, list[float]] = {module: [] for module in modules}
    loaded = ""
    for _ in range(runs):
        for name, label in commands:
            walls[label].append(processes.run(["-m", "forcechains", *([name] if name else []), "--help"]).wall)
        for module in modules:
            stderr = processes.run(["-X", "importtime", "-c", processes.MARKED.format(module)]).stderr
            seconds[module].append(processes.import_seconds(stderr))
            if module == "analysis":
                loaded = forbidden_imports(stderr)
    rows = [Row(f"startup.help.{name or 'forcechains'}", f"start-up: `{label}`, wall", "s", walls[label],
                target=0.5 if not name else None) for name, label in commands]
    rows += [Row(f"startup.import.{module}", f"import time: `import {module}`{name} (-X importtime)", "s",
                 seconds[module]) for module, name in modules.items()]
    rows.append(Row("startup.forbidden.analysis", f"`import analysis` loads any of {', '.join(FORBIDDEN)}?",
                    text=loaded, target_text="none"))
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.startup_bench", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per measurement (median); default 5")
    args = parser.parse_args(argv)
    print("\n".join(markdown([("start-up", measure(args.runs))], {})))


if __name__ == "__main__":
    main()
