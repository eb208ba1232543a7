"""Regions of interest: the particles inside an axis-aligned box, fixed or moving."""

from __future__ import annotations

import numpy as np

from .snapshot import Snapshot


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
    x = snapshot.positions
    return np.all((x >= lower + shift) & (x <= upper + shift), axis=1)
