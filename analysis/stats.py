"""Chain statistics and the exponential fit of the chain-length distribution."""

from __future__ import annotations

import math

import numpy as np

from .chains import mean_magnitude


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
