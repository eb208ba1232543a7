"""LIGGGHTS-format dumps of the synthetic packings (`benchmarks.packing`), written once into a cache folder.

The layout of LIGGGHTS' own files (as in ``shared/datasets/liggghts-compression-2d``): a per-atom
``dump custom`` with the usual 18 columns (``id type x y z ix iy iz vx vy vz fx fy fz omegax omegay
omegaz radius``) and a ``compute pair/gran/local id pos delta force`` dump local (13 columns in
the LIGGGHTS order: ``p1x p1y p1z p2x p2y p2z id1 id2 periodic fx fy fz overlap``), numbers in
``%.6g`` as LIGGGHTS writes them (ids as integers), one frame each, a box periodic in x and y,
no wall dump (the packing's wall contacts are left out). The 2D packing lies in the plane
z = 2.54 mm; velocities, net forces and spins are random (read, not used by the finder).

Files are named by the particle count and a hash of this module and `benchmarks.packing`, so a
change to either writes new inputs; a file is written under a temporary name and renamed, so an
interrupted run leaves no half file behind.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from analysis import Snapshot
from analysis import testing
from analysis.testing import R_MAX, synthetic_packing

CACHE = Path(os.environ.get("FORCECHAINS_BENCH_CACHE", "/tmp/forcechains-bench"))
"""The cache folder (``FORCECHAINS_BENCH_CACHE`` overrides it), shared with ``benchmarks/reading_bench.py``."""
ATOM_COLUMNS = "id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius"
PAIR_COLUMNS = " ".join(f"c_3[{k}]" for k in range(1, 14))
ATOM_FORMAT = "%d 1 %.6g %.6g %.6g 0 0 0" + " %.6g" * 10 + " \n"
PAIR_FORMAT = "%.6g %.6g %.6g %.6g %.6g %.6g %d %d 0 %.6g %.6g %.6g %.6g \n"
ROWS_PER_WRITE = 50_000


def inputs_version() -> str:
    """Eight hex digits of a hash of the sources that decide the dumps' content."""
    digest = hashlib.sha256()
    for source in (Path(testing.__file__), Path(__file__)):
        digest.update(source.read_bytes())
    return digest.hexdigest()[:8]


def liggghts_dumps(n_particles: int, folder: Path = CACHE) -> tuple[Path, Path]:
    """The per-atom and pair dumps of ``synthetic_packing(n_particles)``, written if not cached.

    Parameters
    ----------
    n_particles : int
        Particle count of the packing.
    folder : Path
        The cache folder.

    Returns
    -------
    (Path, Path)
        The per-atom dump (``--particles``) and the pair dump (``--contacts``).
    """
    stem = f"packing-{n_particles}-{inputs_version()}"
    atoms, pairs = folder / f"{stem}.atoms.dump", folder / f"{stem}.pairs.dump"
    if not (atoms.exists() and pairs.exists()):
        folder.mkdir(parents=True, exist_ok=True)
        snapshot = synthetic_packing(n_particles)
        positions = np.column_stack([snapshot.positions, np.full(snapshot.n_particles, R_MAX)])
        low, high = positions.min(axis=0) - 2 * R_MAX, positions.max(axis=0) + 2 * R_MAX
        box = "".join(f"{lo:.6g} {hi:.6g}\n" for lo, hi in zip(low, high))
        _write(atoms, "ATOMS", ATOM_COLUMNS, box, _atom_rows(snapshot, positions), ATOM_FORMAT)
        _write(pairs, "ENTRIES", PAIR_COLUMNS, box, _pair_rows(snapshot, positions), PAIR_FORMAT)
    return atoms, pairs


def _atom_rows(snapshot: Snapshot, positions: np.ndarray) -> np.ndarray:
    """(N, 14) float64: id, x y z, random velocities (m/s), forces (N) and spins (rad/s), radius (m)."""
    rng = np.random.default_rng(1)
    n = snapshot.n_particles
    return np.column_stack([snapshot.ids, positions, 0.1 * rng.normal(size=(n, 3)), rng.normal(size=(n, 3)),
                            10 * rng.normal(size=(n, 3)), snapshot.radii])


def _pair_rows(snapshot: Snapshot, positions: np.ndarray) -> np.ndarray:
    """(M, 12) float64: p1 (3), p2 (3), id1, id2, fx fy fz (N, on id1), overlap (m)."""
    first, second = snapshot.pairs[:, 0], snapshot.pairs[:, 1]
    overlap = snapshot.radii[first] + snapshot.radii[second] - np.linalg.norm(
        snapshot.positions[second] - snapshot.positions[first], axis=1)
    return np.column_stack([positions[first], positions[second], snapshot.ids[first], snapshot.ids[second],
                            snapshot.forces, np.zeros(first.size), overlap])


def _write(path: Path, kind: str, columns: str, box: str, rows: np.ndarray, row_format: str) -> None:
    """One frame (timestep 0, box periodic in x and y) of `rows` formatted by `row_format`, atomically."""
    part = path.with_name(path.name + ".part")
    with open(part, "w") as handle:
        handle.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF {kind}\n{len(rows)}\nITEM: BOX BOUNDS pp pp ff\n{box}"
                     f"ITEM: {kind} {columns} \n")
        for start in range(0, len(rows), ROWS_PER_WRITE):
            chunk = rows[start : start + ROWS_PER_WRITE]
            handle.write(row_format * len(chunk) % tuple(chunk.ravel().tolist()))
    part.rename(path)
