"""The force-chain finder: strong network (eq. 5), links (eqs. 6-7), walks (Section V).

The exact rules, the project's reading of Section V, are on the documentation's page
"How chains are found" (docs/method/finding.md); each function below cites the step it implements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import periodic_lengths
from .lib.kernels import exact_sum, link_contacts, sort_links, walk_kernel
from .snapshot import Snapshot


def cos_alpha(alpha: float) -> float:
    """cos(alpha) of the search angle, eqs. (6)-(7); exactly 0 at 90 degrees.

    Raises
    ------
    ValueError
        Unless 0 <= alpha <= 90 (degrees).
    """
    if not 0.0 <= alpha <= 90.0:
        raise ValueError(f"alpha must be between 0 and 90 degrees, got {alpha}")
    return 0.0 if alpha == 90.0 else math.cos(math.radians(alpha))


def strong_network(sigma3: np.ndarray, region: np.ndarray | None = None) -> np.ndarray:
    """Highly stressed particles, eq. (5): |sigma3_i| > mean over all N of |sigma3| (strict).

    Parameters
    ----------
    sigma3 : (N,) float64
        Minor principal stress, tension positive.
    region : (N,) bool, optional
        Take the mean over these particles only; the others are never
        highly stressed.

    Returns
    -------
    (N,) bool
    """
    magnitude = np.abs(sigma3)
    if region is None:
        return magnitude > mean_magnitude(sigma3)
    return region & (magnitude > mean_magnitude(sigma3[region]))


def mean_magnitude(sigma3: np.ndarray) -> float:
    """(1/N) sum |sigma3|, the eq. (5) threshold, from the correctly rounded sum.

    A correctly rounded sum (as `math.fsum`) does not depend on summation
    order, so equal stresses (a uniform lattice) are never above their mean.
    """
    return exact_sum(np.abs(sigma3)) / sigma3.shape[0]


@dataclass(frozen=True)
class Links:
    """Linked contacts between highly stressed particles (eqs. 6-7), both ways.

    Every link (P, D) appears twice, once from each end, sorted by source so
    that the links of P are ``target[start[P]:start[P + 1]]``; within them,
    the backward side first, then the forward side from ``middle[P]`` on,
    each best-first (|cos| descending, ties by id ascending).

    Attributes
    ----------
    start : (N + 1,) int64
        CSR offsets by source particle index.
    target : (2L,) int64
        Index of the particle D linked to the source P.
    cosine : (2L,) float64
        |cos(l_PD, v_P)|, clipped to 1: how well D lies on P's chain axis.
    side : (2L,) int8
        sign(l_PD . v_P), +1 (forward) or -1 (backward) from P.
    back_side : (2L,) int8
        sign(l_DP . v_D): the side of D on which P lies.
    middle : (N,) int64
        Index of the first forward link of each particle.
    """

    start: np.ndarray
    target: np.ndarray
    cosine: np.ndarray
    side: np.ndarray
    back_side: np.ndarray
    middle: np.ndarray

    @property
    def count(self) -> int:
        """Number of links L (each counted once)."""
        return self.target.shape[0] // 2


def find_links(snapshot: Snapshot, direction: np.ndarray, candidate: np.ndarray, alpha: float) -> Links:
    """Links of eqs. (6)-(7) between candidate particles in contact.

    A particle-particle contact (A, B) with both ends candidates (highly
    stressed, defined direction) is a link when |cos(l, v_A)| > cos(alpha)
    and |cos(l, v_B)| > cos(alpha), l = X_B - X_A the branch vector (minimum
    image). Wall contacts never link.

    Parameters
    ----------
    snapshot : Snapshot
    direction : (N, d) float64
        Unit sigma3 axes v.
    candidate : (N,) bool
        Highly stressed particles with a defined direction.
    alpha : float, degrees
        Search angle, 0 <= alpha <= 90.
    """
    start, target, cosine, side, back_side, _ = link_contacts(
        snapshot.positions, snapshot.pairs, direction, candidate, cos_alpha(alpha), periodic_lengths(snapshot)
    )
    target, cosine, side, back_side, middle = sort_links(start, target, cosine, side, back_side, snapshot.ids)
    return Links(start=start, target=target, cosine=cosine, side=side, back_side=back_side, middle=middle)


def start_order(sigma3: np.ndarray, ids: np.ndarray, links: Links) -> np.ndarray:
    """Walk start particles (Section V, step 4a) in visiting order.

    The start candidates are the highly stressed particles with a defined
    direction; only those with at least one link are returned (any other
    walk stops at one particle), by |sigma3| descending, ties by id
    ascending.
    """
    index = np.flatnonzero(np.diff(links.start) > 0)
    if np.any(np.diff(ids[index]) <= 0):
        index = index[np.argsort(ids[index], kind="stable")]
    # A stable sort keeps the id order among equal |sigma3|.
    return index[np.argsort(-np.abs(sigma3[index]), kind="stable")]


@dataclass(frozen=True)
class Walks:
    """Accepted chains of `walk_chains`.

    Attributes
    ----------
    chain_id : (N,) int64
        Chain index of each particle, -1 for none.
    members : (C,) int64
        Particle indices of all chains, chain after chain, each ordered from
        the far end of its backward walk to the far end of its forward walk.
    offsets : (n_chains + 1,) int64
        Chain k is ``members[offsets[k]:offsets[k + 1]]``.
    """

    chain_id: np.ndarray
    members: np.ndarray
    offsets: np.ndarray


def walk_chains(links: Links, order: np.ndarray, min_length: int = 3) -> Walks:
    """Section V, step 4: grow a chain from each start particle, both ways.

    From the start A the walk first goes to the side l . v_A > 0 as far as
    it can, then from A to the side l . v_A < 0. At P, reached from Q, the
    next particle D is linked to P, not in an accepted chain nor in this
    walk, and on the far side of P from Q; among several, the largest
    |cos(l_PD, v_P)| wins, ties to the smallest id. A walk of at least
    `min_length` particles is a chain; a shorter one is discarded and its
    particles stay available.

    Parameters
    ----------
    links : Links
    order : (S,) int64
        Start particles in visiting order (`start_order`).
    min_length : int
        Minimum number of particles in a chain (3, Section IV).
    """
    chain_id, members, offsets, n_chains = walk_kernel(
        links.start, links.middle, links.target, links.back_side, order, min_length
    )
    return Walks(chain_id=chain_id, members=members, offsets=offsets[: n_chains + 1].copy())


def cluster_chains(links: Links, order: np.ndarray, min_length: int = 3) -> Walks:
    """Branching chains: every connected cluster of linked particles is one chain.

    The ``branching="all"`` reading (as the Force-Chain Finder of Ejtehadi et
    al., Comput. Phys. Commun. 297, 109070 (2024), does): no walk, no
    far-side rule, branches and loops included; a cluster of at least
    `min_length` particles is a chain. Chains are numbered, and their
    members listed, in the start order (|sigma3| descending, ties by id).

    Parameters
    ----------
    links : Links
    order : (S,) int64
        The linked particles in start order (`start_order`).
    min_length : int
    """
    n = links.start.shape[0] - 1
    from scipy.sparse import (
        csr_matrix,  # only --branching all needs SciPy: the default path starts without it
    )
    from scipy.sparse.csgraph import connected_components

    graph = csr_matrix((np.ones(links.target.shape[0], dtype=np.int8), links.target, links.start), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    size = np.bincount(labels)
    kept = order[size[labels[order]] >= min_length]
    clusters, first_seen = np.unique(labels[kept], return_index=True)
    rank = np.empty(labels.max() + 1 if n else 0, dtype=np.int64)
    rank[clusters[np.argsort(first_seen)]] = np.arange(clusters.size)
    chain_of_kept = rank[labels[kept]]
    members = kept[np.argsort(chain_of_kept, kind="stable")]
    chain_id = np.full(n, -1, dtype=np.int64)
    chain_id[kept] = chain_of_kept
    offsets = np.zeros(clusters.size + 1, dtype=np.int64)
    np.cumsum(np.bincount(chain_of_kept, minlength=clusters.size), out=offsets[1:])
    return Walks(chain_id=chain_id, members=members, offsets=offsets)
