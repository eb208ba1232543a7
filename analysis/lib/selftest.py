"""Every kernel once, on a small packing: that the build in use loads and runs (``make setup`` prints `describe`).

    python -m analysis.lib.selftest
"""

from __future__ import annotations

import time

import numpy as np

from ..finder import find_force_chains
from ..snapshot import Snapshot
from .kernels import BACKEND, BUILD_FILE


def warm_up() -> float:
    """Run every kernel once on a small packing; return the seconds taken.

    For the C build this only shows that it loads and runs; for the numba
    fallback it compiles the kernels and fills their cache (where writable),
    so that the next process starts warm. ``make setup`` calls it (see
    `describe`).
    """
    started = time.perf_counter()
    rng = np.random.default_rng(0)
    col, row = np.meshgrid(np.arange(8), np.arange(8))
    positions = np.stack([col.ravel(), row.ravel()], axis=1) * 2.0 + rng.uniform(-0.1, 0.1, size=(64, 2))
    index = np.arange(64).reshape(8, 8)
    pairs = np.concatenate([np.stack([index[:, :-1].ravel(), index[:, 1:].ravel()], axis=1),
                            np.stack([index[:-1].ravel(), index[1:].ravel()], axis=1)])
    branch = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    forces = -branch * rng.lognormal(0.0, 1.0, size=(pairs.shape[0], 1))
    bottom = index[0]
    snapshot = Snapshot(ids=np.arange(1, 65), positions=positions, radii=np.full(64, 1.2), pairs=pairs, forces=forces,
                        wall_particles=bottom, wall_ids=np.full(8, -1), wall_forces=np.tile([0.0, 1.0], (8, 1)),
                        wall_points=positions[bottom] - [0.0, 1.2]).validate()
    find_force_chains(snapshot)
    find_force_chains(Snapshot(**{**snapshot.__dict__, "contact_points": positions[pairs[:, 0]] + 0.5 * branch}),
                      branching="all")
    return time.perf_counter() - started


def describe() -> str:
    """Which build is in use, where, and how long `warm_up` took: the line ``make setup`` prints."""
    seconds = warm_up()
    return f"analysis.lib.kernels: the {BACKEND} build ({BUILD_FILE}); every kernel ran, in {seconds:.2f} s"


if __name__ == "__main__":
    print(describe())
