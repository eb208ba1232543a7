"""The force-balance check (`analysis.balance.force_balance`) on built snapshots with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import Snapshot, force_balance
from analysis.io.csvfile import read_csv, write_csv
from analysis.errors import InputError

G = np.array([0.0, -9.81])


def column(total_forces=None, masses=(2.0, 1.0, 1.0), wall=(0.0, 39.24)) -> Snapshot:
    """Three stacked disks on a floor at rest: each carries the weight of those above (pairs), the floor all of it."""
    masses = np.asarray(masses)
    pairs = np.array([[0, 1], [1, 2]])  # force on the lower disk due to the upper one: the weight above it
    forces = np.array([[0.0, -(masses[1] + masses[2]) * 9.81], [0.0, masses[2] * 9.81]])  # on 2 due to 3: up
    forces[1] = [0.0, masses[2] * 9.81]
    weights = masses[:, None] * G
    contact = np.zeros((3, 2))
    np.add.at(contact, pairs[:, 0], forces)
    np.add.at(contact, pairs[:, 1], -forces)
    contact[0] += wall
    total = contact + weights if total_forces is None else total_forces
    return Snapshot(ids=[1, 2, 3], positions=[[0.0, 1.0], [0.0, 3.0], [0.0, 5.0]], radii=[1.0] * 3, pairs=pairs,
                    forces=forces, wall_particles=[0], wall_ids=[-1], wall_forces=[wall], wall_points=[[0.0, 0.0]],
                    total_forces=total, masses=masses).validate()


def test_a_complete_static_column_balances():
    balance = force_balance(column())
    assert balance.checked and balance.n_checked == 3 and balance.n_flagged == 0
    assert balance.largest < 1e-15 and balance.gravity_source == "fitted"
    np.testing.assert_allclose(balance.gravity, G, atol=1e-12)
    assert "none above 0.01" in balance.summary()


def test_a_missing_wall_contact_is_named():
    complete = column()
    lost = Snapshot(**{**vars(complete), "wall_particles": np.zeros(0, int), "wall_ids": np.zeros(0, int),
                       "wall_forces": np.zeros((0, 2)), "wall_points": np.zeros((0, 2)), "provenance": None}).validate()
    balance = force_balance(lost, gravity=G)
    assert balance.n_flagged == 1 and balance.flagged_ids.tolist() == [1]
    assert "a force is missing from the files" in balance.summary()
    assert balance.to_json()["flagged_ids"] == [1] and balance.to_json()["gravity_source"] == "given"


def test_many_flagged_particles_point_at_the_dumped_state():
    beds = [column() for _ in range(12)]  # twelve columns side by side, every total force 50% off
    shift = lambda k: np.array([3.0 * k, 0.0])  # noqa: E731
    moving = Snapshot(
        ids=np.arange(36) + 1, positions=np.vstack([b.positions + shift(k) for k, b in enumerate(beds)]),
        radii=np.ones(36), pairs=np.vstack([b.pairs + 3 * k for k, b in enumerate(beds)]),
        forces=np.vstack([b.forces for b in beds]), wall_particles=np.arange(12) * 3, wall_ids=-np.ones(12, int),
        wall_forces=np.vstack([b.wall_forces for b in beds]),
        wall_points=np.vstack([b.wall_points + shift(k) for k, b in enumerate(beds)]),
        total_forces=1.5 * np.vstack([b.total_forces for b in beds]), masses=np.concatenate([b.masses for b in beds]),
    ).validate()
    summary = force_balance(moving, gravity=G).summary()
    assert "dump after a 'run 0'" in summary and "a force is missing" not in summary


def test_without_total_forces_the_check_says_it_cannot_run():
    complete = column()
    bare = Snapshot(**{**vars(complete), "total_forces": None, "provenance": None}).validate()
    balance = force_balance(bare)
    assert not balance.checked and "no total force per particle" in balance.summary()
    with pytest.raises(ValueError, match="gravity needs the particles' masses"):
        force_balance(Snapshot(**{**vars(complete), "masses": None, "provenance": None}).validate(), gravity=G)


def test_the_csv_interchange_carries_total_forces_and_masses(tmp_path):
    complete = column()
    write_csv(complete, tmp_path / "p.csv", tmp_path / "c.csv")
    read = read_csv(tmp_path / "p.csv", tmp_path / "c.csv")
    np.testing.assert_array_equal(read.total_forces, complete.total_forces)
    np.testing.assert_array_equal(read.masses, complete.masses)
    assert force_balance(read).n_flagged == 0


def test_a_cohesive_contact_beyond_touching_needs_the_tolerance(tmp_path):
    (tmp_path / "p.csv").write_text("id,x,y,radius\n1,0.0,0.0,1.0\n2,2.06,0.0,1.0\n")
    (tmp_path / "c.csv").write_text("i,j,fx,fy\n1,2,0.5,0.0\n")  # an attractive JKR neck, 3% beyond touching
    with pytest.raises(InputError, match=r"c.csv, line 2: particles 1 and 2 do not touch: .* --touching-tolerance"):
        read_csv(tmp_path / "p.csv", tmp_path / "c.csv")
    assert read_csv(tmp_path / "p.csv", tmp_path / "c.csv", touching_tolerance=0.05).pairs.shape == (1, 2)
