"""The full-scale Walton-Braun run measured as the factor study measures its runs, beside the 1/3-scale factors.

    .venv/bin/python docs/paper-run-walton-braun/measure.py runs/punch-paper-wb > docs/paper-run-walton-braun/measured.md

`forcechains.study.factor_measure.measure_factor_run` on the run folder at 0% and 10% (Section VI's numbers over
the whole bed and under the punch, the bed after levelling, the punch force over the bed's weight, the
alignment of sigma3 and the equivalent search angle, the Section V readings), printed in the tables of
`docs/paper-factors/factors.md` (`forcechains.study.factor_tables`) below the factor-study rows that isolate
what this run changes from the LAMMPS base: the engine (LIGGGHTS, matched elastic law), the law (Walton-Braun),
the thickness (1 m). Those rows are read back from `docs/paper-factors/runs.csv` (per seed, 1/3 scale, 3 seeds);
the full-scale LAMMPS run of `docs/paper-run/` from its summary.csv (whole bed only: its snapshots are not kept).
Chain counts grow with the bed: the columns per 1000 disks compare beds of different sizes.
A `*` marks a mean that differs from the first row's (the 1/3-scale base) by more than sqrt(spread^2 + base
spread^2), a one-seed row taking the base's spread as its own. The full-scale run's row is also written as JSON
(second argument, optional) so that its numbers are kept with the report.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from forcechains.study.factor_measure import measure_factor_run
from forcechains.study.factor_tables import ALIGNMENT, BED, SECTION_VI, table, summarise

FACTORS = ("base", "liggghts-matched", "walton-braun", "thickness-1m")
"""Factor-study rows shown, in order (the first is the reference of the ``*`` marks)."""

DOCS = Path(__file__).resolve().parents[1]
RUNS_CSV = DOCS / "paper-factors" / "runs.csv"
LAMMPS_SUMMARY = DOCS / "paper-run" / "summary.csv"
"""The full-scale LAMMPS run's per-depth table (its snapshots are not kept: Section VI and coordination only)."""


def _number(text: str) -> float | str | None:
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def factor_runs() -> dict[str, list[dict]]:
    """The factor study's per-seed rows of `FACTORS`, numbers parsed, from the committed runs.csv."""
    with open(RUNS_CSV, newline="") as stream:
        rows = [{key: _number(value) for key, value in row.items()} for row in csv.DictReader(stream)]
    return {name: [row for row in rows if row["factor"] == name] for name in FACTORS}


def lammps_full_scale() -> dict:
    """The row of the full-scale LAMMPS run (`docs/paper-run/`) from its summary.csv, whole bed, 0% and 10%."""
    with open(LAMMPS_SUMMARY, newline="") as stream:
        by_depth = {float(r["depth_percent"]): r for r in csv.DictReader(stream)}
    row = {"factor": "lammps-full-scale", "label": "full scale, LAMMPS, 0.0254 m (docs/paper-run)",
           "disks": float(by_depth[0.0]["n_particles"]),
           "coordination": (2 * float(by_depth[0.0]["n_contacts"]) + float(by_depth[0.0]["n_wall_contacts"]))
           / float(by_depth[0.0]["n_particles"])}
    for percent, tag in ((0.0, "0"), (10.0, "10")):
        depth = by_depth[percent]
        row[f"in_chains_of_high_bed_{tag}"] = float(depth["chain_fraction_of_high_stress"])
        row[f"mean_length_bed_{tag}"] = float(depth["mean_length"])
        row[f"chains_bed_{tag}"] = float(depth["n_chains"])
    return row


def with_chains_per_disk(row: dict) -> dict:
    """`row` with ``chains_per_kdisk_<region>_<depth>``: chains per 1000 disks of the bed (comparable across sizes)."""
    row = dict(row)
    for key in [k for k in row if k.startswith("chains_bed_")]:
        if row[key] is not None and row.get("disks"):
            row[key.replace("chains_", "chains_per_kdisk_")] = 1000.0 * row[key] / row["disks"]
    return row


def main(folder: Path, json_out: Path | None = None) -> None:
    row = measure_factor_run(folder, (0.0, 0.10))
    if json_out is not None:
        json_out.write_text(json.dumps(row, indent=1, sort_keys=True) + "\n")
    groups = factor_runs()
    groups["lammps-full-scale"] = [lammps_full_scale()]
    groups["full-scale"] = [{**row, "factor": "full-scale", "label": f"full scale, Walton-Braun, 1 m ({folder.name})"}]
    rows = summarise({name: [with_chains_per_disk(r) for r in group] for name, group in groups.items()})
    per_disk = [("chains per 1000 disks, 0%", "chains_per_kdisk_bed_0", 2),
                ("chains per 1000 disks, 10%", "chains_per_kdisk_bed_10", 2)]
    for title, columns in (("Section VI, whole bed", [(t, k.format(r="bed"), d) for t, k, d in SECTION_VI] + per_disk),
                           ("Section VI, under the punch", [(t, k.format(r="punch"), d) for t, k, d in SECTION_VI]),
                           ("The bed and the cost", BED),
                           ("Alignment and the equivalent search angle", ALIGNMENT)):
        print(f"## {title}\n")
        print("\n".join(table(rows, columns)) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]) if len(sys.argv) > 2 else None)
