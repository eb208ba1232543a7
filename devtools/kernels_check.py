"""The C kernels against the numba kernels, bit for bit: ``python -m devtools.kernels_check`` (and tests/analysis/lib/test_kernels.py).

Each stage of `find_force_chains` (stress, principal stresses, the eq. (5)
sum, links, link sorting, walks) runs in both builds on the same inputs, and
every output must be identical: the same dtype and shape and the same bytes
(so -0.0 against 0.0, or a different NaN, counts as a difference). Inputs:
random packings (2D and 3D, walls, contact points, lattices full of ties,
periodic boxes: `analysis.testing.random_packing`), hubs of tied links (the
merge-sort path), the synthetic paper-size packing
(`analysis.testing.synthetic_packing`) and the shared LIGGGHTS snapshots if found.
Needs the C module built and numba installed; the numba side compiles on
first use (or loads its cache). Exit status 1 on the first difference.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from analysis.lib import _kernels_numba as nb
from analysis.lib import kernels
from analysis.chains import cos_alpha, start_order
from analysis.geometry import periodic_lengths
from analysis.io.liggghts import read_liggghts
from analysis.snapshot import Snapshot
from analysis.testing import random_packing, synthetic_packing
from analysis.stress import AXIS_ZERO_TOL, ISOTROPIC_TOL, particle_volumes, principal_stresses

ROOT = Path(__file__).resolve().parents[1]
"""The checkout (the tests and benchmarks give the packings)."""
C_STAGES = {
    "stress_sum": kernels._c_stress_sum,
    "principal_2d": kernels._c_principal_2d,
    "exact_sum": kernels._c_exact_sum,
    "link_contacts": kernels._c_link_contacts,
    "sort_links": kernels._c_sort_links,
    "walk_kernel": kernels._c_walk_kernel,
    "components": kernels._c_components,
}


def identical(a, b) -> bool:
    """Same type, dtype, shape and bytes (floats compared as their bit patterns)."""
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(identical(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return (isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape
                and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes())
    if isinstance(a, float):
        return isinstance(b, float) and np.float64(a).tobytes() == np.float64(b).tobytes()
    return type(a) is type(b) and a == b


class Checker:
    def __init__(self):
        if kernels._C is None:
            raise SystemExit("the C kernels are not built: pip install -e . (or python setup.py build_ext --inplace)")
        self.calls = 0

    def both(self, name: str, *args):
        """Run one kernel in both builds; return the C result after checking it equals numba's."""
        c_result, nb_result = C_STAGES[name](*args), getattr(nb, name)(*args)
        if not identical(c_result, nb_result):
            raise AssertionError(f"{name}: the C and numba kernels differ")
        self.calls += 1
        return c_result

    def snapshot(self, snapshot: Snapshot, alphas=(0.0, 45.0, 90.0, 30.0), mean_filters=(True, False)) -> None:
        """Every stage of `find_force_chains` on one snapshot, both builds on the same inputs."""
        d = snapshot.dimension
        has_points = snapshot.contact_points is not None
        lengths = periodic_lengths(snapshot)
        sigma = self.both("stress_sum", snapshot.positions, snapshot.radii, particle_volumes(snapshot), snapshot.pairs,
                          snapshot.forces, snapshot.contact_points if has_points else np.zeros((0, d)), has_points,
                          snapshot.wall_particles, snapshot.wall_forces, snapshot.wall_points, lengths)
        if d == 2:
            _, sigma3, direction, defined = self.both("principal_2d", sigma, ISOTROPIC_TOL, AXIS_ZERO_TOL)
        else:
            principal = principal_stresses(sigma)
            sigma3, direction, defined = principal.sigma3, principal.direction, principal.defined
        magnitude = np.abs(sigma3)
        high = magnitude > self.both("exact_sum", magnitude) / sigma3.shape[0]
        self.both("components", snapshot.pairs, high)
        for mean_filter in mean_filters:
            candidate = (high if mean_filter else np.ones_like(high)) & defined
            for alpha in alphas:
                start, target, cosine, side, back_side, _ = self.both(
                    "link_contacts", snapshot.positions, snapshot.pairs, direction, candidate, cos_alpha(alpha), lengths)
                target, cosine, side, back_side, middle = self.both("sort_links", start, target, cosine, side,
                                                                    back_side, snapshot.ids)
                order = start_order(sigma3, snapshot.ids, SimpleNamespace(start=start))
                for min_length in (3, 2):
                    self.both("walk_kernel", start, middle, target, back_side, order, min_length)

    def sums(self, rng: np.random.Generator) -> None:
        """The correctly rounded sum on hard cases: cancellation, huge ranges, ties, signed zeros."""
        cases = [np.zeros(0), np.array([-0.0]), np.array([0.0, -0.0]), np.array([1e308, 1e308, -1e308]),
                 np.array([1.0, 1e100, 1.0, -1e100]), np.array([2.0**-1074] * 7), np.full(1000, 0.1)]
        for _ in range(200):
            size = int(rng.integers(1, 300))
            values = rng.normal(size=size) * 10.0 ** rng.integers(-300, 300, size=size)
            cases += [values, np.concatenate([values, -values[::-1]]), np.abs(values), np.round(values * 4) / 4]
        for values in cases:
            self.both("exact_sum", values)


def periodic(snapshot: Snapshot, rng: np.random.Generator) -> Snapshot:
    """The same snapshot in a box periodic on random axes, tight enough that some arms wrap."""
    low, high = snapshot.positions.min(axis=0), snapshot.positions.max(axis=0)
    box = np.stack([low - 1.0, low + rng.uniform(0.3, 1.0, size=low.size) * (high - low + 2.0)], axis=1)
    axes = rng.random(low.size) < 0.7
    return Snapshot(**{**snapshot.__dict__, "box": box, "periodic": axes})


def hub(rng: np.random.Generator, leaves: int, distinct: int) -> Snapshot:
    """A fan of `leaves` around one hub, at only `distinct` directions: many exactly tied links (a merge sort)."""
    angles = np.repeat(np.linspace(np.radians(50), np.radians(130), distinct), -(-leaves // distinct))[:leaves]
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    unit[::2] *= -1.0  # leaves on both sides of the hub
    positions = np.vstack([[0.0, 0.0], 1001.0 * unit])
    pairs = np.stack([np.zeros(leaves, dtype=np.int64), np.arange(1, leaves + 1)], axis=1)
    forces = -unit * (1.0 + np.arange(leaves) % 7)[:, None]
    radii = np.concatenate([[1000.0], np.ones(leaves)])
    ids = rng.permutation(leaves + 1) + 1
    return Snapshot(ids=ids, positions=positions, radii=radii, pairs=pairs, forces=forces)


def liggghts_folder(given: str | None) -> Path | None:
    for folder in ([Path(given)] if given else [ROOT.parent / "shared" / "datasets" / "liggghts-compression-2d",
                                                 ROOT.parents[1] / "shared" / "datasets" / "liggghts-compression-2d"]):
        if folder.is_dir():
            return folder
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m devtools.kernels_check", description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=300, help="random packings (default 300)")
    parser.add_argument("--liggghts", help="folder of the shared LIGGGHTS snapshots (compress*.liggghts, pair*.txt)")
    parser.add_argument("--large", action="store_true", help="also the 400,000-particle synthetic packing")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    check = Checker()
    rng = np.random.default_rng(20261216)
    check.sums(rng)
    counts = {"sums": check.calls}
    for _ in range(args.examples):
        d = int(rng.choice([2, 3]))
        snapshot = random_packing(rng, int(rng.integers(1, 10)), int(rng.integers(2, 10)), d,
                                  walls=bool(rng.random() < 0.5), points=bool(rng.random() < 0.5),
                                  tangential=float(rng.choice([0.0, 0.3, 1.0])), tree=bool(rng.random() < 0.5),
                                  lattice=bool(rng.random() < 0.3))
        check.snapshot(snapshot, alphas=(0.0, 45.0, 90.0, float(rng.uniform(1, 89))))
        check.snapshot(periodic(snapshot, rng), alphas=(45.0,))
    counts["random packings"] = 2 * args.examples
    for leaves, distinct in ((40, 3), (33, 33), (5000, 17), (200_000, 1000)):
        check.snapshot(hub(rng, leaves, distinct), alphas=(45.0, 90.0), mean_filters=(False,))
    counts["hubs"] = 4
    sizes = (38_849, 400_000) if args.large else (38_849,)
    for n in sizes:
        snapshot = synthetic_packing(n)
        check.snapshot(snapshot, alphas=(45.0,))
        check.snapshot(periodic(snapshot, rng), alphas=(45.0,), mean_filters=(True,))
    counts["synthetic packings"] = 2 * len(sizes)
    folder = liggghts_folder(args.liggghts)
    if folder is not None:
        steps = sorted(int(p.stem.removeprefix("compress")) for p in folder.glob("compress*.liggghts"))
        for step in steps:
            check.snapshot(read_liggghts(folder / f"compress{step}.liggghts", folder / f"pair{step}.txt"),
                           alphas=(45.0, 30.0))
        counts[f"LIGGGHTS snapshots ({folder})"] = len(steps)
    print(f"C and numba kernels identical in {check.calls} kernel calls: "
          + ", ".join(f"{v} {k}" for k, v in counts.items()) + f" ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
