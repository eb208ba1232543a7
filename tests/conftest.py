"""The markers and fixtures every test folder shares (the paths: `tests.support`).

The tests mirror the packages: ``tests/analysis/`` (with ``io/``, ``lib/``,
``runs/``, ``tracking/``), ``tests/workflow/``, ``tests/forcechains/`` (with
``figures/``, ``study/``) and ``tests/cli/``. Three markers select layers:

* ``@pytest.mark.engine("lammps")`` / ``("liggghts")`` / ``("yade")``: the
  test runs that engine; skipped, with the reason, where it is not installed
  (YADE: no ``/usr/bin/yade``). ``-m "not engine"``: the pure-analysis layer.
* ``@pytest.mark.data``: the test reads the nine real LIGGGHTS snapshots of
  ``../shared/datasets/liggghts-compression-2d`` (see its README); skipped
  where they are absent. A test that takes the ``shared_data`` fixture is
  marked so by itself. ``-m "not data"``: what a clone alone can run.
* ``@pytest.mark.slow``: long runs, left out of the default suite (``make test-slow``).
"""

import importlib.util
import shutil
from pathlib import Path

import pytest

from analysis import find_force_chains

from tests.support import SHARED_DATA

_INSTALLED = {
    "lammps": lambda: importlib.util.find_spec("lammps") is not None,
    "liggghts": lambda: shutil.which("liggghts") is not None,
    "yade": lambda: Path("/usr/bin/yade").exists(),
}
_HOW = {"lammps": "pip install 'forcechains[sim]'", "liggghts": "apt-get install liggghts", "yade": "apt-get install yade"}


def pytest_collection_modifyitems(items):
    """A test that takes the ``shared_data`` fixture is marked ``data``."""
    for item in items:
        if "shared_data" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.data)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Skip a test marked ``data`` without the shared dataset, or ``engine(name, ...)`` without that engine."""
    if item.get_closest_marker("data") is not None and not SHARED_DATA.is_dir():
        pytest.skip(f"LIGGGHTS dataset not found at {SHARED_DATA}")
    for marker in item.iter_markers("engine"):
        for name in marker.args:
            if not _INSTALLED[name]():
                pytest.skip(f"{name} is not installed ({_HOW[name]})")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared LIGGGHTS dataset folder (the test is marked ``data``: skipped where it is absent)."""
    return SHARED_DATA


def _reference(snapshot, **kwargs):
    from analysis.reference import reference_force_chains

    return reference_force_chains(snapshot, **kwargs)


@pytest.fixture(params=["fast", "reference"])
def finder(request):
    """Both implementations of the method: every analytic case must hold for each."""
    return find_force_chains if request.param == "fast" else _reference
