"""Regions of interest: the particles inside an axis-aligned box, fixed or moving, and the chains inside one."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .snapshot import Snapshot

Box = tuple[tuple[float, ...], tuple[float, ...]]
"""An axis-aligned box as its (lower, upper) corners, m."""


def box_mask(positions: np.ndarray, lower, upper) -> np.ndarray:
    """(N,) bool: the `positions` (N, d), m, that lie in the box [lower, upper] (bounds included)."""
    return np.all((positions >= np.asarray(lower, dtype=float)) & (positions <= np.asarray(upper, dtype=float)), axis=1)


def box_region(snapshot: Snapshot, lower, upper, velocity=None, time: float = 0.0) -> np.ndarray:
    """Particles whose centres lie in the box [lower, upper], shifted by velocity * time.

    Parameters
    ----------
    snapshot : Snapshot
    lower, upper : (d,) float, m
        Box corners at time 0.
    velocity : (d,) float, m/s, optional
        The box moves with this velocity (one that follows a punch, say).
    time : float, s
        Time of the snapshot since the box was at [lower, upper].

    Returns
    -------
    (N,) bool
        The mask for `find_force_chains(region=...)`.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    d = snapshot.dimension
    if lower.shape != (d,) or upper.shape != (d,) or np.any(upper <= lower):
        raise ValueError(f"a region needs {d} lower bounds below {d} upper bounds, got {lower} and {upper}")
    shift = 0.0 if velocity is None else np.asarray(velocity, dtype=float) * time
    return box_mask(snapshot.positions, lower + shift, upper + shift)


def lowered(box: Box, drop: float) -> tuple[np.ndarray, np.ndarray]:
    """The corners of `box` moved down (along -y, the second axis) by `drop` m, as float arrays."""
    lower, upper = (np.array(corner, dtype=float) for corner in box)
    lower[1] -= drop
    upper[1] -= drop
    return lower, upper


def under_punch_box(scene: dict) -> Box:
    """The report's window under the punch at depth 0, in m, from a scene (as `tomllib` parses it).

    Centred on the box, as wide as three punch widths (at most the box) and
    as deep; from that depth below the bed surface up to 5% of the bed height
    above it. A scene without a ``[punch]`` width takes a fifth of the box
    width; ``[box] x0, y0`` (a foreign run's box corner) default to 0.
    """
    width, bed = scene["box"]["width"], scene["box"]["bed_height"]
    x0, y0 = scene["box"].get("x0", 0.0), scene["box"].get("y0", 0.0)
    punch = scene.get("punch", {}).get("width", 0.2 * width)
    half = min(1.5 * punch, width / 2)
    centre = x0 + width / 2
    return (centre - half, y0 + max(0.0, bed - 2 * half)), (centre + half, y0 + bed + 0.05 * bed)


def chains_mostly_inside(chains: Sequence[np.ndarray], ids: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """(C,) bool: the chains more than half of whose particles are `inside`.

    Parameters
    ----------
    chains : sequence of (L,) int
        Particle ids of each chain.
    ids : (N,) int
        Particle ids, unique; `inside` is indexed like them.
    inside : (N,) bool
        The particles in the region.
    """
    if not len(chains):
        return np.zeros(0, dtype=bool)
    order = np.argsort(ids)
    lengths = np.fromiter(map(len, chains), dtype=np.int64, count=len(chains))
    members = order[np.searchsorted(ids[order], np.concatenate(chains))]
    counted = np.bincount(np.repeat(np.arange(lengths.shape[0]), lengths), weights=inside[members],
                          minlength=lengths.shape[0])
    return 2 * counted > lengths
