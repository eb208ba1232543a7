"""Chain tracking (analysis.tracking): known answers, properties, bad input (agreement with the reference: test_tracking_agreement)."""

import csv
import dataclasses
import io
import json
import math
from collections import Counter

import numpy as np
import pytest
from analysis.testing import chain_pairs, line, normal_contacts
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import InputError, find_force_chains
from analysis.tracking import CLASSES, MIN_OVERLAP, ChainStep, track_chains
from tests.support.strategies import runs

IDS = np.arange(1, 21)
ROW_COLUMNS = ["step", "label", "chain", "track", "age", "length", "arrival", "departure", "centre_x", "centre_y",
               "centre_z", "mean_abs_sigma3", "orientation_deg"]
EVENT_COLUMNS = ["step_from", "label_from", "label_to", "n_chains_from", "n_chains_to", "persists", "grows", "shrinks",
                 "splits", "merges", "ends", "begins", "rearranges", "from_ends", "from_begins", "from_splits",
                 "from_merges", "from_rearranges", "change", "matching_rate"]
CONTRIBUTIONS = ["from_ends", "from_begins", "from_splits", "from_merges", "from_rearranges"]


def run(*chains_per_step, ids=IDS, **kwargs):
    """Track steps labelled 0, 1, ... with the given chains (lists of ids) over `ids`."""
    return track_chains([ChainStep(t, ids, [np.array(c) for c in chains]) for t, chains in enumerate(chains_per_step)],
                        **kwargs)


def column(tracks, name, step):
    return tracks.rows[name][tracks.rows["step"] == step].tolist()


# --- one transition with a known answer -----------------------------------------------------------------------------

TRANSITIONS = {
    # name: (chains at t, chains at t+1, events, continued pairs, total Jaccard, tracks at t+1, departures at t,
    #        arrivals at t+1); a class named once stands for all chains
    "persists": ([[1, 2, 3]], [[1, 2, 3]], {"persists": 1}, [[0, 0]], 1.0, [0], "persists", "persists"),
    "persists with one particle swapped": ([[1, 2, 3, 4]], [[1, 2, 3, 5]], {"persists": 1}, [[0, 0]], 3 / 5, [0],
                                           "persists", "persists"),
    "shrinks (loses its end particle)": ([[1, 2, 3, 4]], [[1, 2, 3]], {"shrinks": 1}, [[0, 0]], 3 / 4, [0],
                                         "shrinks", "shrinks"),
    "grows (gains one)": ([[1, 2, 3]], [[1, 2, 3, 4]], {"grows": 1}, [[0, 0]], 3 / 4, [0], "grows", "grows"),
    "splits": ([[1, 2, 3, 4, 5, 6, 7]], [[1, 2, 3, 4], [5, 6, 7]], {"splits": 1}, [[0, 0]], 4 / 7, [0, 1],
               "splits", "splits"),
    "merges": ([[1, 2, 3, 4], [5, 6, 7]], [[1, 2, 3, 4, 5, 6, 7]], {"merges": 1}, [[0, 0]], 4 / 7, [0],
               "merges", "merges"),
    "ends": ([[1, 2, 3], [4, 5, 6]], [[1, 2, 3]], {"persists": 1, "ends": 1}, [[0, 0]], 1.0, [0],
             ["persists", "ends"], "persists"),
    "begins": ([[1, 2, 3]], [[1, 2, 3], [7, 8, 9]], {"persists": 1, "begins": 1}, [[0, 0]], 1.0, [0, 1],
               "persists", ["persists", "begins"]),
    # a-c 4/8, a-d 2/8, b-c 2/8, b-d 2/6: the pairing a-c, b-d is the unique optimum
    "rearranges (2 -> 2 crossing)": ([[1, 2, 3, 4, 5, 6], [7, 8, 9, 10]], [[1, 2, 3, 4, 7, 8], [5, 6, 9, 10]],
                                     {"rearranges": 1}, [[0, 0], [1, 1]], 1 / 2 + 1 / 3, [0, 1],
                                     "rearranges", "rearranges"),
    # a-c 4/8 is the best single pair, but a-d + b-c = 2/7 + 2/7 is the best pairing (b-d unrelated)
    "rearranges (the optimum is not greedy)": ([[1, 2, 3, 4, 5, 6], [7, 8, 9]], [[1, 2, 3, 4, 7, 8], [5, 6, 10]],
                                               {"rearranges": 1}, [[0, 1], [1, 0]], 4 / 7, [1, 0],
                                               "rearranges", "rearranges"),
    "one of three shared: not related": ([[1, 2, 3]], [[3, 4, 5]], {"ends": 1, "begins": 1}, [], 0.0, [1],
                                         "ends", "begins"),
}


@pytest.mark.parametrize("name", TRANSITIONS)
def test_transition_with_known_answer(name):
    before, after, events, pairs, total, tracks_after, departures, arrivals = TRANSITIONS[name]
    tracks = run(before, after)
    assert {c: int(tracks.events[c][0]) for c in CLASSES} == {c: events.get(c, 0) for c in CLASSES}
    assert tracks.continuations[0].pairs.tolist() == pairs
    assert tracks.continuations[0].total_jaccard == pytest.approx(total, rel=1e-15)
    assert column(tracks, "track", 0) == list(range(len(before)))
    assert column(tracks, "track", 1) == tracks_after
    assert column(tracks, "age", 1) == [1 if track < len(before) else 0 for track in tracks_after]
    assert tracks.events["change"][0] == len(after) - len(before)
    assert tracks.events["matching_rate"][0] == len(pairs) / len(before)
    assert column(tracks, "departure", 0) == ([departures] * len(before) if isinstance(departures, str) else departures)
    assert column(tracks, "arrival", 1) == ([arrivals] * len(after) if isinstance(arrivals, str) else arrivals)
    assert column(tracks, "arrival", 0) == ["initial"] * len(before)
    assert column(tracks, "departure", 1) == ["final"] * len(after)


def test_contributions_of_each_class():
    cases = {"splits": ("from_splits", 1), "merges": ("from_merges", -1), "ends": ("from_ends", -1),
             "begins": ("from_begins", 1), "rearranges (2 -> 2 crossing)": ("from_rearranges", 0)}
    for name, (contribution, value) in cases.items():
        tracks = run(*TRANSITIONS[name][:2])
        assert {c: int(tracks.events[c][0]) for c in CONTRIBUTIONS} == {
            c: (value if c == contribution else 0) for c in CONTRIBUTIONS}, name


def test_three_way_split_and_merge_contribute_their_excess():
    split = run([[1, 2, 3, 4, 5, 6, 7, 8, 9]], [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert split.events["splits"][0] == 1 and split.events["from_splits"][0] == 2
    merge = run([[1, 2, 3], [4, 5, 6], [7, 8, 9]], [[1, 2, 3, 4, 5, 6, 7, 8, 9]])
    assert merge.events["merges"][0] == 1 and merge.events["from_merges"][0] == -2


def test_a_pair_sharing_one_of_three_is_related_at_a_lower_overlap():
    assert run([[1, 2, 3]], [[3, 4, 5]]).continuations[0].pairs.size == 0
    tracks = run([[1, 2, 3]], [[3, 4, 5]], min_overlap=0.3)
    assert tracks.events["persists"][0] == 1 and tracks.events["ends"][0] == 0
    assert tracks.continuations[0].pairs.tolist() == [[0, 0]]
    assert tracks.continuations[0].total_jaccard == pytest.approx(1 / 5)
    assert column(tracks, "track", 1) == [0]


def test_two_of_three_shared_is_related_at_the_default():
    assert MIN_OVERLAP == 0.5
    assert run([[1, 2, 3]], [[2, 3, 4]]).events["persists"][0] == 1


def test_tracks_through_a_run():
    tracks = run(
        [[1, 2, 3], [4, 5, 6]],
        [[10, 11, 12], [1, 2, 3, 7], [13, 14, 15]],  # new, grown track 0, new; track 1 ended
        [[1, 2, 3, 7]],
    )
    assert tracks.labels.tolist() == [0.0, 1.0, 2.0]
    assert tracks.rows["track"].tolist() == [0, 1, 2, 0, 3, 0]
    assert tracks.rows["age"].tolist() == [0, 0, 0, 1, 0, 2]
    assert tracks.rows["length"].tolist() == [3, 3, 3, 4, 3, 4]
    assert tracks.rows["arrival"].tolist() == ["initial", "initial", "begins", "grows", "begins", "persists"]
    assert tracks.rows["departure"].tolist() == ["grows", "ends", "ends", "persists", "ends", "final"]
    assert {key: value.tolist() for key, value in tracks.lifetimes.items()} == {
        "track": [0, 1, 2, 3], "first_step": [0, 0, 1, 1], "last_step": [2, 0, 1, 1], "lifetime": [3, 1, 1, 1],
        "censored": [True, False, False, False]}
    assert tracks.survival.tolist() == [1.0, 0.5, 0.5]
    assert tracks.events["matching_rate"].tolist() == [0.5, 1 / 3]
    assert tracks.particle_ids.tolist() == IDS.tolist()
    expected = {1: 3, 2: 3, 3: 3, 4: 1, 5: 1, 6: 1, 7: 2, **{i: 1 for i in range(10, 16)}}
    assert tracks.particle_steps_in_chain.tolist() == [expected.get(i, 0) for i in IDS]


def test_steps_without_chains():
    tracks = run([], [[1, 2, 3]], [], [])
    assert tracks.survival.shape == (4,) and np.isnan(tracks.survival).all()
    assert np.isnan(tracks.events["matching_rate"][[0, 2]]).all() and tracks.events["matching_rate"][1] == 0.0
    assert tracks.events["begins"].tolist() == [1, 0, 0] and tracks.events["ends"].tolist() == [0, 1, 0]
    assert tracks.rows["track"].tolist() == [0] and tracks.rows["departure"].tolist() == ["ends"]


def test_force_chains_results_and_their_documents():
    n = 6
    positions = line([0.0, 0.0], [0.0, 1.98], n)
    walls = [(0, -1, [0.0, 5.0], [0.0, -1.0]), (n - 1, -3, [0.0, -5.0], [0.0, positions[-1, 1] + 1.0])]
    snap = normal_contacts(positions, np.ones(n), chain_pairs(range(n)), np.full(n - 1, 5.0), spectators=n, walls=walls)
    result = find_force_chains(snap)
    assert len(result.chains) == 1
    tracks = track_chains([result, result])
    assert tracks.labels.tolist() == [0.0, 1.0] and tracks.events["persists"].tolist() == [1]
    assert tracks.rows["mean_abs_sigma3"][0] == pytest.approx(np.abs(result.sigma3[:n]).mean(), rel=1e-12)
    document = json.loads(json.dumps({"depth": 0.25, **result.to_json()}))
    from_document = ChainStep.from_document(document, positions=snap.positions)
    from_result = ChainStep.from_result(result, 0.25, positions=snap.positions)
    assert from_document.label == 0.25
    a, b = track_chains([from_document, from_document]), track_chains([from_result, from_result])
    assert a.tracks_csv() == b.tracks_csv()
    assert a.rows["orientation_deg"].tolist() == [90.0, 90.0]
    assert a.rows["centre_y"][0] == pytest.approx(positions[:, 1].mean())


def test_document_labels():
    document = {"chains": [[1, 2, 3]], "particles": {"id": [1, 2, 3, 4], "sigma3": [-1.0, -2.0, -3.0, 0.0]}}
    assert ChainStep.from_document({**document, "timestep": 2000}).label == 2000.0
    assert ChainStep.from_document({**document, "timestep": 2000, "depth": 0.5}).label == 0.5
    assert ChainStep.from_document({**document, "depth": 0.5}, label=7).label == 7.0
    assert ChainStep.from_document({**document, "depth": 0.0}).sigma3.tolist() == [-1.0, -2.0, -3.0, 0.0]
    with pytest.raises(InputError, match="neither a depth nor a timestep"):
        ChainStep.from_document(document)
    with pytest.raises(InputError, match="'chains'"):
        ChainStep.from_document({"depth": 0.0, "particles": {"id": [1]}})


# --- geometry --------------------------------------------------------------------------------------------------------

def geometry(chain_ids, positions, sigma3=None):
    ids = np.arange(1, positions.shape[0] + 1)
    step = ChainStep(0.0, ids, [np.array(c) for c in chain_ids], sigma3=sigma3, positions=positions)
    return track_chains([step, step]).rows


POINTS_2D = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0], [0.0, 3.0],  # 1-4 vertical
                      [1.0, 0.0], [2.0, 0.0], [3.0, 0.0],  # 5-7 along x
                      [5.0, 5.0], [6.0, 4.0], [7.0, 3.0],  # 8-10 down to the right
                      [1.0, -1e-20]])  # 11: from 1, an angle just below 0 (180 - 6e-19 rounds to 180)


@pytest.mark.parametrize("chain, angle", [([1, 2, 3, 4], 90.0), ([4, 3, 2, 1], 90.0), ([5, 6, 7], 0.0),
                                          ([7, 6, 5], 0.0), ([8, 9, 10], 135.0), ([10, 9, 8], 135.0),
                                          ([1, 6, 8], 45.0), ([1, 9, 5], 0.0), ([1, 11], 0.0)])
def test_orientation_of_the_end_to_end_vector(chain, angle):
    assert geometry([chain], POINTS_2D)["orientation_deg"].tolist() == [angle, angle]


def test_centre_in_2d():
    rows = geometry([[1, 2, 3, 4], [5, 6, 7]], POINTS_2D)
    assert rows["centre_x"].tolist() == [0.0, 2.0] * 2 and rows["centre_y"].tolist() == [1.5, 0.0] * 2
    assert np.isnan(rows["centre_z"]).all() and np.isnan(rows["mean_abs_sigma3"]).all()


def test_centre_orientation_and_stress_in_3d():
    positions = np.array([[1.0, 2.0, 0.0], [1.0, 2.0, 1.0], [1.0, 2.0, 2.0],  # along z: no xy direction
                          [0.0, 0.0, 0.0], [1.0, 1.0, 5.0], [2.0, 2.0, 1.0]])
    sigma3 = np.array([-1.0, -2.0, -6.0, 3.0, -3.0, 0.0])
    rows = geometry([[1, 2, 3], [4, 5, 6]], positions, sigma3)
    assert np.isnan(rows["orientation_deg"][0]) and rows["orientation_deg"][1] == pytest.approx(45.0)
    assert [rows["centre_x"][0], rows["centre_y"][0], rows["centre_z"][0]] == [1.0, 2.0, 1.0]
    assert rows["centre_z"][1] == 2.0
    assert rows["mean_abs_sigma3"][:2].tolist() == [3.0, 2.0]


def test_without_positions_geometry_is_nan():
    rows = run([[1, 2, 3]], [[1, 2, 3]]).rows
    for name in ("centre_x", "centre_y", "centre_z", "orientation_deg", "mean_abs_sigma3"):
        assert np.isnan(rows[name]).all()


# --- the result's form -----------------------------------------------------------------------------------------------

def test_columns_csv_and_read_only():
    assert CLASSES == ("ends", "begins", "persists", "grows", "shrinks", "splits", "merges", "rearranges")
    positions = np.random.default_rng(0).random((IDS.shape[0], 2))
    steps = [ChainStep(0.1 * t, IDS, [np.array([1, 2, 3]), np.array([5, 6, 7, 8])], positions=positions)
             for t in range(3)]
    tracks = track_chains(steps)
    assert list(tracks.rows) == ROW_COLUMNS and list(tracks.events) == EVENT_COLUMNS
    assert len({array.shape for array in tracks.rows.values()}) == 1
    text = tracks.tracks_csv()
    assert "\r" not in text and text.endswith("\n") and text.count("\n") == 1 + tracks.rows["step"].shape[0]
    table = list(csv.DictReader(io.StringIO(text)))
    assert list(table[0]) == ROW_COLUMNS
    assert [float(row["centre_x"]) for row in table] == tracks.rows["centre_x"].tolist()  # full precision
    assert [float(row["label"]) for row in table] == tracks.rows["label"].tolist()
    assert math.isnan(float(table[0]["centre_z"]))
    events = list(csv.DictReader(io.StringIO(tracks.events_csv())))
    assert list(events[0]) == EVENT_COLUMNS and len(events) == 2 and events[1]["label_to"] == repr(0.2)
    with pytest.raises(ValueError):
        tracks.rows["track"][0] = 5
    with pytest.raises(ValueError):
        tracks.survival[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        tracks.survival = None


# --- properties against a brute-force reference -------------------------------------------------------------------------

@settings(max_examples=150, deadline=None)
@given(runs())
def test_tracks_ages_lifetimes_and_survival_are_consistent(case):
    steps, min_overlap = case
    tracks = track_chains(steps, min_overlap=min_overlap)
    rows = tracks.rows
    assert sorted(zip(rows["step"].tolist(), rows["chain"].tolist())) == [
        (t, k) for t, step in enumerate(steps) for k in range(len(step.chains))]
    assert rows["length"].tolist() == [len(c) for step in steps for c in step.chains]
    first_seen = list(dict.fromkeys(rows["track"].tolist()))
    assert first_seen == list(range(len(first_seen)))
    for t, continuation in enumerate(tracks.continuations):
        track_at, age_at = column(tracks, "track", t), column(tracks, "age", t)
        track_next, age_next = column(tracks, "track", t + 1), column(tracks, "age", t + 1)
        continued = dict(continuation.pairs.tolist())
        for b in range(len(track_next)):
            a = next((a for a, to in continued.items() if to == b), None)
            assert (track_next[b], age_next[b]) == ((track_at[a], age_at[a] + 1) if a is not None
                                                    else (track_next[b], 0))
            assert (a is None) == (track_next[b] not in track_at)
    count = Counter(rows["track"].tolist())
    life = tracks.lifetimes
    assert life["lifetime"].tolist() == [count[track] for track in life["track"].tolist()]
    assert (life["last_step"] - life["first_step"] + 1).tolist() == life["lifetime"].tolist()
    assert life["censored"].tolist() == (life["last_step"] == len(steps) - 1).tolist()
    if steps[0].chains:
        assert tracks.survival[0] == 1.0 and np.all(np.diff(tracks.survival) <= 0) and tracks.survival[-1] >= 0
    in_chains = Counter(int(i) for step in steps for chain in step.chains for i in chain)
    assert tracks.particle_steps_in_chain.tolist() == [in_chains[i] for i in tracks.particle_ids.tolist()]


@settings(max_examples=100, deadline=None)
@given(runs(), st.randoms(use_true_random=False))
def test_relabelled_particle_order_gives_the_same_tracks(case, random):
    steps, min_overlap = case
    shuffled = []
    for step in steps:
        order = np.array(random.sample(range(step.ids.shape[0]), step.ids.shape[0]), dtype=np.int64)
        shuffled.append(ChainStep(step.label, step.ids[order], step.chains, step.sigma3[order], step.positions[order]))
    a, b = track_chains(steps, min_overlap), track_chains(shuffled, min_overlap)
    assert a.tracks_csv() == b.tracks_csv() and a.events_csv() == b.events_csv()
    assert [c.pairs.tolist() for c in a.continuations] == [c.pairs.tolist() for c in b.continuations]


# --- bad input -------------------------------------------------------------------------------------------------------

def one_line_error(steps, match, **kwargs):
    with pytest.raises(InputError, match=match) as error:
        track_chains(steps, **kwargs)
    assert "\n" not in str(error.value)
    return str(error.value)


@pytest.mark.parametrize("count", [0, 1])
def test_needs_two_steps(count):
    one_line_error([ChainStep(0.0, IDS, [])] * count, f"^tracking needs at least two snapshots, got {count}$")


def test_mismatched_ids_name_both_labels_and_some_ids():
    message = one_line_error([ChainStep(0.25, np.arange(1, 11), []), ChainStep(0.5, [*range(1, 9), 11, 12, 13], [])],
                             "other particle ids")
    assert "label 0.25" in message and "label 0.5" in message
    assert "3 only in step 1 (label 0.5) (11, 12, 13)" in message and "2 only in step 0 (label 0.25) (9, 10)" in message
    message = one_line_error([ChainStep(0.0, np.arange(20), []), ChainStep(1.0, np.arange(20) + 100, [])], "20 only")
    assert "(100, 101, 102, 103, 104, ...)" in message and "(0, 1, 2, 3, 4, ...)" in message


@pytest.mark.parametrize("ids, chains, match", [
    ([1, 2, 2, 3], [[1, 2, 3]], r"step 1 \(label 1.0\): duplicate particle id 2"),
    ([1, 2, 3, 4], [[1, 2, 99]], r"step 1 \(label 1.0\): chain 0 has particle id 99, which is not an id of the step"),
    ([1, 2, 3, 4, 5], [[1, 2, 3], [3, 4, 5]], r"step 1 \(label 1.0\): particle id 3 is in chains 0 and 1"),
    ([1, 2, 3, 4], [[1, 2, 1]], r"step 1 \(label 1.0\): particle id 1 is twice in chain 0"),
])
def test_bad_step(ids, chains, match):
    good = ChainStep(0.0, sorted(set(ids)), [])
    one_line_error([good, ChainStep(1.0, ids, chains)], match)


def test_bad_arrays_and_options():
    with pytest.raises(InputError, match="chain 1 is empty"):
        ChainStep(0.0, IDS, [[1, 2], []])
    with pytest.raises(InputError, match="integer ids"):
        ChainStep(0.0, IDS.astype(float), [])
    with pytest.raises(InputError, match=r"sigma3 must have shape \(20,\)"):
        ChainStep(0.0, IDS, [], sigma3=np.zeros(3))
    with pytest.raises(InputError, match="positions must have shape"):
        ChainStep(0.0, IDS, [], positions=np.zeros((20, 4)))
    one_line_error([ChainStep(0.0, IDS, [])] * 2, "min_overlap must be in", min_overlap=1.5)
    with pytest.raises(TypeError, match="from_document"):
        track_chains([{"chains": []}, {"chains": []}])
