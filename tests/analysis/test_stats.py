"""The exponential fit of chain lengths: against a numerical MLE and a simulation."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from analysis.stats import exponential_fit


def test_fit_maximises_the_discrete_exponential_likelihood():
    lengths = np.array([3, 3, 4, 5, 3, 7, 4, 3, 6, 11, 4, 3])

    def negative_log_likelihood(decay):
        q = math.exp(-1.0 / decay)
        return -np.sum(np.log(1 - q) + (lengths - 3) * math.log(q))

    numeric = minimize_scalar(negative_log_likelihood, bounds=(0.05, 50), method="bounded", options={"xatol": 1e-10})
    decay, stderr = exponential_fit(lengths)
    assert decay == pytest.approx(numeric.x, rel=1e-6)
    assert stderr > 0


def test_standard_error_matches_the_spread_of_simulated_fits():
    rng = np.random.default_rng(7)
    decay_true, n = 2.5, 400
    q = math.exp(-1.0 / decay_true)
    fits = np.array([exponential_fit(3 + rng.geometric(1 - q, size=n) - 1) for _ in range(400)])
    assert fits[:, 0].mean() == pytest.approx(decay_true, rel=0.02)
    assert fits[:, 1].mean() == pytest.approx(fits[:, 0].std(), rel=0.15)


def test_degenerate_samples():
    assert exponential_fit(np.array([], dtype=int)) == (None, None)
    assert exponential_fit(np.array([3, 3, 3])) == (0.0, None)
