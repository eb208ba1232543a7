"""`forcechains analyze RUN` on a run folder (built here, no engine needed)."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.runs.folder import read_run
from analysis.testing import random_packing
from tests.support.builders import write_run_folder


@pytest.fixture
def run_folder(tmp_path):
    snapshots = {depth: random_packing(np.random.default_rng(k), 9, 9) for k, depth in enumerate((0.02, 0.0, 0.01))}
    return write_run_folder(tmp_path, snapshots, "[particles]\nthickness = 0.0254\n")


def test_read_run_in_depth_order(run_folder):
    assert [depth for depth, _ in read_run(run_folder)] == [0.0, 0.01, 0.02]


def test_analyze_run_writes_json_per_depth_and_summary(run_folder):
    done = subprocess.run([sys.executable, "-m", "forcechains", "analyze", str(run_folder), "--viewers"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    out = run_folder / "analysis"
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [row["depth_percent"] for row in rows] == ["0.0", "1.0", "2.0"]
    for (depth, snap), row in zip(read_run(run_folder), rows):
        document = json.loads((out / f"depth-{depth:.4f}.json").read_text())
        expected = find_force_chains(snap, thickness=0.0254)
        assert document["depth"] == depth and document["stats"]["n_chains"] == expected.stats["n_chains"]
        assert int(row["n_in_chains"]) == expected.stats["n_in_chains"]
        assert np.allclose(document["particles"]["sigma3"], expected.sigma3)
        assert (out / f"depth-{depth:.4f}.dump").exists() and (out / f"depth-{depth:.4f}.vtp").exists()


def test_read_run_snapshots_carry_the_scene_thickness(run_folder):
    """The README's Python example gives the CLI's stresses: a run's snapshots carry its scene's thickness."""
    done = subprocess.run([sys.executable, "-m", "forcechains", "analyze", str(run_folder)], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    for depth, snapshot in read_run(run_folder):
        assert snapshot.thickness == 0.0254
        cli = json.loads((run_folder / "analysis" / f"depth-{depth:.4f}.json").read_text())["particles"]["sigma3"]
        np.testing.assert_array_equal(find_force_chains(snapshot).sigma3, cli)  # no thickness argument
        per_unit = find_force_chains(snapshot, thickness=1.0).sigma3
        np.testing.assert_allclose(per_unit / 0.0254, cli, rtol=1e-14)


def test_analyze_empty_folder_is_a_clear_error(tmp_path):
    (tmp_path / "scene.toml").write_text("[particles]\nthickness = 1.0\n")
    done = subprocess.run([sys.executable, "-m", "forcechains", "analyze", str(tmp_path)], capture_output=True, text=True)
    assert done.returncode == 2 and "no snapshots" in done.stderr and "Traceback" not in done.stderr


def _outputs(folder):
    out = folder / "analysis"
    return {path.name: path.read_text() for path in sorted(out.iterdir())}


def test_workers_and_dask_give_the_serial_result(run_folder, tmp_path):
    import shutil

    from analysis.runs.runner import analyze_run

    analyze_run(run_folder)
    serial = _outputs(run_folder)
    shutil.rmtree(run_folder / "analysis")
    analyze_run(run_folder, workers=2)
    assert _outputs(run_folder) == serial
    distributed = pytest.importorskip("dask.distributed")
    shutil.rmtree(run_folder / "analysis")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        analyze_run(run_folder, scheduler=cluster.scheduler_address)
    assert _outputs(run_folder) == serial


def test_region_following_the_punch(run_folder):
    from analysis.runs.runner import AnalysisOptions, analyze_run

    (run_folder / "scene.toml").write_text("[particles]\nthickness = 0.0254\n[box]\nbed_height = 100.0\n")
    analyze_run(run_folder, AnalysisOptions(region=((-1.0, 4.0), (30.0, 30.0)), follow_punch=True))
    counts = {}
    for depth, snap in read_run(run_folder):
        shift = 100.0 * depth
        inside = ((snap.positions[:, 1] >= 4.0 - shift) & (snap.positions[:, 1] <= 30.0 - shift)
                  & (snap.positions[:, 0] >= -1.0) & (snap.positions[:, 0] <= 30.0))
        document = json.loads((run_folder / "analysis" / f"depth-{depth:.4f}.json").read_text())
        counts[depth] = document["stats"]["n_particles"]
        assert counts[depth] == inside.sum()
        assert not any(h for h, keep in zip(document["particles"]["high_stress"], inside) if not keep)
    assert counts[0.0] != counts[0.02]
