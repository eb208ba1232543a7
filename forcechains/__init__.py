"""forcechains: the applications built on `analysis` and `workflow`, and the command line.

* `forcechains.cli`: the ``forcechains`` command, one module per subcommand;
* `forcechains.pipeline`: simulate (or resume) a scene, then analyse it;
* `forcechains.report`: the paper's figures and tables of analysed run folders;
* `forcechains.study`: sweeps of scene variants measured against a reference;
* `forcechains.crosscheck`: one scene in both engines, the same statistics;
* `forcechains.figures`: helpers of the figures (point labels that overlap nothing);
* `forcechains.lammps`: a LAMMPS instance of the ``lammps`` wheel, its MPI library found.

`analysis` (importable without LAMMPS, MPI or argparse) and `workflow`
(scene -> engine -> run folder) never import from here.
"""

from __future__ import annotations

import importlib.util
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import lammps as _lammps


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
