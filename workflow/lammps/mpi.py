"""Load the MPI library of the `mpich` wheel so that `lammps` finds it.

The `lammps` wheel links against ``libmpi.so.12`` but ships none; the `mpich`
wheel has one outside the default library path. Loading it once with
``RTLD_GLOBAL`` before `lammps` (or `mpi4py`) is imported lets the dynamic
linker resolve the symbols, so nobody has to set ``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
from functools import cache
from pathlib import Path

LIBRARY = "libmpi.so.12"


@cache
def preload_mpi() -> Path:
    """Load ``libmpi.so.12`` from the installed `mpich` wheel, once.

    Returns
    -------
    Path
        The library loaded.

    Raises
    ------
    RuntimeError
        When the `mpich` distribution is missing or has no such library.
    """
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        raise RuntimeError("the 'mpich' package is not installed: pip install 'forcechains[sim]'") from None
    for file in files:
        if file.name == LIBRARY:
            path = Path(file.locate()).resolve()
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            return path
    raise RuntimeError(f"the 'mpich' package has no {LIBRARY}")


def world():
    """The MPI world communicator (mpi4py), after `preload_mpi`.

    MPI is initialised for a single thread, as the plain ``lmp`` does:
    mpi4py's default, ``MPI_THREAD_MULTIPLE``, makes MPICH lock around every
    message.
    """
    preload_mpi()
    import mpi4py

    mpi4py.rc.thread_level = "single"
    from mpi4py import MPI

    return MPI.COMM_WORLD
