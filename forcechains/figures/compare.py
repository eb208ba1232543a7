"""The figure of `forcechains compare`: each statistic of two analyses, depth by depth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis.runs.compare import TABLE


def plot(comparison: dict, path: Path) -> None:
    """One panel per statistic, A and B against the snapshot label."""
    labels = list(comparison["pairs"])
    figure = Figure(figsize=(4 * len(TABLE), 3.6), constrained_layout=True)
    axes = figure.subplots(1, len(TABLE))
    for axis, (key, name) in zip(axes, TABLE):
        for side, marker in (("a", "o-"), ("b", "s--")):
            values = [comparison["pairs"][label][side][key] for label in labels]
            values = [np.nan if v is None else v for v in values]
            axis.plot(range(len(labels)), values, marker, label=f"{side.upper()}: {Path(comparison[side]).name}")
        axis.set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=8)
        axis.set_title(name)
        axis.set_xlabel("snapshot (indentation depth)")
    axes[0].legend(fontsize=8)
    figure.savefig(path, dpi=120)
