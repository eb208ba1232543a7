"""Contact points left empty in a CSV contacts file: per row 'not given', and every consumer agrees."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import InputError, Snapshot, find_force_chains, read_csv
from analysis.reference import reference_force_chains
from analysis.stress import particle_stress
from analysis.testing import random_packing

PARTICLES = "id,x,y,radius\n1,0,0,1\n2,0,1.98,1\n3,0,3.96,1\n4,0,5.94,1\n5,20,0,1\n6,24,0,1\n7,28,0,1\n"
WALL = "1,-1,0,15,0,-1\n"  # the bottom wall pushes disk 1 up at its lowest point


def read(tmp_path: Path, contacts: str) -> Snapshot:
    (tmp_path / "particles.csv").write_text(PARTICLES)
    (tmp_path / "contacts.csv").write_text(contacts)
    return read_csv(tmp_path / "particles.csv", tmp_path / "contacts.csv")


def test_empty_points_on_pair_rows_are_not_given(tmp_path):
    blank = read(tmp_path, "i,j,fx,fy,cx,cy\n1,2,0,-5,,\n2,3,0,-5, , \n3,4,0,-5,,\n" + WALL)
    assert blank.contact_points is None  # every pair row empty: as a file without the columns
    np.testing.assert_array_equal(blank.wall_points, [[0, -1]])
    mixed = read(tmp_path, "i,j,fx,fy,cx,cy\n1,2,0,-5,0,0.99\n2,3,0,-5,,\n3,4,0,-5,,\n" + WALL)
    assert np.isnan(mixed.contact_points[1:]).all() and mixed.contact_points[0].tolist() == [0, 0.99]
    given_as_rule = mixed.contact_points.copy()
    given_as_rule[1:] = [[0, 2.97], [0, 4.95]]  # the r_i - delta/2 points of those rows, written out
    rule = Snapshot(**{**vars(mixed), "contact_points": given_as_rule}).validate()
    np.testing.assert_allclose(particle_stress(mixed), particle_stress(rule), rtol=1e-14, atol=0)
    assert [c.tolist() for c in find_force_chains(mixed).chains] == [c.tolist() for c in find_force_chains(rule).chains]


def test_an_empty_point_on_a_wall_row_is_the_missing_point_error(tmp_path):
    with pytest.raises(InputError, match=r"contacts.csv, line 3: wall contact \(j = -1\) needs a contact point"):
        read(tmp_path, "i,j,fx,fy,cx,cy\n1,2,0,-5,,\n1,-1,0,15,,\n")


@pytest.mark.parametrize("cells, message", [
    ("abc,1", "contacts.csv, line 3: could not convert string 'abc' to float64"),
    ("0,", "contacts.csv, line 3: contact point partly empty"),
    ("nan,nan", r"contacts.csv, line 3: contact point is not finite: \[nan, nan\]"),
])
def test_a_cell_neither_empty_nor_a_number_names_the_line(tmp_path, cells, message):
    with pytest.raises(InputError, match=message):
        read(tmp_path, f"i,j,fx,fy,cx,cy\n1,2,0,-5,,\n2,3,0,-5,{cells}\n" + WALL)


packings = st.builds(
    lambda seed, nx, ny, d, walls: random_packing(np.random.default_rng(seed), nx, ny, d, walls, points=True),
    seed=st.integers(0, 2**32 - 1), nx=st.integers(1, 8), ny=st.integers(2, 8), d=st.sampled_from([2, 3]),
    walls=st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(snapshot=packings, seed=st.integers(0, 2**32 - 1))
def test_nan_rows_of_contact_points_are_the_line_of_centres_rule_everywhere(snapshot, seed):
    absent = np.random.default_rng(seed).random(snapshot.pairs.shape[0]) < 0.5
    points = snapshot.contact_points.copy()
    points[absent] = np.nan
    mixed = Snapshot(**{**vars(snapshot), "contact_points": points}).validate()
    without = Snapshot(**{**vars(snapshot), "contact_points": None}).validate()
    all_nan = Snapshot(**{**vars(snapshot), "contact_points": np.full_like(points, np.nan)}).validate()
    np.testing.assert_array_equal(particle_stress(all_nan), particle_stress(without))
    fast, reference = find_force_chains(mixed), reference_force_chains(mixed)
    scale = np.abs(reference.sigma).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(fast.sigma - reference.sigma) <= 1e-12 * scale)
    assert np.array_equal(fast.high_stress, reference.high_stress)
    assert [[int(i) for i in c] for c in fast.chains] == [[int(i) for i in c] for c in reference.chains]
    # per contact, the stress is the one of the points where given plus the rule's where not (eq. 1 is a sum)
    given_part = Snapshot(**{**vars(snapshot), "pairs": snapshot.pairs[~absent], "forces": snapshot.forces[~absent],
                             "contact_points": snapshot.contact_points[~absent]}).validate()
    rule_part = Snapshot(**{**vars(without), "pairs": snapshot.pairs[absent], "forces": snapshot.forces[absent],
                            "wall_particles": None}).validate()
    np.testing.assert_allclose(particle_stress(mixed), particle_stress(given_part) + particle_stress(rule_part),
                               rtol=0, atol=1e-12 * np.abs(particle_stress(mixed)).max(initial=1.0))
