"""Start-up: ``import analysis`` and the command line load only what they use (timings: ``make bench``)."""

import json
import subprocess
import sys

import pytest
from analysis.testing import random_packing
from tests.support.builders import write_csv_files

HEAVY = ("matplotlib", "scipy.stats", "lammps", "mpi4py", "dask", "numba")
"""Modules that neither the analysis package nor an ``analyze`` of one snapshot may import."""


def imported_after(code: str) -> set[str]:
    """The HEAVY modules imported by running `code` in a fresh interpreter."""
    probe = f"{code}\nimport sys, json\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("code", [
    "import analysis",
    "from analysis import Snapshot, find_force_chains, read_csv, read_run, InputError",
    "import forcechains.cli; forcechains.cli.build_parser()",
])
def test_imports_stay_light(code):
    assert imported_after(code) == set()


def test_analyze_of_one_snapshot_stays_light(tmp_path):
    snapshot = random_packing(__import__("numpy").random.default_rng(1), 8, 8, touching=True)
    particles, contacts = write_csv_files(tmp_path, snapshot)
    code = (f"from forcechains.cli import main; main(['analyze', '--particles', {str(particles)!r}, '--contacts', "
            f"{str(contacts)!r}, '--json', {str(tmp_path / 'out.json')!r}])")
    assert imported_after(code) == set()
    assert json.loads((tmp_path / "out.json").read_text())["stats"]["n_particles"] == snapshot.n_particles
