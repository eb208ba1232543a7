"""Files the tests build: the CSV interchange of a snapshot, a run folder without an engine (packings: `analysis.testing`)."""

from __future__ import annotations

import numpy as np

from analysis.testing import random_packing


def write_csv_files(folder, snapshot):
    """The 2D particle-particle contacts of `snapshot` as the CSV interchange (``p.csv``, ``c.csv`` in `folder`).

    Values are written exactly (repr); walls and contact points are left out. Returns both paths.
    """
    particles, contacts = folder / "p.csv", folder / "c.csv"
    ids = snapshot.ids
    particles.write_text("id,x,y,radius\n" + "".join(f"{i},{x!r},{y!r},{r!r}\n" for i, (x, y), r in
                                                     zip(ids, snapshot.positions.tolist(), snapshot.radii.tolist())))
    rows = [f"{ids[a]},{ids[b]},{fx!r},{fy!r}\n" for (a, b), (fx, fy) in zip(snapshot.pairs, snapshot.forces.tolist())]
    contacts.write_text("i,j,fx,fy\n" + "".join(rows))
    return particles, contacts


def write_run_folder(folder, snapshots, scene_text: str, forces_csv: str | None = None):
    """A run folder of `forcechains simulate` without an engine: its scene, its snapshots, optionally forces.csv.

    Parameters
    ----------
    folder : Path
    snapshots : dict of depth (fraction of the bed height) -> Snapshot; step k, time k x 0.1 s in depth order
    scene_text : the ``scene.toml`` text
    forces_csv : the ``forces.csv`` text, if any
    """
    from analysis.runs.folder import FORCES_FILE, SCENE_FILE, SNAPSHOT_DIR, snapshot_path, write_snapshot

    (folder / SNAPSHOT_DIR).mkdir(parents=True)
    (folder / SCENE_FILE).write_text(scene_text)
    for k, (depth, snapshot) in enumerate(sorted(snapshots.items())):
        write_snapshot(snapshot_path(folder, depth), snapshot, depth, step=k, time=0.1 * k)
    if forces_csv is not None:
        (folder / FORCES_FILE).write_text(forces_csv)
    return folder


SCENE = """[scene]
name = "built"
[box]
width = 20.0
bed_height = 20.0
[particles]
thickness = 1.0
[punch]
width = 4.0
depths = [0.0, 0.01, 0.02]
"""
"""The scene of `build_run`'s folders: a 20 x 20 box, unit thickness, three depths."""


def build_run(folder, depths=(0.0, 0.01, 0.02), seed=0):
    """A run folder of 10 x 10 random packings at `depths` (`SCENE`), with a forces.csv of 30 rows."""
    rows = ["step,time,depth,punch_force_x,punch_force_y"]
    rows += [f"{step},{step * 0.1},{step * 0.001},0.0,{2.0 * step}" for step in range(30)]
    snapshots = {depth: random_packing(np.random.default_rng(seed + k), 10, 10) for k, depth in enumerate(depths)}
    return write_run_folder(folder, snapshots, SCENE, "\n".join(rows) + "\n")
