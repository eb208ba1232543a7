"""The strong network's structure on every bed we have, and what fragments it (issue 22).

    .venv/bin/python docs/paper-factors/strong_network.py runs/factors runs/faithful runs/compress runs/punch-paper-fast \
        > docs/paper-factors/strong_network.md

Section VI of the paper: "most of these highly stressed particles which are currently not part of any force
chain exist either as a single particle in isolation or as isolated pairs". For every run folder found under
the given work folders (a folder with ``snapshots/``), at depth 0 and 10% of the bed height, this prints:

- the strong network's structure (`analysis.stats.strong_network_structure`): highly stressed share (eq. 5),
  the largest cluster's share of the strong network, and of the highly stressed disks outside chains the
  share that are isolated singles or pairs (the paper's "most": above 0.5), whole bed and under the punch
  (the column of `forcechains.study.factors.measure.under_punch_column`);
- Section VI's numbers (in chains / highly stressed, mean length, chains per 1000 disks, the decay length of
  the exponential length law, `analysis.stats.exponential_fit`) with the disk volume (V = pi r^2 t) in
  eq. (1), and the first two and the isolated-or-paired share with the sphere volume (V = 4/3 pi r^3);
- three candidate controls of the fragmentation:
  ``gradient``: the spread of the ten height-band means of |sigma3| over the mean within-band standard
  deviation (a lithostatic bed: large; a bed without a depth gradient: small);
  ``xi``: the integral correlation length of |sigma3| in mean disk diameters (`correlation_length`), and
  ``xi_detrended`` the same of |sigma3| less its height band's mean.

and draws ``strong_network.png``: the isolated-or-paired share against ``gradient`` for every bed, with the
paper's "most" (0.5). Stresses: eq. (1), Pa, tension positive; |sigma3| is the most compressive principal
stress's magnitude (eqs. 2-3).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib
import numpy as np
from scipy.spatial import cKDTree

from analysis import find_force_chains
from analysis.runs.folder import read_run_scene
from analysis.stats import isolated_or_pairs
from analysis.snapshot import Snapshot
from forcechains import Run
from forcechains.study.factors.measure import under_punch_column

DEPTHS = (0.0, 0.10)
BANDS = 10
"""Height bands of the gradient measure."""
CORRELATION_REACH = 12.0
"""Largest pair distance of the correlation function, mean diameters."""
BIN = 0.25
"""Distance bins of the correlation function, mean diameters."""


def isolated_or_paired(stats: dict) -> float:
    """`analysis.stats.isolated_or_pairs` of an analysis' highly stressed particles outside chains (nan: none)."""
    share = isolated_or_pairs(stats["strong_network"]["outside_chains"])
    return math.nan if share is None else share


def band_means(values: np.ndarray, heights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per particle, the mean of `values` over its height band; and each band's standard deviation."""
    edges = np.linspace(heights.min(), heights.max(), BANDS + 1)
    band = np.clip(np.searchsorted(edges, heights, side="right") - 1, 0, BANDS - 1)
    means = np.array([values[band == b].mean() for b in range(BANDS)])
    spreads = np.array([values[band == b].std() for b in range(BANDS)])
    return means[band], np.column_stack([means, spreads])


def correlation_length(values: np.ndarray, positions: np.ndarray, diameter: float) -> float:
    """Integral correlation length of `values`, mean diameters: the pair correlation C(r) of ``values - mean``
    (C(0) = 1) integrated over r from half a diameter to its first zero crossing (or `CORRELATION_REACH`)."""
    fluctuation = values - values.mean()
    pairs = cKDTree(positions).query_pairs(CORRELATION_REACH * diameter, output_type="ndarray")
    distance = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1) / diameter
    product = fluctuation[pairs[:, 0]] * fluctuation[pairs[:, 1]]
    edges = np.arange(0.5, CORRELATION_REACH + BIN, BIN)
    which = np.digitize(distance, edges)
    correlation = np.array([product[which == k].mean() for k in range(1, edges.shape[0])]) / fluctuation.var()
    negative = np.flatnonzero(correlation <= 0.0)
    return float(BIN * correlation[: negative[0] if negative.size else None].sum())


def controls(snapshot: Snapshot, sigma3: np.ndarray) -> dict:
    """The candidate controls of fragmentation of one snapshot (module docstring)."""
    magnitude, heights = np.abs(sigma3), snapshot.positions[:, 1]
    per_particle, bands = band_means(magnitude, heights)
    diameter = 2.0 * float(snapshot.radii.mean())
    return {
        "gradient": float(bands[:, 0].std() / bands[:, 1].mean()),
        "xi": correlation_length(magnitude, snapshot.positions, diameter),
        "xi_detrended": correlation_length(magnitude - per_particle, snapshot.positions, diameter),
    }


def numbers(run: Run, depth: float) -> dict:
    """Every number of one row (module docstring)."""
    snapshot, table = run.snapshots[depth], read_run_scene(run.path)
    disk = find_force_chains(snapshot, volume="disk")
    sphere = find_force_chains(snapshot, volume="sphere")
    punch = find_force_chains(snapshot, region=under_punch_column(snapshot, table)) if "punch" in table else None
    row = {
        "high": disk.stats["n_high_stress"] / snapshot.n_particles,
        "largest": disk.stats["strong_network"]["largest_fraction"],
        "single_pair": isolated_or_paired(disk.stats),
        "punch_largest": punch.stats["strong_network"]["largest_fraction"] if punch else math.nan,
        "punch_single_pair": isolated_or_paired(punch.stats) if punch else math.nan,
        "in_chains": disk.stats["chain_fraction_of_high_stress"],
        "length": disk.stats["mean_length"],
        "chains_per_1000": 1000.0 * disk.stats["n_chains"] / snapshot.n_particles,
        "decay": disk.stats["decay_length"],
        "sphere_in_chains": sphere.stats["chain_fraction_of_high_stress"],
        "sphere_length": sphere.stats["mean_length"],
        "sphere_single_pair": isolated_or_paired(sphere.stats),
    }
    row.update(controls(snapshot, disk.sigma3))
    return row


COLUMNS = ("high", "largest", "single_pair", "punch_largest", "punch_single_pair", "in_chains", "length",
           "chains_per_1000", "decay",
           "sphere_in_chains", "sphere_length", "sphere_single_pair", "gradient", "xi", "xi_detrended")


def run_folders(works: list[Path]) -> list[tuple[str, Path]]:
    """(name within its work folder, path) of every run folder with snapshots at 0 and 10%, sorted; a work folder
    that is itself a run folder is taken by its name."""
    found = [(str(p.parent.relative_to(work)) if p.parent != work else work.name, p.parent)
             for work in works for p in [work / "snapshots", *work.glob("*/**/snapshots")]
             if p.is_dir() and any(p.glob("depth-*.npz"))]
    return sorted((name, p) for name, p in found if all(round(d, 6) in Run(p).depths for d in DEPTHS))


def draw(rows: list[tuple[str, float, dict]], path: Path) -> None:
    """The largest cluster's share and the isolated-or-paired share against the gradient measure: one colour
    per bed, one marker per depth, with the paper's "most" (0.5)."""
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    beds = sorted({name for name, _, _ in rows})
    colours = dict(zip(beds, plt.get_cmap("tab20").colors[::2] + plt.get_cmap("tab20").colors[1::2]))
    figure, panels = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    for axes, key, label in ((panels[0], "largest", "largest cluster / highly stressed"),
                             (panels[1], "single_pair", "isolated singles or pairs\n(share of highly stressed outside chains)")):
        for name, depth, row in rows:
            axes.scatter(row["gradient"], row[key], color=colours[name], marker="o" if depth == 0.0 else "s", s=30)
        axes.set_xlabel("spread of the band means of |sigma3| / within-band spread")
        axes.set_ylabel(label)
        axes.set_ylim(0, 1)
    panels[1].axhline(0.5, color="k", lw=0.8, ls="--")
    panels[1].text(0.02, 0.52, 'the paper: "most" (> 0.5)', fontsize=8, transform=panels[1].get_yaxis_transform())
    handles = [plt.Line2D([], [], ls="", marker="o", color=colours[b], label=b.removesuffix("-seed-1")) for b in beds]
    panels[0].legend(handles=handles, fontsize=7, loc="lower right")
    depths = [plt.Line2D([], [], ls="", marker=m, color="grey", label=f"depth {100 * d:g}%") for d, m in zip(DEPTHS, "os")]
    panels[1].legend(handles=depths, fontsize=7, loc="upper right")
    figure.savefig(path, dpi=150)


def main(works: list[Path]) -> None:
    rows = []
    print("# The strong network's structure on every bed (issue 22)\n")
    print("Made by `.venv/bin/python docs/paper-factors/strong_network.py " + " ".join(map(str, works))
          + " > docs/paper-factors/strong_network.md`; the columns are the script's docstring's. Shares are of "
          "the highly stressed disks (`high`: of all disks), depths are of the bed height.\n")
    print("| bed | depth | " + " | ".join(COLUMNS) + " |")
    print("|---|---:|" + "---:|" * len(COLUMNS))
    for name, folder in run_folders(works):
        run = Run(folder)
        for depth in DEPTHS:
            row = numbers(run, depth)
            rows.append((name, depth, row))
            print(f"| {name} | {100 * depth:g}% | " + " | ".join(f"{row[k]:.3g}" for k in COLUMNS) + " |", flush=True)
    draw(rows, Path(__file__).with_name("strong_network.png"))


if __name__ == "__main__":
    main([Path(arg) for arg in sys.argv[1:]])
