"""Other readings of Section V (`analysis.readings`): step 3 applied, start orders, the banded eq. (5).

Known answers on hand-made snapshots (both finders), the fast path against
the loop reference for every reading (hypothesis), the defaults unchanged
bit for bit (arrays and JSON), the command-line flags reaching the result,
and bad values refused.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import find_force_chains, read_csv
from analysis.chains import find_links, start_order, strong_network, walk_chains
from analysis.finder import ForceChains
from analysis.readings import band_index, contact_degree, reorder_starts, step3_candidates
from analysis.reference import reference_force_chains
from analysis.runs.runner import AnalysisOptions
from analysis.stats import chain_statistics, strong_network_structure
from analysis.stress import particle_stress, principal_stresses
from analysis.testing import chain_pairs, line, normal_contacts, random_packing
from tests.support.builders import write_csv_files


def chain_sets(result):
    return sorted(sorted(int(i) for i in chain) for chain in result.chains)


def chain_lists(result):
    return [[int(i) for i in chain] for chain in result.chains]


# --------------------------------------------------------------------------- step 3, known answers


def column_with_side_particle():
    """A loaded column 1-2-3-4-5 (walls at both ends) and particle 6 squeezed sideways against 1.

    All six are highly stressed (10 spectators keep the mean low). v3 is
    vertical on the column (force 5 vertically, 3 sideways on 1) and
    horizontal on 6, so the contact 1-6 is no link. Contact neighbours
    (walls never count): 1: {2, 6}, 2: {1, 3}, 3: {2, 4}, 4: {3, 5},
    5: {4}, 6: {1}. Links: 1-2, 2-3, 3-4, 4-5.
    """
    column = line([0.0, 0.0], [0.0, 2.0], 5)
    positions = np.vstack([column, [[2.0, 0.0]]])
    walls = [(0, -1, [0.0, 5.0], [0.0, -1.0]), (4, -3, [0.0, -5.0], [0.0, 9.0]), (5, -2, [-3.0, 0.0], [3.0, 0.0])]
    pairs = chain_pairs(range(5)) + [[0, 5]]
    return normal_contacts(positions, np.ones(6), pairs, [5.0, 5.0, 5.0, 5.0, 3.0], spectators=10, walls=walls)


def test_the_side_particle_snapshot_is_as_described(finder):
    result = finder(column_with_side_particle())
    assert result.high_stress[:6].all() and not result.high_stress[6:].any()
    assert np.allclose(np.abs(result.direction[:5]), [0.0, 1.0]) and np.allclose(np.abs(result.direction[5]), [1.0, 0.0])
    assert chain_sets(result) == [[1, 2, 3, 4, 5]]
    assert result.stats["n_links"] == 4 and "n_step3_dropped" not in result.stats


def test_literal_step3_drops_the_particles_with_one_highly_stressed_neighbour(finder):
    # 5 (the wall does not count) and 6 have one neighbour each; 1 has two (2 and 6) and stays.
    result = finder(column_with_side_particle(), step3="literal")
    assert chain_sets(result) == [[1, 2, 3, 4]]
    assert result.stats["n_step3_dropped"] == 2
    assert result.high_stress[:6].all() and result.stats["n_high_stress"] == 6  # eq. (5) reported unchanged
    assert result.chain_id[4] == -1 and result.chain_id[5] == -1


def test_fixed_point_step3_drops_more_than_literal(finder):
    # Without 5 and 6, the line 1-2-3-4 has ends with one neighbour, and so on: nothing is left.
    result = finder(column_with_side_particle(), step3="fixed-point")
    assert chain_sets(result) == []
    assert result.stats["n_step3_dropped"] == 6 > finder(column_with_side_particle(), step3="literal").stats["n_step3_dropped"]
    assert result.stats["n_links"] == 0 and result.high_stress[:6].all()


def test_linked_step3_drops_a_particle_that_literal_keeps(finder):
    # 1 touches two highly stressed particles but is linked (eqs. 6-7) to 2 only: linked drops it.
    result = finder(column_with_side_particle(), step3="linked")
    assert chain_sets(result) == [[2, 3, 4]]
    assert result.stats["n_step3_dropped"] == 3  # 1, 5 and 6
    assert result.chain_id[0] == -1 and finder(column_with_side_particle(), step3="literal").chain_id[0] >= 0
    assert result.stats["n_links"] == 2


def test_fixed_point_keeps_a_ring_and_drops_its_tail():
    # A square ring 0-1-2-3 with a tail 3-4-5: literal drops 5 only, the fixed point 4 and 5.
    positions = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 4.0], [0.0, 6.0]]
    pairs = [[0, 1], [1, 2], [2, 3], [3, 0], [3, 4], [4, 5]]
    snapshot = normal_contacts(positions, np.ones(6), pairs, np.ones(6))
    assert contact_degree(snapshot.pairs, np.ones(6, bool)).tolist() == [2, 2, 2, 3, 2, 1]
    assert contact_degree(snapshot.pairs, np.array([1, 1, 0, 1, 1, 1], bool)).tolist() == [2, 1, 0, 2, 2, 1]
    direction, everyone = np.tile([0.0, 1.0], (6, 1)), np.ones(6, bool)
    literal, _ = step3_candidates(snapshot, direction, everyone, 45.0, "literal")
    fixed, links = step3_candidates(snapshot, direction, everyone, 45.0, "fixed-point")
    walk, walk_links = step3_candidates(snapshot, direction, everyone, 45.0, "walk")
    assert literal.tolist() == [True] * 5 + [False]
    assert fixed.tolist() == [True] * 4 + [False] * 2
    assert walk.tolist() == [True] * 6 and walk_links.count == find_links(snapshot, direction, everyone, 45.0).count
    assert np.all(np.diff(links.start)[4:] == 0)


# --------------------------------------------------------------------------- eq. (5) per band


def two_band_bed():
    """Horizontal dimers: two loaded by 10 N and a spectator at y = 0, one loaded by 4 N and two spectators at y = 10.

    |sigma3| = F / pi for each dimer particle (unit disks, no overlap). The
    global mean is 48 / (9 pi): the 4 N dimer (particles 7, 8) is below it;
    the top band's mean is 8 / (4 pi), which it is above.
    """
    positions = [[0.0, 0.0], [2.0, 0.0], [10.0, 0.0], [12.0, 0.0], [20.0, 0.0],
                 [0.0, 10.0], [2.0, 10.0], [10.0, 10.0], [20.0, 10.0]]
    #                A-B     C-D     F-G (top)
    pairs = [[0, 1], [2, 3], [5, 6]]
    return normal_contacts(positions, np.ones(9), pairs, [10.0, 10.0, 4.0])


def test_a_particle_below_the_global_mean_is_above_its_bands(finder):
    snapshot = two_band_bed()
    one = finder(snapshot)
    two = finder(snapshot, strong_bands=2)
    assert one.high_stress.tolist() == [True] * 4 + [False] * 5
    assert two.high_stress.tolist() == [True] * 4 + [False, True, True, False, False]
    assert np.isclose(one.stats["mean_abs_sigma3"], 48 / (9 * np.pi)) and two.stats["n_high_stress"] == 6
    assert two.stats["mean_abs_sigma3"] == one.stats["mean_abs_sigma3"]  # still the global mean


def test_bands_split_the_height_evenly():
    y = np.array([0.0, 0.49, 0.5, 0.99, 1.0, 2.0])
    assert band_index(y, 1).tolist() == [0] * 6
    assert band_index(y, 2).tolist() == [0, 0, 0, 0, 1, 1]
    assert band_index(y, 4).tolist() == [0, 0, 1, 1, 2, 3]
    assert band_index(np.full(3, 7.0), 5).tolist() == [0, 0, 0]


def test_bands_are_taken_over_the_region():
    snapshot = two_band_bed()
    region = np.array([True] * 4 + [False] + [True] * 2 + [False] * 2)  # the dimers, no spectators
    result = find_force_chains(snapshot, region=region, strong_bands=2)
    # each band holds equal stresses only: none is above its own band's mean
    assert not result.high_stress.any()
    assert find_force_chains(snapshot, region=region).high_stress.tolist() == [True] * 4 + [False] * 5


# --------------------------------------------------------------------------- start orders


def assert_valid_chains(snapshot, result, min_length=3):
    """Disjoint chains of linked, highly stressed particles in contact, consecutive, with a matching chain_id."""
    index = {int(i): k for k, i in enumerate(snapshot.ids)}
    contacts = {frozenset(pair) for pair in snapshot.pairs.tolist()}
    seen = set()
    for number, chain in enumerate(result.chains):
        members = [index[int(i)] for i in chain]
        assert len(members) >= min_length and not seen & set(members)
        seen |= set(members)
        assert all(result.high_stress[k] and result.direction_defined[k] for k in members)
        assert all(frozenset(pair) in contacts for pair in zip(members, members[1:]))
        assert all(result.chain_id[k] == number for k in members)
    assert int(np.count_nonzero(result.chain_id >= 0)) == len(seen)


@pytest.mark.parametrize("seed", range(6))
def test_every_start_order_gives_a_valid_chain_set(seed):
    snapshot = random_packing(np.random.default_rng(seed), 9, 9)
    for options in ({}, {"start": "id"}, {"start": "random"}, {"start": "random", "start_seed": 12345},
                    {"start": "random", "step3": "linked", "strong_bands": 3}):
        result = find_force_chains(snapshot, **options)
        assert_valid_chains(snapshot, result)
        assert result.stats["n_links"] == find_force_chains(snapshot, **{**options, "start": "stress"}).stats["n_links"]
    again = find_force_chains(snapshot, start="random", start_seed=9)
    assert chain_lists(again) == chain_lists(find_force_chains(snapshot, start="random", start_seed=9))


@pytest.mark.parametrize("seed", range(6))
def test_id_order_is_stress_order_when_ids_are_sorted_like_stresses(seed):
    base = random_packing(np.random.default_rng(seed), 9, 9)
    sigma3 = find_force_chains(base).sigma3
    rank = np.argsort(-np.abs(sigma3), kind="stable")
    ids = np.empty_like(base.ids)
    ids[rank] = 10 * np.arange(1, ids.size + 1)
    relabelled = dataclasses.replace(base, ids=ids).validate()
    by_stress, by_id = find_force_chains(relabelled), find_force_chains(relabelled, start="id")
    assert chain_lists(by_id) == chain_lists(by_stress)
    assert np.array_equal(by_id.chain_id, by_stress.chain_id)
    ref = reference_force_chains(relabelled, start="id")
    assert ref.chains == chain_lists(by_stress)


def test_reorder_starts_permutes_the_same_start_set():
    order = np.array([4, 0, 7, 2, 9])
    ids = np.array([50, 40, 30, 20, 10, 0, 60, 70, 80, 5])
    assert reorder_starts(order, ids, "stress") is order
    assert reorder_starts(order, ids, "id").tolist() == [9, 4, 2, 0, 7]
    shuffled = reorder_starts(order, ids, "random", 3)
    assert sorted(shuffled.tolist()) == sorted(order.tolist())
    assert shuffled.tolist() == np.array([9, 4, 2, 0, 7])[np.random.default_rng(3).permutation(5)].tolist()


# --------------------------------------------------------------------------- fast against reference

packings = st.builds(
    lambda seed, nx, ny, d, walls, points, tree, lattice: random_packing(
        np.random.default_rng(seed), nx, ny, d, walls, points, 0.3, tree, lattice
    ),
    seed=st.integers(0, 2**32 - 1),
    nx=st.integers(1, 8),
    ny=st.integers(2, 8),
    d=st.sampled_from([2, 3]),
    walls=st.booleans(),
    points=st.booleans(),
    tree=st.booleans(),
    lattice=st.booleans(),
)
alphas = st.one_of(st.sampled_from([0.0, 45.0, 90.0]), st.floats(1.0, 89.0))
READINGS = {
    "literal": st.just({"step3": "literal"}),
    "fixed-point": st.just({"step3": "fixed-point"}),
    "linked": st.just({"step3": "linked"}),
    "id": st.just({"start": "id"}),
    "random": st.builds(lambda seed: {"start": "random", "start_seed": seed}, st.integers(0, 2**32)),
    "bands": st.builds(lambda bands: {"strong_bands": bands}, st.integers(1, 9)),
    "mixed": st.fixed_dictionaries({
        "step3": st.sampled_from(["walk", "literal", "fixed-point", "linked"]),
        "start": st.sampled_from(["stress", "id", "random"]),
        "start_seed": st.integers(0, 99),
        "strong_bands": st.integers(1, 5),
    }),
}


def assert_same_as_reference(fast, ref):
    assert np.array_equal(fast.high_stress, ref.high_stress)
    assert np.array_equal(fast.chain_id, ref.chain_id)
    assert chain_lists(fast) == ref.chains
    assert set(fast.stats) == set(ref.stats)
    for key, value in ref.stats.items():
        if isinstance(value, float):
            assert np.isclose(fast.stats[key], value, rtol=1e-12), key
        else:
            assert fast.stats[key] == value, key


@pytest.mark.parametrize("reading", sorted(READINGS))
def test_fast_path_equals_reference_for_every_reading(reading):
    @settings(max_examples=40, deadline=None)
    @given(snapshot=packings, alpha=alphas, options=READINGS[reading])
    def check(snapshot, alpha, options):
        fast = find_force_chains(snapshot, alpha=alpha, **options)
        ref = reference_force_chains(snapshot, alpha=alpha, **options)
        assert_same_as_reference(fast, ref)

    check()


# --------------------------------------------------------------------------- defaults unchanged


def today(snapshot, alpha=45.0):
    """The finder as it was before the readings: eq. (5), links, start order, walks, statistics."""
    sigma = particle_stress(snapshot, "auto", 1.0)
    principal = principal_stresses(sigma)
    high = strong_network(principal.sigma3, np.ones(snapshot.n_particles, bool))
    links = find_links(snapshot, principal.direction, high & principal.defined, alpha)
    walks = walk_chains(links, start_order(principal.sigma3, snapshot.ids, links), 3)
    stats = chain_statistics(principal.sigma3, high, principal.defined, np.diff(walks.offsets),
                             n_contacts=snapshot.pairs.shape[0], n_wall_contacts=snapshot.wall_particles.shape[0],
                             n_links=links.count, min_length=3)
    stats["strong_network"] = strong_network_structure(high, snapshot.pairs, walks.chain_id)
    return high, walks, links, stats


@pytest.mark.parametrize("seed", range(8))
def test_defaults_are_bit_identical(seed, tmp_path):
    snapshot = random_packing(np.random.default_rng(seed), 9, 9, d=2 + seed % 2)
    high, walks, links, stats = today(snapshot)
    for result in (find_force_chains(snapshot),
                   find_force_chains(snapshot, step3="walk", start="stress", start_seed=7, strong_bands=1)):
        assert np.array_equal(result.high_stress, high)
        assert np.array_equal(result.chain_id, walks.chain_id)
        assert np.array_equal(result.chain_members, snapshot.ids[walks.members])
        assert np.array_equal(result.chain_offsets, walks.offsets)
        assert result.n_links == links.count and result.stats == stats
        document = result.to_json()
        assert list(document) == ["alpha", "stats", "chains", "particles"]
        assert json.dumps(document) == json.dumps({
            "alpha": 45.0, "stats": stats, "chains": [c.tolist() for c in result.chains],
            "particles": {"id": snapshot.ids.tolist(), "sigma3": result.sigma3.tolist(),
                          "high_stress": high.tolist(), "chain": walks.chain_id.tolist()}})
        assert "".join(result.iter_json()) == json.dumps(document)


def test_readings_are_recorded_in_the_json_only_when_not_the_default():
    snapshot = random_packing(np.random.default_rng(1), 8, 8)
    cases = [
        ({"step3": "linked"}, {"step3": "linked"}),
        ({"start": "id", "start_seed": 5}, {"start": "id"}),
        ({"start": "random", "start_seed": 5}, {"start": "random", "start_seed": 5}),
        ({"strong_bands": 3}, {"strong_bands": 3}),
        ({"step3": "fixed-point", "start": "random", "strong_bands": 2},
         {"step3": "fixed-point", "start": "random", "start_seed": 0, "strong_bands": 2}),
    ]
    for options, keys in cases:
        result = find_force_chains(snapshot, **options)
        document = result.to_json()
        assert list(document) == ["alpha", *keys, "stats", "chains", "particles"]
        assert {key: document[key] for key in keys} == keys
        assert "".join(result.iter_json()) == json.dumps(document)
        labels = {"depth": 0.25, "step3": "label"}
        assert "".join(result.iter_json(labels)) == json.dumps({**labels, **document})


def test_result_fields_default_to_the_paper_reading():
    fields = ForceChains.__dataclass_fields__
    assert [fields[k].default for k in ("step3", "start", "start_seed", "strong_bands")] == ["walk", "stress", 0, 1]
    result = find_force_chains(random_packing(np.random.default_rng(2), 6, 6), step3="literal", start="random",
                               start_seed=4, strong_bands=2)
    assert (result.step3, result.start, result.start_seed, result.strong_bands) == ("literal", "random", 4, 2)


# --------------------------------------------------------------------------- bad values

BAD = [
    ({"step3": "literally"}, "step3 must be one of"),
    ({"step3": None}, "step3 must be one of"),
    ({"start": "stresses"}, "start must be one of"),
    ({"start_seed": -1}, "start_seed must be an integer >= 0"),
    ({"start_seed": 1.5}, "start_seed must be an integer >= 0"),
    ({"strong_bands": 0}, "strong_bands must be an integer >= 1"),
    ({"strong_bands": 2.0}, "strong_bands must be an integer >= 1"),
    ({"strong_bands": True}, "strong_bands must be an integer >= 1"),
]


@pytest.mark.parametrize("options, message", BAD)
def test_bad_readings_are_refused(options, message):
    snapshot = random_packing(np.random.default_rng(0), 4, 4)
    with pytest.raises(ValueError, match=message):
        find_force_chains(snapshot, **options)
    with pytest.raises(ValueError):
        reference_force_chains(snapshot, **options)


# --------------------------------------------------------------------------- command line


def forcechains(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *args], capture_output=True, text=True)


def test_the_flags_reach_the_result(tmp_path):
    particles, contacts = write_csv_files(tmp_path, random_packing(np.random.default_rng(5), 9, 9, walls=False, touching=True))
    snapshot = read_csv(particles, contacts)
    out = tmp_path / "readings.json"
    done = forcechains("analyze", "--particles", str(particles), "--contacts", str(contacts), "--json", str(out),
                       "--step3", "fixed-point", "--start-order", "random", "--start-seed", "4", "--strong-bands", "3")
    assert done.returncode == 0, done.stderr
    document = json.loads(out.read_text())
    assert (document["step3"], document["start"], document["start_seed"], document["strong_bands"]) == ("fixed-point", "random", 4, 3)
    expected = find_force_chains(snapshot, step3="fixed-point", start="random", start_seed=4, strong_bands=3)
    assert document["chains"] == [c.tolist() for c in expected.chains]
    assert document["particles"]["high_stress"] == expected.high_stress.tolist()
    plain = tmp_path / "plain.json"
    done = forcechains("analyze", "--particles", str(particles), "--contacts", str(contacts), "--json", str(plain))
    assert done.returncode == 0, done.stderr
    assert plain.read_text() == json.dumps(find_force_chains(snapshot).to_json())


def test_analysis_options_pass_the_readings_on():
    snapshot = random_packing(np.random.default_rng(6), 8, 8)
    options = AnalysisOptions(step3="linked", start="id", start_seed=3, strong_bands=2)
    result = options.analyze(snapshot, 1.0)
    expected = find_force_chains(snapshot, step3="linked", start="id", start_seed=3, strong_bands=2)
    assert (result.step3, result.start, result.start_seed, result.strong_bands) == ("linked", "id", 3, 2)
    assert chain_lists(result) == chain_lists(expected)
    assert AnalysisOptions().analyze(snapshot, 1.0).to_json() == find_force_chains(snapshot).to_json()


@pytest.mark.parametrize("flag, value, message", [
    ("--strong-bands", "0", "must be an integer >= 1"),
    ("--strong-bands", "two", "not an integer"),
    ("--start-seed", "-1", "must be an integer >= 0"),
    ("--step3", "strict", "invalid choice"),
    ("--start-order", "size", "invalid choice"),
])
def test_bad_flags_are_refused(tmp_path, flag, value, message):
    particles, contacts = write_csv_files(tmp_path, random_packing(np.random.default_rng(0), 4, 4, walls=False, touching=True))
    done = forcechains("analyze", "--particles", str(particles), "--contacts", str(contacts), flag, value)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert flag in done.stderr and message in done.stderr


def test_the_flags_are_in_the_help():
    done = forcechains("analyze", "--help")
    assert done.returncode == 0
    for flag in ("--step3", "--start-order", "--start-seed", "--strong-bands", "fixed-point", "linked"):
        assert flag in done.stdout
