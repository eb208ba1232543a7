"""Periodic boundaries: the box lengths that the minimum-image convention wraps by."""

from __future__ import annotations

import numpy as np

from .snapshot import Snapshot


def periodic_lengths(snapshot: Snapshot) -> np.ndarray:
    """Box length of each periodic axis and 0 for the others.

    Separations (branch vectors, centre-to-contact arms) are wrapped by the
    compiled kernels onto their nearest image: on an axis of length L > 0 a
    component c becomes c - L * rint(c / L), which handles corners (several
    periodic axes at once) too.

    Returns
    -------
    (d,) float64, m
    """
    lengths = np.zeros(snapshot.dimension)
    if snapshot.periodic is not None:
        lengths[snapshot.periodic] = (snapshot.box[:, 1] - snapshot.box[:, 0])[snapshot.periodic]
    return lengths
