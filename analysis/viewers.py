"""Results for viewers: a LAMMPS dump for OVITO, chains as VTK PolyData for ParaView."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .finder import ForceChains
from .snapshot import Snapshot

DUMP_COLUMNS = ("id", "x", "y", "z", "radius", "sigma1", "sigma3", "v3x", "v3y", "v3z", "high_stress", "chain")


def write_ovito_dump(path: Path, snapshot: Snapshot, result: ForceChains, step: int | None = None) -> None:
    """Per-particle results as a LAMMPS text dump that OVITO (and MDAnalysis) open.

    Columns `DUMP_COLUMNS`: positions in m (z = 0 in 2D), sigma1 and sigma3
    in Pa (N/m per unit thickness in 2D; tension positive), the unit sigma3
    axis v3 (NaN where undefined, 0 for z in 2D), high_stress (0/1) and the
    chain index (-1: none). The timestep is `step`, else the analysed
    frame's (``snapshot.provenance.timestep``), else 0. The box is the
    snapshot's, or the particles' bounding box; in 2D the z range is +- the
    largest radius. The boundary flags are the source file's
    (``snapshot.provenance.boundary``: ``fm``, ``ss`` ... kept), else
    ``pp`` on periodic axes and ``ff`` on the others.
    """
    n, d = snapshot.positions.shape
    pad = np.zeros((n, 3 - d))
    positions = np.hstack([snapshot.positions, pad])
    direction = np.hstack([result.direction, pad])
    reach = positions[:, :, None] + snapshot.radii[:, None, None] * np.array([-1.0, 1.0])
    box = np.stack([reach[:, :, 0].min(axis=0), reach[:, :, 1].max(axis=0)], axis=1)  # z: +- r_max in 2D
    if snapshot.box is not None:
        box[:d] = snapshot.box
    periodic = np.zeros(3, dtype=bool)
    if snapshot.periodic is not None:
        periodic[:d] = snapshot.periodic
    source = snapshot.provenance
    given = source.boundary if source is not None and source.boundary is not None and len(source.boundary) == 3 else None
    flags = " ".join(given or ("pp" if p else "ff" for p in periodic))
    if step is None:
        step = source.timestep if source is not None and source.timestep is not None else 0
    header = (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS {flags}\n"
        + "".join(f"{lo:.17g} {hi:.17g}\n" for lo, hi in box)
        + "ITEM: ATOMS " + " ".join(DUMP_COLUMNS)
    )
    table = np.column_stack([
        snapshot.ids, positions, snapshot.radii, result.sigma1, result.sigma3, direction,
        result.high_stress.astype(int), result.chain_id,
    ])
    formats = ["%d"] + ["%.17g"] * 9 + ["%d", "%d"]
    _atomic(path, lambda stream: np.savetxt(stream, table, fmt=formats, header=header, comments=""))


def write_chains_vtp(path: Path, snapshot: Snapshot, result: ForceChains) -> None:
    """Chains as VTK PolyData (``.vtp``, XML) that ParaView opens, written by VTK itself.

    With ``branching="paper"`` each chain is a polyline through its particle
    centres in chain order; with ``branching="all"`` (clusters, not paths)
    each chain is a set of vertices. Cell data: ``chain`` (index) and
    ``length`` (particles); point data: ``id``, ``sigma3`` (Pa, tension
    positive) and ``radius`` (m). Coordinates in m, z = 0 in 2D.
    """
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk

    index_of = {int(i): k for k, i in enumerate(snapshot.ids.tolist())}
    members = np.array([index_of[int(i)] for i in result.chain_members], dtype=np.int64)
    positions = np.hstack([snapshot.positions, np.zeros((snapshot.n_particles, 3 - snapshot.dimension))])
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(positions[members]), deep=True))
    cells = vtk.vtkCellArray()
    for start, stop in zip(result.chain_offsets[:-1], result.chain_offsets[1:]):
        cell = vtk.vtkPolyLine() if result.branching == "paper" else vtk.vtkPolyVertex()
        cell.GetPointIds().SetNumberOfIds(int(stop - start))
        for k, point in enumerate(range(int(start), int(stop))):
            cell.GetPointIds().SetId(k, point)
        cells.InsertNextCell(cell)
    polydata = vtk.vtkPolyData()
    polydata.SetPoints(points)
    if result.branching == "paper":
        polydata.SetLines(cells)
    else:
        polydata.SetVerts(cells)
    lengths = np.diff(result.chain_offsets)
    for name, values, target in (
        ("chain", np.arange(lengths.size), polydata.GetCellData()),
        ("length", lengths, polydata.GetCellData()),
        ("id", snapshot.ids[members], polydata.GetPointData()),
        ("sigma3", result.sigma3[members], polydata.GetPointData()),
        ("radius", snapshot.radii[members], polydata.GetPointData()),
    ):
        array = numpy_to_vtk(np.ascontiguousarray(values), deep=True)
        array.SetName(name)
        target.AddArray(array)
    temporary = Path(str(path) + ".tmp")
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(str(temporary))
    writer.SetInputData(polydata)
    if not writer.Write():
        raise OSError(f"{path}: VTK could not write the file")
    os.replace(temporary, path)


def _atomic(path: Path, write) -> None:
    temporary = Path(str(path) + ".tmp")
    with open(temporary, "w") as stream:
        write(stream)
    os.replace(temporary, path)
