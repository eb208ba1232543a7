"""Shared helpers of the workflow tests: scene variants, small LAMMPS sessions, LIGGGHTS run folders read back."""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from tests.support import INPUTS

from analysis.snapshot import Snapshot
from forcechains.same_state import keyed_pairs, keyed_walls
from workflow.liggghts import data as liggghts_data


def scene_data(name: str = "punch-tiny") -> dict[str, Any]:
    """The parsed TOML of ``inputs/<name>.toml``."""
    return tomllib.loads((INPUTS / f"{name}.toml").read_text())


def write_scene(path: Path, data: dict[str, Any]) -> Path:
    """Write a scene dict (tables of scalars and lists) as TOML; return the path."""
    path.write_text(tomli_w.dumps(data))
    return path


def variant(path: Path, base: str = "punch-tiny", drop: tuple[str, ...] = (), **tables: dict[str, Any]) -> Path:
    """Write a copy of an input scene with some tables dropped and some keys changed.

    ``variant(p, punch={"velocity": 0.1}, drop=("rolling",))`` changes the
    punch velocity and switches rolling off.
    """
    data = copy.deepcopy(scene_data(base))
    for table in drop:
        data.pop(table)
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return write_scene(path, data)


def write_positions(path: Path, centres: np.ndarray, radii: np.ndarray) -> Path:
    """Write disks as a ``[fill] positions`` CSV file (header ``x,y,radius``, full precision); return the path."""
    rows = [f"{float(x)!r},{float(y)!r},{float(r)!r}" for (x, y), r in zip(centres, radii)]
    path.write_text("\n".join(["x,y,radius", *rows]) + "\n")
    return path


def positions_variant(
    path: Path, positions: str, base: str = "punch-tiny", drop: tuple[str, ...] = (), **tables: dict[str, Any]
) -> Path:
    """Write a copy of an input scene that starts from the disks of file `positions` (relative to `path`).

    The base scene loses its ``[particles]`` count and radius range (the
    file gives them) and its ``[fill]`` grid; `drop` and `tables` act as in
    `variant`.
    """
    data = copy.deepcopy(scene_data(base))
    for table in drop:
        data.pop(table)
    for key in ("count", "radius_min", "radius_max"):
        data["particles"].pop(key)
    data["fill"] = {"positions": positions}
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return write_scene(path, data)


def packing_scene(
    folder: Path,
    centres: np.ndarray,
    radii: np.ndarray,
    base: str = "punch-tiny",
    drop: tuple[str, ...] = (),
    name: str = "packing",
    **tables: dict[str, Any],
) -> Path:
    """A scene starting from the given disks: ``folder/<name>.csv`` and ``folder/<name>.toml`` (`positions_variant`)."""
    write_positions(folder / f"{name}.csv", centres, radii)
    return positions_variant(folder / f"{name}.toml", f"{name}.csv", base, drop, **tables)


def hexagonal_bed(
    columns: int, rows: int, radius: float, gap: float, squeeze: float = 0.0
) -> tuple[np.ndarray, np.ndarray, float]:
    """Equal disks in a hexagonal packing, mirror-symmetric about the box centre.

    Even rows hold `columns` disks at pitch p = 2r (1 - `squeeze`), odd
    rows `columns - 1` shifted by p / 2, rows p sqrt(3) / 2 apart: every
    neighbour is at distance p, so touching (`squeeze` 0) or overlapping by
    2 r `squeeze`. `gap` lies between the outer disks and each side wall and
    under the bottom row. With a dyadic `radius`, `gap` and p every x and
    its mirror image width - x are exact.

    Returns
    -------
    centres : (N, 2), m
    radii : (N,), m
    width : float, m
        The box width: (columns - 1) p + 2 r + 2 gap.
    """
    pitch = 2.0 * radius * (1.0 - squeeze)
    centres = []
    for row in range(rows):
        count, first = (columns, radius) if row % 2 == 0 else (columns - 1, radius + 0.5 * pitch)
        y = gap + radius + row * 0.5 * math.sqrt(3.0) * pitch
        centres += [(gap + first + pitch * k, y) for k in range(count)]
    return np.array(centres), np.full(len(centres), radius), (columns - 1) * pitch + 2 * radius + 2 * gap


def random_bed(
    columns: int, rows: int, seed: int = 1, radii: tuple[float, float] = (1.27e-3, 2.54e-3)
) -> tuple[np.ndarray, np.ndarray, float]:
    """Disks of random radii on a staggered, jittered grid with no contacts (they fall and settle into a bed).

    Pitch 1.1 x the largest diameter; odd rows shifted by half a pitch;
    each disk moves at random by up to half its free gap.

    Returns
    -------
    centres : (N, 2), m
    radii : (N,), m
    width : float, m
        The box width, columns + 1/2 pitches.
    """
    rng = np.random.default_rng(seed)
    pitch = 1.1 * 2 * radii[1]
    r = rng.uniform(*radii, columns * rows)
    k = np.arange(columns * rows)
    centres = np.column_stack([(k % columns + 0.5 + 0.5 * (k // columns % 2)) * pitch, (k // columns + 0.5) * pitch])
    centres += rng.uniform(-1.0, 1.0, centres.shape) * 0.5 * (0.5 * pitch - r[:, None])
    return centres, r, (columns + 0.5) * pitch


def lammps_session(folder: Path):
    """A LAMMPS instance on this process alone, logging into ``folder``."""
    from workflow.lammps.mpi import preload_mpi

    preload_mpi()
    from lammps import lammps

    return lammps(cmdargs=["-log", str(folder / "log.lammps"), "-screen", "none", "-nocite"])


def read_matched_scene(path: Path):
    """A scene on the engine-matched model and its law: ``(Scene, workflow.contact.Matched)``."""
    from workflow.contact import matched_model
    from workflow.scene_file import read_scene

    scene = read_scene(path)
    return scene, matched_model(scene)


def generic_snapshot(scene, stem: Path) -> Snapshot:
    """The dumps of one depth through `analysis.io.liggghts` (pairs, punch) and `analysis.io.lammps` (planes).

    The LIGGGHTS snapshot, its wall contacts joined by those the LAMMPS reader finds on each plane.
    """
    from analysis.io.lammps import read_lammps
    from analysis.io.liggghts import read_liggghts

    atoms, pairs, walls = (stem.with_name(f"{stem.name}.{kind}.dump") for kind in ("atoms", "pairs", "walls"))
    snapshot = read_liggghts(atoms, pairs, walls, keywords=liggghts_data.PAIR_KEYWORDS, wall_keywords=liggghts_data.WALL_KEYWORDS)
    snapshot.wall_ids = np.where(snapshot.wall_ids == -1, liggghts_data.PUNCH_ID, snapshot.wall_ids)  # mesh 0 is the punch here
    parts = [snapshot]
    for name, position in liggghts_data.primitive_walls(scene).items():
        style, wall_id = liggghts_data.PRIMITIVE_WALLS[name]
        point = f"cx={position!r},cy=y" if style == "xplane" else f"cx=x,cy={position!r}"
        mapping = f"id1=id,touching=v_touch_{name},fx=f_force_{name}[1],fy=f_force_{name}[2],{point},wall={wall_id}"
        parts.append(read_lammps(atoms, walls=atoms, wall_columns=mapping))
    wall_contacts = ("wall_particles", "wall_ids", "wall_forces", "wall_points")
    return dataclasses.replace(
        snapshot, **{name: np.concatenate([getattr(part, name) for part in parts]) for name in wall_contacts}
    ).validate()


def assert_run_equals_generic_readers(folder: Path, scene) -> None:
    """Every snapshot of LIGGGHTS run `folder` equals its dumps read through the generic readers (`generic_snapshot`)."""
    from analysis.runs.folder import read_run, snapshot_stem

    for depth, stored in read_run(folder):
        generic = generic_snapshot(scene, folder / snapshot_stem(depth))
        for name in ("ids", "positions", "radii", "velocities", "box", "periodic"):
            np.testing.assert_array_equal(getattr(generic, name), getattr(stored, name), err_msg=name)
        assert keyed_pairs(generic).keys() == keyed_pairs(stored).keys()
        assert all(np.array_equal(keyed_pairs(generic)[k], f) for k, f in keyed_pairs(stored).items())
        assert keyed_walls(generic).keys() == keyed_walls(stored).keys()
        assert all(np.array_equal(keyed_walls(generic)[k], f) for k, f in keyed_walls(stored).items())
        points = lambda s: sorted(map(tuple, np.column_stack([s.ids[s.wall_particles], s.wall_ids, s.wall_points])))
        assert points(generic) == points(stored)
