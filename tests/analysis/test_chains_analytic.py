"""Known-answer cases for the chain finder (eqs. 5-7, Section V), run on both implementations."""

import math

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.testing import chain_pairs, line, normal_contacts


def chain_sets(result):
    return sorted(sorted(int(i) for i in chain) for chain in result.chains)


def test_straight_column_under_end_load_is_one_chain(finder):
    n = 6
    positions = line([0.0, 0.0], [0.0, 1.98], n)
    walls = [(0, -1, [0.0, 5.0], [0.0, -1.0]), (n - 1, -3, [0.0, -5.0], [0.0, positions[-1, 1] + 1.0])]
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 5.0), spectators=n, walls=walls)
    result = finder(snap)
    assert result.high_stress[:n].all() and not result.high_stress[n:].any()
    assert [list(map(int, c)) for c in result.chains] in ([list(range(1, n + 1))], [list(range(n, 0, -1))])
    assert np.allclose(np.abs(result.direction[:n]), [0.0, 1.0])


def test_column_direction_sign_rule_orders_the_chain(finder):
    # v3 = (0, 1) for a vertical column: the forward walk goes up (+y), so the
    # chain is listed from the bottom end to the top end.
    n = 4
    positions = line([0.0, 0.0], [0.0, 2.0], n)
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), [2.0, 3.0, 2.0], spectators=n)
    result = finder(snap)
    assert [list(map(int, c)) for c in result.chains] == [[1, 2, 3, 4]]
    assert np.array_equal(result.direction[0], [0.0, 1.0])


@pytest.mark.parametrize("angle, expected", [(30.0, 1), (44.0, 1), (50.0, 0), (60.0, 0)])
def test_zigzag(finder, angle, expected):
    # Each bond makes `angle` with the y axis. Below 45 deg, v3 is along y and
    # consecutive neighbours lie on opposite sides: one chain. Above, v3 turns
    # to x, both neighbours of a particle lie on the same side of it, and no
    # walk gets past two particles.
    n = 7
    t = math.radians(angle)
    positions = np.array([[2.0 * math.sin(t) * (k % 2), 2.0 * math.cos(t) * k] for k in range(n)])
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 2.0), spectators=n)
    result = finder(snap)
    assert len(result.chains) == expected
    if expected:
        assert chain_sets(result) == [list(range(1, n + 1))]


def test_zigzag_steeper_than_alpha_is_none_even_with_wide_alpha(finder):
    n = 7
    t = math.radians(60.0)
    positions = np.array([[2.0 * math.sin(t) * (k % 2), 2.0 * math.cos(t) * k] for k in range(n)])
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 2.0), spectators=n)
    assert len(finder(snap, alpha=75.0).chains) == 0


def figure8_snapshot():
    """Fig. 8: A has two candidates B and C within alpha of v_A; B fails the back check.

    Chain line D-A-C-E tilted -20 deg from vertical; B sits 20 deg right of
    vertical above A (40 deg from v_A, inside alpha = 45) but is squeezed
    horizontally by BL and BR, so v_B is nearly horizontal and A lies outside
    B's cone: B is rejected, C accepted (Fig. 8c-d).
    """
    u = np.array([-math.sin(math.radians(20)), math.cos(math.radians(20))])
    a = np.zeros(2)
    d, c, e = a - 2 * u, a + 2 * u, a + 4 * u
    b = 1.5 * np.array([math.sin(math.radians(20)), math.cos(math.radians(20))])
    bl, br = b - [1.5, 0.0], b + [1.5, 0.0]
    positions = np.array([a, b, c, d, e, bl, br])
    radii = np.array([1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0])
    #            A-B     A-C     D-A     C-E     B-BL    B-BR
    pairs = [[0, 1], [0, 2], [3, 0], [2, 4], [1, 5], [1, 6]]
    return normal_contacts(positions, radii, pairs, [0.5, 4.0, 4.0, 4.0, 12.0, 12.0], spectators=20)


def test_figure8_back_check_rejects_b_accepts_c(finder):
    result = finder(figure8_snapshot())
    ids = {name: k + 1 for k, name in enumerate(["A", "B", "C", "D", "E", "BL", "BR"])}
    chains = chain_sets(result)
    assert sorted([ids["D"], ids["A"], ids["C"], ids["E"]]) in chains
    assert sorted([ids["BL"], ids["B"], ids["BR"]]) in chains
    assert result.chain_id[0] != result.chain_id[1]


def cross_snapshot():
    """A vertical line of 7 and a horizontal line of 7 sharing the centre X = index 3.

    The vertical forces are larger, so v_X is vertical and X links only
    vertically: the vertical line is one chain of 7, the horizontal one
    splits into its two arms of 3 on either side of X.
    """
    vertical = line([0.0, -6.0], [0.0, 2.0], 7)
    left = line([-6.0, 0.0], [2.0, 0.0], 3)
    right = line([2.0, 0.0], [2.0, 0.0], 3)
    positions = np.vstack([vertical, left, right])
    pairs = chain_pairs(list(range(7))) + chain_pairs([7, 8, 9, 3, 10, 11, 12])
    magnitudes = [6.0] * 6 + [3.0] * 6
    return normal_contacts(positions, np.ones(13), pairs, magnitudes, spectators=30)


def test_cross_of_two_lines(finder):
    result = finder(cross_snapshot())
    assert chain_sets(result) == [[1, 2, 3, 4, 5, 6, 7], [8, 9, 10], [11, 12, 13]]


def test_loop_terminates_and_uses_each_particle_once(finder):
    # A ring of 8: each particle's v3 is along the ring's tangent, so the walk
    # goes round and must stop when the next particle is its own start.
    k = 8
    angles = 2 * np.pi * np.arange(k) / k
    radius_ring = 1.0 / math.sin(math.pi / k)
    positions = radius_ring * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    pairs = chain_pairs(list(range(k)) + [0])
    result = finder(normal_contacts(positions, np.ones(k), pairs, np.full(k, 3.0), spectators=k))
    assert chain_sets(result) == [list(range(1, k + 1))]
    assert len(result.chains[0]) == k


def test_isotropic_stress_links_nothing(finder):
    # A column whose particles are also squeezed sideways by walls with the
    # same force: every stress is isotropic, highly stressed but directionless.
    n = 5
    positions = line([0.0, 0.0], [0.0, 2.0], n)
    walls = [(0, -1, [0.0, 2.0], [0.0, -1.0]), (n - 1, -1, [0.0, -2.0], [0.0, positions[-1, 1] + 1.0])]
    for k in range(n):
        walls += [(k, -2, [2.0, 0.0], positions[k] - [1.0, 0.0]), (k, -2, [-2.0, 0.0], positions[k] + [1.0, 0.0])]
    result = finder(normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 2.0), spectators=n,
                                    walls=walls))
    assert result.high_stress[:n].all()
    assert not result.direction_defined[:n].any()
    assert len(result.chains) == 0 and result.stats["n_links"] == 0


def test_alpha_zero_links_nothing_and_alpha_90_is_handled(finder):
    n = 5
    positions = line([0.0, 0.0], [0.0, 2.0], n)
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), [2.0, 3.0, 3.0, 2.0], spectators=2 * n)
    assert finder(snap, alpha=0.0).stats["n_links"] == 0
    assert chain_sets(finder(snap, alpha=90.0)) == [[1, 2, 3, 4, 5]]
    with pytest.raises(ValueError):
        finder(snap, alpha=91.0)


def test_branch_point_takes_the_best_aligned_then_smallest_id(finder):
    # X at the origin with v_X vertical (strong up-down contacts); above it
    # two candidates at +-10 deg from vertical (equal |cos|), and one at 0 deg.
    # The 0-deg one wins; without it, the tie goes to the smaller id.
    def build(with_straight):
        x, below = [0.0, 0.0], [0.0, -2.0]
        tilt = 2.0 * np.array([math.sin(math.radians(10)), math.cos(math.radians(10))])
        positions = [x, below, [tilt[0], tilt[1]], [-tilt[0], tilt[1]]]
        pairs, magnitudes = [[0, 1], [0, 2], [0, 3]], [5.0, 2.0, 2.0]
        if with_straight:
            positions.append([0.0, 2.0])
            pairs.append([0, 4])
            magnitudes.append(2.0)
        return normal_contacts(np.array(positions), np.ones(len(positions)), pairs, magnitudes,
                               spectators=20)

    assert chain_sets(finder(build(True))) == [[1, 2, 5]]
    assert chain_sets(finder(build(False))) == [[1, 2, 3]]


def test_short_walk_is_discarded_and_its_particles_stay_available(finder):
    # Two particles alone are not a chain (Section IV: three or more).
    positions = line([0.0, 0.0], [0.0, 2.0], 2)
    result = finder(normal_contacts(positions, np.ones(2), [[0, 1]], [3.0], spectators=4))
    assert len(result.chains) == 0 and (result.chain_id == -1).all()


def test_zero_contacts_is_valid_and_gives_no_chains(finder):
    snap = normal_contacts(line([0.0, 0.0], [3.0, 0.0], 4), np.ones(4), np.zeros((0, 2), int), [])
    result = finder(snap)
    assert len(result.chains) == 0
    assert result.stats["n_chains"] == 0 and result.stats["mean_length"] is None
    assert not result.direction_defined.any()


def test_three_d_column_is_one_chain(finder):
    n = 5
    positions = line([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], n)
    result = finder(normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 2.0), spectators=n))
    assert chain_sets(result) == [list(range(1, n + 1))]
    assert np.allclose(result.direction[:n], [0.0, 0.0, 1.0])


def test_branching_all_keeps_a_branch_point_in_one_cluster():
    # X with a straight and a tilted candidate above: the paper's walk takes one
    # branch (the other stays out, a walk of one); branching="all" keeps all four.
    x, below, straight = [0.0, 0.0], [0.0, -2.0], [0.0, 2.0]
    tilt = [2.0 * math.sin(math.radians(10)), 2.0 * math.cos(math.radians(10))]
    snap = normal_contacts(np.array([x, below, straight, tilt]), np.ones(4), [[0, 1], [0, 2], [0, 3]],
                           [5.0, 2.0, 2.0], spectators=20)
    assert chain_sets(find_force_chains(snap)) == [[1, 2, 3]]
    clustered = find_force_chains(snap, branching="all")
    assert chain_sets(clustered) == [[1, 2, 3, 4]]
    assert clustered.stats["n_in_chains"] == 4
    with pytest.raises(ValueError):
        find_force_chains(snap, branching="some")


def test_branching_all_counts_a_loop_once():
    k = 8
    angles = 2 * np.pi * np.arange(k) / k
    positions = (1.0 / math.sin(math.pi / k)) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    snap = normal_contacts(positions, np.ones(k), chain_pairs(list(range(k)) + [0]), np.full(k, 3.0), spectators=k)
    result = find_force_chains(snap, branching="all")
    assert [sorted(c.tolist()) for c in result.chains] == [list(range(1, k + 1))]
    assert result.stats["n_in_chains"] == k


def test_region_takes_the_mean_over_its_own_particles():
    from analysis.region import box_region

    # Two columns: a strong one at x = 0 and a weak one at x = 20. Over the whole
    # packing only the strong one is above the mean; in a region around the weak
    # one, the weak one is the strong network of its region.
    strong = line([0.0, 0.0], [0.0, 2.0], 5)
    weak = line([20.0, 0.0], [0.0, 2.0], 5)
    snap = normal_contacts(np.vstack([strong, weak]), np.ones(10), chain_pairs(range(5)) + chain_pairs(range(5, 10)),
                           [9.0] * 4 + [1.0] * 4, spectators=10)
    assert chain_sets(find_force_chains(snap)) == [[1, 2, 3, 4, 5]]
    region = box_region(snap, [15.0, -5.0], [25.0, 40.0]) | (np.arange(20) >= 10)  # weak column + spectators
    inside = find_force_chains(snap, region=region)
    assert chain_sets(inside) == [[6, 7, 8, 9, 10]]
    assert inside.stats["n_particles"] == 15 and inside.stats["n_contacts"] == 4
    moved = box_region(snap, [-5.0, -5.0], [5.0, 40.0], velocity=[4.0, 0.0], time=5.0)
    assert np.array_equal(np.flatnonzero(moved), np.arange(5, 10))


def test_result_arrays_are_read_only_and_the_snapshot_stays_writeable():
    from analysis.finder import ARRAY_FIELDS

    n = 4
    snap = normal_contacts(line([0.0, 0.0], [0.0, 2.0], n), np.ones(n), chain_pairs(range(n)), [2.0, 3.0, 2.0],
                           spectators=n)
    result = find_force_chains(snap)
    for name in ARRAY_FIELDS:
        with pytest.raises(ValueError, match="read-only"):
            getattr(result, name)[...] = 0
    with pytest.raises(ValueError, match="read-only"):
        result.chains[0][0] = 7
    snap.ids[0] = snap.ids[0]  # the snapshot's own arrays are not frozen by the result
