"""The closest combination, measured: Section VI's numbers of the base and the friction-0.5 beds at narrower alphas.

    .venv/bin/python docs/paper-factors/narrow_alpha.py runs/factors > docs/paper-factors/narrow_alpha.txt

For each alpha (degrees) and factor: in chains / highly stressed and mean length at 0% and 10% (whole bed),
and the change of the chain count from 0% to 10% over the whole bed and under the punch (the column of
`forcechains.study.factors.measure.under_punch_column`), mean ± sample standard deviation over the seeds.
"""

import statistics
import sys
from pathlib import Path

from analysis import find_force_chains
from analysis.runs.folder import read_run_scene, read_snapshot_file, snapshot_path
from forcechains.study.factors.measure import under_punch_column

ALPHAS = (26.0, 28.0, 30.0, 45.0)
FACTORS = ("base", "friction-0.5")


def numbers(folder: Path, alpha: float) -> dict:
    scene, row = read_run_scene(folder), {}
    for depth in (0.0, 0.10):
        _, snapshot = read_snapshot_file(snapshot_path(folder, depth))
        whole = find_force_chains(snapshot, alpha=alpha).stats
        column = find_force_chains(snapshot, alpha=alpha, region=under_punch_column(snapshot, scene)).stats
        tag = f"{100 * depth:g}"
        row[f"fraction {tag}%"] = whole["chain_fraction_of_high_stress"]
        row[f"length {tag}%"] = whole["mean_length"]
        row[f"chains {tag}%"], row[f"punch chains {tag}%"] = whole["n_chains"], column["n_chains"]
    row["change"] = row["chains 10%"] - row["chains 0%"]
    row["punch change"] = row["punch chains 10%"] - row["punch chains 0%"]
    return row


def main(work: Path) -> None:
    keys = ("fraction 0%", "fraction 10%", "length 0%", "length 10%", "change", "punch change")
    print("| alpha | factor | " + " | ".join(keys) + " |")
    print("|---:|---|" + "---:|" * len(keys))
    for alpha in ALPHAS:
        for factor in FACTORS:
            rows = [numbers(folder, alpha) for folder in sorted(work.glob(f"{factor}-seed-[0-9]"))]
            cells = [f"{statistics.fmean(r[k] for r in rows):.3g} ± {statistics.stdev(r[k] for r in rows):.2g}"
                     for k in keys]
            print(f"| {alpha:g} | {factor} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
