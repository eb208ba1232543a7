"""The Examples sections of the main entry points run as doctests (issue 24).

Each docstring's examples run in a fresh temporary folder (they write the
small files they read; ``inputs/`` there is the checkout's scene files, as
from the checkout's root), with NumPy's printing fixed, so that the examples
on the documentation site are checked by the default suite.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import numpy as np
import pytest

MODULES = (
    "analysis.finder",             # find_force_chains
    "analysis.io.csvfile",         # read_csv, write_csv
    "analysis.io.lammps",          # read_lammps, iter_lammps_frames
    "analysis.io.liggghts",        # read_liggghts
    "analysis.io.mdanalysis",      # read_mdanalysis (skipped without MDAnalysis)
    "analysis.runs.folder",        # read_run, read_run_scene
    "analysis.runs.compare",       # compare
    "analysis.tracking.tracks",    # track_chains
    "forcechains.run",             # Run
    "workflow.engines",            # engine_named
    "workflow.contact",            # law_of
    "analysis.testing",            # the packings the examples use
    "forcechains.figures.paper",   # Window
)
"""Modules whose docstring examples are doctests of the default suite."""

ROOT = Path(__file__).resolve().parents[2]

ENTRY_POINTS = (
    "analysis.io.csvfile.read_csv",
    "analysis.finder.find_force_chains",
    "analysis.runs.folder.read_run",
    "analysis.tracking.tracks.track_chains",
    "analysis.io.lammps.read_lammps",
    "analysis.io.lammps.iter_lammps_frames",
    "analysis.io.liggghts.read_liggghts",
    "analysis.io.mdanalysis.read_mdanalysis",
    "analysis.runs.compare.compare",
    "forcechains.run.Run",
)
"""The issue's main entry points: each must have an Examples section that runs."""


def _doctests(module_name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(module_name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [test for test in finder.find(module, module_name) if test.examples]


CASES = [(name, test.name) for name in MODULES for test in _doctests(name)]


@pytest.mark.filterwarnings("ignore:Reader has no dt information")  # MDAnalysis on a dump without times
@pytest.mark.parametrize(("module_name", "test_name"), CASES, ids=[test for _, test in CASES])
def test_docstring_examples(module_name, test_name, tmp_path, monkeypatch):
    if module_name == "analysis.io.mdanalysis":
        pytest.importorskip("MDAnalysis", reason="the mdanalysis extra is not installed")
    test = next(test for test in _doctests(module_name) if test.name == test_name)
    (tmp_path / "inputs").symlink_to(ROOT / "inputs")
    monkeypatch.chdir(tmp_path)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    with np.printoptions(legacy=False, precision=8):
        result = runner.run(test, out=lambda text: print(text, end=""))
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {test_name} failed (output above)"


@pytest.mark.parametrize("name", ENTRY_POINTS)
def test_entry_point_has_examples(name):
    assert name in {test for _, test in CASES}, f"{name}: no Examples section that runs as a doctest"


@pytest.mark.engine("lammps")
def test_lammps_example(tmp_path, monkeypatch):
    """`forcechains.lammps` starts LAMMPS: only where the ``sim`` extra is installed."""
    import forcechains

    (test,) = [test for test in doctest.DocTestFinder().find(forcechains.lammps, "forcechains.lammps")]
    monkeypatch.chdir(tmp_path)
    result = doctest.DocTestRunner().run(test, out=lambda text: print(text, end=""))
    assert result.failed == 0 and result.attempted > 0
