"""The strong network's structure (issue 22): its connected clusters, and where the particles outside the chains sit.

Known answers on hand-built graphs, on both implementations (the fast path,
`analysis.stats.strong_network_structure` through `find_force_chains`, and
the union-find of `analysis.reference`); the fast path against the reference
on hypothesis packings, whole bed and regions; the keys of the JSON
documents, of ``summary.csv``, of ``forcechains compare`` and the paragraph of
``forcechains report``.
"""

from __future__ import annotations

import csv
import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import find_force_chains
from analysis.runs.compare import compare
from analysis.reference.finder import _strong_network_structure
from analysis.runs.folder import analysis_path, read_analysis, read_snapshot_file, snapshot_path, write_analysis
from analysis.runs.runner import analyze_run
from analysis.stats import strong_network_structure
from analysis.testing import chain_pairs, line, normal_contacts, random_packing
from forcechains.cli import main
from tests.support.builders import SCENE, build_run

PAPER_SENTENCE = ("most of these highly stressed particles which are currently not part of any force chain exist "
                  "either as a single particle in isolation or as isolated pairs")
OLD_SUMMARY_COLUMNS = [
    "depth_percent", "n_particles", "n_contacts", "n_wall_contacts", "n_high_stress", "n_in_chains", "n_chains",
    "fraction_high_stress", "fraction_in_chains", "chain_fraction_of_high_stress", "mean_length", "max_length",
    "decay_length", "decay_length_stderr", "mean_abs_sigma3",
]
"""``summary.csv``'s columns before the strong network: they keep their positions."""
REPORT_DEPTHS = (0.0, 0.01, 0.02)
"""The depths of `tests.support.builders.build_run`."""
NEW_SUMMARY_COLUMNS = ["strong_clusters", "strong_largest", "strong_largest_fraction", "outside_isolated",
                       "outside_pairs", "outside_larger"]


def structure(clusters, largest, n_high, isolated, pairs, larger):
    """The expected ``stats["strong_network"]``."""
    return {"clusters": clusters, "largest": largest, "largest_fraction": largest / n_high if n_high else None,
            "outside_chains": {"isolated": isolated, "pairs": pairs, "larger": larger}}


def squeezed(index, x, y, force=10.0, wall_ids=(-1, -3)):
    """Two opposite wall contacts pressing particle `index` (radius 1, centre x, y) along y with `force` (N)."""
    return [(index, wall_ids[0], [0.0, force], [x, y - 1.0]), (index, wall_ids[1], [0.0, -force], [x, y + 1.0])]


# --------------------------------------------------------------------------- known answers


def test_a_chain_of_three_beside_an_isolated_particle_and_an_isolated_pair(finder):
    # Column 0-1-2 (a chain), particle 3 alone between two walls, particles 4-5 a pair between two walls
    # (linked, but a walk of two is no chain); the spectators keep the eq. (5) mean low.
    positions = np.vstack([line([0.0, 0.0], [0.0, 2.0], 3), [[10.0, 0.0]], line([20.0, 0.0], [0.0, 2.0], 2)])
    walls = [(0, -1, [0.0, 10.0], [0.0, -1.0]), (2, -3, [0.0, -10.0], [0.0, 5.0]), *squeezed(3, 10.0, 0.0),
             (4, -1, [0.0, 10.0], [20.0, -1.0]), (5, -3, [0.0, -10.0], [20.0, 3.0])]
    snap = normal_contacts(positions, np.ones(6), [[0, 1], [1, 2], [4, 5]], [10.0, 10.0, 10.0], spectators=8,
                           walls=walls)
    result = finder(snap)
    assert result.high_stress[:6].all() and not result.high_stress[6:].any()
    assert [sorted(map(int, chain)) for chain in result.chains] == [[1, 2, 3]]
    assert result.stats["strong_network"] == structure(3, 3, 6, isolated=1, pairs=2, larger=0)


def test_a_ring_is_one_cluster(finder):
    # Six particles on a hexagon, each pressed by its two neighbours: one cluster of six, however the walk goes.
    angles = np.radians(60.0 * np.arange(6))
    positions = 2.0 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    snap = normal_contacts(positions, np.ones(6), chain_pairs([0, 1, 2, 3, 4, 5, 0]), np.full(6, 5.0),
                           spectators=8)
    result = finder(snap)
    assert result.high_stress[:6].all() and not result.high_stress[6:].any()
    in_chains = int(result.stats["n_in_chains"])
    assert result.stats["strong_network"] == structure(1, 6, 6, isolated=0, pairs=0, larger=6 - in_chains)


def test_a_ring_by_hand_and_a_chain_in_it():
    ring = np.array(chain_pairs([0, 1, 2, 3, 4, 5, 0]))
    high = np.ones(6, dtype=bool)
    assert strong_network_structure(high, ring, np.full(6, -1)) == structure(1, 6, 6, 0, 0, 6)
    chain_id = np.array([0, 0, 0, -1, -1, -1])
    assert strong_network_structure(high, ring, chain_id) == structure(1, 6, 6, 0, 0, 3)


def test_walls_never_join(finder):
    # Two highly stressed particles side by side on the same walls, not touching each other: two clusters.
    positions = np.array([[0.0, 0.0], [3.0, 0.0]])
    walls = [*squeezed(0, 0.0, 0.0), *squeezed(1, 3.0, 0.0)]
    snap = normal_contacts(positions, np.ones(2), np.zeros((0, 2)), [], spectators=4, walls=walls)
    result = finder(snap)
    assert result.high_stress[:2].all() and result.stats["n_wall_contacts"] == 4
    assert result.stats["strong_network"] == structure(2, 1, 2, isolated=2, pairs=0, larger=0)


def test_a_particle_not_highly_stressed_breaks_the_cluster(finder):
    # A - B - C along x, lightly pressed (1 N); A and C squeezed hard by walls (100 N), B is below the mean.
    positions = line([0.0, 0.0], [2.0, 0.0], 3)
    walls = [*squeezed(0, 0.0, 0.0, force=100.0), *squeezed(2, 4.0, 0.0, force=100.0)]
    snap = normal_contacts(positions, np.ones(3), chain_pairs(range(3)), [1.0, 1.0], spectators=3, walls=walls)
    result = finder(snap)
    assert result.high_stress.tolist() == [True, False, True, False, False, False]
    assert result.stats["strong_network"] == structure(2, 1, 2, isolated=2, pairs=0, larger=0)


def test_by_hand_a_gap_breaks_and_nothing_highly_stressed_gives_nulls():
    pairs = np.array([[0, 1], [1, 2]])
    assert strong_network_structure(np.array([True, False, True]), pairs, np.full(3, -1)) == structure(2, 1, 2, 2, 0, 0)
    assert strong_network_structure(np.array([True, True, False]), pairs, np.full(3, -1)) == structure(1, 2, 2, 0, 2, 0)
    assert strong_network_structure(np.zeros(3, dtype=bool), pairs, np.full(3, -1)) == structure(0, 0, 0, 0, 0, 0)
    empty = strong_network_structure(np.zeros(0, dtype=bool), np.zeros((0, 2), dtype=np.int64), np.zeros(0, np.int64))
    assert empty == structure(0, 0, 0, 0, 0, 0) and empty["largest_fraction"] is None


# --------------------------------------------------------------------------- fast path against the reference

packings = st.builds(
    lambda seed, nx, ny, d, walls, tree, lattice: random_packing(np.random.default_rng(seed), nx, ny, d, walls,
                                                                 tree=tree, lattice=lattice),
    seed=st.integers(0, 2**32 - 1), nx=st.integers(1, 9), ny=st.integers(2, 9), d=st.sampled_from([2, 3]),
    walls=st.booleans(), tree=st.booleans(), lattice=st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(snapshot=packings, alpha=st.sampled_from([0.0, 30.0, 45.0, 90.0]),
       step3=st.sampled_from(["walk", "literal", "fixed-point"]))
def test_fast_path_equals_the_reference(snapshot, alpha, step3):
    from analysis.reference import reference_force_chains

    fast = find_force_chains(snapshot, alpha=alpha, step3=step3)
    ref = reference_force_chains(snapshot, alpha=alpha, step3=step3)
    assert np.array_equal(fast.high_stress, ref.high_stress)
    assert fast.stats["strong_network"] == ref.stats["strong_network"]
    network = fast.stats["strong_network"]
    outside = network["outside_chains"]
    n_high = fast.stats["n_high_stress"]
    assert sum(outside.values()) == n_high - int(np.count_nonzero(fast.high_stress & (fast.chain_id >= 0)))
    assert network["largest"] <= n_high and network["clusters"] <= n_high


@settings(max_examples=80, deadline=None)
@given(snapshot=packings, seed=st.integers(0, 2**32 - 1))
def test_a_region_analysis_counts_the_region_graph(snapshot, seed):
    """With a region, nothing outside it is highly stressed: the plain-loop union-find over the region's result."""
    inside = np.random.default_rng(seed).random(snapshot.n_particles) < 0.6
    inside[0] = True
    result = find_force_chains(snapshot, region=inside)
    assert not result.high_stress[~inside].any()
    chains = [np.flatnonzero(result.chain_id == k).tolist() for k in range(len(result.chains))]
    expected = _strong_network_structure(snapshot, result.high_stress.tolist(), chains)
    assert result.stats["strong_network"] == expected
    assert result.stats["n_high_stress"] == int(result.high_stress.sum())


# --------------------------------------------------------------------------- documents, summary.csv, compare, report


def test_the_json_documents_carry_it(tmp_path):
    snapshot = random_packing(np.random.default_rng(4), 9, 9)
    result = find_force_chains(snapshot)
    document = result.to_json()
    assert list(document["stats"])[-1] == "strong_network"
    assert set(document["stats"]["strong_network"]) == {"clusters", "largest", "largest_fraction", "outside_chains"}
    assert set(document["stats"]["strong_network"]["outside_chains"]) == {"isolated", "pairs", "larger"}
    assert "".join(result.iter_json()) == json.dumps(document)
    write_analysis(tmp_path / "a.json", result, {"depth": 0.0})
    assert read_analysis(tmp_path / "a.json")["stats"]["strong_network"] == json.loads(json.dumps(
        result.stats["strong_network"]))


def test_summary_csv_appends_the_flat_columns(tmp_path):
    run = build_run(tmp_path / "run")
    analyze_run(run)
    with open(run / "analysis" / "summary.csv") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
    assert reader.fieldnames == OLD_SUMMARY_COLUMNS + NEW_SUMMARY_COLUMNS
    for depth, row in zip(REPORT_DEPTHS, rows):
        network = read_analysis(analysis_path(run, depth))["stats"]["strong_network"]
        outside = network["outside_chains"]
        assert [row[name] for name in NEW_SUMMARY_COLUMNS] == [
            str(network["clusters"]), str(network["largest"]), str(network["largest_fraction"]),
            str(outside["isolated"]), str(outside["pairs"]), str(outside["larger"])]


def test_compare_shows_the_largest_cluster_and_the_isolated_or_paired_share(tmp_path):
    snapshot = random_packing(np.random.default_rng(3), 12, 12)
    documents = {}
    for name, alpha in (("a", 45.0), ("b", 30.0)):
        result = find_force_chains(snapshot, alpha=alpha)
        write_analysis(tmp_path / f"{name}.json", result)
        documents[name] = result.stats["strong_network"]
    comparison = compare(tmp_path / "a.json", tmp_path / "b.json")
    pair = next(iter(comparison["pairs"].values()))
    for side, network in documents.items():
        outside = network["outside_chains"]
        assert pair[side]["strong_largest_fraction"] == network["largest_fraction"]
        share = (outside["isolated"] + outside["pairs"]) / sum(outside.values())
        assert pair[side]["outside_isolated_or_pairs"] == share
    out = tmp_path / "cmp.md"
    assert main(["compare", str(tmp_path / "a.json"), str(tmp_path / "b.json"), "--out", str(out)]) == 0
    header = out.read_text().splitlines()[2]
    assert "largest strong cluster A" in header and "outside chains: isolated or pairs B" in header


def test_the_report_sets_the_paper_sentence_beside_our_shares(tmp_path):
    import tomllib

    from forcechains.report import _window_under_punch

    run = build_run(tmp_path / "run")
    analyze_run(run)
    assert main(["report", str(run)]) == 0
    text = (run / "report" / "report.md").read_text()
    paragraph = text.split("**Highly stressed particles outside the chains.**")[1].split("Where and why")[0]
    assert PAPER_SENTENCE in paragraph
    whole, under = [line for line in paragraph.splitlines() if line.startswith("* ")]
    deepest = read_analysis(analysis_path(run, REPORT_DEPTHS[-1]))["stats"]["strong_network"]
    assert whole.startswith("* whole bed, at 2%: ")
    assert f"{deepest['largest_fraction']:.3f} of the highly stressed particles" in whole
    _, snapshot = read_snapshot_file(snapshot_path(run, REPORT_DEPTHS[-1]))
    result = find_force_chains(snapshot, thickness=1.0)
    window = _window_under_punch(tomllib.loads(SCENE))
    chains = [np.flatnonzero(result.chain_id == k).tolist() for k in range(len(result.chains))]
    outside_window = [i for i, (x, y) in enumerate(snapshot.positions.tolist())
                      if not (window.x0 <= x <= window.x1 and window.y0 <= y <= window.y1)]
    # Particles outside the window treated as chain members: the same clusters, only the window's counted.
    counts = _strong_network_structure(snapshot, result.high_stress.tolist(), [*chains, outside_window])
    counts = counts["outside_chains"]
    for shares, sentence in ((deepest["outside_chains"], whole), (counts, under)):
        total = sum(shares.values())
        expected = [f"{(shares['isolated'] + shares['pairs']) / total:.1%} isolated or in isolated pairs",
                    f"{shares['isolated'] / total:.1%} isolated", f"{shares['pairs'] / total:.1%} in isolated pairs",
                    f"{shares['larger'] / total:.1%} in clusters of 3 or more", f"of {total} highly stressed"]
        assert all(piece in sentence for piece in expected), (sentence, expected)
    assert under.startswith("* under the punch, at 2%: ") and "whole bed's graph" in under
    assert "(x 4 to 16 m, y 8 to 21 m)" in under
