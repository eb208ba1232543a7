"""The LAMMPS engine: scene -> commands (`commands`), the run (`run`, `driver`, `restarts`), snapshots (`probe`, `extract`).

`ENGINE` is what `forcechains simulate --engine lammps` calls (`workflow.engine.Engine`).
"""

from .run import ENGINE

__all__ = ["ENGINE"]
