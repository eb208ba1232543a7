"""One more hypothesis, measured: did the paper's sigma3 follow a smoother stress field than eq. (1)'s?

Our sigma3 axes line up with the contacts of the strong network (|cos(l, v3)| about 0.78; factors.md), so
that eqs. (6)-(7) link much of it. A stress averaged over a particle's neighbourhood would follow the bed's
field more than its strongest contact. This replaces each particle's eq. (1) stress by the plain mean over
itself and its contact neighbours, repeated `hops` times, then runs the finder's steps (eqs. 2-7, Section V)
on the result, for every run folder given, at depths 0% and 10%:

    .venv/bin/python docs/paper-factors/smoothed_stress.py runs/factors/*-seed-[123] > docs/paper-factors/smoothed.txt

Prints per folder and depth: in chains / highly stressed, mean chain length and number of chains at 0, 1 and 2
hops (0 hops is the filed finder). Stresses tension positive; the averaging is not volume-weighted.
"""

import sys
from pathlib import Path

import numpy as np

from analysis.chains import find_links, start_order, strong_network, walk_chains
from analysis.runs.folder import read_snapshot_file
from analysis.snapshot import Snapshot
from analysis.stress import particle_stress, principal_stresses

HOPS = (0, 1, 2)


def smoothed(snapshot: Snapshot, sigma: np.ndarray, hops: int) -> np.ndarray:
    """Each (N, 2, 2) tensor replaced `hops` times by the mean over the particle and its contact neighbours."""
    n, pairs = snapshot.n_particles, snapshot.pairs
    for _ in range(hops):
        total, count = sigma.copy(), np.ones(n)
        np.add.at(total, pairs[:, 0], sigma[pairs[:, 1]])
        np.add.at(total, pairs[:, 1], sigma[pairs[:, 0]])
        np.add.at(count, pairs.ravel(), 1)
        sigma = total / count[:, None, None]
    return sigma


def chain_numbers(snapshot: Snapshot, sigma: np.ndarray, alpha: float = 45.0) -> tuple[float, float, int]:
    """In chains / highly stressed, mean length and count of the chains Section V finds with these stresses."""
    principal = principal_stresses(sigma)
    high = strong_network(principal.sigma3)
    links = find_links(snapshot, principal.direction, high & principal.defined, alpha)
    walks = walk_chains(links, start_order(principal.sigma3, snapshot.ids, links))
    lengths = np.diff(walks.offsets)
    return lengths.sum() / high.sum(), lengths.mean(), lengths.size


def main(folders: list[str]) -> None:
    print("folder | depth | " + " | ".join(f"{h} hops: in chains/high, mean length, chains" for h in HOPS))
    for folder in folders:
        for depth in ("0.0000", "0.1000"):
            file = Path(folder) / "snapshots" / f"depth-{depth}.npz"
            if not file.exists():
                continue
            _, snapshot = read_snapshot_file(file)
            sigma = particle_stress(snapshot)
            cells = [" ".join(f"{v:.3g}" for v in chain_numbers(snapshot, smoothed(snapshot, sigma, h))) for h in HOPS]
            print(f"{Path(folder).name} | {depth} | " + " | ".join(cells))


if __name__ == "__main__":
    main(sys.argv[1:])
