"""What the test modules share: the data paths, the skip guards, the ``engine`` marker, the two finders.

* ``@pytest.mark.engine("lammps")`` / ``("liggghts")`` / ``("yade")`` marks a
  test that runs that engine (``pytest -m "not engine"`` runs the
  pure-analysis layer alone); it is skipped, with the reason, where the
  engine is not installed (YADE: no ``/usr/bin/yade``).
* The ``shared_data`` fixture is the folder of the nine real LIGGGHTS
  snapshots (``../shared/datasets/liggghts-compression-2d``, see its README);
  a test that asks for it is skipped where it is absent.
"""

import importlib.util
import shutil
from pathlib import Path

import pytest

from analysis import find_force_chains

ROOT = Path(__file__).resolve().parents[1]
INPUTS = ROOT / "inputs"
VENV_BIN = ROOT / ".venv" / "bin"
SHARED_DATA = ROOT.parent / "shared" / "datasets" / "liggghts-compression-2d"
"""The real LIGGGHTS dataset beside the checkout (not part of it)."""
SHARED_STEPS = tuple(range(0, 4001, 500))
"""Timesteps of its nine snapshots."""
needs_shared_data = pytest.mark.skipif(not SHARED_DATA.is_dir(), reason=f"LIGGGHTS dataset not found at {SHARED_DATA}")
"""For parameters (``pytest.param(..., marks=needs_shared_data)``); tests take the `shared_data` fixture."""

_INSTALLED = {
    "lammps": lambda: importlib.util.find_spec("lammps") is not None,
    "liggghts": lambda: shutil.which("liggghts") is not None,
    "yade": lambda: Path("/usr/bin/yade").exists(),
}
_HOW = {"lammps": "pip install 'forcechains[sim]'", "liggghts": "apt-get install liggghts", "yade": "apt-get install yade"}


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Skip a test marked ``engine(name, ...)`` when one of its engines is not installed."""
    for marker in item.iter_markers("engine"):
        for name in marker.args:
            if not _INSTALLED[name]():
                pytest.skip(f"{name} is not installed ({_HOW[name]})")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared LIGGGHTS dataset folder; skips the test where it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"LIGGGHTS dataset not found at {SHARED_DATA}")
    return SHARED_DATA


def _reference(snapshot, **kwargs):
    from analysis.reference import reference_force_chains

    return reference_force_chains(snapshot, **kwargs)


@pytest.fixture(params=["fast", "reference"])
def finder(request):
    """Both implementations of the method: every analytic case must hold for each."""
    return find_force_chains if request.param == "fast" else _reference
