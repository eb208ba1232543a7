"""The engines by name, and the engine a run folder was made by."""

from __future__ import annotations

from pathlib import Path

from analysis.errors import InputError

from . import lammps, liggghts
from .engine import Engine

ENGINES: dict[str, Engine] = {engine.name: engine for engine in (lammps.ENGINE, liggghts.ENGINE)}
"""Every engine, by the name ``forcechains simulate --engine`` takes."""


def engine_named(name: str) -> Engine:
    """The engine called `name` (a key of `ENGINES`)."""
    try:
        return ENGINES[name]
    except KeyError:
        raise InputError(f"unknown engine {name!r}: choose one of {', '.join(ENGINES)}") from None


def engine_of_run(folder: Path, default: str = "lammps") -> Engine:
    """The engine whose input script is in run `folder` (`default` when none is)."""
    for engine in ENGINES.values():
        if (folder / engine.input_file).exists():
            return engine
    return ENGINES[default]
