"""One snapshot, every reader: the same chains and the same `Snapshot` fields through every format.

A snapshot (`builders.random_packing` in 2D and 3D; two of the shared
LIGGGHTS dataset) is written as CSV, LAMMPS dumps with a column mapping,
LIGGGHTS dumps, a per-atom dump read through MDAnalysis and the run folder's
NPZ, and read back: the fields the format carries are exact (MDAnalysis:
positions and velocities to float32 precision), the chains the same. Then
the frame iterators in the sense of MDAnalysis' reader conformance: number
of frames, iteration and random access by timestep in multi-frame files.
Both suites run over the registry (`analysis.io.READERS`): a registered
reader with no route here fails them.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from analysis import InputError, Snapshot, find_force_chains
from analysis.io import READERS
from analysis.io.columns import PROJECT_WALL_FIELDS
from analysis.io.lammps import iter_lammps_frames
from analysis.io.liggghts import LiggghtsLayout, iter_liggghts_frames, liggghts_columns, read_liggghts
from analysis.projection import project_to_plane
from analysis.io.csvfile import write_csv as write_interchange
from analysis.runs.folder import read_snapshot_file, write_snapshot
from analysis.testing import random_packing
from tests.support import SHARED_DATA

AXES = ("x", "y", "z")
PAIR_KEYWORDS = ("id", "pos", "force", "contactPoint")
WALL_KEYWORDS = ("id", "pos", "force")
FLOAT32 = np.finfo(np.float32).eps
pytestmark = pytest.mark.filterwarnings(  # MDAnalysis guesses masses and has no time step in a dump
    "ignore:Guessed all Masses:UserWarning", "ignore:Reader has no dt:UserWarning")


def synthetic(d: int) -> Snapshot:
    """A packing with contact points and bottom-wall contacts, in a non-periodic box, with velocities."""
    rng = np.random.default_rng(20 + d)
    packing = random_packing(rng, *((8, 8) if d == 2 else (5, 5)), d=d, walls=True, points=True, touching=True)
    low, high = packing.positions.min(axis=0) - 3.0, packing.positions.max(axis=0) + 3.0
    return Snapshot(**{**vars(packing), "box": np.column_stack([low, high]), "periodic": np.zeros(d, bool),
                       "velocities": rng.normal(size=packing.positions.shape)}).validate()


def shared(step: int) -> Snapshot:
    return read_liggghts(SHARED_DATA / f"compress{step}.liggghts", SHARED_DATA / f"pair{step}.txt")


def crosses_a_periodic_boundary(snapshot: Snapshot) -> np.ndarray:
    """(M,) bool: pair contacts whose centres are more than half a periodic box length apart."""
    if snapshot.periodic is None or not snapshot.periodic.any():
        return np.zeros(snapshot.pairs.shape[0], bool)
    lengths = np.where(snapshot.periodic, snapshot.box[:, 1] - snapshot.box[:, 0], np.inf)
    separation = snapshot.positions[snapshot.pairs[:, 1]] - snapshot.positions[snapshot.pairs[:, 0]]
    return np.any(np.abs(separation) > lengths / 2, axis=1)


# ---------------------------------------------------------------- each format: a writer, and the route back


def as_columns(values) -> np.ndarray:
    """(n, k) float64 of an (n,) or (n, k) array."""
    array = np.asarray(values, dtype=float)
    return array[:, None] if array.ndim == 1 else array


def number_rows(*columns: np.ndarray, separator: str = " ", end: str = " \n") -> list[str]:
    """Rows of the values side by side, exact (``%.17g``); by default as LAMMPS writes them (trailing space)."""
    table = np.column_stack([as_columns(c) for c in columns])
    return [separator.join(f"{v:.17g}" for v in row) + end for row in table]


def dump_frame(kind: str, columns: list[str], rows: list[str], box: np.ndarray, periodic: np.ndarray, timestep: int) -> str:
    """One frame of a LAMMPS text dump; a 2D box gets a thin non-periodic z slab."""
    bounds = np.vstack([box, np.tile([-1.0, 1.0], (3 - box.shape[0], 1))])
    flags = " ".join("pp" if p else "ff" for p in [*periodic, *[False] * (3 - len(periodic))])
    header = f"ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF {kind}\n{len(rows)}\nITEM: BOX BOUNDS {flags}\n"
    return header + "".join(f"{lo:.17g} {hi:.17g}\n" for lo, hi in bounds) + f"ITEM: {kind} {' '.join(columns)}\n" + "".join(rows)


def in_3d(array: np.ndarray, d: int = 3) -> np.ndarray:
    """(n, d): a 2D array with a zero z column where d is 3, else as it is."""
    return np.column_stack([array, np.zeros((array.shape[0], d - array.shape[1]))])


def write_csv(snapshot: Snapshot, folder: Path) -> tuple[Path, Path]:
    particles, contacts = folder / "particles.csv", folder / "contacts.csv"
    write_interchange(snapshot, particles, contacts)
    return particles, contacts


def lammps_frames(snapshot: Snapshot, timestep: int = 0, for_mdanalysis: bool = False) -> dict[str, str]:
    """Frames of LAMMPS dumps: ``atoms`` (per-atom), ``pairs`` and ``walls`` (``dump local``).

    The pair force is written in two halves (normal + tangential, as ``compute
    pair/local fx fy p1 p2``). `for_mdanalysis`: the per-atom frame in 3D (z
    0 for a 2D snapshot) with the wall contacts in this project's ``fix
    wall/gran`` columns (``f_bottom[1..7]``), as MDAnalysis needs x, y, z.
    """
    d = 3 if for_mdanalysis else snapshot.dimension

    def frame(kind: str, columns: list[str], *values: np.ndarray) -> str:
        return dump_frame(kind, columns, number_rows(*values), snapshot.box, snapshot.periodic, timestep)

    atom_columns = ["id", "type", *AXES[:d], *(f"v{a}" for a in AXES[:d]), "radius"]
    atom_values = [snapshot.ids, np.ones(snapshot.n_particles), in_3d(snapshot.positions, d),
                   in_3d(snapshot.velocities, d), snapshot.radii]
    if for_mdanalysis:
        atom_columns += [f"f_bottom[{column}]" for column in sorted(PROJECT_WALL_FIELDS.values())]
        atom_values.append(bottom_wall_columns(snapshot))
    points = [] if snapshot.contact_points is None else [in_3d(snapshot.contact_points, d)]
    pair_columns = ["c_pa[1]", "c_pa[2]", *(f"c_pf[{k + 1}]" for k in range(2 * d))]
    pair_columns += [f"c_cp[{k + 1}]" for k in range(d) if points]
    half = in_3d(snapshot.forces, d) / 2
    wall_columns = ["c_w[1]", "c_w[2]", *(f"c_w[{k + 3}]" for k in range(2 * d))]
    return {
        "atoms": frame("ATOMS", atom_columns, *atom_values),
        "pairs": frame("ENTRIES", pair_columns, snapshot.ids[snapshot.pairs], half, half, *points),
        "walls": frame("ENTRIES", wall_columns, snapshot.ids[snapshot.wall_particles], snapshot.wall_ids,
                       in_3d(snapshot.wall_forces, d), in_3d(snapshot.wall_points, d)),
    }


def bottom_wall_columns(snapshot: Snapshot) -> np.ndarray:
    """(N, 7): columns 1..7 of a ``fix wall/gran`` contacts array of the one wall, -1, of the snapshot."""
    assert set(snapshot.wall_ids) <= {-1} and np.unique(snapshot.wall_particles).size == snapshot.wall_particles.size
    contacts = np.zeros((snapshot.n_particles, 7))
    touching = np.ones(snapshot.wall_particles.size)
    contacts[snapshot.wall_particles] = np.column_stack([touching, in_3d(snapshot.wall_forces), in_3d(snapshot.wall_points)])
    return contacts


def lammps_mappings(d: int, has_points: bool) -> tuple[str, str]:
    """Column mappings of the ``pairs`` and ``walls`` frames of `lammps_frames`."""
    pairs = ["id1=c_pa[1]", "id2=c_pa[2]", *(f"f{a}=c_pf[{k + 1}]+c_pf[{k + 1 + d}]" for k, a in enumerate(AXES[:d]))]
    pairs += [f"c{a}=c_cp[{k + 1}]" for k, a in enumerate(AXES[:d])] if has_points else []
    walls = ["id1=c_w[1]", "wall=c_w[2]", *(f"f{a}=c_w[{k + 3}]" for k, a in enumerate(AXES[:d])),
             *(f"c{a}=c_w[{k + 3 + d}]" for k, a in enumerate(AXES[:d]))]
    return ",".join(pairs), ",".join(walls)


def liggghts_frames(snapshot: Snapshot, timestep: int = 0) -> dict[str, str]:
    """Frames of LIGGGHTS dumps: per-atom (always 3D) and the ``pair/gran/local``, ``wall/gran/local`` layouts."""
    first, second = snapshot.pairs.T
    positions = in_3d(snapshot.positions)
    atoms = dump_frame("ATOMS", ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"],
                       number_rows(snapshot.ids, np.ones(snapshot.n_particles), positions, in_3d(snapshot.velocities),
                                   snapshot.radii),
                       snapshot.box, snapshot.periodic, timestep)
    has_points = snapshot.contact_points is not None
    pair_values = {"p1x": positions[first], "id1": snapshot.ids[first], "id2": snapshot.ids[second],
                   "periodic": crosses_a_periodic_boundary(snapshot), "fx": in_3d(snapshot.forces)}
    pair_values |= {"p2x": positions[second]} | ({"cx": in_3d(snapshot.contact_points)} if has_points else {})
    particles = snapshot.wall_particles
    wall_values = {"cx": in_3d(snapshot.wall_points), "px": positions[particles], "mesh": -1 - snapshot.wall_ids,
                   "tri": np.zeros(particles.size), "id1": snapshot.ids[particles], "fx": in_3d(snapshot.wall_forces)}
    frames = {"atoms": atoms}
    for kind, keywords, values, wall in (("pairs", pair_keywords(snapshot), pair_values, False),
                                         ("walls", WALL_KEYWORDS, wall_values, True)):
        columns = liggghts_columns(keywords, wall=wall)
        ordered = [values[name] for name in columns if name in values]  # a vector is named by its first column
        assert sum(as_columns(v).shape[1] for v in ordered) == len(columns)
        frames[kind] = dump_frame("ENTRIES", [f"c_{kind}[{k + 1}]" for k in range(len(columns))],
                                  number_rows(*ordered), snapshot.box, snapshot.periodic, timestep)
    return frames


def pair_keywords(snapshot: Snapshot) -> tuple[str, ...]:
    return PAIR_KEYWORDS if snapshot.contact_points is not None else PAIR_KEYWORDS[:-1]


def write_frames(folder: Path, stem: str, frames: list[dict[str, str]]) -> dict[str, Path]:
    """Files ``<stem>.<kind>.dump`` holding the frames one after the other."""
    paths = {kind: folder / f"{stem}.{kind}.dump" for kind in frames[0]}
    for kind, path in paths.items():
        path.write_text("".join(frame[kind] for frame in frames))
    return paths


def via_csv(snapshot: Snapshot, folder: Path) -> Snapshot:
    read = READERS["csv"].read
    return read(*write_csv(snapshot, folder), box=snapshot.box, periodic=snapshot.periodic)  # --box, --periodic


def via_lammps(snapshot: Snapshot, folder: Path) -> Snapshot:
    files = write_frames(folder, "lammps", [lammps_frames(snapshot)])
    pairs, walls = lammps_mappings(snapshot.dimension, snapshot.contact_points is not None)
    return READERS["lammps"].read(files["atoms"], files["pairs"], columns=pairs, walls=files["walls"],
                                  wall_columns=walls)


def via_liggghts(snapshot: Snapshot, folder: Path) -> Snapshot:
    files = write_frames(folder, "liggghts", [liggghts_frames(snapshot)])
    read = READERS["liggghts"].read(files["atoms"], files["pairs"], walls=files["walls"],
                                    keywords=pair_keywords(snapshot), wall_keywords=WALL_KEYWORDS)
    return project_to_plane(read, "xy") if snapshot.dimension == 2 else read


def via_mdanalysis(snapshot: Snapshot, folder: Path) -> Snapshot:
    pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
    files = write_frames(folder, "mdanalysis", [lammps_frames(snapshot, for_mdanalysis=True)])
    pairs, _ = lammps_mappings(3, snapshot.contact_points is not None)
    read = READERS["mdanalysis"].read(files["atoms"], files["pairs"], columns=pairs)  # walls: f_bottom columns
    return project_to_plane(read, "xy") if snapshot.dimension == 2 else read


def via_npz(snapshot: Snapshot, folder: Path) -> Snapshot:
    write_snapshot(folder / "depth-0.0300.npz", snapshot, 0.03, 1000, 0.5)
    return read_snapshot_file(folder / "depth-0.0300.npz")[1]


ROUTES = {"csv": via_csv, "lammps": via_lammps, "liggghts": via_liggghts, "mdanalysis": via_mdanalysis, "npz": via_npz}
CARRIES = {
    "csv": ("positions", "radii", "contact_points", "box", "periodic"),
    "lammps": ("positions", "radii", "velocities", "contact_points", "box", "periodic"),
    "liggghts": ("positions", "radii", "velocities", "contact_points", "box", "periodic"),
    "mdanalysis": ("radii", "contact_points", "box", "periodic"),
    "npz": ("positions", "radii", "velocities", "contact_points", "box", "periodic"),
}
"""Fields each route gives exactly, besides ids, pairs, forces and wall contacts (all routes)."""


def test_every_registered_reader_has_a_route():
    assert set(READERS) <= set(ROUTES), f"readers with no conformance route: {sorted(set(READERS) - set(ROUTES))}"
    assert set(ROUTES) - set(READERS) == {"npz"}  # the run folder's own file, read by analysis.runs.folder
    assert {name for name, reader in READERS.items() if reader.frames is not None} == set(FRAME_READERS)
    for reader in READERS.values():
        assert {"keep_zero_force", "touching_tolerance"} <= set(reader.options), reader.name
        assert reader.frames is None or "timestep" in reader.options, reader.name


def by_id(snapshot: Snapshot) -> dict[str, np.ndarray]:
    """The snapshot with particle arrays in id order and contacts by particle id: free of the particle order."""
    order = np.argsort(snapshot.ids)
    canonical = {name: getattr(snapshot, name)[order] for name in ("ids", "positions", "radii", "velocities")
                 if getattr(snapshot, name) is not None}
    walls = np.column_stack([snapshot.ids[snapshot.wall_particles], snapshot.wall_ids, snapshot.wall_forces,
                             snapshot.wall_points])
    return canonical | {"pairs": snapshot.ids[snapshot.pairs], "forces": snapshot.forces,
                        "walls": walls[np.lexsort(walls[:, :2].T[::-1])]}


def assert_conforms(read: Snapshot, reference: Snapshot, route: str) -> None:
    """`read` has the fields of `reference` that `route` carries, and the same chains."""
    ours, theirs = by_id(read), by_id(reference)
    for name in ("ids", "pairs", "forces", "walls"):
        np.testing.assert_array_equal(ours[name], theirs[name], err_msg=f"{route}: {name}")
    for name in CARRIES[route]:
        mine, expected = ours.get(name, getattr(read, name)), theirs.get(name, getattr(reference, name))
        assert (mine is None) == (expected is None), f"{route}: {name}"
        if expected is not None:
            np.testing.assert_array_equal(mine, expected, err_msg=f"{route}: {name}")
    if route == "mdanalysis":  # float32 positions and velocities, box origin restored
        for name in ("positions", "velocities"):
            scale = np.abs(theirs[name]).max() + np.abs(reference.box).max()
            np.testing.assert_allclose(ours[name], theirs[name], rtol=0, atol=4 * FLOAT32 * scale, err_msg=name)
    assert read.dimension == reference.dimension
    expected_chains = [chain.tolist() for chain in find_force_chains(reference).chains]
    assert [chain.tolist() for chain in find_force_chains(read).chains] == expected_chains, route
    assert expected_chains, "the conformance snapshot should have chains"


SOURCES = [
    pytest.param(lambda: synthetic(2), id="synthetic-2d"),
    pytest.param(lambda: synthetic(3), id="synthetic-3d"),
    *(pytest.param(lambda step=step: shared(step), id=f"liggghts-{step}", marks=pytest.mark.data) for step in (2000, 4000)),
]


@pytest.mark.parametrize("route", sorted(ROUTES))
@pytest.mark.parametrize("source", SOURCES)
def test_one_snapshot_through_every_reader(route, source, tmp_path):
    reference = source()
    assert_conforms(ROUTES[route](reference, tmp_path), reference, route)


# ---------------------------------------------------------------- frame iterators: frames, iteration, random access


TIMESTEPS = (0, 250, 500, 1000)


def moving(snapshot: Snapshot) -> list[Snapshot]:
    """`snapshot` at each of `TIMESTEPS`: moved along x by 1/8 and loaded more frame after frame."""
    frames = []
    for k in range(len(TIMESTEPS)):
        shift = np.eye(snapshot.dimension)[0] * k / 8
        moved = {name: getattr(snapshot, name) + shift for name in ("positions", "contact_points", "wall_points")}
        loaded = {name: getattr(snapshot, name) * (1 + k) for name in ("forces", "wall_forces")}
        frames.append(Snapshot(**{**vars(snapshot), **moved, **loaded}))
    return frames


@pytest.fixture(scope="module")
def multi_frame(tmp_path_factory) -> dict[str, dict[str, Path]]:
    """The 2D synthetic packing at four timesteps, as multi-frame LAMMPS, LIGGGHTS and MDAnalysis-ready dumps."""
    folder, frames = tmp_path_factory.mktemp("frames"), moving(synthetic(2))
    writers = {"lammps": lammps_frames, "liggghts": liggghts_frames, "mdanalysis": partial(lammps_frames, for_mdanalysis=True)}
    return {name: write_frames(folder, name, list(map(writer, frames, TIMESTEPS))) for name, writer in writers.items()}


def registered(name: str, *arguments, **options) -> tuple[Callable, Callable]:
    """(iterate(timesteps=...), read(timestep=...)) of the registered reader `name` over the files `arguments`."""
    reader = READERS[name]
    return partial(reader.frames, *arguments, **options), partial(reader.read, *arguments, **options)


def lammps_reader(files: dict[str, Path]) -> tuple[Callable, Callable]:
    """Over LAMMPS dumps of `lammps_frames`."""
    pairs, walls = lammps_mappings(2, True)
    return registered("lammps", files["atoms"], files["pairs"], columns=pairs, walls=files["walls"],
                      wall_columns=walls)


def liggghts_reader(files: dict[str, Path]) -> tuple[Callable, Callable]:
    """Over LIGGGHTS dumps of `liggghts_frames`."""
    return registered("liggghts", files["atoms"], files["pairs"], walls=files["walls"], keywords=PAIR_KEYWORDS,
                      wall_keywords=WALL_KEYWORDS)


def mdanalysis_reader(files: dict[str, Path]) -> tuple[Callable, Callable]:
    """Over the MDAnalysis-ready dumps (walls in the per-atom file's ``f_bottom`` columns)."""
    pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
    return registered("mdanalysis", files["atoms"], files["pairs"], columns=lammps_mappings(3, True)[0])


FRAME_READERS = {"lammps": lammps_reader, "liggghts": liggghts_reader, "mdanalysis": mdanalysis_reader}
FLOAT32_FIELDS = {"mdanalysis": ("positions", "velocities", "contact_points", "wall_points")}
"""Fields a reader gives to float32 precision only (compared to it), besides the exact ones."""


def assert_same_snapshot(a: Snapshot, b: Snapshot) -> None:
    for name, value in vars(a).items():
        if value is None:
            assert getattr(b, name) is None, name
        else:
            np.testing.assert_array_equal(value, getattr(b, name), err_msg=name)


@pytest.mark.parametrize("engine", sorted(FRAME_READERS))
def test_number_of_frames_and_iteration(engine, multi_frame):
    iterate, _ = FRAME_READERS[engine](multi_frame[engine])
    frames = list(iterate())
    assert [frame.timestep for frame in frames] == list(TIMESTEPS)  # n_frames, in file order
    expected = moving(synthetic(2))
    for frame, reference in zip(frames, expected):
        read = project_to_plane(frame.snapshot) if engine == "liggghts" else frame.snapshot
        if "positions" in FLOAT32_FIELDS.get(engine, ()):
            order = np.argsort(read.ids)
            scale = np.abs(reference.positions).max() + np.abs(reference.box).max()
            np.testing.assert_allclose(read.positions[order], reference.positions[np.argsort(reference.ids)],
                                       rtol=0, atol=8 * FLOAT32 * scale)
        else:
            np.testing.assert_array_equal(read.positions, reference.positions)
        np.testing.assert_array_equal(read.forces, reference.forces)
    for first, again in zip(frames, iterate()):  # a second iteration reads the same
        assert first.timestep == again.timestep
        assert_same_snapshot(first.snapshot, again.snapshot)
    assert [frame.timestep for frame in iterate(timesteps={1000, 250, 7})] == [250, 1000]


@pytest.mark.parametrize("engine", sorted(FRAME_READERS))
def test_random_access_by_timestep(engine, multi_frame):
    iterate, read = FRAME_READERS[engine](multi_frame[engine])
    frames = {frame.timestep: frame.snapshot for frame in iterate()}
    for timestep in (1000, 0, 500, 250, 1000):
        assert_same_snapshot(read(timestep=timestep), frames[timestep])
    assert_same_snapshot(read(timestep=None), frames[0])
    with pytest.raises(InputError, match="no frame at timestep 750"):
        read(timestep=750)


def test_mdanalysis_trajectory_has_our_frames(multi_frame):
    pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
    from analysis.io.mdanalysis import read_mdanalysis, universe_from_dump

    files = multi_frame["mdanalysis"]
    pairs, _ = lammps_mappings(3, True)
    ours = list(iter_lammps_frames(files["atoms"], files["pairs"], pairs))
    universe = universe_from_dump(files["atoms"])
    assert universe.trajectory.n_frames == len(universe.trajectory) == len(ours) == len(TIMESTEPS)
    assert [ts.data["step"] for ts in universe.trajectory] == list(TIMESTEPS)
    for index in (3, 0, 2, 1):  # random access by frame index
        theirs = read_mdanalysis(universe, files["pairs"], pairs, frame=index)
        assert universe.trajectory.ts.frame == index
        mine = ours[index].snapshot
        order = np.argsort(mine.ids)
        np.testing.assert_array_equal(theirs.ids, mine.ids[order])
        np.testing.assert_allclose(theirs.positions, mine.positions[order], rtol=0, atol=8 * FLOAT32 * np.abs(mine.box).max())
        np.testing.assert_array_equal(theirs.ids[theirs.pairs], mine.ids[mine.pairs])
        np.testing.assert_array_equal(theirs.forces, mine.forces)
        np.testing.assert_array_equal(theirs.wall_forces, mine.wall_forces)


@pytest.mark.data
def test_shared_dataset_as_one_multi_frame_run(tmp_path):
    pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
    from analysis.io.mdanalysis import read_mdanalysis, universe_from_dump

    steps = (1000, 2500, 4000)
    atoms, pairs = tmp_path / "atoms.dump", tmp_path / "pairs.dump"
    atoms.write_text("".join((SHARED_DATA / f"compress{s}.liggghts").read_text() for s in steps))
    pairs.write_text("".join((SHARED_DATA / f"pair{s}.txt").read_text() for s in steps))
    frames = list(iter_liggghts_frames(atoms, pairs))
    assert [frame.timestep for frame in frames] == list(steps)
    universe = universe_from_dump(atoms)
    assert universe.trajectory.n_frames == len(frames)
    for index in (2, 0, 1):
        alone = shared(steps[index])
        assert_same_snapshot(read_liggghts(atoms, pairs, timestep=steps[index]), alone)
        assert_same_snapshot(frames[index].snapshot, alone)
        theirs = read_mdanalysis(universe, pairs, LiggghtsLayout(), frame=index)
        np.testing.assert_array_equal(theirs.ids[theirs.pairs], alone.ids[alone.pairs])
        assert [c.tolist() for c in find_force_chains(theirs).chains] == [c.tolist() for c in find_force_chains(alone).chains]


def test_old_keyword_names_still_read(tmp_path):
    snapshot = synthetic(2)
    particles, contacts = write_csv(snapshot, tmp_path)
    with pytest.warns(DeprecationWarning, match="'particles_path' is now called 'particles'"):
        old = READERS["csv"].read(particles_path=particles, contacts_path=contacts)
    assert_same_snapshot(old, READERS["csv"].read(particles, contacts))
    files = write_frames(tmp_path, "liggghts", [liggghts_frames(snapshot)])
    with pytest.warns(DeprecationWarning, match="'pairs' is now called 'contacts'"):
        old = read_liggghts(files["atoms"], pairs=files["pairs"], keywords=pair_keywords(snapshot))
    assert_same_snapshot(old, read_liggghts(files["atoms"], files["pairs"], keywords=pair_keywords(snapshot)))
    with pytest.raises(TypeError, match="'pairs' is the old name of 'contacts'"):
        read_liggghts(files["atoms"], pairs=files["pairs"], contacts=files["pairs"])
