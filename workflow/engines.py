"""The engines by name, and the engine a run folder was made by; imports no engine until one is asked for.

Each engine is a package with an ``ENGINE`` (`workflow.engine.Engine`) and the
input script it writes into a run folder, whose presence marks the folder
as that engine's.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from analysis.errors import InputError

if TYPE_CHECKING:
    from .engine import Engine


@dataclass(frozen=True)
class EngineEntry:
    """Where an engine is: its package, and the input script its run folders hold."""

    package: str
    input_file: str


ENGINES = {
    "lammps": EngineEntry("workflow.lammps", "in.lammps"),
    "liggghts": EngineEntry("workflow.liggghts", "in.liggghts"),
    "yade": EngineEntry("workflow.yade", "script.yade.py"),
}
"""Every engine, by the name ``forcechains simulate --engine`` takes."""


def engine_named(name: str) -> Engine:
    """The engine called `name` (a key of `ENGINES`), its package imported now.

    Parameters
    ----------
    name : {"lammps", "liggghts", "yade"}
        As ``forcechains simulate --engine`` takes it.

    Returns
    -------
    workflow.engine.Engine
        The engine's ``ENGINE`` (`workflow.lammps.ENGINE`, ...).

    Raises
    ------
    InputError
        For a name that is not a key of `ENGINES`.

    Examples
    --------
    >>> from workflow.engines import engine_named
    >>> engine_named("liggghts").name
    'liggghts'
    """
    try:
        entry = ENGINES[name]
    except KeyError:
        raise InputError(f"unknown engine {name!r}: choose one of {', '.join(ENGINES)}") from None
    return importlib.import_module(entry.package).ENGINE


def engine_of_run(folder: Path, default: str = "lammps") -> Engine:
    """The engine whose input script is in run `folder` (`default` when none is).

    Parameters
    ----------
    folder : Path
        A run folder (``forcechains simulate --out``): ``in.lammps``,
        ``in.liggghts`` or ``script.yade.py`` marks its engine.
    default : str
        The engine of a folder with no input script yet.

    Returns
    -------
    workflow.engine.Engine

    Raises
    ------
    InputError
        For an unknown `default`.
    """
    for name, entry in ENGINES.items():
        if (folder / entry.input_file).exists():
            return engine_named(name)
    return engine_named(default)
