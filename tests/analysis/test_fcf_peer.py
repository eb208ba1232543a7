"""Against the peer Force-Chain Finder's own results on the shared LIGGGHTS dataset (alpha = pi/4).

README, "Against the Force-Chain Finder": the peer follows every branch (our
``branching="all"``), works in 3D, and in practice lets every particle link,
not only the strong network. With the same three choices we find its chains;
with the paper's mean filter, its chains contain particles that are not
highly stressed.
"""

import csv

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.io.liggghts import read_liggghts

from tests.support import SHARED_DATA
pytestmark = pytest.mark.data
STEPS = (500, 1000, 1500, 2000, 2500, 3000, 3500, 4000)


def peer(step):
    rows = list(csv.DictReader(open(SHARED_DATA / "fcf-alpha-pi-4" / f"forceChains_{step}.csv")))
    return {int(r["LiggghtsId"]) for r in rows}, {int(r["LiggghtsId"]): float(r["minorStress"]) for r in rows}


def snapshot(step):
    return read_liggghts(SHARED_DATA / f"compress{step}.liggghts", SHARED_DATA / f"pair{step}.txt")


@pytest.mark.parametrize("step", STEPS)
def test_branching_all_without_the_mean_filter_finds_the_peer_chains(step):
    members, _ = peer(step)
    result = find_force_chains(snapshot(step), alpha=45.0, branching="all", mean_filter=False)
    ours = {int(i) for chain in result.chains for i in chain}
    jaccard = len(ours & members) / len(ours | members)
    assert jaccard >= (1.0 if step <= 1000 else 0.85), jaccard


def test_the_peer_puts_weak_particles_in_chains():
    members, _ = peer(4000)
    snap = snapshot(4000)
    result = find_force_chains(snap, alpha=45.0)
    strong = set(snap.ids[result.high_stress].tolist())
    assert len(members - strong) > 0.25 * len(members)  # 98 of 275: no eq. (5) filter in practice
    assert len(members) > 1.8 * result.stats["n_in_chains"]


@pytest.mark.parametrize("step", (2000, 4000))
def test_sigma3_agrees_with_the_peer(step):
    _, minor = peer(step)
    snap = snapshot(step)
    result = find_force_chains(snap)
    index = {int(i): k for k, i in enumerate(snap.ids)}
    ratio = np.array([value / result.sigma3[index[i]] for i, value in minor.items()])
    assert abs(np.median(ratio) - 1) < 2e-3 and np.percentile(ratio, 5) > 0.97
