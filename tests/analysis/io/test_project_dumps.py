"""This project's own LAMMPS dumps read back without a column mapping: a real tiny run, and hand-made dumps."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis import InputError, find_force_chains
from analysis.io.columns import PROJECT_CONTACT_HEADER, PROJECT_WALL_FIELDS
from analysis.runs.folder import WALL_IDS
from analysis.io.text.dump import first_frame
from analysis.io.lammps import read_lammps
from analysis.runs.folder import read_run_scene, read_snapshot_file
from tests.support import INPUTS, ROOT
EXPLICIT_COLUMNS = (
    "id1=c_pair_atoms[1],id2=c_pair_atoms[2],fx=c_pair_force[1]+c_pair_force[3],fy=c_pair_force[2]+c_pair_force[4]"
)


def forcechains(*args: str | Path, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A run folder of the tiny scene (``forcechains simulate``, about 15 s)."""
    folder = tmp_path_factory.mktemp("project-dumps") / "run"
    done = forcechains("simulate", INPUTS / "punch-tiny.toml", "--out", folder)
    assert done.returncode == 0, done.stderr[-3000:]
    return folder


def stems(run: Path) -> list[Path]:
    return [npz.with_suffix("") for npz in sorted((run / "snapshots").glob("depth-*.npz"))]


def wall_rows(snapshot) -> np.ndarray:
    """The wall contacts as rows (particle id, wall id, fx, fy, cx, cy), sorted."""
    rows = np.column_stack([snapshot.ids[snapshot.wall_particles], snapshot.wall_ids, snapshot.wall_forces,
                            snapshot.wall_points])
    return rows[np.lexsort(rows.T[::-1])]


@pytest.mark.engine("lammps")
def test_project_dumps_give_the_run_folder_snapshot(tiny_run):
    friction = read_run_scene(tiny_run)["contact"]["friction"]
    for stem in stems(tiny_run):
        _, stored = read_snapshot_file(Path(f"{stem}.npz"))
        read = read_lammps(f"{stem}.atoms.dump", f"{stem}.contacts.dump")
        for name in ("ids", "positions", "radii", "velocities", "box", "periodic", "pairs"):
            np.testing.assert_array_equal(getattr(read, name), getattr(stored, name), err_msg=f"{stem.name} {name}")
        np.testing.assert_array_equal(wall_rows(read), wall_rows(stored), err_msg=stem.name)
        assert set(read.wall_ids) <= set(WALL_IDS.values()) and {-1, -2} <= set(read.wall_ids)
        # The NPZ forces and the dump come from two calls of compute pair/local in one probe, and each call
        # rescales the tangential history of a sliding contact (LAMMPS' granular single()): only contacts at
        # the Coulomb limit |ft| = mu |fn| may differ, in the last bits. Every other force is exact (%.17g).
        _, columns = first_frame(f"{stem}.contacts.dump")
        normal = np.hypot(columns["c_pair_force[1]"], columns["c_pair_force[2]"])
        tangential = np.hypot(columns["c_pair_force[3]"], columns["c_pair_force[4]"])
        sliding = np.isclose(tangential, friction * normal, rtol=1e-9, atol=0)
        np.testing.assert_array_equal(read.forces[~sliding], stored.forces[~sliding], err_msg=stem.name)
        scale = np.abs(stored.forces[sliding]).max(initial=0.0)
        np.testing.assert_allclose(read.forces[sliding], stored.forces[sliding], rtol=0, atol=1e-14 * scale)
        assert np.mean(sliding) < 0.6


@pytest.mark.engine("lammps")
def test_cli_reads_the_project_dumps_without_columns_or_walls(tiny_run, tmp_path):
    stem = stems(tiny_run)[3]
    files = ("--format", "lammps", "--particles", f"{stem}.atoms.dump", "--contacts", f"{stem}.contacts.dump")
    automatic, explicit = tmp_path / "automatic.json", tmp_path / "explicit.json"
    done = forcechains("analyze", *files, "--json", automatic)
    assert done.returncode == 0, done.stderr
    mapping = "id1=id,touching=f_{0}[1],fx=f_{0}[2],fy=f_{0}[3],cx=f_{0}[5],cy=f_{0}[6],wall=-1"
    done = forcechains("analyze", *files, "--columns", EXPLICIT_COLUMNS, "--walls", f"{stem}.atoms.dump",
                       "--wall-columns", mapping.format("bottom"), "--json", explicit)
    assert done.returncode == 0, done.stderr
    result, bottom_only = json.loads(automatic.read_text()), json.loads(explicit.read_text())
    snapshot = read_lammps(f"{stem}.atoms.dump", f"{stem}.contacts.dump")
    assert result["stats"] == json.loads(json.dumps(find_force_chains(snapshot).stats))
    assert result["stats"]["n_wall_contacts"] == snapshot.wall_ids.size > bottom_only["stats"]["n_wall_contacts"] > 0
    assert result["stats"]["n_contacts"] == bottom_only["stats"]["n_contacts"] == snapshot.pairs.shape[0]


def test_the_layout_constants_are_what_the_workflow_writes():
    from workflow.lammps import commands
    from workflow.scene_file import read_scene

    atoms, contacts = commands.dumps(read_scene(INPUTS / "punch-tiny.toml"), "stem")
    assert tuple(contacts.split(" modify ")[0].split()[4:]) == PROJECT_CONTACT_HEADER
    written = atoms.split(" modify ")[0].split()[4:]
    for wall in WALL_IDS:
        in_2d = [f"f_{wall}[{column}]" for name, column in PROJECT_WALL_FIELDS.items() if name not in ("fz", "cz")]
        assert [name for name in written if name.startswith(f"f_{wall}[")] == in_2d


# ---------------------------------------------------------------- hand-made dumps of the project's layout


def write_dump(path: Path, kind: str, columns: list[str], rows, timestep: int = 7) -> Path:
    """A one-frame dump with a fixed box (non-periodic x y, periodic z), values written exactly."""
    header = f"ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF {kind}\n{len(rows)}\nITEM: BOX BOUNDS ff ff pp\n"
    header += "0 10\n0 10\n-1 1\n" + f"ITEM: {kind} {' '.join(columns)}\n"
    path.write_text(header + "".join(" ".join(f"{v:.17g}" for v in row) + "\n" for row in rows))
    return path


def wall_columns(walls, dimension: int) -> list[str]:
    return [f"f_{wall}[{column}]" for wall in walls for name, column in PROJECT_WALL_FIELDS.items()
            if dimension == 3 or name not in ("fz", "cz")]


@pytest.fixture
def column_of_three(tmp_path):
    """Three disks stacked on the bottom wall under the punch, three unloaded ones; the project's dumps of them (2D)."""
    # id x y radius | bottom: touching fx fy cx cy | punch: touching fx fy cx cy
    atoms = write_dump(tmp_path / "x.atoms.dump", "ATOMS", ["id", "x", "y", "radius", *wall_columns(("bottom", "punch"), 2)], [
        (1, 5, 1, 1, 1, 0, 3, 5, 0, 0, 0, 0, 0, 0),
        (2, 5, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
        (3, 5, 5, 1, 0, 0, 0, 0, 0, 1, 0, -3, 5, 6),
        *((k, x, 8, 1, *[0] * 10) for k, x in ((4, 1), (5, 8), (6, 3))),
    ])
    contacts = write_dump(tmp_path / "x.contacts.dump", "ENTRIES", list(PROJECT_CONTACT_HEADER), [
        (1, 2, 0, -2.5, 0, -0.5),  # normal and tangential part: the force on 1 is (0, -3)
        (2, 3, 0, -2, 0, -1),
    ])
    return atoms, contacts


def test_hand_made_project_dumps(column_of_three):
    atoms, contacts = column_of_three
    snapshot = read_lammps(atoms, contacts)
    np.testing.assert_array_equal(snapshot.ids[snapshot.pairs], [[1, 2], [2, 3]])
    np.testing.assert_array_equal(snapshot.forces, [[0, -3], [0, -3]])
    np.testing.assert_array_equal(snapshot.ids[snapshot.wall_particles], [1, 3])
    np.testing.assert_array_equal(snapshot.wall_ids, [-1, -3])
    np.testing.assert_array_equal(snapshot.wall_forces, [[0, 3], [0, -3]])
    np.testing.assert_array_equal(snapshot.wall_points, [[5, 0], [5, 6]])
    assert [chain.tolist() for chain in find_force_chains(snapshot).chains] in ([[1, 2, 3]], [[3, 2, 1]])


def test_a_wall_file_or_wall_mapping_turns_the_project_walls_off(column_of_three, tmp_path):
    atoms, contacts = column_of_three
    mapping = "id1=id,touching=f_punch[1],fx=f_punch[2],fy=f_punch[3],cx=f_punch[5],cy=f_punch[6],wall=-7"
    assert read_lammps(atoms, contacts, walls=atoms, wall_columns=mapping).wall_ids.tolist() == [-7]
    # a mapping without a file reads the per-atom file (fix wall/gran ... contacts columns dumped with the atoms)
    assert read_lammps(atoms, contacts, wall_columns=mapping).wall_ids.tolist() == [-7]


def test_other_contact_headers_still_need_a_mapping(column_of_three, tmp_path):
    atoms, _ = column_of_three
    shuffled = list(PROJECT_CONTACT_HEADER)
    shuffled[2:4] = shuffled[3:1:-1]
    contacts = write_dump(tmp_path / "other.dump", "ENTRIES", shuffled, [(1, 2, 0, -2.5, 0, -0.5)])
    with pytest.raises(InputError, match=r"the column mapping gives no id1, id2, fx, fy \(ITEM: ENTRIES has: c_pair_atoms"):
        read_lammps(atoms, contacts)


def test_3d_project_walls_need_their_z_columns(tmp_path):
    rows = [(1, 5, 1, 0, 1, 1, 0, 3, 0.5, 5, 0, 0)]
    full = write_dump(tmp_path / "full.dump", "ATOMS", ["id", "x", "y", "z", "radius", *wall_columns(("bottom",), 3)], rows)
    snapshot = read_lammps(full, plane=None)  # one particle: its z is trivially the same for all, so keep 3D
    np.testing.assert_array_equal(snapshot.wall_forces, [[0, 3, 0.5]])
    np.testing.assert_array_equal(snapshot.wall_points, [[5, 0, 0]])
    planar = [name for name in wall_columns(("bottom",), 3) if name not in ("f_bottom[4]", "f_bottom[7]")]
    only_2d = write_dump(tmp_path / "2d.dump", "ATOMS", ["id", "x", "y", "z", "radius", *planar], [(1, 5, 1, 0, 1, 1, 0, 3, 5, 0)])
    assert read_lammps(only_2d, plane=None).wall_ids.size == 0
    in_plane = read_lammps(only_2d)  # a flat z: a 2D run, whose walls need no z columns
    assert in_plane.dimension == 2 and in_plane.provenance.plane == "xy"
    np.testing.assert_array_equal(in_plane.wall_forces, [[0, 3]])


@pytest.mark.engine("lammps")
def test_force_balance_of_our_own_runs_is_round_off(tiny_run):
    """The dumps of a run of ours hold every force its particles feel: residuals of 1e-16 (measured: median 4e-17,
    largest 2.4e-15 of the summed contact force), gravity fitted to the scene's."""
    from analysis.balance import force_balance

    gravity = read_run_scene(tiny_run)["gravity"]["g"]
    for stem in stems(tiny_run):
        balance = force_balance(read_lammps(f"{stem}.atoms.dump", f"{stem}.contacts.dump"))
        assert balance.checked and balance.n_flagged == 0, stem.name
        np.testing.assert_allclose(balance.gravity, [0.0, -gravity], rtol=0, atol=1e-9)
        assert balance.median < 1e-15 and balance.largest < 1e-13, (stem.name, balance.median, balance.largest)
