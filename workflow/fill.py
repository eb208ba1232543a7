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
import json
import math
from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.io.text.table import read_columns, read_header

from .contact import ContactLaw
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
    _check_overlaps(path, centres, radii, lines)
    for array in (centres, radii):
        array.flags.writeable = False
    return Packing(path=path, centres=centres, radii=radii)


def _check_overlaps(path: Path, centres: np.ndarray, radii: np.ndarray, lines: np.ndarray) -> None:
    """Refuse two disks overlapping by more than `MAX_OVERLAP` of the smaller radius (the deepest pair named)."""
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


def _check_inside(path: Path, line: int, x: float, y: float, radius: float, box: Box, reach: float = 0.0) -> None:
    """Refuse a radius <= 0, or a disk not strictly inside the box: 0 < x - r, x + r < width, 0 < y - r, y + r < top.

    `reach` (of the radius) lets a disk overlap a wall that far (a settled state rests on its walls).
    """
    if radius <= 0:
        raise InputError(f"{path}: line {line}: radius = {radius!r} must be > 0")
    inner = radius * (1.0 - reach)
    for crossed, bound in (
        (x - inner <= 0, "the side x = 0"),
        (x + inner >= box.width, f"the side x = [box] width = {box.width!r} m"),
        (y - inner <= 0, "the bottom y = 0"),
        (y + inner >= box.fill_height, f"the top y = [box] fill_height = {box.fill_height!r} m"),
    ):
        if crossed:
            where = "strictly inside the box" if not reach else f"inside the box, overlapping a wall by {reach:.0%} " \
                "of its radius at most"
            raise InputError(
                f"{path}: line {line}: the disk at ({x!r}, {y!r}) of radius {radius!r} m reaches {bound}: "
                f"every disk must lie {where}"
            )


STATE_PARTICLES = "particles.csv"
"""A state folder's disks: ``id,x,y,radius,mass,inertia,vx,vy,omegaz`` (`forcechains.export`)."""
STATE_CONTACTS = "contacts.csv"
"""A state folder's contacts (the CSV interchange, plus ``overlap``)."""
BED_FILE = "bed.json"
"""A state folder's walls, punch and law (`forcechains.export`)."""
STATE_COLUMNS = ("id", "x", "y", "radius", "vx", "vy", "omegaz")


def read_state(folder: Path, box: Box, where: str) -> Packing:
    """The bed of a ``[fill] state`` folder (written by ``forcechains export``): disks, velocities, spins, punch.

    Parameters
    ----------
    folder : Path
        With `STATE_PARTICLES` and `BED_FILE`.
    box : Box
        The scene's box: the disks must lie in it, overlapping a wall by at
        most `MAX_OVERLAP` of their radius, and no two by more than that.
    where : str
        The scene file, for messages.

    Returns
    -------
    Packing
        With ``ids``, ``velocities`` (m/s), ``spins`` (rad/s) and
        ``punch_face`` (m, the face's height; None without a punch).

    Raises
    ------
    InputError
        Naming the file and line: a missing file or column, a value that is
        not a finite number, a duplicate id, a disk outside the box, two disks
        overlapping too much, a ``bed.json`` that is not JSON or has another box width.
    """
    particles, bed_file = folder / STATE_PARTICLES, folder / BED_FILE
    for path in (particles, bed_file):
        if not path.is_file():
            raise InputError(f"{where}: [fill] state {folder}: no {path.name} (a folder of forcechains export)")
    try:
        bed = json.loads(bed_file.read_text())
    except json.JSONDecodeError as error:
        raise InputError(f"{bed_file}: not JSON: {error}") from None
    width = bed.get("box", {}).get("width")
    if width is None or not math.isclose(width, box.width, rel_tol=1e-12):
        raise InputError(f"{bed_file}: the state's box is {width!r} m wide, the scene's [box] width {box.width!r} m")
    header = read_header(particles)
    missing = [name for name in STATE_COLUMNS if name not in header]
    if missing:
        raise InputError(f"{particles}: line 1: the header must name {', '.join(STATE_COLUMNS)} (missing "
                         f"{', '.join(missing)})")
    table = read_columns(particles, header, list(STATE_COLUMNS))
    if not table.shape[0]:
        raise InputError(f"{particles}: no disks (a header and no rows)")
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if bad.size:
        raise InputError(f"{particles}: line {bad[0] + 2}: a value is not finite: {table[bad[0]].tolist()}")
    ids = table[:, 0].astype(np.int64)
    if np.any(ids != table[:, 0]) or np.unique(ids).size != ids.size or ids.min() < 1:
        raise InputError(f"{particles}: ids must be distinct positive integers")
    lines = np.arange(table.shape[0]) + 2
    for line, (x, y, radius) in zip(lines, table[:, 1:4]):
        _check_inside(particles, int(line), x, y, radius, box, reach=MAX_OVERLAP)
    centres, radii = table[:, 1:3].copy(), table[:, 3].copy()
    _check_overlaps(particles, centres, radii, lines)
    punch, given = bed.get("punch"), bed.get("particles", {})
    radius_range = (float(given["radius_min"]), float(given["radius_max"])) if "radius_min" in given else None
    if radius_range is not None and (radii.min() < radius_range[0] or radii.max() > radius_range[1]):
        raise InputError(f"{particles}: radii from {radii.min()!r} to {radii.max()!r} m, outside the state's radius "
                         f"range {radius_range} of {bed_file}")
    return Packing(path=folder, centres=centres, radii=radii, ids=ids, velocities=table[:, 4:6].copy(),
                   spins=table[:, 6].copy(), punch_face=None if punch is None else float(punch["face_y"]),
                   radius_range=radius_range)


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


def overlap_energy(scene: Scene, law: ContactLaw) -> float:
    """Elastic energy of the initial overlaps, J: sum of kn delta^2 / 2 over overlapping pairs, kn `law`'s.

    The grid fill has no contacts (0 J); the disks of ``[fill] positions``
    lie strictly inside the box, so walls hold no energy either, and only
    pair overlaps count; a ``[fill] state``'s disks rest on their walls, whose
    overlaps count too. The tangential and rolling springs start relaxed.
    """
    packing = scene.fill.positions
    if packing is None:
        return 0.0
    _, overlap = pair_overlaps(packing.centres, packing.radii)
    energy = 0.5 * law.kn * np.sum(overlap**2)
    if packing.is_state:  # a state's disks rest on their walls: those overlaps hold energy too
        walls = np.concatenate([packing.radii - packing.centres[:, 1] if scene.walls.bottom else [],
                                *([packing.radii - packing.centres[:, 0],
                                   packing.centres[:, 0] + packing.radii - scene.box.width] if scene.walls.sides else [])])
        energy += 0.5 * law.kn * np.sum(np.clip(walls, 0.0, None) ** 2)
    return float(energy)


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
