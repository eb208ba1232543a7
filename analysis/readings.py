"""Other readings of Section V of Peters et al. (2005): step 3 applied, start orders, banded eq. (5).

The default finder (`analysis.finder.find_force_chains` with ``step3="walk"``,
``start="stress"``, ``strong_bands=1``) is the project's reading of the paper
("How chains are found", docs/method/finding.md). The functions here implement the
alternatives that the text also allows, so that their effect on the chains
can be measured:

* ``step3``: the paper's step 3 ("filter out all particles that are not in
  contact with any other highly stressed particles, and all particles that
  are only in contact with one other highly stressed particle") applied
  before the walk, once (``"literal"``), until nothing changes
  (``"fixed-point"``), or counting only the neighbours linked by eqs. (6)-(7)
  (``"linked"``); `step3_candidates`.
* ``start``: the order in which step 4(a) chooses start particles
  (`reorder_starts`).
* ``strong_bands``: the eq. (5) mean taken per horizontal band of the bed
  rather than over all particles (`banded_strong_network`).

Eq. (1)'s volume rule (``volume``, computed in `analysis.stress`) is recorded
like them (`volume_reading`): the paper's "V is the volume of the particle"
read for 2D disks as a sphere's, V = 4/3 pi r^3, rather than a disk's,
V = pi r^2 t, is another reading of the same data.

SI units: positions in m, stresses in Pa (N/m per unit thickness in 2D),
tension positive.
"""

from __future__ import annotations

import numbers

import numpy as np

from .chains import Links, find_links, mean_magnitude
from .snapshot import Snapshot

STEP3 = ("walk", "literal", "fixed-point", "linked")
"""Readings of Section V step 3; ``"walk"`` (the default) leaves it to the walk."""
START = ("stress", "id", "random")
"""Start orders of Section V step 4(a); ``"stress"`` (|sigma3| descending) is the default."""
VOLUMES = ("disk", "sphere")
"""Volume rules of eq. (1) that can be asked for (`analysis.stress.particle_volumes`; ``"auto"`` picks one)."""
VOLUME_AUTO = {2: "disk", 3: "sphere"}
"""The rule ``volume="auto"`` takes in each dimension (`analysis.stress.particle_volumes`)."""
VERTICAL_AXIS = 1
"""The axis of the bands of `banded_strong_network`: y, the bed's height (also in 3D, as `analysis.region`)."""


def check_readings(step3: str, start: str, start_seed: int, strong_bands: int) -> None:
    """Refuse an unknown reading with a clear message.

    Raises
    ------
    ValueError
        Unless `step3` is one of `STEP3`, `start` one of `START`,
        `start_seed` an integer >= 0 and `strong_bands` an integer >= 1.
    """
    if step3 not in STEP3:
        raise ValueError(f"step3 must be one of {STEP3}, got {step3!r}")
    if start not in START:
        raise ValueError(f"start must be one of {START}, got {start!r}")
    if isinstance(start_seed, bool) or not isinstance(start_seed, numbers.Integral) or start_seed < 0:
        raise ValueError(f"start_seed must be an integer >= 0, got {start_seed!r}")
    if isinstance(strong_bands, bool) or not isinstance(strong_bands, numbers.Integral) or strong_bands < 1:
        raise ValueError(f"strong_bands must be an integer >= 1, got {strong_bands!r}")


def volume_reading(volume: str | np.ndarray, dimension: int) -> str:
    """The volume rule of eq. (1) as an analysis document records it (`analysis.finder.ForceChains.readings`).

    Parameters
    ----------
    volume : {"auto", "disk", "sphere"} or (N,) float64 array, m^3
        The ``volume`` of `analysis.stress.particle_volumes` (which checks it).
    dimension : {2, 3}
        The snapshot's.

    Returns
    -------
    str
        ``"auto"`` where the rule is the dimension's own (``"disk"``,
        V = pi r^2 t, in 2D; ``"sphere"``, V = 4/3 pi r^3, in 3D), so that
        such a document is unchanged; else ``"disk"`` or ``"sphere"``, or
        ``"array"`` for volumes given per particle.
    """
    if isinstance(volume, np.ndarray):
        return "array"
    return "auto" if volume == VOLUME_AUTO[dimension] else volume


# --------------------------------------------------------------------------- eq. (5) per band


def band_index(y: np.ndarray, bands: int) -> np.ndarray:
    """Band of each height: ``floor((y - min y) / (max y - min y) * bands)``, the top one in the last band.

    Parameters
    ----------
    y : (n,) float64, m
        Heights (n >= 1).
    bands : int
        Number of bands of equal height between the lowest and the highest
        value; all in band 0 when they are equal.

    Returns
    -------
    (n,) int64, in 0 .. bands - 1
    """
    low, high = float(y.min()), float(y.max())
    if high == low:
        return np.zeros(y.shape[0], dtype=np.int64)
    band = np.floor((y - low) / (high - low) * bands).astype(np.int64)
    return np.minimum(band, bands - 1)


def banded_strong_network(sigma3: np.ndarray, y: np.ndarray, bands: int, region: np.ndarray) -> np.ndarray:
    """Eq. (5) per horizontal band: |sigma3_i| > mean of |sigma3| over the band of i (strict).

    The region's particles are split into `bands` bands of equal height by
    their centre's y, between the lowest and the highest centre of the
    region (`band_index`); each band's mean is correctly rounded
    (`analysis.chains.mean_magnitude`). With ``bands=1`` this is eq. (5)
    itself (`analysis.chains.strong_network`), which the finder then calls.

    Parameters
    ----------
    sigma3 : (N,) float64, Pa
        Minor principal stress, tension positive.
    y : (N,) float64, m
        Heights of the particle centres.
    bands : int
        Number of bands, >= 1.
    region : (N,) bool
        Particles taking part (non-empty); the others are never highly stressed.

    Returns
    -------
    (N,) bool
    """
    inside = np.flatnonzero(region)
    band = band_index(y[inside], bands)
    magnitude = np.abs(sigma3[inside])
    high_inside = np.zeros(inside.size, dtype=bool)
    for b in np.unique(band):
        members = band == b
        high_inside[members] = magnitude[members] > mean_magnitude(sigma3[inside[members]])
    high = np.zeros(sigma3.shape[0], dtype=bool)
    high[inside] = high_inside
    return high


# --------------------------------------------------------------------------- Section V step 3


def contact_degree(pairs: np.ndarray, candidate: np.ndarray) -> np.ndarray:
    """Number of candidate contact neighbours of each particle (particle-particle contacts only).

    Parameters
    ----------
    pairs : (M, 2) int64
        Particle-particle contacts (each once); wall contacts are not pairs
        and never count.
    candidate : (N,) bool

    Returns
    -------
    (N,) int64
        For a candidate, how many of its contacts end at another candidate;
        0 for the others.
    """
    both = candidate[pairs].all(axis=1)
    return np.bincount(pairs[both].ravel(), minlength=candidate.shape[0]).astype(np.int64)


def step3_candidates(
    snapshot: Snapshot, direction: np.ndarray, candidate: np.ndarray, alpha: float, step3: str
) -> tuple[np.ndarray, Links]:
    """Section V step 3 applied before the walk: the candidates that survive it, and their links.

    The paper's step 3 removes the highly stressed particles "not in contact
    with any other highly stressed particles" and those "only in contact
    with one other highly stressed particle": a candidate (a highly
    stressed particle, eq. 5, with a defined sigma3 direction; every
    particle with a direction without the mean filter) with fewer than two
    candidate contact neighbours is dropped. Wall contacts never count.

    * ``"walk"``: nothing is dropped (the default; the walk's minimum
      length already discards what step 3 would leave isolated).
    * ``"literal"``: one pass, every particle counted against the
      candidates before the pass.
    * ``"fixed-point"``: passes repeated until none drops a particle (the
      2-core of the candidates' contact graph), since a pass can leave a
      particle with fewer than two remaining neighbours.
    * ``"linked"``: only neighbours linked by eqs. (6)-(7) count: the links
      are found on the candidates, those with fewer than two links are
      dropped, and the links are found again on the rest. One pass only: a
      particle that loses a linked neighbour in it can keep fewer than two
      links; the walk then treats it as usual.

    Dropped particles stay highly stressed (eq. 5 is reported unchanged)
    but can neither link nor be in a chain.

    Parameters
    ----------
    snapshot : Snapshot
    direction : (N, d) float64
        Unit sigma3 axes v.
    candidate : (N,) bool
        The particles that may link (step 2).
    alpha : float, degrees
        Search angle of eqs. (6)-(7).
    step3 : {"walk", "literal", "fixed-point", "linked"}

    Returns
    -------
    candidate : (N,) bool
        The candidates left.
    links : Links
        `analysis.chains.find_links` on them.
    """
    if step3 not in STEP3:
        raise ValueError(f"step3 must be one of {STEP3}, got {step3!r}")
    kept = np.array(candidate, dtype=bool)
    if step3 == "linked":
        links = find_links(snapshot, direction, kept, alpha)
        kept &= np.diff(links.start) >= 2
    elif step3 != "walk":
        while True:
            weak = kept & (contact_degree(snapshot.pairs, kept) < 2)
            kept &= ~weak
            if step3 == "literal" or not weak.any():
                break
    return kept, find_links(snapshot, direction, kept, alpha)


# --------------------------------------------------------------------------- Section V step 4(a)


def reorder_starts(order: np.ndarray, ids: np.ndarray, start: str, seed: int = 0) -> np.ndarray:
    """The start particles of `analysis.chains.start_order` in another visiting order.

    Parameters
    ----------
    order : (S,) int64
        Start particle indices, |sigma3| descending, ties by id (`start_order`).
    ids : (N,) int64
        Particle ids.
    start : {"stress", "id", "random"}
        ``"stress"``: `order` itself; ``"id"``: by id ascending;
        ``"random"``: the id-ascending list permuted by
        ``numpy.random.default_rng(seed).permutation(S)`` (so the order does
        not depend on the file order of the particles).
    seed : int
        Seed of ``"random"``, >= 0.

    Returns
    -------
    (S,) int64
    """
    if start not in START:
        raise ValueError(f"start must be one of {START}, got {start!r}")
    if start == "stress":
        return order
    by_id = order[np.argsort(ids[order], kind="stable")]
    if start == "id":
        return by_id
    return by_id[np.random.default_rng(seed).permutation(by_id.size)]
