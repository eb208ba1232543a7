"""The fast protocol against the faithful one: Section VI's numbers at 0% and 10%, and what each costs.

    .venv/bin/python docs/paper-run-fast/protocols.py \
        --faithful runs/factors/base-seed-1 runs/faithful/default/seed-2 runs/faithful/default/seed-3 \
        --fast runs/fast/default/seed-1 runs/fast/default/seed-2 runs/fast/default/seed-3 \
        --full-faithful docs/paper-run/summary.csv --full-fast runs/punch-paper-fast/analysis/summary.csv \
        > docs/paper-run-fast/protocols.md

At 1/3 scale (`inputs/punch-default.toml`, Table I's protocol, against `inputs/punch-default-fast.toml`),
each run's snapshots at 0% and 10% of the bed height are analysed with the finder's defaults (eq. 1 with the
run's disk thickness, eq. 5, alpha = 45 deg; `analysis.find_force_chains`), whole bed: the fraction of the
highly stressed disks in chains, the mean chain length (disks), the chains per 1000 disks and the decay length
of the exponential length law (disks). Mean ± sample standard deviation over the seeds, and the difference of
the means in units of the faithful protocol's standard deviation (``|d| <= 1``: within its seed spread). At
full scale, one run of each, from the ``summary.csv`` of their reports, the difference in units of the
spread expected there (`FULL_SCALE_SPREAD`). Costs: steps and simulated time (s)
of the preparation (fill, both settles) and of the indentation, and the wall time (s) of each.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

from analysis import find_force_chains
from forcechains import Run
from workflow.runstate import RunState

DEPTHS = (0.0, 0.10)
FULL_SCALE_SPREAD = 3.0
"""The 1/3-scale seed spread over the full scale's expected one: 9 times the disks, spread as 1/sqrt(disks)."""


def section_vi(stats: dict, disks: int) -> dict:
    """The four numbers of one analysis' statistics (module docstring)."""
    return {"in_chains": stats["chain_fraction_of_high_stress"], "mean_length": stats["mean_length"],
            "chains_per_1000": 1000.0 * stats["n_chains"] / disks, "decay_length": stats["decay_length"]}


def numbers(folder: Path) -> dict:
    """Section VI's numbers at each depth and the run's costs."""
    run, state = Run(folder), RunState.load(folder)
    row = {}
    for depth in DEPTHS:
        snapshot = run.snapshots[depth]
        stats = find_force_chains(snapshot).stats
        row.update({f"{key} {100 * depth:g}%": value for key, value in section_vi(stats, snapshot.n_particles).items()})
    dt = run.table["numerics"]["timestep"]
    prepared = state.phase_ends["settle_level"]["step"]
    row["preparation steps"], row["preparation simulated s"] = prepared, prepared * dt
    row["indentation steps"] = state.phase_ends["indent"]["step"] - prepared
    row["indentation simulated s"] = row["indentation steps"] * dt
    row["preparation wall s"] = state.wall_seconds["settle_fill"] + state.wall_seconds["settle_level"]
    row["indentation wall s"] = state.wall_seconds["indent"]
    row["wall s"] = sum(state.wall_seconds.values())
    return row


def summary_numbers(path: Path) -> dict:
    """Section VI's numbers at each depth from a report's ``summary.csv``."""
    rows = {round(float(r["depth_percent"]), 6): r for r in csv.DictReader(open(path))}
    out = {}
    for depth in DEPTHS:
        r = rows[round(100 * depth, 6)]
        stats = {"chain_fraction_of_high_stress": float(r["chain_fraction_of_high_stress"]),
                 "mean_length": float(r["mean_length"]), "n_chains": int(r["n_chains"]),
                 "decay_length": float(r["decay_length"])}
        out.update({f"{key} {100 * depth:g}%": v for key, v in section_vi(stats, int(r["n_particles"])).items()})
    return out


def cell(values: list[float]) -> str:
    mean = statistics.fmean(values)
    return f"{mean:.4g} ± {statistics.stdev(values):.2g}" if len(values) > 1 else f"{mean:.4g}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faithful", nargs="+", type=Path, required=True)
    parser.add_argument("--fast", nargs="+", type=Path, required=True)
    parser.add_argument("--full-faithful", type=Path)
    parser.add_argument("--full-fast", type=Path)
    args = parser.parse_args(argv)
    faithful, fast = [numbers(f) for f in args.faithful], [numbers(f) for f in args.fast]
    print("# The fast protocol against the faithful one\n")
    print("Made by `.venv/bin/python docs/paper-run-fast/protocols.py` (its docstring has the command and the "
          "definitions). Wall times were measured on a loaded machine; steps and simulated times are not "
          "affected by the load. A run that indents deeper than 10% counts those steps too.\n")
    print(f"## 1/3 scale: {len(faithful)} seeds of each protocol\n")
    print("| quantity | faithful (Table I) | fast | difference / faithful spread |")
    print("|---|---:|---:|---:|")
    for key in faithful[0]:
        a, b = [r[key] for r in faithful], [r[key] for r in fast]
        spread = statistics.stdev(a) if len(a) > 1 else 0.0
        ratio = (statistics.fmean(b) - statistics.fmean(a)) / spread if spread and "%" in key else None
        print(f"| {key} | {cell(a)} | {cell(b)} | {'' if ratio is None else f'{ratio:+.2f}'} |")
    if args.full_faithful and args.full_fast:
        full_a, full_b = summary_numbers(args.full_faithful), summary_numbers(args.full_fast)
        print("\n## Full scale: one run of each\n")
        print("| quantity | faithful (docs/paper-run/) | fast | difference / expected full-scale spread |")
        print("|---|---:|---:|---:|")
        for key in full_a:
            spread = statistics.stdev([r[key] for r in faithful]) / FULL_SCALE_SPREAD
            print(f"| {key} | {full_a[key]:.4g} | {full_b[key]:.4g} | {(full_b[key] - full_a[key]) / spread:+.2f} |")


if __name__ == "__main__":
    main()
