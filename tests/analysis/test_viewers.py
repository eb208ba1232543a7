"""Viewer output: the OVITO dump reads back, the VTK file holds the chains as polylines."""

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.viewers import DUMP_COLUMNS, write_chains_vtp, write_ovito_dump
from analysis.testing import random_packing


def test_ovito_dump_round_trip(tmp_path):
    snap = random_packing(np.random.default_rng(5), 8, 8)
    result = find_force_chains(snap)
    path = tmp_path / "result.dump"
    write_ovito_dump(path, snap, result, step=7)
    lines = path.read_text().splitlines()
    assert lines[:4] == ["ITEM: TIMESTEP", "7", "ITEM: NUMBER OF ATOMS", str(snap.n_particles)]
    assert lines[4] == "ITEM: BOX BOUNDS ff ff ff" and lines[8] == "ITEM: ATOMS " + " ".join(DUMP_COLUMNS)
    table = np.loadtxt(path, skiprows=9)
    assert np.array_equal(table[:, 0], snap.ids) and np.array_equal(table[:, 6], result.sigma3)
    assert np.array_equal(table[:, 11], result.chain_id)
    low = np.array([float(v) for v in lines[5].split()])
    assert low[0] <= (snap.positions[:, 0] - snap.radii).min()


@pytest.mark.parametrize("branching", ["paper", "all"])
def test_chains_vtp(tmp_path, branching):
    vtk = pytest.importorskip("vtk")
    snap = random_packing(np.random.default_rng(6), 10, 10)
    result = find_force_chains(snap, branching=branching)
    assert len(result.chains) > 0
    path = tmp_path / "chains.vtp"
    write_chains_vtp(path, snap, result)
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    polydata = reader.GetOutput()
    assert polydata.GetNumberOfCells() == len(result.chains)
    assert polydata.GetNumberOfPoints() == result.chain_members.size
    cells = polydata.GetLines() if branching == "paper" else polydata.GetVerts()
    assert cells.GetNumberOfCells() == len(result.chains)
    first = polydata.GetCell(0)
    ids = polydata.GetPointData().GetArray("id")
    assert [int(ids.GetValue(first.GetPointId(k))) for k in range(first.GetNumberOfPoints())] == result.chains[0].tolist()
