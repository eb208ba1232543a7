"""The fast chain tracking (`analysis.tracking`) against the independent plain-loop one (`analysis.reference.tracking`).

On hypothesis-generated runs both must give the same events, contributions,
classes of every chain and optimal total Jaccard at every transition, the
same geometry of every chain, and, where every transition's optimal
continuation is unique (the rules leave the choice among equal optima open),
the same tracks, ages, lifetimes, survival and matching rates.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from tests.support.strategies import runs

from analysis.tracking import track_chains
from analysis.reference import reference_track_chains

COUNTS = ("persists", "grows", "shrinks", "splits", "merges", "ends", "begins", "rearranges",
          "from_ends", "from_begins", "from_splits", "from_merges", "from_rearranges", "change",
          "n_chains_from", "n_chains_to")
ALWAYS = ("step", "chain", "length", "arrival", "departure")
IF_UNIQUE = ("track", "age")
GEOMETRY = ("centre_x", "centre_y", "centre_z", "mean_abs_sigma3", "orientation_deg")


def as_reference_steps(steps):
    return [{"label": step.label, "ids": step.ids, "chains": step.chains, "sigma3": step.sigma3,
             "positions": step.positions} for step in steps]


def same_float(a: float, b: float, tolerance: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tolerance * max(1.0, abs(b))


@settings(max_examples=300, deadline=None)
@given(runs())
def test_fast_tracking_equals_the_reference(case):
    steps, min_overlap = case
    fast = track_chains(steps, min_overlap=min_overlap)
    reference = reference_track_chains(as_reference_steps(steps), min_overlap=min_overlap)
    for t, event in enumerate(reference["events"]):
        assert {key: int(fast.events[key][t]) for key in COUNTS} == {key: event[key] for key in COUNTS}
        assert fast.continuations[t].total_jaccard == pytest.approx(reference["continuations"][t]["total_jaccard"],
                                                                    abs=1e-12)
    assert len(fast.rows["step"]) == len(reference["rows"])
    for k, row in enumerate(reference["rows"]):
        assert {key: fast.rows[key][k].item() for key in ALWAYS} == {key: row[key] for key in ALWAYS}
        for key in GEOMETRY:
            assert same_float(float(fast.rows[key][k]), row[key], 1e-9), (key, fast.rows[key][k], row[key])
    steps_in_chain = dict(zip(fast.particle_ids.tolist(), fast.particle_steps_in_chain.tolist()))
    assert steps_in_chain == reference["particle_steps"]
    if all(entry["unique"] for entry in reference["continuations"]):
        for t, entry in enumerate(reference["continuations"]):
            assert sorted(map(tuple, fast.continuations[t].pairs.tolist())) == [tuple(p) for p in entry["pairs"]]
            rate = reference["events"][t]["matching_rate"]
            assert same_float(float(fast.events["matching_rate"][t]), math.nan if rate is None else rate, 1e-15)
        for k, row in enumerate(reference["rows"]):
            assert {key: int(fast.rows[key][k]) for key in IF_UNIQUE} == {key: row[key] for key in IF_UNIQUE}
        lifetimes = [{"first": int(first), "last": int(last), "lifetime": int(life), "censored": bool(censored)}
                     for first, last, life, censored in zip(fast.lifetimes["first_step"], fast.lifetimes["last_step"],
                                                             fast.lifetimes["lifetime"], fast.lifetimes["censored"])]
        assert lifetimes == reference["lifetimes"]
        np.testing.assert_allclose(fast.survival, reference["survival"], rtol=0, atol=1e-15)
