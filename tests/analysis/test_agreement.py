"""Property-based tests: the fast path against the independent reference, and invariances."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import Snapshot, find_force_chains
from analysis.reference import reference_force_chains
from analysis.testing import random_packing

packings = st.builds(
    lambda seed, nx, ny, d, walls, points, tangential, tree, lattice: random_packing(
        np.random.default_rng(seed), nx, ny, d, walls, points, tangential, tree, lattice
    ),
    seed=st.integers(0, 2**32 - 1),
    nx=st.integers(1, 9),
    ny=st.integers(2, 9),
    d=st.sampled_from([2, 3]),
    walls=st.booleans(),
    points=st.booleans(),
    tangential=st.sampled_from([0.0, 0.3, 1.0]),
    tree=st.booleans(),
    lattice=st.booleans(),
)
alphas = st.one_of(st.sampled_from([0.0, 45.0, 90.0]), st.floats(1.0, 89.0))


def chain_lists(result):
    return [[int(i) for i in chain] for chain in result.chains]


def chain_sets(result):
    return {frozenset(int(i) for i in chain) for chain in result.chains}


@settings(max_examples=300, deadline=None)
@given(snapshot=packings, alpha=alphas)
def test_fast_path_equals_reference(snapshot, alpha):
    fast = find_force_chains(snapshot, alpha=alpha)
    ref = reference_force_chains(snapshot, alpha=alpha)
    scale = np.abs(ref.sigma).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(fast.sigma - ref.sigma) <= 1e-12 * scale)
    assert np.allclose(fast.sigma3, ref.sigma3, rtol=1e-12, atol=0)
    assert np.array_equal(fast.direction_defined, ref.direction_defined)
    assert np.allclose(fast.direction, ref.direction, rtol=0, atol=1e-9, equal_nan=True)
    assert np.array_equal(fast.high_stress, ref.high_stress)
    assert np.array_equal(fast.chain_id, ref.chain_id)
    assert chain_lists(fast) == chain_lists(ref)
    for key, value in ref.stats.items():
        if isinstance(value, float):
            assert np.isclose(fast.stats[key], value, rtol=1e-12), key
        else:
            assert fast.stats[key] == value, key


def transformed(snapshot: Snapshot, rotation=None, shift=None, force_scale=1.0, ids=None) -> Snapshot:
    d = snapshot.dimension
    rotation = np.eye(d) if rotation is None else rotation
    shift = np.zeros(d) if shift is None else shift
    move = lambda points: None if points is None else points @ rotation.T + shift  # noqa: E731
    return Snapshot(
        ids=snapshot.ids if ids is None else ids,
        positions=move(snapshot.positions),
        radii=snapshot.radii,
        pairs=snapshot.pairs,
        forces=force_scale * snapshot.forces @ rotation.T,
        contact_points=move(snapshot.contact_points),
        wall_particles=snapshot.wall_particles,
        wall_ids=snapshot.wall_ids,
        wall_forces=force_scale * snapshot.wall_forces @ rotation.T,
        wall_points=move(snapshot.wall_points),
    ).validate()


def random_rotation(rng, d):
    q, r = np.linalg.qr(rng.normal(size=(d, d)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


trees = st.builds(
    lambda seed, nx, ny, d: random_packing(np.random.default_rng(seed), nx, ny, d, tree=True),
    seed=st.integers(0, 2**32 - 1),
    nx=st.integers(2, 9),
    ny=st.integers(2, 9),
    d=st.sampled_from([2, 3]),
)


@settings(max_examples=60, deadline=None)
@given(snapshot=trees, seed=st.integers(0, 2**32 - 1))
def test_chains_invariant_under_rotation_translation_scaling_relabelling(snapshot, seed):
    rng = np.random.default_rng(seed)
    d = snapshot.dimension
    base = find_force_chains(snapshot)
    expected = chain_sets(base)
    rotated = find_force_chains(transformed(snapshot, rotation=random_rotation(rng, d), shift=rng.normal(size=d) * 50))
    assert chain_sets(rotated) == expected
    scaled = find_force_chains(transformed(snapshot, force_scale=float(rng.lognormal(0.0, 3.0))))
    assert chain_sets(scaled) == expected
    new_ids = rng.permutation(10 * snapshot.ids + 7)
    relabelled = find_force_chains(transformed(snapshot, ids=new_ids))
    mapping = dict(zip(snapshot.ids.tolist(), new_ids.tolist()))
    assert chain_sets(relabelled) == {frozenset(mapping[i] for i in chain) for chain in expected}
