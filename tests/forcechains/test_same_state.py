"""Same state, same forces (`forcechains.same_state`): the comparison on built snapshots, and real engines on a run's bed."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import Snapshot
from tests.support import INPUTS
from forcechains.same_state import pair_differences, wall_differences


def two_pairs(forces, wall_force=(0.0, 2.0)) -> Snapshot:
    return Snapshot(ids=[5, 7, 9], positions=[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], radii=[0.6] * 3,
                    pairs=[[0, 1], [2, 1]], forces=forces, wall_particles=[0], wall_ids=[-1],
                    wall_forces=[wall_force], wall_points=[[0.0, -0.6]]).validate()


def test_differences_split_into_normal_and_tangential_parts():
    reference = two_pairs([[-1.0, 0.0], [1.0, 0.0]])
    other = two_pairs([[-1.0, 0.01], [1.0 + 1e-3, 0.0]], wall_force=(0.0, 2.2))
    pairs, walls = pair_differences(reference, other), wall_differences(reference, other)
    assert pairs["n_pairs"] == [2, 2] and not pairs["only_in_first"] and not pairs["only_in_other"]
    assert pairs["max_rel_normal"] == pytest.approx(1e-3) and pairs["max_rel_tangential"] == pytest.approx(0.01)
    assert walls["max_rel_wall"] == pytest.approx(0.1)


def test_a_pair_in_one_engine_only_is_named():
    reference = two_pairs([[-1.0, 0.0], [1.0, 0.0]])
    other = Snapshot(**{**vars(reference), "pairs": np.array([[0, 1]]), "forces": np.array([[-1.0, 0.0]]),
                        "provenance": None}).validate()
    pairs = pair_differences(reference, other)
    assert pairs["only_in_first"] == [(7, 9)] and pairs["n_pairs"] == [2, 1]


@pytest.mark.engine("lammps", "liggghts")
def test_lammps_and_liggghts_give_a_runs_bed_the_same_forces(tmp_path):
    run = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "forcechains", "simulate", str(INPUTS / "punch-tiny-three.toml"),
                           "--out", str(run)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    compared = subprocess.run([sys.executable, "-m", "forcechains", "crosscheck", "--same-state", str(run), "--engines",
                               "lammps,liggghts", "--depth", "0.05"], capture_output=True, text=True)
    assert compared.returncode == 0, compared.stderr[-2000:]
    result = json.loads((run / "same-state" / "same-state.json").read_text())
    for steps in ("0", "1"):
        row = result["steps"][steps]["against"]["liggghts"]
        assert row["n_pairs"][0] == row["n_pairs"][1] > 300 and not row["only_in_first"] and not row["only_in_other"]
        assert row["n_walls"][0] == row["n_walls"][1] and not row["walls_only_in_first"]
        assert max(row["max_rel_normal"], row["max_rel_tangential"], row["max_rel_wall"]) < 1e-12, row
    assert "| 1 | liggghts |" in (run / "same-state" / "same-state.md").read_text()


@pytest.mark.engine("lammps", "yade")
def test_yade_gives_a_runs_bed_the_same_first_forces(tmp_path):
    """At the first evaluation YADE's forces are LAMMPS' (walls: YADE's box faces put delta's round-off at 1e-9
    of a wall force); after one step they are not: from rest YADE's leapfrog moves each disk twice as far as
    LAMMPS' velocity Verlet (v(-dt/2) = 0 against v(0) = 0; measured ratio 2.000)."""
    run = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "forcechains", "simulate", str(INPUTS / "punch-tiny-three.toml"),
                           "--out", str(run)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    compared = subprocess.run([sys.executable, "-m", "forcechains", "crosscheck", "--same-state", str(run), "--engines",
                               "lammps,yade", "--depth", "0.05"], capture_output=True, text=True)
    assert compared.returncode == 0, compared.stderr[-2000:]
    row = json.loads((run / "same-state" / "same-state.json").read_text())["steps"]["0"]["against"]["yade"]
    assert row["n_pairs"][0] == row["n_pairs"][1] and not row["only_in_first"] and not row["only_in_other"]
    assert max(row["max_rel_normal"], row["max_rel_tangential"]) < 1e-12 and row["max_rel_wall"] < 1e-8, row
