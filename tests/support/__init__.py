"""What the tests share besides fixtures: the checkout's paths and the shared dataset's.

The file builders are in `tests.support.builders`, the workflow tests' scene
variants and sessions in `tests.support.workflow`, the LAMMPS inputs a user
writes in `tests.support.user_lammps` (the inputs in ``tests/user_inputs/``),
the Walton-Braun runs in `tests.support.walton_braun`; packings come from
`analysis.testing`.
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
"""The checkout."""
INPUTS = ROOT / "inputs"
VENV_BIN = ROOT / ".venv" / "bin"
SHARED_DATA = ROOT.parent / "shared" / "datasets" / "liggghts-compression-2d"
"""The real LIGGGHTS dataset beside the checkout (not part of it): tests that need it are marked ``data``."""
SHARED_STEPS = tuple(range(0, 4001, 500))
"""Timesteps of its nine snapshots."""
