"""`project_to_plane`: quasi-2D data as disks."""

from __future__ import annotations


import numpy as np
import pytest

from analysis import InputError, Snapshot, find_force_chains
from analysis.projection import project_to_plane
from analysis.stress import particle_stress

from tests.support import SHARED_DATA


def slab(seed: int = 0) -> Snapshot:
    """A small 3D snapshot with contact points, wall contacts, velocities and a periodic box."""
    rng = np.random.default_rng(seed)
    positions = np.column_stack([np.arange(6) * 1.9e-3, rng.uniform(0, 1e-4, 6), 1e-3 + rng.uniform(-5e-5, 5e-5, 6)])
    pairs = np.array([[k, k + 1] for k in range(5)])
    branch = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    return Snapshot(
        ids=np.arange(10, 16),
        positions=positions,
        radii=np.full(6, 1e-3),
        pairs=pairs,
        forces=-branch / np.linalg.norm(branch, axis=1)[:, None] + rng.normal(scale=0.05, size=(5, 3)),
        contact_points=0.5 * (positions[pairs[:, 0]] + positions[pairs[:, 1]]),
        wall_particles=[0],
        wall_ids=[-1],
        wall_forces=[[1.0, 0.1, 0.01]],
        wall_points=[positions[0] - [1e-3, 0, 0]],
        box=[[-1e-3, 0.0114], [-1e-3, 1e-3], [0.0, 2e-3]],
        periodic=[False, True, True],
        velocities=rng.normal(size=(6, 3)),
    ).validate()


def test_drops_the_third_axis_everywhere():
    snapshot = slab()
    flat = project_to_plane(snapshot, "xy")
    assert flat.dimension == 2
    for name in ("positions", "forces", "contact_points", "wall_forces", "wall_points", "velocities"):
        np.testing.assert_array_equal(getattr(flat, name), getattr(snapshot, name)[:, :2])
    np.testing.assert_array_equal(flat.box, snapshot.box[:2])
    np.testing.assert_array_equal(flat.periodic, [False, True])
    np.testing.assert_array_equal(flat.pairs, snapshot.pairs)
    np.testing.assert_array_equal(flat.ids, snapshot.ids)
    flat.validate()
    xz = project_to_plane(snapshot, "xz")
    np.testing.assert_array_equal(xz.positions, snapshot.positions[:, [0, 2]])
    np.testing.assert_array_equal(xz.periodic, [False, True])


def test_in_plane_stress_is_the_in_plane_block_of_the_3d_stress():
    snapshot = slab()
    volumes = np.full(snapshot.n_particles, 2.0)
    flat = particle_stress(project_to_plane(snapshot), volumes)
    full = particle_stress(snapshot, volumes)
    np.testing.assert_allclose(flat, full[:, :2, :2], rtol=1e-12, atol=1e-12 * np.abs(full).max())


def test_projection_does_not_alias_the_input():
    snapshot = slab()
    flat = project_to_plane(snapshot)
    flat.ids[0] = 99
    flat.radii[0] = 5.0
    assert snapshot.ids[0] == 10 and snapshot.radii[0] == 1e-3


def test_refuses_2d_data_and_unknown_planes():
    flat = project_to_plane(slab())
    assert project_to_plane(flat) is flat  # already in the xy plane
    with pytest.raises(InputError, match="projection onto xz needs 3D data"):
        project_to_plane(flat, "xz")
    with pytest.raises(InputError, match="unknown plane 'xw'"):
        project_to_plane(slab(), "xw")


@pytest.mark.data
def test_quasi_2d_dataset_projected_and_in_3d():
    from analysis.io.liggghts import read_liggghts

    snapshot = read_liggghts(SHARED_DATA / "compress4000.liggghts", SHARED_DATA / "pair4000.txt")
    flat = project_to_plane(snapshot, "xy")
    in_2d, in_3d = find_force_chains(flat), find_force_chains(snapshot)
    assert in_2d.stats["n_chains"] > 10 and in_3d.stats["n_chains"] > 10
    # the slab is one layer: the strong networks of both readings nearly coincide
    agreement = np.mean(in_2d.high_stress == in_3d.high_stress)
    assert agreement > 0.9
