"""Force-chain analysis after Peters, Muthuswamy, Wibowo and Tordesillas,
Phys. Rev. E 72, 041307 (2005), for snapshots of any DEM code.

SI units throughout; stresses are tension positive, so sigma3 (the minor
principal stress) is the most compressive.

The names below are imported on first use, so that ``import analysis`` imports
nothing beyond the standard library (not even NumPy) and ``forcechains
--help`` starts fast; `find_force_chains` brings NumPy and the compiled
kernels, the readers bring their parsers.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "ChainStep": "tracking",
    "ChainTracks": "tracking",
    "ForceBalance": "balance",
    "ForceChains": "finder",
    "InputError": "errors",
    "Provenance": "snapshot",
    "Snapshot": "snapshot",
    "box_region": "region",
    "find_force_chains": "finder",
    "force_balance": "balance",
    "read_csv": "io.csvfile",
    "read_run": "runs.folder",
    "read_run_scene": "runs.folder",
    "track_chains": "tracking",
}
"""Public name -> the module of this package that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
