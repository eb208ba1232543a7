"""LAMMPS runs written the way a user writes them, with LAMMPS' own truth, for the dump readers' tests.

Each ``run_<scene>(folder)`` runs ``tests/user_inputs/<scene>.in`` on the
`lammps` wheel in this process (one rank, log in ``folder/log.lammps``,
about 1-2 s) and returns a `UserRun`: the dump files it wrote, their exact
columns and timesteps, the mappings our readers take for them, and what
LAMMPS holds at the final step (a dump step of every file), extracted
through its Python interface rather than read back from text. The inputs
are plain LAMMPS scripts (``lmp -in pour2d.in -var folder out`` runs one);
they take ``folder`` (default ``.``) and write every dump into it.

Units are SI throughout (m, kg, s, N). Per-atom arrays are in atom-id
order; pair arrays keep the row order of the ``dump local`` (LAMMPS'
neighbour-list order) and give the force on ``id1`` due to ``id2``.

What LAMMPS 22Jul2025 (the wheel) gives, measured on these runs:

* ``compute pair/local fx fy fz`` is the normal force on atom 1 (elastic
  plus normal damping) and ``p1 p2 p3`` the tangential force on atom 1, so
  the total is ``fx = c_pf[1] + c_pf[4]`` etc. Both are recomputed by the
  pair style's ``single()`` when the dump asks, with the end-of-step
  velocities, whereas the force loop used the half-step ones: on a settled
  bed ``f - sum(pair) - sum(wall) - m g`` is about 1e-7 of a particle's
  summed contact force, not round-off (`force_balance`).
* Rows of a ``dump local`` at the pair style's default cutoff include
  neighbours that do not touch, with all six force components exactly 0.
* The per-atom ``contacts`` array of ``fix wall/gran/region`` holds ONE
  contact per particle: a particle touching two faces of one fix's region
  (a corner of a ``side in`` block) has only the last face it was computed
  for (the floor, after the side) in the array, while ``f`` has both.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

INPUTS = Path(__file__).resolve().parents[1] / "user_inputs"
"""The LAMMPS inputs, one ``<scene>.in`` per scene."""

CONTACTS_COLUMNS = {"touching": 1, "fx": 2, "fy": 3, "fz": 4, "cx": 5, "cy": 6, "cz": 7}
"""Field -> 1-based column of the per-atom ``contacts`` array of ``fix wall/gran[/region]`` (8th: radius)."""


@dataclass(frozen=True)
class WallFix:
    """One wall fix with the ``contacts`` keyword.

    Attributes
    ----------
    fix : str
        The fix ID (its dump columns are ``f_<fix>[1]`` ... ``f_<fix>[8]``).
    wall : int
        The (negative) wall id given to the reader in `mapping`.
    dump : str
        Role (key of `UserRun.dumps`) of the per-atom dump with its columns.
    mapping : str
        Our readers' wall column mapping for that dump.
    contacts : numpy.ndarray
        ``(N, 8)``: LAMMPS' per-atom ``contacts`` array at the final step, in
        atom-id order: touching flag, force on the atom by the wall (N),
        contact point on the wall (m), atom radius (m).
    """

    fix: str
    wall: int
    dump: str
    mapping: str
    contacts: np.ndarray


@dataclass(frozen=True)
class UserRun:
    """A finished user-style LAMMPS run: its files and LAMMPS' own arrays at the final step.

    Attributes
    ----------
    name : str
        The scene (``tests/user_inputs/<name>.in``).
    folder : Path
        Where the run wrote its dumps and ``log.lammps``.
    wall_time : float
        Seconds to create LAMMPS and run the input.
    dumps : dict of str to Path
        Role (``"atoms"``, ``"pairs"``, ``"walls1"``, ...) -> dump file.
    columns : dict of str to tuple of str
        Role -> the column names of its ``ITEM: ATOMS`` / ``ITEM: ENTRIES`` line.
    timesteps : dict of str to tuple of int
        Role -> the timesteps written to that file, in order.
    pair_mapping : str
        Our readers' ``--columns`` mapping for the ``pairs`` dump.
    walls : tuple of WallFix
        The wall fixes with ``contacts``.
    step : int
        The final timestep (written to every dump).
    dimension : int
        2 or 3.
    gravity : numpy.ndarray
        ``(3,)`` gravitational acceleration, m/s^2.
    box : numpy.ndarray
        ``(3, 2)`` box bounds, m.
    periodic : tuple of bool
        Periodicity of x, y, z.
    ids, x, radius, f, mass : numpy.ndarray
        Per atom in id order: id, position ``(N, 3)`` m, radius m, total
        force ``(N, 3)`` N (pairs, walls and gravity), mass kg.
    pair_ids : numpy.ndarray
        ``(P, 2)`` the ``compute property/local patom1 patom2`` rows.
    pair_normal, pair_tangential : numpy.ndarray
        ``(P, 3)`` ``compute pair/local fx fy fz`` and ``p1 p2 p3``: normal and
        tangential force on ``id1`` due to ``id2``, N.
    facts : dict
        The scene's known facts (see each ``run_*``).
    csv_files : dict of str to Path
        ``"particles"``, ``"contacts"``: the CSV route's files, where written.
    """

    name: str
    folder: Path
    wall_time: float
    dumps: dict[str, Path]
    columns: dict[str, tuple[str, ...]]
    timesteps: dict[str, tuple[int, ...]]
    pair_mapping: str
    walls: tuple[WallFix, ...]
    step: int
    dimension: int
    gravity: np.ndarray
    box: np.ndarray
    periodic: tuple[bool, bool, bool]
    ids: np.ndarray
    x: np.ndarray
    radius: np.ndarray
    f: np.ndarray
    mass: np.ndarray
    pair_ids: np.ndarray
    pair_normal: np.ndarray
    pair_tangential: np.ndarray
    facts: dict[str, object] = field(default_factory=dict)
    csv_files: dict[str, Path] = field(default_factory=dict)

    @property
    def pair_force(self) -> np.ndarray:
        """``(P, 3)`` total pair force on ``id1`` due to ``id2`` (normal + tangential), N."""
        return self.pair_normal + self.pair_tangential


def pair_mapping(dimension: int) -> str:
    """The ``--columns`` mapping of a ``dump local index c_pl[1] c_pl[2] c_pf[1..6]`` file."""
    axes = "xyz"[:dimension]
    sums = ",".join(f"f{a}=c_pf[{k + 1}]+c_pf[{k + 4}]" for k, a in enumerate(axes))
    return f"id1=c_pl[1],id2=c_pl[2],{sums}"


def wall_mapping(fix: str, wall: int, dimension: int) -> str:
    """The wall mapping of fix `fix`'s ``contacts`` columns in a per-atom dump."""
    names = ["touching", *(f"f{a}" for a in "xyz"[:dimension]), *(f"c{a}" for a in "xyz"[:dimension])]
    fields = ",".join(f"{name}=f_{fix}[{CONTACTS_COLUMNS[name]}]" for name in names)
    return f"id1=id,{fields},wall={wall}"


def dump_headers(path: Path) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """The timesteps of a LAMMPS text dump and the column names of its first frame."""
    steps, columns, lines = [], (), path.read_text().splitlines()
    for k, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP"):
            steps.append(int(lines[k + 1]))
        elif not columns and line.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
            columns = tuple(line.split()[2:])
    return tuple(steps), columns


def minimum_image(run: UserRun, delta: np.ndarray) -> np.ndarray:
    """`delta` ``(P, 3)`` with the minimum image taken on the periodic axes of `run`."""
    out = np.array(delta, dtype=float)
    for axis in range(3):
        if run.periodic[axis]:
            length = run.box[axis, 1] - run.box[axis, 0]
            out[:, axis] -= length * np.round(out[:, axis] / length)
    return out


def pair_rows(run: UserRun) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the pairs' two atoms in the per-atom arrays: ``(i1, i2)``."""
    order = np.searchsorted(run.ids, run.pair_ids)
    return order[:, 0], order[:, 1]


def pair_touching(run: UserRun) -> np.ndarray:
    """``(P,)`` True where the pair's centre distance (minimum image) is below the sum of the radii."""
    i1, i2 = pair_rows(run)
    distance = np.linalg.norm(minimum_image(run, run.x[i1] - run.x[i2]), axis=1)
    return distance < run.radius[i1] + run.radius[i2]


def force_balance(run: UserRun) -> tuple[np.ndarray, np.ndarray]:
    """What the contact arrays leave of each particle's total force.

    Returns
    -------
    residual : numpy.ndarray
        ``(N, 3)`` ``f - sum of pair forces - sum of the walls' contacts forces
        - m g``, N, in atom-id order.
    magnitude : numpy.ndarray
        ``(N,)`` sum of the magnitudes of those contact forces, N (0: no contact).
    """
    i1, i2 = pair_rows(run)
    force = run.pair_force
    total = run.mass[:, None] * run.gravity[None, :]
    magnitude = np.zeros(len(run.ids))
    np.add.at(total, i1, force)
    np.add.at(total, i2, -force)
    size = np.linalg.norm(force, axis=1)
    np.add.at(magnitude, i1, size)
    np.add.at(magnitude, i2, size)
    for wall in run.walls:
        wall_force = wall.contacts[:, 1:4]
        total += wall_force
        magnitude += np.linalg.norm(wall_force, axis=1)
    return run.f - total, magnitude


def relative_residual(run: UserRun, exclude: np.ndarray | None = None) -> dict[str, float]:
    """Median, 95th percentile and maximum of ``|residual| / magnitude`` over particles in contact.

    `exclude`: ids to leave out (e.g. particles whose contacts array is incomplete).
    """
    residual, magnitude = force_balance(run)
    keep = magnitude > 0
    if exclude is not None:
        keep &= ~np.isin(run.ids, exclude)
    rel = np.linalg.norm(residual[keep], axis=1) / magnitude[keep]
    return {"n": int(keep.sum()), "median": float(np.median(rel)), "p95": float(np.percentile(rel, 95)),
            "max": float(rel.max())}


def _run(name: str, folder: Path, dumps: dict[str, str], walls: dict[str, tuple[int, str]],
         variables: tuple[str, ...] = ()) -> tuple[UserRun, dict[str, float]]:
    """Run ``user_inputs/<name>.in`` in `folder`; return the run and the input's `variables` (equal-style)."""
    folder = Path(folder).resolve()
    if any(c.isspace() for c in str(folder)):
        raise ValueError(f"LAMMPS input paths cannot hold blanks: {folder}")
    folder.mkdir(parents=True, exist_ok=True)
    from workflow.lammps.mpi import preload_mpi

    preload_mpi()
    from lammps import LMP_STYLE_ATOM, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, lammps

    start = time.perf_counter()
    lmp = lammps(cmdargs=["-log", str(folder / "log.lammps"), "-screen", "none", "-nocite",
                          "-var", "folder", str(folder)])
    try:
        lmp.file(str(INPUTS / f"{name}.in"))
        wall_time = time.perf_counter() - start
        nlocal = lmp.extract_global("nlocal")
        ids = np.array(lmp.numpy.extract_atom("id")[:nlocal], dtype=np.int64)
        order = np.argsort(ids)

        def atom(key: str) -> np.ndarray:
            return np.array(lmp.numpy.extract_atom(key)[:nlocal])[order]

        def local(compute: str, ncols: int) -> np.ndarray:
            rows = lmp.numpy.extract_compute(compute, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
            return np.zeros((0, ncols)) if rows is None else np.array(rows).reshape(-1, ncols)

        contacts = {fix: np.array(lmp.numpy.extract_fix(fix, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:nlocal])[order]
                    for fix in walls}
        boxlo, boxhi, _, _, _, periodicity, _ = lmp.extract_box()
        values = {v: float(lmp.extract_variable(v)) for v in variables}
        dimension = int(lmp.extract_setting("dimension"))
        step = int(lmp.extract_global("ntimestep"))
        pl, pf = local("pl", 2), local("pf", 6)
        run = UserRun(
            name=name, folder=folder, wall_time=wall_time,
            dumps={role: folder / file for role, file in dumps.items()},
            columns={}, timesteps={}, pair_mapping=pair_mapping(dimension),
            walls=tuple(WallFix(fix, wall, role, wall_mapping(fix, wall, dimension), contacts[fix])
                        for fix, (wall, role) in walls.items()),
            step=step, dimension=dimension,
            gravity=np.array([0.0, -values.get("g", 0.0), 0.0]) if dimension == 2
            else np.array([0.0, 0.0, -values.get("g", 0.0)]),
            box=np.array([boxlo, boxhi]).T, periodic=tuple(bool(p) for p in periodicity),
            ids=ids[order], x=atom("x"), radius=atom("radius"), f=atom("f"), mass=atom("rmass"),
            pair_ids=pl.astype(np.int64), pair_normal=pf[:, :3], pair_tangential=pf[:, 3:])
    finally:
        lmp.close()
    for role, path in run.dumps.items():
        run.timesteps[role], run.columns[role] = dump_headers(path)
    return run, values


def run_pour2d(folder: Path) -> UserRun:
    """2D pour: 300 disks (16/20/24 mm) by ``fix pour`` into a 0.4 m box, settled for 10,000 steps.

    Walls: ``xwalls`` (``wall/gran xplane 0 0.4``, wall id -1) and ``ywalls``
    (``yplane 0 NULL``, -2), both in the ``atoms`` dump. Dumps every 1000
    steps from step 0 (step 0: no atoms yet). ``facts``: ``pair_rows``,
    ``zero_force_rows`` (all six pair/local components exactly 0),
    ``touching_rows`` (centre distance < r_i + r_j), ``residual`` (see
    `relative_residual`), ``max_speed`` (m/s).
    """
    run, _ = _run("pour2d", folder, {"atoms": "pour2d.atoms.dump", "pairs": "pour2d.pairs.dump"},
                  {"xwalls": (-1, "atoms"), "ywalls": (-2, "atoms")}, ("g",))
    forces = np.hstack([run.pair_normal, run.pair_tangential])
    run.facts.update(pair_rows=len(forces), zero_force_rows=int((forces == 0).all(axis=1).sum()),
                     touching_rows=int(pair_touching(run).sum()), residual=relative_residual(run))
    return run


def run_periodic3d(folder: Path) -> UserRun:
    """3D bed periodic in x and y: 288 spheres (14-22 mm) dropped from a lattice onto a floor, 8000 steps.

    Wall: ``floor`` (``wall/gran zplane 0 NULL``, wall id -1), in the
    ``atoms`` dump. Also writes ``particles.csv`` (``id,x,y,z,radius``) and
    ``contacts.csv`` (``i,j,fx,fy,fz,cx,cy,cz``: touching pairs, force on i
    due to j, contact point on the line of centres at ``r_i - delta/2``
    from i, minimum image; floor rows with ``j = -1`` and LAMMPS' contact
    point) of the final state. ``facts``: ``periodic_pairs`` (``(K, 2)`` ids
    of touching pairs that cross a periodic boundary), ``n_periodic_pairs``,
    ``touching_rows``, ``residual``.
    """
    run, _ = _run("periodic3d", folder, {"atoms": "periodic3d.atoms.dump", "pairs": "periodic3d.pairs.dump"},
                  {"floor": (-1, "atoms")}, ("g",))
    i1, i2 = pair_rows(run)
    touching = pair_touching(run)
    direct = run.x[i1] - run.x[i2]
    crossing = touching & (np.abs(minimum_image(run, direct) - direct) > 0).any(axis=1)
    run.facts.update(periodic_pairs=run.pair_ids[crossing], n_periodic_pairs=int(crossing.sum()),
                     touching_rows=int(touching.sum()), residual=relative_residual(run))
    run.csv_files.update(particles=run.folder / "particles.csv", contacts=run.folder / "contacts.csv")
    with run.csv_files["particles"].open("w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["id", "x", "y", "z", "radius"])
        for i, p, r in zip(run.ids, run.x, run.radius):
            out.writerow([int(i), *map(repr, map(float, p)), repr(float(r))])
    branch = minimum_image(run, run.x[i2] - run.x[i1])
    distance = np.linalg.norm(branch, axis=1)
    arm = run.radius[i1] - 0.5 * (run.radius[i1] + run.radius[i2] - distance)
    point = run.x[i1] + branch * (arm / distance)[:, None]
    floor = run.walls[0].contacts
    with run.csv_files["contacts"].open("w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["i", "j", "fx", "fy", "fz", "cx", "cy", "cz"])
        for k in np.flatnonzero(touching):
            out.writerow([*map(int, run.pair_ids[k]), *map(repr, map(float, run.pair_force[k])),
                          *map(repr, map(float, point[k]))])
        for k in np.flatnonzero(floor[:, 0] != 0):
            out.writerow([int(run.ids[k]), -1, *map(repr, map(float, floor[k, 1:4])),
                          *map(repr, map(float, floor[k, 4:7]))])
    return run


def run_regionbox(folder: Path) -> UserRun:
    """2D bin of ``wall/gran/region`` walls: 221 disks (14-20 mm) settled for 8000 steps.

    Walls: ``box`` (the bin, a ``side in`` block: floor and both sides,
    wall id -1) and ``shelf`` (-2) in the ``walls1`` dump from step 0;
    ``peg`` (-3) in the ``walls2`` dump, defined after the first run of
    2000 steps, so it starts at step 2000. Dumps every 1000 steps.
    ``facts``: ``corner_ids`` (particles touching two faces of ``box``, by
    geometry), ``corner_faces`` (for each, the faces: ``"xlo" "xhi" "ylo"
    "yhi"``), ``corner_missing`` (``(K, 3)``: ``f - pairs - dumped walls - m
    g`` for them, N: the force of the face the contacts array dropped),
    ``corner_side_force`` (``(K,)`` what the side face's hooke spring alone
    gives, ``kn * overlap``, N, for comparison), ``residual`` (particles in
    contact other than the corner ones).
    """
    run, values = _run("regionbox", folder,
                       {"atoms": "regionbox.atoms.dump", "pairs": "regionbox.pairs.dump",
                        "walls1": "regionbox.walls1.dump", "walls2": "regionbox.walls2.dump"},
                       {"box": (-1, "walls1"), "shelf": (-2, "walls1"), "peg": (-3, "walls2")},
                       ("g", "kn", "cup_xhi", "cup_yhi"))
    gaps = {"xlo": run.x[:, 0], "xhi": values["cup_xhi"] - run.x[:, 0],
            "ylo": run.x[:, 1], "yhi": values["cup_yhi"] - run.x[:, 1]}
    touches = {face: gap < run.radius for face, gap in gaps.items()}
    corner = np.sum(list(touches.values()), axis=0) >= 2
    residual, _ = force_balance(run)
    side = np.where(touches["xlo"], gaps["xlo"], gaps["xhi"])
    run.facts.update(
        corner_ids=run.ids[corner],
        corner_faces=[tuple(face for face in touches if touches[face][k]) for k in np.flatnonzero(corner)],
        corner_missing=residual[corner],
        corner_side_force=values["kn"] * (run.radius - side)[corner],
        residual=relative_residual(run, exclude=run.ids[corner]))
    return run
