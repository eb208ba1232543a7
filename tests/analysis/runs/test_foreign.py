"""A foreign run folder (``run.toml`` and CSV snapshots, `analysis.runs.foreign`) is a run like ours.

Built here from synthetic packings, no engine: `analysis.read_run`, ``forcechains analyze``, ``track``,
``report`` and ``compare`` take it as they take a run folder of ours, and each malformed folder is one message.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import InputError, find_force_chains, read_run
from analysis.io.csvfile import write_csv
from analysis.testing import random_packing
from tests.support.builders import write_run_folder

DEPTHS = (0.0, 0.01, 0.02)
MANIFEST = 'thickness = 0.0254\nengine = "in-house"\nname = "theirs"\nbed_height = 16.0\nbox = [-3.0, 20.0, -3.0, 20.0]\n'
SCENE = """[scene]
name = "ours"
[box]
width = 23.0
bed_height = 16.0
[particles]
thickness = 0.0254
[punch]
depths = [0.0, 0.01, 0.02]
"""


def forcechains(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *map(str, args)], capture_output=True, text=True)


def packings() -> dict[float, object]:
    """The same particles (ids) at three depths, with other forces and positions."""
    return {depth: random_packing(np.random.default_rng(7 + k), 9, 9, points=True, touching=True)
            for k, depth in enumerate(DEPTHS)}


def write_foreign(folder, snapshots, manifest: str = MANIFEST):
    folder.mkdir(parents=True)
    (folder / "run.toml").write_text(manifest)
    for depth, snapshot in snapshots.items():
        write_csv(snapshot, folder / f"depth-{depth:.4f}.particles.csv", folder / f"depth-{depth:.4f}.contacts.csv")
    return folder


@pytest.fixture
def foreign(tmp_path):
    return write_foreign(tmp_path / "theirs", packings())


def test_read_run_takes_a_foreign_folder(foreign):
    expected = packings()
    read = list(read_run(foreign))
    assert [depth for depth, _ in read] == list(DEPTHS)
    for depth, snapshot in read:
        assert snapshot.thickness == 0.0254
        np.testing.assert_array_equal(snapshot.ids, expected[depth].ids)
        np.testing.assert_array_equal(snapshot.forces, expected[depth].forces)
        np.testing.assert_array_equal(snapshot.box, [[-3.0, 20.0], [-3.0, 20.0]])


def test_analyze_track_report_and_compare_take_it(foreign, tmp_path):
    assert forcechains("analyze", foreign).returncode == 0
    for depth, snapshot in read_run(foreign):
        document = json.loads((foreign / "analysis" / f"depth-{depth:.4f}.json").read_text())
        assert document["particles"]["sigma3"] == find_force_chains(snapshot).sigma3.tolist()
    tracked = forcechains("track", foreign)
    assert tracked.returncode == 0, tracked.stderr
    assert (foreign / "tracks" / "events.csv").exists()
    reported = forcechains("report", foreign)
    assert reported.returncode == 0, reported.stderr
    assert "theirs" in (foreign / "report" / "report.md").read_text()
    ours = write_run_folder(tmp_path / "ours", packings(), SCENE)
    assert forcechains("analyze", ours).returncode == 0
    compared = forcechains("compare", ours, foreign, "--json", tmp_path / "compare.json", "--out", tmp_path / "compare.md")
    assert compared.returncode == 0, compared.stderr
    pairs = json.loads((tmp_path / "compare.json").read_text())["pairs"]
    assert list(pairs) == ["0.00%", "1.00%", "2.00%"]
    assert all(pair["jaccard_in_chains"] == 1.0 and pair["a"] == pair["b"] for pair in pairs.values())


def test_malformed_foreign_folders_are_one_message(tmp_path):
    snapshots = packings()
    no_manifest = write_foreign(tmp_path / "a", snapshots)
    (no_manifest / "run.toml").unlink()
    half = write_foreign(tmp_path / "b", snapshots)
    (half / "depth-0.0100.contacts.csv").unlink()
    other_ids = write_foreign(tmp_path / "c", snapshots)
    path = other_ids / "depth-0.0200.contacts.csv"
    lines = path.read_text().splitlines(keepends=True)
    lines[1] = "99999," + lines[1].split(",", 1)[1]
    path.write_text("".join(lines))
    too_large = write_foreign(tmp_path / "d", snapshots, "thickness = 0.0254\nbox = [0.0, 0.5, 0.0, 0.5]\n")
    no_thickness = write_foreign(tmp_path / "e", snapshots, 'engine = "x"\n')
    for folder, message in ((no_manifest, r"a/run.toml: missing"),
                            (half, r"depth-0.0100.particles.csv: its depth has no depth-0.0100.contacts.csv"),
                            (other_ids, r"depth-0.0200.contacts.csv, line 2: particle id 99999 is not in the particle file"),
                            (too_large, r"depth-0.0000.particles.csv: particle \d+ has radius .* larger than half the box"),
                            (no_thickness, r"e/run.toml: thickness must be a positive number")):
        with pytest.raises(InputError, match=message):
            list(read_run(folder))
        done = forcechains("analyze", folder)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert done.stderr.count("error:") == 1 and "error:" in done.stderr.strip().splitlines()[-1]
