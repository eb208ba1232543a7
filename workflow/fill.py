"""The initial packing as a LAMMPS data file: disks on a jittered grid without contacts, or given ones.

A scene's ``[fill] positions = "file.csv"`` gives the disks instead: a CSV
file with a header naming at least the columns ``x,y,radius`` (m; other
columns are ignored, so a snapshot's ``particles.csv`` will do), one disk a
line, its path relative to the scene file. `read_packing` checks it: finite
numbers, positive radii, every disk strictly inside the box (no wall
overlap), and no two disks overlapping by more than `MAX_OVERLAP` of the
smaller radius. Smaller overlaps are accepted: their elastic energy
(`overlap_energy`) is released at the first steps, so it belongs to the
run's energy budget.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from analysis.errors import InputError

from .scene import Box, Packing, Scene, grid_shape
from .stability import MAX_OVERLAP

POSITION_COLUMNS = ("x", "y", "radius")


def read_packing(path: Path, box: Box, where: str) -> Packing:
    """Read and check the disks of a ``[fill] positions`` file.

    Parameters
    ----------
    path : Path
        The CSV file.
    box : Box
        The scene's box: side walls at x = 0 and ``width``, bottom at y = 0,
        top of the simulation box at ``fill_height``.
    where : str
        The scene file, for messages.

    Returns
    -------
    Packing

    Raises
    ------
    InputError
        Naming the file and line: unreadable file, missing column, short row,
        a value that is not a finite number, a radius <= 0, a disk not
        strictly inside the box, or two disks overlapping by more than
        `MAX_OVERLAP` of the smaller radius (the deepest such pair is named).
    """
    try:
        text = path.read_text()
    except OSError as error:
        raise InputError(f"{where}: [fill] positions {path}: cannot read: {error.strerror}") from None
    reader = csv.reader(text.splitlines())
    header = [name.strip() for name in next(reader, [])]
    missing = [name for name in POSITION_COLUMNS if name not in header]
    if missing:
        missing_text = ", ".join(missing)
        raise InputError(f"{path}: line 1: the header must name the columns x, y, radius (missing {missing_text})")
    columns = [header.index(name) for name in POSITION_COLUMNS]
    rows, lines = [], []
    for row in reader:
        if not any(cell.strip() for cell in row):
            continue
        line = reader.line_num
        if len(row) < len(header):
            raise InputError(f"{path}: line {line}: {len(row)} values, fewer than the {len(header)} columns")
        values = []
        for name, column in zip(POSITION_COLUMNS, columns):
            try:
                value = float(row[column])
            except ValueError:
                raise InputError(f"{path}: line {line}: {name} = {row[column].strip()!r} is not a number") from None
            if not math.isfinite(value):
                raise InputError(f"{path}: line {line}: {name} = {value!r} is not finite")
            values.append(value)
        _check_inside(path, line, *values, box)
        rows.append(values)
        lines.append(line)
    if not rows:
        raise InputError(f"{path}: no disks (a header and no rows)")
    data = np.array(rows)
    centres, radii, lines = data[:, :2], data[:, 2], np.array(lines, dtype=np.int64)
    pairs, overlap = pair_overlaps(centres, radii)
    fraction = overlap / np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]])
    if fraction.size and fraction.max() > MAX_OVERLAP:
        worst = int(np.argmax(fraction))
        a, b = sorted(lines[pairs[worst]])
        deep = int(np.count_nonzero(fraction > MAX_OVERLAP))
        raise InputError(
            f"{path}: lines {a} and {b}: the disks overlap by {overlap[worst]:.4g} m, {fraction[worst]:.1%} of the "
            f"smaller radius, more than {MAX_OVERLAP:.0%} ({deep} pair(s) do): separate them"
        )
    for array in (centres, radii):
        array.flags.writeable = False
    return Packing(path=path, centres=centres, radii=radii)


def _check_inside(path: Path, line: int, x: float, y: float, radius: float, box: Box) -> None:
    """Refuse a radius <= 0, or a disk not strictly inside the box: 0 < x - r, x + r < width, 0 < y - r, y + r < top."""
    if radius <= 0:
        raise InputError(f"{path}: line {line}: radius = {radius!r} must be > 0")
    for crossed, bound in (
        (x - radius <= 0, "the side x = 0"),
        (x + radius >= box.width, f"the side x = [box] width = {box.width!r} m"),
        (y - radius <= 0, "the bottom y = 0"),
        (y + radius >= box.fill_height, f"the top y = [box] fill_height = {box.fill_height!r} m"),
    ):
        if crossed:
            raise InputError(
                f"{path}: line {line}: the disk at ({x!r}, {y!r}) of radius {radius!r} m reaches {bound}: "
                "every disk must lie strictly inside the box"
            )


def pair_overlaps(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The overlapping pairs of disks and their overlaps r_i + r_j - d > 0.

    Returns
    -------
    pairs : (M, 2) int64
        Indices, i < j.
    overlap : (M,) float64, m
    """
    from scipy.spatial import (
        cKDTree,  # only [fill] positions needs it: the grid fill starts without SciPy
    )

    pairs = cKDTree(centres).query_pairs(2.0 * float(radii.max()), output_type="ndarray").astype(np.int64)
    distance = np.linalg.norm(centres[pairs[:, 0]] - centres[pairs[:, 1]], axis=1)
    overlap = radii[pairs[:, 0]] + radii[pairs[:, 1]] - distance
    touching = overlap > 0
    return pairs[touching], overlap[touching]


def overlap_energy(scene: Scene) -> float:
    """Elastic energy of the initial overlaps, J: sum of kn delta^2 / 2 over overlapping pairs.

    The grid fill has no contacts (0 J); the disks of ``[fill] positions``
    lie strictly inside the box, so walls hold no energy either, and only
    pair overlaps count. The tangential and rolling springs start relaxed.
    """
    if scene.fill.positions is None:
        return 0.0
    _, overlap = pair_overlaps(scene.fill.positions.centres, scene.fill.positions.radii)
    return float(0.5 * scene.contact.kn * np.sum(overlap**2))


def fill_positions(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Centres and radii of the initial disks: the ``[fill] positions``, or the grid of the scene's seed.

    The grid: the box width is split into equal cells of at least the grid
    pitch; rows of pitch height are filled from the bottom. Each disk moves
    at random within its cell by at most ``jitter`` of its free gap, so no
    two disks (and no disk and wall) touch.

    Returns
    -------
    positions : (N, 2) float64, m
    radii : (N,) float64, m
    """
    if scene.fill.positions is not None:
        return scene.fill.positions.centres.copy(), scene.fill.positions.radii.copy()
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
