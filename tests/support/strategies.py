"""Hypothesis strategies the property tests share."""

import numpy as np
from hypothesis import strategies as st

from analysis.tracking import ChainStep


@st.composite
def runs(draw):
    """Small random runs: steps of random chains over a few particles, in random id order."""
    n = draw(st.integers(1, 9))
    ids = draw(st.lists(st.integers(-30, 30), min_size=n, max_size=n, unique=True))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    steps = []
    for t in range(draw(st.integers(2, 4))):
        chain_of = draw(st.lists(st.integers(-1, 3), min_size=n, max_size=n))
        along = draw(st.permutations(range(n)))
        chains = [np.array([ids[i] for i in along if chain_of[i] == k], dtype=np.int64)
                  for k in sorted(set(chain_of) - {-1})]
        listed = rng.permutation(n)
        steps.append(ChainStep(0.5 * t, np.array(ids)[listed], chains, sigma3=rng.normal(size=n),
                               positions=rng.normal(size=(n, draw(st.sampled_from([2, 3]))))))
    return steps, draw(st.sampled_from([0.0, 0.3, 0.5, 2 / 3, 1.0]))
