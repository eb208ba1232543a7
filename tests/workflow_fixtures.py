"""Shared helpers of the workflow tests: scene variants and small LAMMPS sessions."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
INPUTS = ROOT / "inputs"
VENV_BIN = ROOT / ".venv" / "bin"


def scene_data(name: str = "punch-tiny") -> dict[str, Any]:
    """The parsed TOML of ``inputs/<name>.toml``."""
    return tomllib.loads((INPUTS / f"{name}.toml").read_text())


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def write_scene(path: Path, data: dict[str, Any]) -> Path:
    """Write a scene dict (tables of scalars and lists) as TOML; return the path."""
    lines = []
    for table, values in data.items():
        lines.append(f"[{table}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in values.items()]
        lines.append("")
    path.write_text("\n".join(lines))
    return path


def variant(path: Path, base: str = "punch-tiny", drop: tuple[str, ...] = (), **tables: dict[str, Any]) -> Path:
    """Write a copy of an input scene with some tables dropped and some keys changed.

    ``variant(p, punch={"velocity": 0.1}, drop=("rolling",))`` changes the
    punch velocity and switches rolling off.
    """
    data = copy.deepcopy(scene_data(base))
    for table in drop:
        data.pop(table)
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return write_scene(path, data)


def lammps_session(folder: Path):
    """A LAMMPS instance on this process alone, logging into ``folder``."""
    from workflow.mpi import preload_mpi

    preload_mpi()
    from lammps import lammps

    return lammps(cmdargs=["-log", str(folder / "log.lammps"), "-screen", "none", "-nocite"])
