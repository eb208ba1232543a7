"""The files a LIGGGHTS run reads and writes besides its script: the data file, the punch mesh, the dump layouts.

Atom types: disks (1), walls (2) and, only when ``[walls] side_friction``
differs from ``[contact] wall_friction``, side walls (3). The bottom and the
sides are primitive walls (``left``, ``right``); the punch is a closed box
mesh (``punch.stl``). LIGGGHTS writes the columns of ``compute
pair/gran/local`` and ``compute wall/gran/local`` in a fixed order whatever
the keyword order (`PAIR_COLUMNS`, `WALL_COLUMNS`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..fill import fill_positions
from ..scene import Scene
from .stl import write_box_stl

DATA_FILE = "fill.data"
PUNCH_STL = "punch.stl"
FINAL_DUMP = "final.atoms.dump"
MARKER = "forcechains:"
HALF_THICKNESS = 0.05
"""m: half thickness in z of the punch mesh (thinner meshes fail an assertion in LIGGGHTS 3.8)."""
BOX_HALF_Z = 0.1
"""m: half extent of the simulation box in z (must contain the mesh)."""
DISK_TYPE, WALL_TYPE, SIDE_TYPE = 1, 2, 3

PRIMITIVE_WALLS = {"bottom": ("yplane", -1), "left": ("xplane", -2), "right": ("xplane", -2)}
"""Primitive wall fix -> (LIGGGHTS wall style, wall id in snapshots)."""
PUNCH_ID = -3
PAIR_COLUMNS = ("p1x", "p1y", "p1z", "p2x", "p2y", "p2z", "id1", "id2", "periodic", "fx", "fy", "fz", "delta", "cx", "cy", "cz")
"""Columns of ``compute pair/gran/local id pos force contactPoint delta`` in the order LIGGGHTS writes them."""
WALL_COLUMNS = ("cx", "cy", "cz", "px", "py", "pz", "mesh", "tri", "id1", "fx", "fy", "fz", "delta")
"""Columns of ``compute wall/gran/local id pos force delta``: contact point, particle position,
mesh, triangle and particle ids, force on the particle, overlap."""
PAIR_KEYWORDS = ("id", "pos", "force", "contactPoint", "delta")
WALL_KEYWORDS = ("id", "pos", "force", "delta")


def atom_types(scene: Scene) -> int:
    """Number of atom types: disks and walls, plus the side walls when their friction differs (`SIDE_TYPE`)."""
    return SIDE_TYPE if scene.walls.side_friction != scene.contact.wall_friction else WALL_TYPE


def wall_type(scene: Scene, name: str) -> int:
    """Atom type of primitive wall `name` (a key of `PRIMITIVE_WALLS`)."""
    return SIDE_TYPE if atom_types(scene) == SIDE_TYPE and name != "bottom" else WALL_TYPE


def primitive_walls(scene: Scene) -> dict[str, float]:
    """Primitive wall fix ID -> plane position (m), for the walls the scene has."""
    walls = {"bottom": 0.0} if scene.walls.bottom else {}
    if scene.walls.sides:
        walls.update(left=0.0, right=scene.box.width)
    return walls


def write_data_file(path: Path, scene: Scene, centres: np.ndarray | None = None, radii: np.ndarray | None = None) -> int:
    """Disks as a LIGGGHTS ``atom_style granular`` data file: the fill grid, or the given ones.

    A ``[fill] state`` keeps its ids and gets a ``Velocities`` section.

    The density column is rho x thickness (kg/m^2): LIGGGHTS' 2D ``read_data``
    sets the mass to pi r^2 times it. Atom types: disks (1), walls (2) and,
    with a side-wall friction of their own, side walls (3) (`atom_types`).

    Parameters
    ----------
    path : Path
    scene : Scene
    centres, radii : (N, 2) and (N,) float64, m, optional
        The disks; by default the jittered grid of `workflow.fill.fill_positions`.

    Returns
    -------
    int
        The number of disks written.
    """
    packing = scene.fill.positions
    state = centres is None and packing is not None and packing.is_state
    if centres is None or radii is None:
        centres, radii = fill_positions(scene)
    ids = packing.ids if state else range(1, len(radii) + 1)
    areal = scene.particles.density * scene.particles.thickness
    lines = [
        f"forcechains disks of scene {scene.name} (seed {scene.seed}); density column = rho x thickness, kg/m^2",
        "",
        f"{len(radii)} atoms",
        f"{atom_types(scene)} atom types",
        "",
        f"0 {scene.box.width!r} xlo xhi",
        f"0 {scene.box.fill_height!r} ylo yhi",
        f"{-BOX_HALF_Z!r} {BOX_HALF_Z!r} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    lines += [f"{i} {DISK_TYPE} {2 * r:.17g} {areal:.17g} {x:.17g} {y:.17g} 0" for i, r, (x, y) in zip(ids, radii, centres)]
    if state:  # a [fill] state's velocities and spins: vx vy vz omegax omegay omegaz
        lines += ["", "Velocities", ""]
        lines += [f"{i} {vx:.17g} {vy:.17g} 0 0 0 {w:.17g}" for i, (vx, vy), w in zip(ids, packing.velocities, packing.spins)]
    path.write_text("\n".join(lines) + "\n")
    return len(radii)


def write_punch_stl(path: Path, scene: Scene) -> None:
    """The punch as a closed box, face at y = 0 (the script moves it to its start)."""
    p = scene.punch
    assert p is not None
    centre, half = 0.5 * scene.box.width, 0.5 * p.width
    lower = np.array([centre - half, 0.0, -HALF_THICKNESS])
    write_box_stl(path, lower, np.array([centre + half, p.height, HALF_THICKNESS]), "punch")
