"""How far one run is from a reference run of the same scene (`forcechains study`).

Every error here is of a run against a reference at a more accurate
setting, on the quantities a user of the paper's method reads:

- the punch force curve: the RMS of F - F_ref over the RMS of F_ref, at the
  reference's logged depths inside both runs' range (F interpolated linearly
  in depth), F the vertical force of the bed on the punch, N;
- the contact-force distribution: the Kolmogorov-Smirnov distance between
  the distributions of |f| / <|f|> over the particle-particle contacts of
  one snapshot each (0 for the same distribution, 1 for disjoint ones);
- the chain statistics of `analysis.runs.compare.compare_pair`: relative errors
  (x - x_ref) / x_ref of the fraction of particles in chains, the mean chain
  length and the exponential decay length, and the per-particle Jaccard
  index of chain membership where both runs hold the same particles.
"""

from __future__ import annotations

import numpy as np
from scipy import stats as scipy_stats

from .compare import compare_pair
from ..snapshot import Snapshot

CHAIN_STATISTICS = ("fraction_in_chains", "mean_length", "decay_length")
"""The chain statistics whose relative errors `chain_errors` reports."""


def punch_curve_error(
    reference: tuple[np.ndarray, np.ndarray], other: tuple[np.ndarray, np.ndarray]
) -> float | None:
    """Relative RMS difference of two punch force curves.

    Parameters
    ----------
    reference, other : (depth, force)
        Depth (fraction of the bed height, increasing) and the punch force, N,
        as `analysis.runs.folder.read_forces` returns them.

    Returns
    -------
    float or None
        sqrt(mean (F - F_ref)^2) / sqrt(mean F_ref^2) over the reference
        depths within both ranges; None when there is no common depth or the
        reference force is zero there.
    """
    depth_ref, force_ref = (np.asarray(a, dtype=float) for a in reference)
    depth, force = (np.asarray(a, dtype=float) for a in other)
    if len(depth_ref) == 0 or len(depth) == 0:
        return None
    inside = (depth_ref >= depth[0]) & (depth_ref <= depth[-1])
    if not inside.any():
        return None
    at = depth_ref[inside]
    scale = np.sqrt(np.mean(force_ref[inside] ** 2))
    if scale == 0:
        return None
    return float(np.sqrt(np.mean((np.interp(at, depth, force) - force_ref[inside]) ** 2)) / scale)


def contact_force_distance(reference: Snapshot, other: Snapshot) -> float | None:
    """Kolmogorov-Smirnov distance between the normalised contact-force distributions.

    Parameters
    ----------
    reference, other : Snapshot
        Their particle-particle contacts (wall contacts are not counted).

    Returns
    -------
    float or None
        sup |F_ref(x) - F(x)| of the empirical distributions of |f| / <|f|>;
        None when either snapshot has no contact with a force.
    """
    samples = []
    for snapshot in (reference, other):
        magnitude = np.linalg.norm(snapshot.forces, axis=1)
        mean = magnitude.mean() if len(magnitude) else 0.0
        if mean == 0:
            return None
        samples.append(magnitude / mean)
    return float(scipy_stats.ks_2samp(*samples).statistic)


def relative_error(value: float | None, reference: float | None) -> float | None:
    """(value - reference) / |reference|; None when either is missing or the reference is 0."""
    if value is None or reference is None or reference == 0:
        return None
    return (value - reference) / abs(reference)


def chain_errors(reference: dict, other: dict) -> dict[str, float | None]:
    """Relative errors of the chain statistics and the chain-membership Jaccard index.

    Parameters
    ----------
    reference, other : dict
        Analysis documents (``forcechains analyze``'s JSON) of one depth each.

    Returns
    -------
    dict
        ``<statistic>_error`` for each of `CHAIN_STATISTICS` (`relative_error`),
        ``jaccard_in_chains`` (None unless both hold the same particle ids).
    """
    pair = compare_pair(reference, other)
    errors = {f"{key}_error": relative_error(pair["b"][key], pair["a"][key]) for key in CHAIN_STATISTICS}
    errors["jaccard_in_chains"] = pair["jaccard_in_chains"]
    return errors
