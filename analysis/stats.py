"""Chain statistics, the exponential fit of the chain-length distribution, and the strong network's structure."""

from __future__ import annotations

import math

import numpy as np

from .chains import mean_magnitude
from .lib.kernels import components


def exponential_fit(lengths: np.ndarray, min_length: int = 3) -> tuple[float | None, float | None]:
    """Maximum-likelihood decay length of a discrete exponential length law.

    Model: P(L = k) = (1 - q) q^(k - min_length) for k >= min_length, i.e.
    P ~ exp(-L / lambda) with q = exp(-1 / lambda). With n chains of mean
    excess m = mean(L) - min_length, the estimate is q = m / (1 + m); the
    standard error follows from the Fisher information,
    SE(q) = sqrt(q (1 - q)^2 / n), and the delta method,
    SE(lambda) = SE(q) / (q ln(q)^2).

    Parameters
    ----------
    lengths : (n,) int
        Chain lengths in particles, all >= min_length.

    Returns
    -------
    decay_length, stderr : float or None, particles
        (None, None) without chains; (0.0, None) when every chain has the
        minimum length (q = 0).
    """
    n = lengths.shape[0]
    if n == 0:
        return None, None
    excess = float(lengths.mean()) - min_length
    if excess <= 0.0:
        return 0.0, None
    q = excess / (1.0 + excess)
    log_q = math.log(q)
    stderr_q = math.sqrt(q * (1.0 - q) ** 2 / n)
    return -1.0 / log_q, stderr_q / (q * log_q**2)


def chain_statistics(
    sigma3: np.ndarray,
    high_stress: np.ndarray,
    defined: np.ndarray,
    lengths: np.ndarray,
    n_contacts: int,
    n_wall_contacts: int,
    n_links: int,
    min_length: int = 3,
) -> dict:
    """The statistics of one analysed snapshot, as JSON-ready Python numbers.

    Parameters
    ----------
    sigma3 : (N,) float64
        Minor principal stress, tension positive.
    high_stress, defined : (N,) bool
        Strong network (eq. 5) and defined sigma3 directions.
    lengths : (n_chains,) int
        Length of each chain, in particles.
    n_contacts, n_wall_contacts, n_links : int
    min_length : int
        Shortest chain length, the origin of the exponential fit.

    Returns
    -------
    dict
        n_particles, n_contacts, n_wall_contacts, n_high_stress,
        n_undefined_direction, n_links, n_in_chains, n_chains, mean_length
        (None without chains), max_length, length_histogram ({"length":
        count}), fraction_high_stress, fraction_in_chains,
        chain_fraction_of_high_stress (in chains / highly stressed, None
        without highly stressed particles), mean_abs_sigma3 (the eq. 5
        threshold, same unit as the stress), decay_length and
        decay_length_stderr (particles, `exponential_fit`).
    """
    n = sigma3.shape[0]
    n_high = int(high_stress.sum())
    n_in = int(lengths.sum())
    values, counts = np.unique(lengths, return_counts=True)
    decay, decay_err = exponential_fit(lengths, min_length)
    return {
        "n_particles": n,
        "n_contacts": n_contacts,
        "n_wall_contacts": n_wall_contacts,
        "n_high_stress": n_high,
        "n_undefined_direction": int(n - defined.sum()),
        "n_links": n_links,
        "n_in_chains": n_in,
        "n_chains": int(lengths.shape[0]),
        "mean_length": float(lengths.mean()) if lengths.size else None,
        "max_length": int(lengths.max()) if lengths.size else 0,
        "length_histogram": {str(int(v)): int(c) for v, c in zip(values, counts)},
        "fraction_high_stress": n_high / n,
        "fraction_in_chains": n_in / n,
        "chain_fraction_of_high_stress": n_in / n_high if n_high else None,
        "mean_abs_sigma3": mean_magnitude(sigma3),
        "decay_length": decay,
        "decay_length_stderr": decay_err,
    }


STRONG_NETWORK_COLUMNS = (
    ("strong_clusters", ("clusters",)),
    ("strong_largest", ("largest",)),
    ("strong_largest_fraction", ("largest_fraction",)),
    ("outside_isolated", ("outside_chains", "isolated")),
    ("outside_pairs", ("outside_chains", "pairs")),
    ("outside_larger", ("outside_chains", "larger")),
)
"""Flat names of the `strong_network_structure` numbers (``summary.csv``) and their path in the nested dict."""


def strong_components(high_stress: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Connected components of the strong network: highly stressed particles joined by their contacts.

    The graph's nodes are the highly stressed particles (eq. 5); its edges
    the particle-particle contacts whose two ends are both highly stressed
    (walls never join, and a particle that is not highly stressed breaks
    the path through it). A union-find over the contacts in the compiled
    kernels (`analysis.lib.kernels.components`), components numbered in the
    order of their lowest particle index.

    Parameters
    ----------
    high_stress : (N,) bool
        Strong network (eq. 5; within the analysis region where there is one).
    pairs : (M, 2) int64
        Particle-particle contacts, indices into the particles.

    Returns
    -------
    component : (N,) int64
        Index of each particle's component, -1 for particles not highly stressed.
    sizes : (K,) int64
        Particles in each component (K components, each at least 1).
    """
    component, count = components(pairs, high_stress)
    return component, np.bincount(component[component >= 0], minlength=count).astype(np.int64)


def outside_chain_counts(component_sizes: np.ndarray) -> dict:
    """How many highly stressed particles outside the chains are isolated, in pairs, or in larger components.

    Parameters
    ----------
    component_sizes : (n,) int
        For each highly stressed particle in no chain (the ones to count),
        the number of particles of its strong-network component
        (`strong_components`).

    Returns
    -------
    dict
        ``isolated`` (component of 1 particle), ``pairs`` (2) and ``larger``
        (3 or more): the paper's Section VI says most of them are isolated
        single particles or isolated pairs.
    """
    return {
        "isolated": int(np.count_nonzero(component_sizes == 1)),
        "pairs": int(np.count_nonzero(component_sizes == 2)),
        "larger": int(np.count_nonzero(component_sizes >= 3)),
    }


def isolated_or_pairs(outside: dict) -> float | None:
    """Share of the highly stressed particles in no chain that are isolated or in isolated pairs.

    Parameters
    ----------
    outside : dict
        ``isolated``, ``pairs``, ``larger`` (`outside_chain_counts`).

    Returns
    -------
    float or None
        (isolated + pairs) / all three; None when there are none.
    """
    total = outside["isolated"] + outside["pairs"] + outside["larger"]
    return (outside["isolated"] + outside["pairs"]) / total if total else None


def strong_network_structure(high_stress: np.ndarray, pairs: np.ndarray, chain_id: np.ndarray) -> dict:
    """The strong network's connected structure, and where its particles outside the chains sit.

    Parameters
    ----------
    high_stress : (N,) bool
        Strong network (eq. 5; with a region, the region's: nothing outside
        it is highly stressed, so the graph is the region's).
    pairs : (M, 2) int64
        Particle-particle contacts (`strong_components`).
    chain_id : (N,) int64
        Chain of each particle, -1 for none.

    Returns
    -------
    dict
        ``clusters`` (components of the graph of `strong_components`),
        ``largest`` (particles in the largest), ``largest_fraction``
        (largest / highly stressed particles, None without any) and
        ``outside_chains`` (`outside_chain_counts` of the highly stressed
        particles in no chain).
    """
    component, sizes = strong_components(high_stress, pairs)
    n_high = int(np.count_nonzero(high_stress))
    largest = int(sizes.max(initial=0))
    outside = high_stress & (chain_id < 0)
    return {
        "clusters": int(sizes.shape[0]),
        "largest": largest,
        "largest_fraction": largest / n_high if n_high else None,
        "outside_chains": outside_chain_counts(sizes[component[outside]]),
    }


def flat_statistics(stats: dict) -> dict:
    """`stats` with the numbers of ``stats["strong_network"]`` also under the flat names of `STRONG_NETWORK_COLUMNS`."""
    flat = dict(stats)
    for name, path in STRONG_NETWORK_COLUMNS:
        value = stats["strong_network"]
        for key in path:
            value = value[key]
        flat[name] = value
    return flat
