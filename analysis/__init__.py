"""Force-chain analysis after Peters, Muthuswamy, Wibowo and Tordesillas,
Phys. Rev. E 72, 041307 (2005), for snapshots of any DEM code.

SI units throughout; stresses are tension positive, so sigma3 (the minor
principal stress) is the most compressive.
"""

from .errors import InputError
from .finder import ForceChains, find_force_chains
from .io.csvfile import read_csv
from .region import box_region
from .run_folder import read_run, read_run_scene
from .snapshot import Snapshot

__all__ = ["ForceChains", "InputError", "Snapshot", "box_region", "find_force_chains", "read_csv", "read_run",
           "read_run_scene"]
