"""Known-answer cases for the loop-based chain-tracking reference (analysis.reference.tracking).

Every expected value below is worked out by hand from the tracking rules
(shared s, Jaccard J = s / (|a| + |b| - s), overlap o = s / min(|a|, |b|),
related when s >= 1 and o >= min_overlap) and written out in the test.
"""

import math

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.reference import reference_track_chains

CLASSES = ("persists", "grows", "shrinks", "splits", "merges", "ends", "begins", "rearranges")


def step(label, ids, chains, sigma3=None, positions=None):
    return {"label": label, "ids": ids, "chains": chains, "sigma3": sigma3, "positions": positions}


def two_steps(chains_0, chains_1, ids=None, **kwargs):
    if ids is None:
        ids = sorted({i for c in chains_0 + chains_1 for i in c} | {99})
    return reference_track_chains([step(0.0, ids, chains_0), step(1.0, ids, chains_1)], **kwargs)


def counts(event):
    return {name: event[name] for name in CLASSES if event[name]}


def contributions(event):
    keys = ("from_ends", "from_begins", "from_splits", "from_merges", "from_rearranges")
    return tuple(event[k] for k in keys)


def column(result, key):
    return [row[key] for row in result["rows"]]


def same(a, b):
    """Equality of nested results with NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


# --------------------------------------------------------------------------- the seven classes


def test_unchanged_chain_persists():
    result = two_steps([[1, 2, 3]], [[1, 2, 3]], ids=[1, 2, 3, 4, 5, 6])
    (event,) = result["events"]
    assert counts(event) == {"persists": 1}
    assert event["change"] == 0 and contributions(event) == (0, 0, 0, 0, 0)
    assert event["matching_rate"] == 1.0
    assert event["n_chains_from"] == 1 and event["n_chains_to"] == 1
    assert event["step_from"] == 0 and event["label_from"] == 0.0 and event["label_to"] == 1.0
    assert result["continuations"] == [{"pairs": [(0, 0)], "total_jaccard": 1.0, "unique": True}]
    assert column(result, "track") == [0, 0]
    assert column(result, "age") == [0, 1]
    assert column(result, "length") == [3, 3]
    assert column(result, "arrival") == ["initial", "persists"]
    assert column(result, "departure") == ["persists", "final"]
    assert result["lifetimes"] == [{"first": 0, "last": 1, "lifetime": 2, "censored": True}]
    assert result["survival"] == [1.0, 1.0]
    assert result["particle_steps"] == {1: 2, 2: 2, 3: 2, 4: 0, 5: 0, 6: 0}


def test_swapping_one_particle_still_persists():
    # s = 2, o = 2/3, J = 2 / (3 + 3 - 2) = 1/2; equal lengths.
    result = two_steps([[1, 2, 3]], [[1, 2, 4]])
    assert counts(result["events"][0]) == {"persists": 1}
    assert result["continuations"][0] == {"pairs": [(0, 0)], "total_jaccard": 0.5, "unique": True}


def test_losing_an_end_particle_shrinks():
    # s = 3, o = 1, J = 3/4.
    result = two_steps([[1, 2, 3, 4]], [[1, 2, 3]])
    assert counts(result["events"][0]) == {"shrinks": 1}
    assert result["continuations"][0] == {"pairs": [(0, 0)], "total_jaccard": 0.75, "unique": True}
    assert column(result, "track") == [0, 0]
    assert column(result, "length") == [4, 3]
    assert column(result, "arrival") == ["initial", "shrinks"]
    assert column(result, "departure") == ["shrinks", "final"]


def test_gaining_a_particle_grows():
    result = two_steps([[1, 2, 3]], [[1, 2, 3, 4]])
    assert counts(result["events"][0]) == {"grows": 1}
    assert result["continuations"][0] == {"pairs": [(0, 0)], "total_jaccard": 0.75, "unique": True}
    assert column(result, "departure") == ["grows", "final"]


def check_one_event(result, name, expected_contributions, matching_rate, pairs, total):
    """The transition of `result` is one event of class `name`, with these contributions and this unique continuation."""
    (event,) = result["events"]
    assert counts(event) == {name: 1}
    assert contributions(event) == expected_contributions and event["change"] == sum(expected_contributions)
    assert event["matching_rate"] == matching_rate
    assert result["continuations"][0] == {"pairs": pairs, "total_jaccard": total, "unique": True}


def test_split_in_two():
    # 7 -> 4 + 3: o = 1 for both, J = 4/7 and 3/7; the longer part continues.
    result = two_steps([[1, 2, 3, 4, 5, 6, 7]], [[1, 2, 3, 4], [5, 6, 7]])
    check_one_event(result, "splits", (0, 0, 1, 0, 0), matching_rate=1.0, pairs=[(0, 0)], total=4 / 7)
    assert [column(result, key) for key in ("track", "age", "arrival", "departure")] == [
        [0, 0, 1], [0, 1, 0], ["initial", "splits", "splits"], ["splits", "final", "final"]]
    assert result["lifetimes"] == [
        {"first": 0, "last": 1, "lifetime": 2, "censored": True},
        {"first": 1, "last": 1, "lifetime": 1, "censored": True},
    ]


@pytest.mark.parametrize("halves", [[[1, 2, 3], [4, 5, 6]], [[4, 5, 6], [1, 2, 3]]])
def test_even_split_is_a_tie_broken_to_the_smallest_pair_list(halves):
    # J = 3/6 for each half: [(0, 0)] and [(0, 1)] are both optimal; the
    # reference takes [(0, 0)] whichever half is chain 0.
    result = two_steps([[1, 2, 3, 4, 5, 6]], halves)
    assert result["continuations"][0] == {"pairs": [(0, 0)], "total_jaccard": 0.5, "unique": False}
    assert column(result, "track") == [0, 0, 1]


def test_two_merge():
    # 3 + 4 -> 7: J = 3/7 and 4/7; the longer one continues.
    result = two_steps([[1, 2, 3], [4, 5, 6, 7]], [[1, 2, 3, 4, 5, 6, 7]])
    check_one_event(result, "merges", (0, 0, 0, -1, 0), matching_rate=0.5, pairs=[(1, 0)], total=4 / 7)
    assert [column(result, key) for key in ("track", "age", "departure", "arrival")] == [
        [0, 1, 1], [0, 0, 1], ["merges", "merges", "final"], ["initial", "initial", "merges"]]
    assert result["lifetimes"] == [
        {"first": 0, "last": 0, "lifetime": 1, "censored": False},
        {"first": 0, "last": 1, "lifetime": 2, "censored": True},
    ]
    assert result["survival"] == [1.0, 0.5]


def test_vanishing_chain_ends():
    result = two_steps([[1, 2, 3]], [])
    (event,) = result["events"]
    assert counts(event) == {"ends": 1}
    assert contributions(event) == (-1, 0, 0, 0, 0) and event["change"] == -1
    assert event["matching_rate"] == 0.0
    assert result["continuations"][0] == {"pairs": [], "total_jaccard": 0.0, "unique": True}
    assert column(result, "departure") == ["ends"]
    assert result["lifetimes"] == [{"first": 0, "last": 0, "lifetime": 1, "censored": False}]
    assert result["survival"] == [1.0, 0.0]


def test_new_chain_begins():
    result = two_steps([], [[1, 2, 3]])
    (event,) = result["events"]
    assert counts(event) == {"begins": 1}
    assert contributions(event) == (0, 1, 0, 0, 0) and event["change"] == 1
    assert event["matching_rate"] is None
    assert result["continuations"][0] == {"pairs": [], "total_jaccard": 0.0, "unique": True}
    assert [(r["step"], r["track"], r["age"], r["arrival"], r["departure"]) for r in result["rows"]] == [
        (1, 0, 0, "begins", "final")
    ]
    assert result["lifetimes"] == [{"first": 1, "last": 1, "lifetime": 1, "censored": True}]
    # No track at step 0: survival is 0/0 at every step.
    assert len(result["survival"]) == 2 and all(math.isnan(v) for v in result["survival"])


def test_two_to_two_rearrangement_with_a_unique_optimum():
    # a0 = 1..4, a1 = 5..8 -> b0 = {1, 2, 3, 5, 6}, b1 = {4, 7, 8}.
    # (a0, b0): s = 3, o = 3/4, J = 3/6;  (a0, b1): s = 1, o = 1/3, not related;
    # (a1, b0): s = 2, o = 2/4, J = 2/7;  (a1, b1): s = 2, o = 2/3, J = 2/5.
    # One component (p = 2, q = 2). Matchings: {a0b0, a1b1} = 9/10 beats
    # {a1b0} = 2/7 and every single pair.
    result = two_steps([[1, 2, 3, 4], [5, 6, 7, 8]], [[1, 2, 3, 5, 6], [4, 7, 8]])
    (event,) = result["events"]
    assert counts(event) == {"rearranges": 1}
    assert contributions(event) == (0, 0, 0, 0, 0) and event["change"] == 0
    assert event["matching_rate"] == 1.0
    cont = result["continuations"][0]
    assert cont["pairs"] == [(0, 0), (1, 1)] and cont["unique"] is True
    assert cont["total_jaccard"] == pytest.approx(0.9, abs=1e-15)
    assert column(result, "track") == [0, 1, 0, 1]
    assert column(result, "arrival") == ["initial", "initial", "rearranges", "rearranges"]
    assert column(result, "departure") == ["rearranges", "rearranges", "final", "final"]


def test_two_to_two_rearrangement_tie():
    # Each of a0 = 1..4, a1 = 5..8 gives half to each of b0 = {1, 2, 5, 6},
    # b1 = {3, 4, 7, 8}: all four J = 2/6. Both perfect matchings total 2/3.
    result = two_steps([[1, 2, 3, 4], [5, 6, 7, 8]], [[1, 2, 5, 6], [3, 4, 7, 8]])
    assert counts(result["events"][0]) == {"rearranges": 1}
    cont = result["continuations"][0]
    assert cont["pairs"] == [(0, 0), (1, 1)] and cont["unique"] is False
    assert cont["total_jaccard"] == pytest.approx(2 / 3, abs=1e-15)


def test_one_shared_particle_relates_only_below_one_third():
    # s = 1 between two 3-chains: o = 1/3, J = 1/5.
    chains = ([[1, 2, 3]], [[3, 4, 5]])
    at_half = two_steps(*chains)
    (event,) = at_half["events"]
    assert counts(event) == {"ends": 1, "begins": 1}
    assert contributions(event) == (-1, 1, 0, 0, 0) and event["change"] == 0
    assert event["matching_rate"] == 0.0
    assert at_half["continuations"][0]["pairs"] == []
    assert column(at_half, "track") == [0, 1]
    assert column(at_half, "departure") == ["ends", "final"]
    assert column(at_half, "arrival") == ["initial", "begins"]

    at_03 = two_steps(*chains, min_overlap=0.3)
    assert counts(at_03["events"][0]) == {"persists": 1}
    assert at_03["continuations"][0] == {"pairs": [(0, 0)], "total_jaccard": 0.2, "unique": True}
    assert column(at_03, "track") == [0, 0]


def test_overlap_is_compared_as_a_float_ratio():
    # s = 1, min length 10: o = 1/10, related at min_overlap = 0.1 (the float
    # 0.1 is a hair above 1/10, but 1 / 10 rounds to it).
    result = two_steps([list(range(1, 11))], [[10] + list(range(20, 29))], min_overlap=0.1)
    assert counts(result["events"][0]) == {"persists": 1}


# --------------------------------------------------------------------------- bookkeeping


def test_five_contributions_add_to_the_change():
    # One transition with every class:
    #   a0 = {1, 2, 3}                       -> nothing                    ends
    #   a1 = {10..15}                        -> b0 {10,11} b1 {12,13} b2 {14,15}   splits (q = 3)
    #   a2 = {20,21,22}, a3 = {23,24,25}     -> b3 {20..25}                merges (p = 2)
    #   a4 = {30..33}, a5 = {34..37}         -> b4 {30,31,32} b5 {33,34} b6 {35,36,37}
    #                                            (a4b5, a5b5: s = 1, o = 1/2) rearranges (2 -> 3)
    #   a6 = {40,41,42}                      -> b7 {40,41,42}              persists
    #   nothing                              -> b8 {50, 51}                begins
    # dN = 9 - 7 = 2 = -1 (ends) + 1 (begins) + 2 (splits) - 1 (merges) + 1 (rearranges).
    chains_0 = [[1, 2, 3], [10, 11, 12, 13, 14, 15], [20, 21, 22], [23, 24, 25],
                [30, 31, 32, 33], [34, 35, 36, 37], [40, 41, 42]]
    chains_1 = [[10, 11], [12, 13], [14, 15], [20, 21, 22, 23, 24, 25],
                [30, 31, 32], [33, 34], [35, 36, 37], [40, 41, 42], [50, 51]]
    result = two_steps(chains_0, chains_1)
    (event,) = result["events"]
    assert counts(event) == {name: 1 for name in ("persists", "splits", "merges", "ends", "begins", "rearranges")}
    assert contributions(event) == (-1, 1, 2, -1, 1)
    assert event["change"] == 2 == sum(contributions(event))
    assert event["n_chains_from"] == 7 and event["n_chains_to"] == 9
    # Continuation: split a1 -> b0/b1/b2 ties at J = 1/3 (take b0); merge
    # a2/a3 -> b3 ties at J = 1/2 (take a2); rearrangement a4b4 + a5b6 =
    # 3/4 + 3/4 beats anything using b5 (J = 1/5); persists J = 1.
    cont = result["continuations"][0]
    assert cont["pairs"] == [(1, 0), (2, 3), (4, 4), (5, 6), (6, 7)]
    assert cont["unique"] is False
    assert cont["total_jaccard"] == pytest.approx(1 / 3 + 1 / 2 + 3 / 4 + 3 / 4 + 1, abs=1e-14)
    assert event["matching_rate"] == 5 / 7
    rows_1 = [r for r in result["rows"] if r["step"] == 1]
    assert [r["track"] for r in rows_1] == [1, 7, 8, 2, 4, 9, 5, 6, 10]
    assert [r["age"] for r in rows_1] == [1, 0, 0, 1, 1, 0, 1, 1, 0]
    assert [r["arrival"] for r in rows_1] == ["splits"] * 3 + ["merges"] + ["rearranges"] * 3 + ["persists", "begins"]
    rows_0 = [r for r in result["rows"] if r["step"] == 0]
    assert [r["departure"] for r in rows_0] == [
        "ends", "splits", "merges", "merges", "rearranges", "rearranges", "persists"
    ]
    assert result["survival"] == [1.0, 5 / 7]


def test_survival_lifetimes_and_particle_time_by_hand():
    # Four steps. A = {1,2,3} lives throughout, B = {4,5,6} for steps 0-1,
    # C = {7,8,9} for step 0 only, D = {10,11,12} from step 2.
    A, B, C, D = [1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]
    ids = list(range(1, 14))
    steps = [step(0.0, ids, [A, B, C]), step(0.25, ids, [A, B]), step(0.5, ids, [A, D]), step(0.75, ids, [A, D])]
    result = reference_track_chains(steps)
    assert result["survival"] == [1.0, 2 / 3, 1 / 3, 1 / 3]
    assert result["lifetimes"] == [
        {"first": 0, "last": 3, "lifetime": 4, "censored": True},
        {"first": 0, "last": 1, "lifetime": 2, "censored": False},
        {"first": 0, "last": 0, "lifetime": 1, "censored": False},
        {"first": 2, "last": 3, "lifetime": 2, "censored": True},
    ]
    assert [(r["step"], r["chain"], r["track"], r["age"]) for r in result["rows"]] == [
        (0, 0, 0, 0), (0, 1, 1, 0), (0, 2, 2, 0),
        (1, 0, 0, 1), (1, 1, 1, 1),
        (2, 0, 0, 2), (2, 1, 3, 0),
        (3, 0, 0, 3), (3, 1, 3, 1),
    ]
    assert column(result, "label") == [0.0] * 3 + [0.25] * 2 + [0.5] * 2 + [0.75] * 2
    assert column(result, "arrival") == ["initial"] * 3 + ["persists"] * 2 + ["persists", "begins"] + ["persists"] * 2
    assert column(result, "departure") == (
        ["persists", "persists", "ends", "persists", "ends", "persists", "persists", "final", "final"]
    )
    assert [e["step_from"] for e in result["events"]] == [0, 1, 2]
    assert [e["change"] for e in result["events"]] == [-1, 0, 0]
    assert [e["matching_rate"] for e in result["events"]] == [2 / 3, 0.5, 1.0]
    assert result["particle_steps"] == {
        1: 4, 2: 4, 3: 4, 4: 2, 5: 2, 6: 2, 7: 1, 8: 1, 9: 1, 10: 2, 11: 2, 12: 2, 13: 0
    }


def test_a_track_broken_by_a_split_does_not_come_back():
    # Step 1 splits A evenly (tie, track 0 goes to chain 0 = {4,5,6}); at step 2
    # only {1,2,3} remains: it carries track 1, track 0 has ended.
    ids = list(range(1, 7))
    steps = [step(0, ids, [[1, 2, 3, 4, 5, 6]]), step(1, ids, [[4, 5, 6], [1, 2, 3]]), step(2, ids, [[1, 2, 3]])]
    result = reference_track_chains(steps)
    assert column(result, "track") == [0, 0, 1, 1]
    assert result["survival"] == [1.0, 1.0, 0.0]
    assert result["lifetimes"][0] == {"first": 0, "last": 1, "lifetime": 2, "censored": False}


def test_particle_order_and_id_names_do_not_matter():
    ids = [1, 2, 3, 4, 5, 6, 7]
    pos = {1: [0.0, 0.0], 2: [1.0, 0.5], 3: [2.0, 1.5], 4: [3.0, 1.0], 5: [4.0, 4.0], 6: [0.5, 3.0], 7: [9.0, 9.0]}
    sig = {1: -1.0, 2: -2.0, 3: -4.0, 4: 0.5, 5: -8.0, 6: -3.0, 7: 0.0}
    chains = [[[1, 2, 3, 4, 5], [6, 7]], [[1, 2, 3], [4, 5, 6]]]

    def build(order, rename):
        return [
            step(
                float(t),
                [rename[i] for i in order],
                [[rename[i] for i in c] for c in chains[t]],
                [sig[i] for i in order],
                [pos[i] for i in order],
            )
            for t in range(2)
        ]

    identity = {i: i for i in ids}
    base = reference_track_chains(build(ids, identity))
    shuffled = reference_track_chains(build([5, 3, 7, 1, 6, 2, 4], identity))
    assert same(base, shuffled)
    rename = {1: 70, 2: 11, 3: 42, 4: 5, 5: 3, 6: 1000, 7: 8}
    renamed = reference_track_chains(build([4, 6, 1, 2, 7, 3, 5], rename))
    assert same({k: v for k, v in base.items() if k != "particle_steps"},
                {k: v for k, v in renamed.items() if k != "particle_steps"})
    assert renamed["particle_steps"] == {rename[i]: n for i, n in base["particle_steps"].items()}
    # a0 = {1..5}, a1 = {6, 7} -> b0 = {1, 2, 3}, b1 = {4, 5, 6}: a0b0 (s = 3, o = 1,
    # J = 3/5), a0b1 (s = 2, o = 2/3, J = 1/3), a1b1 (s = 1, o = 1/2, J = 1/4):
    # one 2 -> 2 component; best a0b0 + a1b1 = 0.85.
    assert counts(base["events"][0]) == {"rearranges": 1}
    assert base["continuations"][0]["pairs"] == [(0, 0), (1, 1)]
    assert base["continuations"][0]["total_jaccard"] == pytest.approx(0.85, abs=1e-15)
    assert base["continuations"][0]["unique"] is True


def test_numpy_arrays_are_accepted():
    chains_0, chains_1 = [[1, 2, 3, 4]], [[1, 2, 3], [4, 5]]
    sig = [-1.0, -2.0, -3.0, -4.0, -5.0]
    pos = [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0], [0.0, 3.0], [1.0, 3.0]]
    lists = reference_track_chains(
        [step(0.0, [1, 2, 3, 4, 5], chains_0, sig, pos), step(1.0, [1, 2, 3, 4, 5], chains_1, sig, pos)]
    )
    arrays = reference_track_chains(
        [
            step(np.float64(0.0), np.arange(1, 6), [np.array(c, dtype=np.int64) for c in chains_0], np.array(sig), np.array(pos)),
            step(np.float64(1.0), np.arange(1, 6), [np.array(c, dtype=np.int64) for c in chains_1], np.array(sig), np.array(pos)),
        ]
    )
    assert same(lists, arrays)
    assert all(type(k) is int for k in arrays["particle_steps"])


# --------------------------------------------------------------------------- geometry


def _orientation(coords, chain):
    ids = list(range(1, len(coords) + 1))
    result = reference_track_chains([step(0.0, ids, [chain], None, coords), step(1.0, ids, [], None, coords)])
    return result["rows"][0]["orientation_deg"]


def test_vertical_chain_and_its_reverse_are_at_90_degrees():
    coords = [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]
    assert _orientation(coords, [1, 2, 3]) == 90.0
    assert _orientation(coords, [3, 2, 1]) == 90.0


@pytest.mark.parametrize(
    "end, expected",
    [([1.0, 1.0], 45.0), ([-1.0, -1.0], 45.0), ([-1.0, 1.0], 135.0), ([1.0, -1.0], 135.0),
     ([1.0, 0.0], 0.0), ([-1.0, 0.0], 0.0), ([-1.0, -0.0], 0.0)],
)
def test_orientation_is_in_0_180(end, expected):
    # Only the first and last members count, not the middle one.
    coords = [[0.0, 0.0], [5.0, -7.0], end]
    assert _orientation(coords, [1, 2, 3]) == pytest.approx(expected, abs=1e-12)


def test_orientation_undefined_without_xy_extent():
    assert math.isnan(_orientation([[2.0, 3.0]], [1]))
    assert math.isnan(_orientation([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [1, 2]))
    assert _orientation([[0.0, 0.0, 0.0], [1.0, 1.0, 5.0]], [1, 2]) == pytest.approx(45.0)
    # Closed loop: last member at the first's xy position.
    assert math.isnan(_orientation([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], [1, 2, 3]))


def test_centre_and_mean_abs_sigma3_by_hand():
    # ids listed out of order: values are looked up by id.
    ids = [3, 1, 2, 4]
    positions = [[4.0, 6.0], [0.0, 0.0], [2.0, 0.0], [8.0, 8.0]]  # ids 3, 1, 2, 4
    sigma3 = [1.5, -3.0, -6.0, -100.0]
    steps = [step(0.0, ids, [[1, 2, 3]], sigma3, positions), step(1.0, ids, [[1, 2, 3]], None, None)]
    result = reference_track_chains(steps)
    first, second = result["rows"]
    # centre ((0 + 2 + 4) / 3, (0 + 0 + 6) / 3) = (2, 2); mean |sigma3| = (3 + 6 + 1.5) / 3.
    assert (first["centre_x"], first["centre_y"]) == (2.0, 2.0)
    assert math.isnan(first["centre_z"])
    assert first["mean_abs_sigma3"] == 3.5
    # 1 -> 3 is (4, 6): atan2(6, 4).
    assert first["orientation_deg"] == pytest.approx(math.degrees(math.atan2(6.0, 4.0)), abs=1e-12)
    for key in ("centre_x", "centre_y", "centre_z", "mean_abs_sigma3", "orientation_deg"):
        assert math.isnan(second[key])


def test_centre_in_3d():
    ids = [1, 2]
    positions = [[1.0, 2.0, 3.0], [3.0, 4.0, 5.0]]
    result = reference_track_chains([step(0.0, ids, [[1, 2]], [-2.0, -4.0], positions), step(1.0, ids, [], None, None)])
    (row,) = result["rows"]
    assert (row["centre_x"], row["centre_y"], row["centre_z"]) == (2.0, 3.0, 4.0)
    assert row["mean_abs_sigma3"] == 3.0
    assert row["orientation_deg"] == pytest.approx(45.0)


def test_row_keys_and_order():
    result = two_steps([[1, 2], [3, 4]], [[3, 4], [1, 2]])
    assert list(result["rows"][0]) == [
        "step", "label", "chain", "track", "age", "length", "arrival", "departure",
        "centre_x", "centre_y", "centre_z", "mean_abs_sigma3", "orientation_deg",
    ]
    assert [(r["step"], r["chain"], r["track"]) for r in result["rows"]] == [(0, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 0)]
    assert result["continuations"][0]["pairs"] == [(0, 1), (1, 0)]
    assert set(result["events"][0]) == {
        "step_from", "label_from", "label_to", "n_chains_from", "n_chains_to", *CLASSES,
        "from_ends", "from_begins", "from_splits", "from_merges", "from_rearranges", "change", "matching_rate",
    }


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("n", [0, 1])
def test_fewer_than_two_snapshots(n):
    steps = [step(0.0, [1], [])] * n
    with pytest.raises(InputError) as info:
        reference_track_chains(steps)
    assert str(info.value) == f"tracking needs at least two snapshots, got {n}"


def test_different_id_sets_name_both_labels_and_the_difference():
    with pytest.raises(InputError) as info:
        reference_track_chains([step(0.0, [1, 2, 3, 4], []), step(0.5, [5, 2, 1], [])])
    assert str(info.value) == (
        "step label 0.5 has a different id set from step label 0.0: "
        "2 ids only in step label 0.0 (3, 4), 1 id only in step label 0.5 (5)"
    )


def test_different_id_sets_list_at_most_five_of_each():
    with pytest.raises(InputError) as info:
        reference_track_chains([step(0.0, list(range(10)), []), step(1.0, list(range(20, 27)), [])])
    message = str(info.value)
    assert "\n" not in message
    assert "10 ids only in step label 0.0 (0, 1, 2, 3, 4, ...)" in message
    assert "7 ids only in step label 1.0 (20, 21, 22, 23, 24, ...)" in message


def test_a_different_id_order_is_fine():
    result = reference_track_chains([step(0.0, [1, 2, 3], [[1, 2]]), step(1.0, [3, 1, 2], [[1, 2]])])
    assert counts(result["events"][0]) == {"persists": 1}


@pytest.mark.parametrize("where", [0, 1])
def test_duplicate_ids(where):
    steps = [step(0.0, [1, 2, 3], []), step(1.0, [1, 2, 3], [])]
    steps[where]["ids"] = [1, 2, 2, 3]
    with pytest.raises(InputError) as info:
        reference_track_chains(steps)
    assert str(info.value) == f"step label {float(where)}: duplicate particle id 2"


def test_chain_member_not_an_id():
    with pytest.raises(InputError) as info:
        reference_track_chains([step(0.0, [1, 2, 3], []), step(1.0, [1, 2, 3], [[1, 9]])])
    assert str(info.value) == "step label 1.0: chain 0 member 9 is not a particle id of the step"


def test_particle_in_two_chains():
    with pytest.raises(InputError) as info:
        reference_track_chains([step(0.25, [1, 2, 3], [[1, 2], [2, 3]]), step(1.0, [1, 2, 3], [])])
    assert str(info.value) == "step label 0.25: particle id 2 is in two chains (0 and 1)"


def test_particle_twice_in_one_chain():
    with pytest.raises(InputError) as info:
        reference_track_chains([step(0.0, [1, 2, 3], [[1, 2, 1]]), step(1.0, [1, 2, 3], [])])
    assert str(info.value) == "step label 0.0: particle id 1 appears twice in chain 0"


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"sigma3": [1.0, 2.0]}, "sigma3 has 2 values for 3 particle ids"),
        ({"positions": [[0.0, 0.0]] * 2}, "positions has 2 rows for 3 particle ids"),
        ({"positions": [[0.0]] * 3}, "positions must have 2 or 3 columns"),
        ({"positions": [[0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0]]}, "positions must have 2 or 3 columns"),
        ({"ids": [1, 2.5, 3]}, "is not an integer id"),
        ({"ids": [1, True, 3]}, "is not an integer id"),
        ({"chains": [["a"]]}, "is not an integer id"),
        ({"sigma3": [1.0, "x", 2.0]}, "is not a number"),
        ({"label": "late"}, "is not a number"),
    ],
)
def test_malformed_step(change, fragment):
    steps = [step(0.0, [1, 2, 3], []), step(1.0, [1, 2, 3], [])]
    steps[1].update(change)
    with pytest.raises(InputError, match=fragment):
        reference_track_chains(steps)


@pytest.mark.parametrize("key", ["label", "ids", "chains"])
def test_missing_key(key):
    steps = [step(0.0, [1, 2, 3], []), step(1.0, [1, 2, 3], [])]
    del steps[0][key]
    with pytest.raises(InputError, match=f"step 0: missing key '{key}'"):
        reference_track_chains(steps)


def test_optional_keys_may_be_absent():
    steps = [{"label": 0.0, "ids": [1, 2], "chains": [[1, 2]]}, {"label": 1.0, "ids": [1, 2], "chains": [[1, 2]]}]
    result = reference_track_chains(steps)
    assert math.isnan(result["rows"][0]["centre_x"]) and math.isnan(result["rows"][0]["mean_abs_sigma3"])


def test_not_a_list_of_steps():
    with pytest.raises(InputError):
        reference_track_chains(None)
    with pytest.raises(InputError):
        reference_track_chains([step(0.0, [1], []), "step"])


# --------------------------------------------------------------------------- tie rule


def test_tie_between_matchings_of_different_sizes():
    # a0 = {10, 12}, a1 = {1, 3, 6}, a2 = {2, 7, 11} -> b0 = {2, 7, 10}, b1 = {9, 11}, b2 = {5}.
    # a0b0: s = 1, o = 1/2, J = 1/4; a2b0: s = 2, o = 2/3, J = 1/2;
    # a2b1: s = 1, o = 1/2, J = 1/4; a1 and b2 are alone (ends, begins).
    # {a0b0, a2b1} and {a2b0} both total 1/2; [(0, 0), (2, 1)] < [(2, 0)].
    chains_0 = [[10, 12], [6, 1, 3], [11, 2, 7]]
    chains_1 = [[2, 7, 10], [11, 9], [5]]
    result = two_steps(chains_0, chains_1)
    (event,) = result["events"]
    assert counts(event) == {"rearranges": 1, "ends": 1, "begins": 1}
    assert contributions(event) == (-1, 1, 0, 0, 0) and event["change"] == 0
    assert result["continuations"][0] == {"pairs": [(0, 0), (2, 1)], "total_jaccard": 0.5, "unique": False}
    # The matching rate and the tracks depend on the tie choice here.
    assert event["matching_rate"] == 2 / 3
    assert column(result, "track") == [0, 1, 2, 0, 2, 3]


def _all_matchings_brute_force(chains_0, chains_1, min_overlap):
    """Every one-to-one set of related pairs over the whole transition (no components)."""
    import itertools
    from fractions import Fraction

    related = {}
    for a, ca in enumerate(chains_0):
        for b, cb in enumerate(chains_1):
            s = len(set(ca) & set(cb))
            if s >= 1 and s / min(len(ca), len(cb)) >= min_overlap:
                related[(a, b)] = Fraction(s, len(ca) + len(cb) - s)
    pairs = sorted(related)
    out = []
    for k in range(len(pairs) + 1):
        for sub in itertools.combinations(pairs, k):
            if len({a for a, _ in sub}) == k and len({b for _, b in sub}) == k:
                out.append((sum((related[p] for p in sub), Fraction(0)), sorted(sub)))
    return out


@pytest.mark.parametrize("min_overlap", [0.5, 0.3])
def test_component_search_agrees_with_a_global_brute_force(min_overlap):
    # The lexicographically smallest optimal list is chosen component by
    # component; over the whole transition it must be the same list.
    import random

    rng = random.Random(12345)
    ids = list(range(1, 13))

    def random_chains():
        perm = ids[:]
        rng.shuffle(perm)
        chains, pos = [], 0
        for _ in range(rng.randint(0, 4)):
            n = rng.randint(1, 5)
            if pos + n > len(perm):
                break
            chains.append(perm[pos:pos + n])
            pos += n
        return chains

    for _ in range(300):
        chains_0, chains_1 = random_chains(), random_chains()
        result = two_steps(chains_0, chains_1, ids=ids, min_overlap=min_overlap)
        matchings = _all_matchings_brute_force(chains_0, chains_1, min_overlap)
        best = max(total for total, _ in matchings)
        optimal = sorted(m for total, m in matchings if float(best - total) <= 1e-12)
        cont = result["continuations"][0]
        assert cont["pairs"] == optimal[0]
        assert cont["unique"] == (len(optimal) == 1)
        assert cont["total_jaccard"] == pytest.approx(float(best), abs=1e-14)
        (event,) = result["events"]
        assert event["change"] == sum(contributions(event)) == len(chains_1) - len(chains_0)
        assert sum(event[name] for name in ("persists", "grows", "shrinks", "splits", "ends")) + event["merges"] \
            + event["rearranges"] <= len(chains_0)
