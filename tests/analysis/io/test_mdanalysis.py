"""The MDAnalysis adapter: same snapshot as our own reader, box origin restored, float32 precision."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis import InputError
from analysis.io.liggghts import LiggghtsLayout, read_liggghts

mda = pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
from analysis.io.mdanalysis import read_mdanalysis, universe_from_dump  # noqa: E402

from tests.support import SHARED_DATA
pytestmark = [
    pytest.mark.data,
    pytest.mark.filterwarnings("ignore::UserWarning"),  # MDAnalysis guesses masses and warns about dt
]


def shuffled_dump(source: Path, target: Path, seed: int = 0) -> Path:
    """The dump with its atom rows in random order (as LAMMPS writes them without dump_modify sort)."""
    lines = source.read_text().splitlines(keepends=True)
    rows = lines[9:]
    np.random.default_rng(seed).shuffle(rows)
    target.write_text("".join(lines[:9] + rows))
    return target


def test_same_snapshot_as_our_reader_with_the_box_origin_restored(tmp_path):
    atoms = shuffled_dump(SHARED_DATA / "compress4000.liggghts", tmp_path / "compress4000.liggghts")
    ours = read_liggghts(atoms, SHARED_DATA / "pair4000.txt")
    theirs = read_mdanalysis(atoms, SHARED_DATA / "pair4000.txt", LiggghtsLayout())
    assert theirs.box[0, 0] == 0.022  # the origin MDAnalysis drops
    np.testing.assert_array_equal(theirs.box, ours.box)
    np.testing.assert_array_equal(theirs.periodic, ours.periodic)
    order = np.argsort(ours.ids)
    np.testing.assert_array_equal(theirs.ids, ours.ids[order])
    np.testing.assert_allclose(theirs.positions, ours.positions[order], rtol=0, atol=1e-8)  # float32
    np.testing.assert_array_equal(theirs.radii, ours.radii[order])
    np.testing.assert_array_equal(np.sort(theirs.ids[theirs.pairs], axis=0), np.sort(ours.ids[ours.pairs], axis=0))
    np.testing.assert_array_equal(theirs.forces[np.lexsort(theirs.ids[theirs.pairs].T)], ours.forces[np.lexsort(ours.ids[ours.pairs].T)])


def test_universe_frame_selects_the_contacts_of_its_timestep(tmp_path):
    atoms = tmp_path / "run.dump"
    atoms.write_text((SHARED_DATA / "compress3500.liggghts").read_text() + (SHARED_DATA / "compress4000.liggghts").read_text())
    pairs = tmp_path / "pairs.dump"
    pairs.write_text((SHARED_DATA / "pair3500.txt").read_text() + (SHARED_DATA / "pair4000.txt").read_text())
    universe = universe_from_dump(atoms)
    first = read_mdanalysis(universe, pairs, LiggghtsLayout())
    last = read_mdanalysis(universe, pairs, LiggghtsLayout(), frame=1)
    assert (first.pairs.shape[0], last.pairs.shape[0]) == (446, 555)
    assert last.box[0, 0] == 0.022 and first.box[0, 0] != 0.022


def test_universe_without_radius_is_a_clear_error():
    universe = mda.Universe(str(SHARED_DATA / "compress4000.liggghts"), format="LAMMPSDUMP")
    with pytest.raises(InputError, match=r"additional_columns=\['radius'\]"):
        read_mdanalysis(universe)
