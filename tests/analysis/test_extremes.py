"""Numerical stability of the analysis at the extremes (scales, near-isotropy, angles, hubs, float32)."""

import math

import numpy as np
import pytest
from tests.support import SHARED_STEPS

from analysis import Snapshot, find_force_chains
from analysis.stress import principal_stresses
from analysis.testing import chain_pairs, line, normal_contacts, random_packing


def chain_sets(result):
    return {frozenset(c.tolist()) for c in result.chains}


@pytest.mark.parametrize("scale", [1e-30, 1e30, 1e-150, 1e150])
def test_force_scaling_leaves_the_chains_unchanged(scale):
    snap = random_packing(np.random.default_rng(11), 14, 14)
    base = find_force_chains(snap)
    scaled = Snapshot(**{**snap.__dict__, "forces": snap.forces * scale, "wall_forces": snap.wall_forces * scale})
    result = find_force_chains(scaled.validate())
    assert chain_sets(result) == chain_sets(base)
    assert np.array_equal(result.high_stress, base.high_stress)
    assert np.allclose(result.sigma3, base.sigma3 * scale, rtol=1e-12, atol=0)


def test_near_isotropic_stress_is_stable():
    rng = np.random.default_rng(2)
    iso = -np.eye(2)[None] * rng.uniform(1, 2, size=(1000, 1, 1))
    noise = rng.normal(size=(1000, 2, 2))
    noise = noise + np.transpose(noise, (0, 2, 1))
    # Below the 1e-10 relative gap: undefined, never a random direction.
    tiny = principal_stresses(iso + 1e-13 * noise)
    assert not tiny.defined.any() and np.isnan(tiny.direction).all()
    # Above it: defined, and the direction agrees with eigh.
    small = principal_stresses(iso + 1e-8 * noise)
    assert small.defined.all()
    _, vectors = np.linalg.eigh(iso + 1e-8 * noise)
    assert np.allclose(np.abs(np.einsum("nd,nd->n", small.direction, vectors[:, :, 0])), 1.0, atol=1e-6)


@pytest.mark.parametrize("alpha, chains", [(0.01, 1), (1e-9, 0), (0.0, 0), (89.999999, 1), (90.0, 1)])
def test_alpha_near_0_and_90(alpha, chains):
    # Below about 2e-6 degrees cos(alpha) rounds to 1, and alpha acts as 0: no links.
    n = 5
    snap = normal_contacts(line([0.0, 0.0], [0.0, 2.0], n), np.ones(n), chain_pairs(range(n)), [2.0, 3.0, 3.0, 2.0],
                           spectators=2 * n)
    assert len(find_force_chains(snap, alpha=alpha).chains) == chains


def test_a_hub_with_a_million_links_does_not_hang():
    # A fan: one hub below a million leaves, all on its upper side. Every
    # leaf's walk reaches the hub and finds nothing on its far side; the walk
    # must not rescan the million links each time (it stops at the side split).
    m, hub = 1_000_000, 1000.0  # a big hub, so that its stress does not swamp the eq. (5) mean
    angles = np.linspace(math.radians(60), math.radians(120), m)
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    positions = np.vstack([[0.0, 0.0], (hub + 1.0) * unit])
    pairs = np.stack([np.zeros(m, dtype=np.int64), np.arange(1, m + 1)], axis=1)
    forces = -unit * (1.0 + np.arange(m) % 7)[:, None]  # on the hub, away from each leaf
    radii = np.concatenate([[hub], np.ones(m)])
    snap = Snapshot(ids=np.arange(1, m + 2), positions=positions, radii=radii, pairs=pairs, forces=forces)
    result = find_force_chains(snap)
    assert result.high_stress[0] and result.n_links > m // 4 and len(result.chains) == 0


def test_float32_input_gives_the_float64_chains_on_a_packing():
    snap = random_packing(np.random.default_rng(4), 20, 20)
    low = Snapshot(**{**snap.__dict__, "positions": snap.positions.astype(np.float32),
                      "forces": snap.forces.astype(np.float32), "wall_forces": snap.wall_forces.astype(np.float32),
                      "wall_points": snap.wall_points.astype(np.float32)}).validate()
    assert chain_sets(find_force_chains(low)) == chain_sets(find_force_chains(snap))


@pytest.mark.parametrize("step", SHARED_STEPS)
def test_float32_input_gives_the_float64_chains_on_the_shared_liggghts_dataset(step, shared_data):
    """Every float field of the nine LIGGGHTS snapshots rounded to float32: the same strong network and chains.

    Rounding moves sigma3 by about 2e-6 relative (float32's 6e-8, amplified
    by the sums of eq. 1); no particle of these snapshots sits that close to
    the eq. (5) mean or to the alpha cone, so no decision changes.
    """
    from analysis.io.liggghts import read_liggghts

    exact = read_liggghts(shared_data / f"compress{step}.liggghts", shared_data / f"pair{step}.txt")
    rounded = {
        name: value.astype(np.float32) if isinstance(value, np.ndarray) and value.dtype == np.float64 else value
        for name, value in exact.__dict__.items()
    }
    rounded["box"] = exact.box  # the box bounds are geometry, not measured data
    low = Snapshot(**rounded).validate()
    assert not np.array_equal(low.positions, exact.positions)  # the rounding happened (Snapshot stores float64)
    high_result, low_result = find_force_chains(exact), find_force_chains(low)
    assert chain_sets(low_result) == chain_sets(high_result)
    assert np.array_equal(low_result.high_stress, high_result.high_stress)
    defined = high_result.direction_defined & (high_result.sigma3 != 0)
    relative = np.abs(low_result.sigma3[defined] / high_result.sigma3[defined] - 1)
    assert relative.max(initial=0.0) < 1e-5
