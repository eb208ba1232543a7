"""The bed of a run at one depth, in a neutral form another DEM code can start from (`forcechains export`).

    forcechains export RUN --depth D --out DIR

``DIR/particles.csv``
    ``id,x,y,radius,mass,inertia,vx,vy,omegaz``: m, kg, kg m^2 (about the
    disk's axis, as the run's law takes it), m/s, rad/s (counter-clockwise
    positive). The CSV interchange's particle file (`analysis.io.csvfile`),
    with the state a code needs to continue it.
``DIR/contacts.csv``
    The interchange's contact file: ``i,j,fx,fy,cx,cy`` (the force on i due
    to j, N; the contact point, m; j negative: a wall, -1 bottom, -2 sides,
    -3 punch), plus ``overlap`` (m: r_i + r_j - d for pairs, r_i - |c - x_i|
    for walls). The tangential spring displacement is not in the engines'
    dumps, so it is not written: a code started from this state starts its
    tangential springs relaxed.
``DIR/bed.json``
    Units and sign conventions; the box and walls (bottom y = 0, sides x = 0
    and x = width), the punch (its x range and its face's height at the snapshot's step,
    its velocity, m/s downward), gravity (m/s^2, along -y), the disks'
    density and thickness, the time step, and the contact law's numbers
    (`workflow.contact`, as the run's scene gives them); where it came from
    (run, depth, step).

A scene starts from such a folder with ``[fill] state = "DIR"``
(`workflow.fill.read_state`): the disks, their velocities and spins, and the
punch where it was.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.io.csvfile import write_csv
from analysis.io.text.dump import first_frame
from analysis.runs.folder import SCENE_FILE, read_snapshot_file, read_state, snapshot_path
from workflow.contact import law_of
from workflow.engine import punch_face
from workflow.fill import BED_FILE, STATE_CONTACTS, STATE_PARTICLES
from workflow.scene_file import read_scene

UNITS = {"length": "m", "mass": "kg", "time": "s", "force": "N", "velocity": "m/s", "angular velocity": "rad/s",
         "moment of inertia": "kg m^2", "stress": "Pa"}
CONVENTIONS = ("contacts.csv: the force vector on particle i due to j (j < 0: a wall), its opposite on j; the "
               "analysis's stresses are tension positive; angular velocity about +z, counter-clockwise positive; the "
               "punch moves towards -y")


def export_state(run: Path, depth: float, out: Path) -> Path:
    """Write the state of `run` at `depth` into `out` (module docstring); return ``out / bed.json``.

    Raises
    ------
    InputError
        When the run has no snapshot at `depth`, or no per-atom dump beside it (masses, spins).
    """
    run = Path(run)
    scene = read_scene(run / SCENE_FILE)
    file = snapshot_path(run, depth)
    if not file.exists():
        raise InputError(f"{run}: no snapshot at depth {depth:g} ({file.name}); the run's depths are "
                         f"{', '.join(f'{d:g}' for d in (scene.punch.depths if scene.punch else ()))}")
    _, snapshot = read_snapshot_file(file)
    atoms_dump = file.with_suffix(".atoms.dump")
    if not atoms_dump.exists():
        raise InputError(f"{atoms_dump}: missing; the export takes masses and spins from the engine's per-atom dump")
    _, atoms = first_frame(atoms_dump)
    order = np.searchsorted(atoms["id"], snapshot.ids)
    if not np.array_equal(atoms["id"][order].astype(np.int64), snapshot.ids):
        raise InputError(f"{atoms_dump}: its atom ids are not the snapshot's")
    law = law_of(scene)
    masses, spins = atoms["mass"][order], atoms["omegaz"][order]
    out.mkdir(parents=True, exist_ok=True)
    state = dataclasses.replace(snapshot, masses=masses, total_forces=None)
    pair_overlap = snapshot.radii[snapshot.pairs].sum(axis=1) - np.linalg.norm(
        snapshot.positions[snapshot.pairs[:, 1]] - snapshot.positions[snapshot.pairs[:, 0]], axis=1)
    wall_overlap = snapshot.radii[snapshot.wall_particles] - np.linalg.norm(
        snapshot.wall_points - snapshot.positions[snapshot.wall_particles], axis=1)
    write_csv(state, out / STATE_PARTICLES, out / STATE_CONTACTS,
              particle_columns={"inertia": law.inertia * masses * snapshot.radii**2, "vx": snapshot.velocities[:, 0],
                                "vy": snapshot.velocities[:, 1], "omegaz": spins},
              contact_columns={"overlap": (pair_overlap, wall_overlap)})
    run_state = read_state(run) or {}
    if scene.punch is not None and run_state.get("punch_y0") is None:
        raise InputError(f"{run}: state.json has no punch start; is the run finished?")
    step = int(np.load(file)["step"])
    bed = {
        "units": UNITS,
        "conventions": CONVENTIONS,
        "source": {"run": str(run.resolve()), "depth": depth, "step": step},
        "box": {"width": scene.box.width, "bed_height": scene.box.bed_height, "fill_height": scene.box.fill_height},
        "walls": {"bottom": {"y": 0.0, "id": -1} if scene.walls.bottom else None,
                  "sides": {"x": [0.0, scene.box.width], "id": -2} if scene.walls.sides else None},
        "punch": None if scene.punch is None else {
            "x": [0.5 * (scene.box.width - scene.punch.width), 0.5 * (scene.box.width + scene.punch.width)],
            "face_y": punch_face(scene, float(run_state["punch_y0"]), int(run_state["punch_step0"]), step),
            "velocity": scene.punch.velocity,
            "height": scene.punch.height, "id": -3},
        "gravity": scene.gravity,
        "particles": {"density": scene.particles.density, "thickness": scene.particles.thickness,
                      "radius_min": scene.particles.radius_min, "radius_max": scene.particles.radius_max,
                      "inertia": f"{law.inertia:g} m r^2"},
        "timestep": scene.numerics.timestep,
        "contact": {"model": scene.contact.model, **dataclasses.asdict(law)},
    }
    path = out / BED_FILE
    path.write_text(json.dumps(bed, indent=2) + "\n")
    return path
