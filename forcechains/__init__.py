"""forcechains: force chains in granular DEM snapshots (Peters et al., Phys. Rev. E 72, 041307 (2005)), and the
punch simulations in LAMMPS, LIGGGHTS and YADE that make them.

The public face (each name imported on first use, so that ``import forcechains`` stays light):

* the method: `find_force_chains`, `ForceChains`, `Snapshot`, `force_balance`, `track_chains`, `ChainTracks`;
* the readers: `read_csv`, `read_lammps`, `iter_lammps_frames`, `read_liggghts`, `iter_liggghts_frames`,
  `read_mdanalysis`, `project_to_plane`; a run folder: `Run` (typed, lazy) and `read_run`;
* the figures on your Axes: `plot_chains`, `plot_sigma3`, `plot_evolution` (`forcechains.figures`);
* `lammps`: a LAMMPS instance of the ``lammps`` wheel, its MPI library found.

The packages: `analysis` (the method, its readers and runs: no LAMMPS, MPI or matplotlib), `workflow`
(scene -> engine -> run folder), and here the applications (`forcechains.cli`, `forcechains.pipeline`,
`forcechains.report`, `forcechains.study`, `forcechains.crosscheck`, `forcechains.same_state`,
`forcechains.export`, `forcechains.figures`). `analysis` and `workflow` never import from here.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import lammps as _lammps

_EXPORTS = {
    "ChainTracks": "analysis.tracking",
    "ForceChains": "analysis.finder",
    "InputError": "analysis.errors",
    "Run": "forcechains.run",
    "Snapshot": "analysis.snapshot",
    "find_force_chains": "analysis.finder",
    "force_balance": "analysis.balance",
    "iter_lammps_frames": "analysis.io.lammps",
    "iter_liggghts_frames": "analysis.io.liggghts",
    "plot_chains": "forcechains.figures",
    "plot_evolution": "forcechains.figures",
    "plot_sigma3": "forcechains.figures",
    "project_to_plane": "analysis.projection",
    "read_csv": "analysis.io.csvfile",
    "read_lammps": "analysis.io.lammps",
    "read_liggghts": "analysis.io.liggghts",
    "read_mdanalysis": "analysis.io.mdanalysis",
    "read_run": "analysis.runs.folder",
    "track_chains": "analysis.tracking",
}
"""Public name -> the module that defines it."""

__all__ = sorted([*_EXPORTS, "lammps"])


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


def lammps(*args: Any, **kwargs: Any) -> _lammps.lammps:
    """A LAMMPS instance of the ``lammps`` wheel, after loading the ``mpich`` wheel's MPI library.

    ``from lammps import lammps; lammps()`` alone fails with ``libmpi.so.12:
    cannot open shared object file``: the wheel links against the library
    but does not ship it. This loads it first (`workflow.lammps.mpi.preload_mpi`),
    then passes every argument on to ``lammps.lammps``.

    Parameters
    ----------
    *args, **kwargs
        Those of ``lammps.lammps`` (``name``, ``cmdargs``, ``ptr``, ``comm``).

    Returns
    -------
    lammps.lammps
        The LAMMPS instance (close it with ``close()``).

    Raises
    ------
    ImportError
        When the ``lammps`` package is not installed (``pip install 'forcechains[sim]'``).
    RuntimeError
        When the ``mpich`` package (or its ``libmpi.so.12``) is missing.

    Examples
    --------
    >>> import forcechains
    >>> lmp = forcechains.lammps(cmdargs=["-screen", "none"])
    >>> lmp.commands_string('''
    ... units si
    ... dimension 2
    ... ''')
    >>> lmp.close()
    """
    if importlib.util.find_spec("lammps") is None:
        raise ImportError("forcechains.lammps() needs the 'lammps' package: pip install 'forcechains[sim]'")
    from workflow.lammps.mpi import preload_mpi

    preload_mpi()
    from lammps import lammps as instance

    return instance(*args, **kwargs)
