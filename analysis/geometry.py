"""Separation vectors under the minimum-image convention."""

from __future__ import annotations

import numpy as np

from .snapshot import Snapshot


def minimum_image(vectors: np.ndarray, snapshot: Snapshot) -> np.ndarray:
    """Wrap separation vectors onto the nearest periodic image.

    Parameters
    ----------
    vectors : (..., d) float64, m
        Separations (b - a) between two points of the snapshot.
    snapshot : Snapshot
        Supplies ``box`` and ``periodic``; without periodic axes the input
        is returned unchanged.

    Returns
    -------
    (..., d) float64, m
        On each periodic axis of length L, the component shifted by a
        multiple of L into [-L/2, L/2]; corners (several axes) included.
    """
    if snapshot.periodic is None or not snapshot.periodic.any():
        return vectors
    lengths = snapshot.box[:, 1] - snapshot.box[:, 0]
    wrapped = np.array(vectors, dtype=np.float64, copy=True)
    for axis in np.flatnonzero(snapshot.periodic):
        length = lengths[axis]
        wrapped[..., axis] -= length * np.round(wrapped[..., axis] / length)
    return wrapped


def branch_vectors(snapshot: Snapshot, pairs: np.ndarray | None = None) -> np.ndarray:
    """Branch vectors l = X_j - X_i of particle-particle contacts (eqs. 6-7).

    Parameters
    ----------
    snapshot : Snapshot
    pairs : (M, 2) int64, optional
        Index pairs (i, j); the snapshot's own contacts by default.

    Returns
    -------
    (M, d) float64, m
        From the centre of the first particle to the centre of the second,
        minimum image on periodic axes.
    """
    pairs = snapshot.pairs if pairs is None else pairs
    x = snapshot.positions
    return minimum_image(x[pairs[:, 1]] - x[pairs[:, 0]], snapshot)
