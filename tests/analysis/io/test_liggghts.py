"""LIGGGHTS readers on the real dataset ``shared/datasets/liggghts-compression-2d`` and on small hand-made dumps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis import InputError, find_force_chains
from analysis.io.liggghts import LIGGGHTS_DEFAULT, iter_liggghts_frames, liggghts_columns, read_liggghts

from tests.support import SHARED_DATA
STEPS = range(0, 4001, 500)
CONTACTS = {0: 0, 500: 56, 1000: 109, 1500: 166, 2000: 236, 2500: 295, 3000: 366, 3500: 446, 4000: 555}
PERIODIC_4000 = {(247, 155), (47, 36), (354, 121), (262, 163), (189, 183), (364, 92), (192, 139)}



def read_step(step: int, **kwargs):
    return read_liggghts(SHARED_DATA / f"compress{step}.liggghts", SHARED_DATA / f"pair{step}.txt", **kwargs)


@pytest.mark.data
@pytest.mark.parametrize("step", STEPS)
def test_dataset_contact_counts(step):
    snapshot = read_step(step)
    assert snapshot.n_particles == 415 and snapshot.dimension == 3
    assert snapshot.pairs.shape[0] == CONTACTS[step]
    np.testing.assert_array_equal(snapshot.periodic, [True, True, True])
    np.testing.assert_allclose(snapshot.radii, 0.0025)


@pytest.mark.data
def test_dataset_periodic_contacts_at_step_4000_use_the_minimum_image():
    snapshot = read_step(4000)
    np.testing.assert_allclose(snapshot.box, [[0.022, 0.124059], [0.022, 0.124059], [0.0, 0.0055]])
    lengths = snapshot.box[:, 1] - snapshot.box[:, 0]
    raw = snapshot.positions[snapshot.pairs[:, 1]] - snapshot.positions[snapshot.pairs[:, 0]]
    crossing = np.any(np.abs(raw) > lengths / 2, axis=1)
    assert {tuple(pair) for pair in snapshot.ids[snapshot.pairs[crossing]]} == PERIODIC_4000
    image = raw - lengths * np.rint(raw / lengths)
    overlap = np.loadtxt(SHARED_DATA / "pair4000.txt", skiprows=9)[:, 12]
    # every contact, across the boundary or not, is a touching pair in the minimum image
    np.testing.assert_allclose(np.linalg.norm(image, axis=1), 0.005 - overlap, atol=1e-5)
    assert np.linalg.norm(raw[crossing], axis=1).min() > 0.09


@pytest.mark.data
def test_dataset_snapshot_0_without_contacts_gives_no_chains():
    result = find_force_chains(read_step(0))
    assert result.stats["n_contacts"] == 0 and result.stats["n_chains"] == 0
    assert result.chains == []


@pytest.mark.data
def test_dataset_later_snapshots_have_chains():
    result = find_force_chains(read_step(4000))
    assert result.stats["n_chains"] > 10
    assert all(len(chain) >= 3 for chain in result.chains)


@pytest.mark.data
def test_keyword_order_does_not_matter():
    default = read_step(4000)
    shuffled = read_step(4000, keywords=("force", "delta", "pos", "id"))
    np.testing.assert_array_equal(shuffled.pairs, default.pairs)
    np.testing.assert_array_equal(shuffled.forces, default.forces)


@pytest.mark.data
def test_wrong_keywords_are_a_clear_error():
    with pytest.raises(InputError, match=r"pair4000.txt: ITEM: ENTRIES has 13 columns, but pair/gran/local id force writes 6"):
        read_step(4000, keywords=("id", "force"))


@pytest.mark.data
def test_periodic_flag_that_contradicts_the_geometry(tmp_path):
    lines = (SHARED_DATA / "pair4000.txt").read_text().splitlines(keepends=True)
    fields = lines[9].split()
    assert fields[8] == "0"
    fields[8] = "1"
    lines[9] = " ".join(fields) + " \n"
    pairs = tmp_path / "pair4000.txt"
    pairs.write_text("".join(lines))
    with pytest.raises(InputError, match=rf"^{pairs}, line 10: periodic flag 1, but particles 26 and 165 .* do not cross a periodic boundary"):
        read_liggghts(SHARED_DATA / "compress4000.liggghts", pairs)


@pytest.mark.data
def test_frames_of_a_concatenated_run(tmp_path):
    atoms, pairs = tmp_path / "atoms.dump", tmp_path / "pairs.dump"
    atoms.write_text("".join((SHARED_DATA / f"compress{s}.liggghts").read_text() for s in STEPS))
    pairs.write_text("".join((SHARED_DATA / f"pair{s}.txt").read_text() for s in STEPS))
    counts = {frame.timestep: frame.snapshot.pairs.shape[0] for frame in iter_liggghts_frames(atoms, pairs)}
    assert counts == CONTACTS
    assert read_liggghts(atoms, pairs, timestep=2500).pairs.shape[0] == 295


@pytest.mark.data
def test_frames_are_read_lazily_up_to_a_truncated_last_frame(tmp_path):
    atoms, pairs = tmp_path / "atoms.dump", tmp_path / "pairs.dump"
    atoms.write_text("".join((SHARED_DATA / f"compress{s}.liggghts").read_text() for s in STEPS)[:-2000])
    pairs.write_text("".join((SHARED_DATA / f"pair{s}.txt").read_text() for s in STEPS))
    frames = iter_liggghts_frames(atoms, pairs)
    assert [next(frames).timestep for _ in range(8)] == list(STEPS)[:8]
    with pytest.raises(InputError, match=rf"^{atoms}, line \d+: (NUMBER OF ATOMS says 415 but \d+ rows follow|\d+ values but)"):
        next(frames)


def test_columns_follow_the_liggghts_order_and_sizes():
    assert liggghts_columns() == (
        "p1x", "p1y", "p1z", "p2x", "p2y", "p2z", "id1", "id2", "periodic", "fx", "fy", "fz", "overlap",
    )
    everything = liggghts_columns(
        ("contactPoint", "delta", "contactArea", "history", "torque_tangential", "torque_normal", "torque",
         "force_tangential", "force_normal", "force", "id", "vel", "pos"),
        history=3,
    )
    assert len(everything) == 6 + 6 + 3 + 3 * 6 + 3 + 1 + 1 + 3
    assert everything[:6] == ("p1x", "p1y", "p1z", "p2x", "p2y", "p2z") and everything[12:15] == ("id1", "id2", "periodic")
    assert everything[-8:] == ("h1", "h2", "h3", "area", "overlap", "cx", "cy", "cz")
    assert liggghts_columns((), history=3) == liggghts_columns(LIGGGHTS_DEFAULT, history=3)
    assert liggghts_columns(("id", "pos", "force"), wall=True)[:9] == ("cx", "cy", "cz", "px", "py", "pz", "mesh", "tri", "id1")
    with pytest.raises(InputError, match="unknown LIGGGHTS keyword"):
        liggghts_columns(("position",))
    with pytest.raises(InputError, match="history"):
        liggghts_columns(("id", "force", "history"))


# ---------------------------------------------------------------- hand-made dumps: walls, split forces


def _dump(path: Path, kind: str, rows, names: int) -> Path:
    header = f"ITEM: TIMESTEP\n10\nITEM: NUMBER OF {kind}\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
    columns = " ".join(f"c_1[{k + 1}]" for k in range(names)) if kind == "ENTRIES" else "id type x y z radius"
    path.write_text(header + f"ITEM: {kind} {columns} \n" + "".join(" ".join(f"{v:.17g}" for v in row) + " \n" for row in rows))
    return path


@pytest.fixture
def column(tmp_path):
    """Three spheres in a vertical column (floor mesh 0, lid mesh 1), and three unloaded spectators."""
    rows = [(k + 1, 1, 0.5, 0.5, 0.1 + 0.2 * k, 0.1) for k in range(3)] + [(k + 4, 1, 0.9, 0.5, 0.1 + 0.3 * k, 0.1) for k in range(3)]
    atoms = _dump(tmp_path / "atoms.dump", "ATOMS", rows, 6)
    return tmp_path, atoms


def test_wall_contacts_and_split_force(column):
    folder, atoms = column
    # id force_normal force_tangential: id1 id2 periodic fnx fny fnz ftx fty ftz
    pairs = _dump(folder / "pairs.dump", "ENTRIES", [(1, 2, 0, 0, 0, -2.0, 0.1, 0, 0), (2, 3, 0, 0, 0, -2.0, -0.1, 0, 0)], 9)
    # wall keywords pos id force: cx cy cz px py pz mesh tri id1 fx fy fz
    walls = _dump(folder / "walls.dump", "ENTRIES", [(0.5, 0.5, 0.0, 0.5, 0.5, 0.1, 0, 7, 1, 0, 0, 2.0),
                                                      (0.5, 0.5, 0.6, 0.5, 0.5, 0.5, 1, 3, 3, 0, 0, -2.0)], 12)
    snapshot = read_liggghts(atoms, pairs, walls, keywords=("force_tangential", "id", "force_normal"), wall_keywords=("pos", "id", "force"))
    np.testing.assert_array_equal(snapshot.forces, [[0.1, 0, -2.0], [-0.1, 0, -2.0]])
    np.testing.assert_array_equal(snapshot.ids[snapshot.wall_particles], [1, 3])
    np.testing.assert_array_equal(snapshot.wall_ids, [-1, -2])
    renumbered = read_liggghts(atoms, pairs, walls, keywords=("force_tangential", "id", "force_normal"),
                               wall_keywords=("pos", "id", "force"), first_wall_id=-3)
    np.testing.assert_array_equal(renumbered.wall_ids, [-3, -4])
    np.testing.assert_array_equal(snapshot.wall_points, [[0.5, 0.5, 0.0], [0.5, 0.5, 0.6]])
    np.testing.assert_array_equal(snapshot.periodic, [False, False, False])
    result = find_force_chains(snapshot)
    assert [chain.tolist() for chain in result.chains] in ([[1, 2, 3]], [[3, 2, 1]])


def test_wall_dump_without_contact_point_is_refused(column):
    folder, atoms = column
    walls = _dump(folder / "walls.dump", "ENTRIES", [(0, 7, 1, 0, 0, 2.0)], 6)
    with pytest.raises(InputError, match="wall/gran/local needs the keywords id pos and force"):
        read_liggghts(atoms, None, walls, wall_keywords=("id", "force"))


def test_periodic_flag_without_a_periodic_box(column):
    folder, atoms = column
    pairs = _dump(folder / "pairs.dump", "ENTRIES", [(1, 2, 1, 0, 0, -2.0)], 6)
    with pytest.raises(InputError, match=r"pairs.dump, line 10: periodic flag 1, but particles 1 and 2 .* do not cross"):
        read_liggghts(atoms, pairs, keywords=("id", "force"))
