"""Transitions between consecutive steps: related chains, events, their classes, the continuation.

See `analysis.tracking` for the rules.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .steps import Prepared

MIN_OVERLAP = 0.5
"""Default overlap coefficient from which two chains of consecutive steps are related."""

CLASSES = ("ends", "begins", "persists", "grows", "shrinks", "splits", "merges", "rearranges")
"""Event classes, in the order of the rules; a class code is an index into this tuple."""

INITIAL, FINAL = "initial", "final"
"""Arrival class of the chains of step 0, departure class of those of the last step."""

EVENT_COUNT_COLUMNS = ("persists", "grows", "shrinks", "splits", "merges", "ends", "begins", "rearranges")
"""Order of the per-class event counts in `ChainTracks.events` and events.csv."""

CONTRIBUTIONS = ("ends", "begins", "splits", "merges", "rearranges")
"""Classes whose contribution to the change in the number of chains is reported (``from_<class>``)."""

CLASS_NAMES = np.array((*CLASSES, INITIAL, FINAL))

INITIAL_CODE, FINAL_CODE = len(CLASSES), len(CLASSES) + 1

class Continuation(NamedTuple):
    """The continuation of one transition t -> t+1 (the optimal one-to-one pairing).

    Attributes
    ----------
    pairs : (k, 2) int64
        Continued (chain index at t, chain index at t+1), by the first column.
    total_jaccard : float
        Sum of the Jaccard indices of the pairs, the maximised quantity.
    """

    pairs: np.ndarray
    total_jaccard: float

class Transition(NamedTuple):
    """Events and continuation of one transition t -> t+1."""

    departure: np.ndarray  # (C_t,) class code of each chain of step t
    arrival: np.ndarray  # (C_t+1,) class code of each chain of step t+1
    counts: np.ndarray  # (len(CLASSES),) events per class
    contributions: np.ndarray  # (len(CLASSES),) sum of q - p per class
    pairs: np.ndarray  # (k, 2) continued chain indices
    total_jaccard: float

def _related_pairs(before: Prepared, after: Prepared, min_overlap: float) -> tuple[np.ndarray, ...]:
    """The related pairs of chains of two consecutive steps.

    Returns
    -------
    a, b : (E,) int64
        Chain indices at t and t+1, ascending by (a, b).
    jaccard : (E,) float64
    """
    chain_after = after.chain_of_particle[before.particle]
    both = chain_after >= 0
    n_after = max(after.lengths.shape[0], 1)
    key, shared = np.unique(before.chain_of_member[both] * n_after + chain_after[both], return_counts=True)
    a, b = np.divmod(key, n_after)
    length_a, length_b = before.lengths[a], after.lengths[b]
    related = shared / np.minimum(length_a, length_b) >= min_overlap
    jaccard = shared / (length_a + length_b - shared)
    return a[related], b[related], jaccard[related]

def _components(a: np.ndarray, b: np.ndarray, n_before: int, n_after: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Connected components of the bipartite graph of the related pairs (a, b).

    Returns
    -------
    n_components : int
    component_before, component_after : (C_t,), (C_t+1,) int
        Component of each chain of steps t and t+1.
    """
    n = n_before + n_after
    graph = coo_matrix((np.ones(a.shape[0]), (a, n_before + b)), shape=(n, n))
    n_components, component = connected_components(graph, directed=False)
    return n_components, component[:n_before], component[n_before:]

def _classify(p: np.ndarray, q: np.ndarray, growth: np.ndarray) -> np.ndarray:
    """Class code (index into `CLASSES`) of components with p chains at t, q at t+1 and `growth` in total length."""
    single = (p == 1) & (q == 1)
    conditions = {
        "ends": (p == 1) & (q == 0),
        "begins": (p == 0) & (q == 1),
        "persists": single & (growth == 0),
        "grows": single & (growth > 0),
        "shrinks": single & (growth < 0),
        "splits": (p == 1) & (q >= 2),
        "merges": (p >= 2) & (q == 1),
        "rearranges": (p >= 2) & (q >= 2),
    }
    return np.select([conditions[name] for name in CLASSES], np.arange(len(CLASSES)))

def transition_between(before: Prepared, after: Prepared, min_overlap: float) -> Transition:
    """Relations, events and continuation of one transition."""
    a, b, jaccard = _related_pairs(before, after, min_overlap)
    n_components, component_before, component_after = _components(a, b, before.lengths.shape[0],
                                                                   after.lengths.shape[0])
    p = np.bincount(component_before, minlength=n_components)
    q = np.bincount(component_after, minlength=n_components)
    growth = (np.bincount(component_after, weights=after.lengths, minlength=n_components)
              - np.bincount(component_before, weights=before.lengths, minlength=n_components))
    code = _classify(p, q, growth)
    chosen = _continuation(a, b, jaccard, component_before[a], np.minimum(p, q) >= 2)
    return Transition(
        departure=code[component_before],
        arrival=code[component_after],
        counts=np.bincount(code, minlength=len(CLASSES)),
        contributions=np.bincount(code, weights=q - p, minlength=len(CLASSES)).astype(np.int64),
        pairs=np.stack([a[chosen], b[chosen]], axis=1),
        total_jaccard=float(jaccard[chosen].sum()),
    )

def _continuation(a: np.ndarray, b: np.ndarray, jaccard: np.ndarray, component: np.ndarray,
                  crossing: np.ndarray) -> np.ndarray:
    """Indices of the related pairs in a one-to-one pairing of maximal total Jaccard, by chain at t.

    Parameters
    ----------
    a, b, jaccard : (E,)
        Related pairs, see `_related_pairs`.
    component : (E,) int64
        Component of each pair.
    crossing : (K,) bool
        Components with at least two chains on each side.

    Where one side of a component is a single chain, a one-to-one pairing
    makes at most one pair there, so the best is the pair of largest J; only
    the crossing components need an assignment.
    """
    order = np.lexsort((-jaccard, component))
    start = np.flatnonzero(np.diff(component[order], prepend=-1))
    best = order[start]
    needs_assignment = crossing[component[best]]
    bounds = np.append(start, order.shape[0])
    chosen = [best[~needs_assignment]]
    for first, stop in zip(bounds[:-1][needs_assignment], bounds[1:][needs_assignment]):
        pairs = order[first:stop]
        chosen.append(pairs[_assignment(a[pairs], b[pairs], jaccard[pairs])])
    chosen = np.concatenate(chosen)
    return chosen[np.argsort(a[chosen], kind="stable")]

def _assignment(a: np.ndarray, b: np.ndarray, jaccard: np.ndarray) -> np.ndarray:
    """Indices of the pairs (a, b) that `linear_sum_assignment` takes to maximise the sum of J."""
    _, row = np.unique(a, return_inverse=True)
    _, column = np.unique(b, return_inverse=True)
    weight = np.zeros((row.max() + 1, column.max() + 1))
    weight[row, column] = jaccard
    pair = np.full(weight.shape, -1)
    pair[row, column] = np.arange(a.shape[0])
    chosen = pair[linear_sum_assignment(weight, maximize=True)]
    return chosen[chosen >= 0]  # an unrelated pair (weight 0) is no continuation
