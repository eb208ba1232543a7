"""`forcechains.Run`: a run folder read as one object, equal to what the folder's own readers give."""

import subprocess
import sys

import numpy as np
import pytest

import forcechains
from analysis.runs.folder import SCENE_FILE, read_forces, read_run_analyses, read_snapshot_file, snapshot_path

from tests.support import INPUTS
from tests.support.builders import build_run
from workflow.scene_file import read_scene


def analysed_run(folder):
    run = build_run(folder)
    done = subprocess.run([sys.executable, "-m", "forcechains", "analyze", str(run)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return run


def test_a_run_is_its_folder(tmp_path):
    folder = analysed_run(tmp_path / "run")
    run = forcechains.Run(folder)
    assert run.thickness == 1.0 and run.bed_height == 20.0
    assert run.depths == [0.0, 0.01, 0.02]
    for depth in run.depths:
        snapshot = run.snapshots[depth]
        _, expected = read_snapshot_file(snapshot_path(folder, depth), 1.0)
        assert snapshot.thickness == 1.0
        np.testing.assert_array_equal(snapshot.forces, expected.forces)
        np.testing.assert_array_equal(snapshot.ids, expected.ids)
    assert list(run.analyses.values()) == read_run_analyses(folder)
    for ours, theirs in zip(run.forces, read_forces(folder)):
        np.testing.assert_array_equal(ours, theirs)
    assert run.tracks == {}
    assert repr(run) == f"Run({str(folder)!r})"


def test_a_missing_depth_is_a_key_error(tmp_path):
    run = forcechains.Run(build_run(tmp_path / "run"))
    with pytest.raises(KeyError):
        run.snapshots[0.5]


def test_an_unanalysed_run_says_what_to_run(tmp_path):
    run = forcechains.Run(build_run(tmp_path / "run"))
    with pytest.raises(forcechains.InputError, match="forcechains analyze"):
        run.analyses


def test_the_scene_is_the_typed_scene(tmp_path):
    (tmp_path / SCENE_FILE).write_text((INPUTS / "punch-tiny.toml").read_text())
    run = forcechains.Run(tmp_path)
    assert run.scene == read_scene(tmp_path / SCENE_FILE)
    assert run.thickness == run.scene.particles.thickness
