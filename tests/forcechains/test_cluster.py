"""Runs on a Dask cluster (`forcechains.cluster`): the run folders and tables are a local run's."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.runs.folder import read_snapshot_file, snapshot_files
from forcechains import cli
from tests.support import INPUTS

distributed = pytest.importorskip("dask.distributed")

TIMING = {"wall_seconds", "indent_seconds", "atom_steps_per_second", "read_seconds"}


@pytest.fixture(scope="module")
def scheduler():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def same_snapshots(first, other) -> None:
    files = snapshot_files(first)
    assert [f.name for f in files] == [f.name for f in snapshot_files(other)]
    for file in files:
        _, a = read_snapshot_file(file)
        _, b = read_snapshot_file(other / "snapshots" / file.name)
        assert np.array_equal(a.positions, b.positions) and np.array_equal(a.forces, b.forces)


@pytest.mark.engine("lammps")
def test_seeds_on_a_cluster_are_the_local_runs(tmp_path, scheduler, capsys):
    """simulate --seeds 2 --scheduler: both seeds as tasks; seed 1 equals a local run of it bit for bit."""
    assert cli.main(["simulate", str(INPUTS / "punch-tiny.toml"), "--out", str(tmp_path / "cluster"), "--seeds", "2",
                     "--scheduler", scheduler]) == 0
    assert "seed-2: done" in capsys.readouterr().out
    assert cli.main(["simulate", str(INPUTS / "punch-tiny.toml"), "--out", str(tmp_path / "local")]) == 0
    same_snapshots(tmp_path / "local", tmp_path / "cluster" / "seed-1")
    assert (tmp_path / "cluster" / "seed-2.log").read_text().startswith("$ forcechains simulate")
    assert cli.main(["simulate", "--resume", str(tmp_path / "cluster"), "--scheduler", scheduler]) == 0  # both done


@pytest.mark.engine("lammps")
def test_a_study_on_a_cluster_writes_a_local_studys_tables(tmp_path, scheduler):
    """The same small speed study, locally and through --scheduler: every number but the timings equal."""
    def study(name: str, *extra: str) -> list[dict]:
        out = tmp_path / f"{name}-out"
        assert cli.main(["study", str(INPUTS / "punch-tiny.toml"), "--work", str(tmp_path / name), "--out", str(out),
                         "--sweeps", "alpha", "--alphas", "30,45", "--final-depth", "0.01", *extra]) == 0
        return list(csv.DictReader(open(out / "study.csv")))

    local, remote = study("local", "--workers", "1"), study("cluster", "--scheduler", scheduler)
    assert len(local) == len(remote) == 2
    for a, b in zip(local, remote):
        assert {k: v for k, v in a.items() if k not in TIMING} == {k: v for k, v in b.items() if k not in TIMING}


def test_no_scheduler_there_is_one_line():
    from forcechains.cluster import connect

    with pytest.raises(InputError, match="no Dask scheduler answers"):
        connect("tcp://127.0.0.1:1", timeout=1.0)
