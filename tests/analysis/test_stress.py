"""Eq. (1) and eqs. (2)-(4): analytic cases, identities and the eigh cross-check."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from analysis import Snapshot
from analysis.stress import particle_stress, particle_volumes, principal_stresses
from analysis.testing import random_packing


def two_disks(contact_points=None):
    # Disks of radius 1 and 2 whose centres are 2.9 apart along x: overlap 0.1.
    return Snapshot(
        ids=[1, 2], positions=[[0.0, 0.0], [2.9, 0.0]], radii=[1.0, 2.0], pairs=[[0, 1]],
        forces=[[-3.0, 0.5]], contact_points=contact_points,
    ).validate()


def test_contact_point_on_line_of_centres_at_r_minus_half_overlap():
    sigma = particle_stress(two_disks())
    # r_1 = (1 - 0.05) x; f_1 = (-3, 0.5): sigma_xx = -3 * 0.95 / pi, sigma_xy = sym(0.5 * 0.95) / pi
    assert sigma[0, 0, 0] == pytest.approx(-3.0 * 0.95 / math.pi, rel=1e-14)
    assert sigma[0, 0, 1] == pytest.approx(0.5 * 0.95 / 2 / math.pi, rel=1e-14)
    assert sigma[0, 1, 1] == 0.0
    # particle 2: f = (3, -0.5), r = -(2 - 0.05) x, V = 4 pi
    assert sigma[1, 0, 0] == pytest.approx(-3.0 * 1.95 / (4 * math.pi), rel=1e-14)
    # The same point given explicitly gives the same stress.
    explicit = particle_stress(two_disks(contact_points=[[0.95, 0.0]]))
    assert np.allclose(explicit, sigma, rtol=1e-14, atol=0)


def test_compression_is_negative_and_symmetric():
    sigma = particle_stress(two_disks())
    assert np.array_equal(sigma, np.transpose(sigma, (0, 2, 1)))
    principal = principal_stresses(sigma)
    assert (principal.sigma3 < 0).all() and (principal.sigma3 <= principal.sigma1).all()


def test_wall_contact_counts_as_external_force():
    snap = Snapshot(ids=[1], positions=[[0.0, 0.0]], radii=[0.5], pairs=np.zeros((0, 2)), forces=np.zeros((0, 2)),
                    wall_particles=[0, 0], wall_ids=[-1, -3], wall_forces=[[0.0, 2.0], [0.0, -2.0]],
                    wall_points=[[0.0, -0.5], [0.0, 0.5]]).validate()
    sigma = particle_stress(snap)
    assert sigma[0] == pytest.approx(np.array([[0.0, 0.0], [0.0, -2.0 / (math.pi * 0.25)]]), rel=1e-14)


def test_volume_rules():
    snap = two_disks()
    assert np.allclose(particle_volumes(snap), math.pi * snap.radii**2)
    assert np.allclose(particle_volumes(snap, "disk", thickness=0.0254), math.pi * snap.radii**2 * 0.0254)
    assert np.allclose(particle_volumes(snap, "sphere"), 4 / 3 * math.pi * snap.radii**3)
    assert np.allclose(particle_stress(snap, "disk", 0.5), particle_stress(snap) / 0.5)
    with pytest.raises(ValueError):
        particle_volumes(snap, "cube")


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.sampled_from([2, 3]), points=st.booleans())
def test_sum_of_volume_weighted_stresses_is_the_virial(seed, d, points):
    # sum_i V_i sigma_i = sum_c sym(F_c (outer) l_c) + sum_walls sym(F_w (outer) (p_w - x)):
    # the arms of a contact add up to the branch vector whatever the contact point.
    snap = random_packing(np.random.default_rng(seed), 4, 5, d, walls=True, points=points)
    total = np.einsum("n,nab->ab", particle_volumes(snap), particle_stress(snap))
    branch = snap.positions[snap.pairs[:, 1]] - snap.positions[snap.pairs[:, 0]]
    virial = np.einsum("ma,mb->ab", snap.forces, branch)
    virial += np.einsum("ka,kb->ab", snap.wall_forces, snap.wall_points - snap.positions[snap.wall_particles])
    virial = 0.5 * (virial + virial.T)
    assert np.allclose(total, virial, rtol=1e-10, atol=1e-10 * np.abs(virial).max())


@settings(max_examples=300, deadline=None)
@given(values=hnp.arrays(np.float64, (20, 3), elements=st.floats(-1e6, 1e6, allow_subnormal=False)))
def test_closed_form_2d_equals_eigh(values):
    sigma = np.stack([np.stack([values[:, 0], values[:, 2]], 1), np.stack([values[:, 2], values[:, 1]], 1)], 1)
    closed = principal_stresses(sigma)
    eigen_values, eigen_vectors = np.linalg.eigh(sigma)
    scale = np.abs(values).max() + 1e-300
    assert np.allclose(closed.sigma3, eigen_values[:, 0], rtol=0, atol=1e-12 * scale)
    assert np.allclose(closed.sigma1, eigen_values[:, 1], rtol=0, atol=1e-12 * scale)
    gap = (eigen_values[:, 1] - eigen_values[:, 0]) / scale
    well_posed = closed.defined & (gap > 1e-6)
    alignment = np.abs(np.einsum("nd,nd->n", closed.direction[well_posed], eigen_vectors[well_posed, :, 0]))
    assert np.allclose(alignment, 1.0, atol=1e-8)


def test_direction_sign_rule_and_undefined_directions():
    sigma = np.array([
        [[-1.0, 0.0], [0.0, -3.0]],  # v3 = y: (0, 1), not (0, -1)
        [[-3.0, 0.0], [0.0, -1.0]],  # v3 = x: (1, 0)
        [[-2.0, -1.0], [-1.0, -2.0]],  # v3 along (1, 1)/sqrt 2
        [[-2.0, 0.0], [0.0, -2.0]],  # isotropic: undefined
        [[0.0, 0.0], [0.0, 0.0]],  # zero stress: undefined
    ])
    principal = principal_stresses(sigma)
    assert np.array_equal(principal.direction[0], [0.0, 1.0])
    assert np.allclose(principal.direction[1], [1.0, 0.0], rtol=0, atol=1e-15)
    assert np.allclose(principal.direction[2], [math.sqrt(0.5), math.sqrt(0.5)])
    assert principal.defined.tolist() == [True, True, True, False, False]
    assert np.isnan(principal.direction[3:]).all()
    assert principal.sigma3.tolist()[3:] == [-2.0, 0.0]


def test_three_d_principal_matches_eigh_and_sign_rule():
    rng = np.random.default_rng(4)
    a = rng.normal(size=(50, 3, 3))
    sigma = a + np.transpose(a, (0, 2, 1))
    principal = principal_stresses(sigma)
    values, vectors = np.linalg.eigh(sigma)
    assert np.array_equal(principal.sigma3, values[:, 0])
    assert (principal.direction[:, 0] > 0).all()
    assert np.allclose(np.abs(np.einsum("nd,nd->n", principal.direction, vectors[:, :, 0])), 1.0)
