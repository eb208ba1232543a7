"""The initial packing: disks on a jittered grid, no contacts, as a LAMMPS data file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .scene import Scene, grid_shape


def fill_positions(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Centres and radii of the initial disks, reproducible from the scene's seed.

    The box width is split into equal cells of at least the grid pitch; rows
    of pitch height are filled from the bottom. Each disk moves at random
    within its cell by at most ``jitter`` of its free gap, so no two disks
    (and no disk and wall) touch.

    Returns
    -------
    positions : (N, 2) float64, m
    radii : (N,) float64, m
    """
    p = scene.particles
    columns, _, pitch = grid_shape(scene)
    cell = scene.box.width / columns
    rng = np.random.default_rng(scene.seed)
    radii = rng.uniform(p.radius_min, p.radius_max, p.count)
    index = np.arange(p.count)
    centres = np.column_stack([(index % columns + 0.5) * cell, (index // columns + 0.5) * pitch])
    gap = np.column_stack([0.5 * cell - radii, 0.5 * pitch - radii])
    centres += scene.fill.jitter * gap * rng.uniform(-1.0, 1.0, (p.count, 2))
    return centres, radii


def write_data_file(path: Path, scene: Scene) -> int:
    """Write the initial disks as a LAMMPS ``atom_style sphere`` data file.

    The per-atom density column is the material density; the input script
    then sets disk masses with ``set density/disc`` (density x thickness).

    Returns
    -------
    int
        The number of disks written.
    """
    centres, radii = fill_positions(scene)
    half_z = scene.particles.radius_max
    lines = [
        f"forcechains fill of scene {scene.name} (seed {scene.seed})",
        "",
        f"{len(radii)} atoms",
        "1 atom types",
        "",
        f"0 {scene.box.width!r} xlo xhi",
        f"0 {scene.box.fill_height!r} ylo yhi",
        f"{-half_z!r} {half_z!r} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    density = scene.particles.density
    lines += [
        f"{k + 1} 1 {2 * r:.17g} {density:.17g} {x:.17g} {y:.17g} 0"
        for k, (r, (x, y)) in enumerate(zip(radii, centres))
    ]
    path.write_text("\n".join(lines) + "\n")
    return len(radii)
