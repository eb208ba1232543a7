"""The full-scale Walton-Braun run measured as the factor study measures its runs, beside the 1/3-scale factors.

    .venv/bin/python docs/paper-run-walton-braun/measure.py runs/punch-paper-wb \
        --json docs/paper-run-walton-braun/measured.json \
        --overlaps-of runs/factors/{base,liggghts-matched,walton-braun,thickness-1m}-seed-1 \
        > docs/paper-run-walton-braun/measured.md

`forcechains.study.factors.measure.measure_factor_run` on the run folder at 0% and 10% (Section VI's numbers over
the whole bed and under the punch, the bed after levelling, the punch force over the bed's weight, the
alignment of sigma3 and the equivalent search angle, the Section V readings), printed in the tables of
`docs/paper-factors/factors.md` (`forcechains.study.factors.tables`) below the factor-study rows that isolate
what this run changes from the LAMMPS base: the engine (LIGGGHTS, matched elastic law), the law (Walton-Braun),
the thickness (1 m). Those rows are read back from `docs/paper-factors/runs.csv` (per seed, 1/3 scale, 3 seeds);
the full-scale LAMMPS run of `docs/paper-run/` from its summary.csv (whole bed only: its snapshots are not kept).
Chain counts grow with the bed: the columns per 1000 disks compare beds of different sizes.
A `*` marks a mean that differs from the first row's (the 1/3-scale base) by more than sqrt(spread^2 + base
spread^2), a one-seed row taking the base's spread as its own. The full-scale run's row is also written as JSON
(``--json``) so that its numbers are kept with the report. Last, the overlaps after levelling of the run and of
any further run folders given (``--overlaps-of``; the factor study's run folders are not committed).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from analysis.runs.folder import SCENE_FILE, read_snapshot_file, snapshot_path
from forcechains.study.factors.measure import measure_factor_run
from forcechains.study.factors.tables import ALIGNMENT, BED, SECTION_VI, summarise, table
from workflow.contact import WaltonBraun, law_of
from workflow.scene_file import read_scene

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
    level = {key: float(by_depth[0.0][key]) for key in ("n_particles", "n_contacts", "n_wall_contacts")}
    row = {"factor": "lammps-full-scale", "label": "full scale, LAMMPS, 0.0254 m (docs/paper-run)",
           "disks": level["n_particles"],
           "coordination": (2 * level["n_contacts"] + level["n_wall_contacts"]) / level["n_particles"]}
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


def overlaps(folder: Path) -> dict:
    """Disk-disk overlaps after levelling (depth 0), in units of the smallest radius, and the bed's height.

    Overlap delta = r_i + r_j - |x_j - x_i| (m) over every disk-disk contact: median, 95th percentile, maximum,
    divided by ``radius_min``; ``top``: the highest disk top (m); ``nominal_fill``: the disks' area over width x
    top, which exceeds the rigid-disk packing fraction by the area the overlaps hide; ``loading_ratio``: the
    median of F_n / (kn delta), F_n the normal force (N, repulsion positive here): 1 on the loading line, below
    it on a Walton-Braun unloading branch; for a walton-braun scene also ``plastic``, the median plastic
    overlap delta - F_n / k2 over ``radius_min`` (k2 the law's unloading stiffness), and ``on_unloading``, the
    share of contacts with F_n < kn delta; ``thickness``: the disks' (m).
    """
    scene = read_scene(folder / SCENE_FILE)
    law = law_of(scene)
    _, snapshot = read_snapshot_file(snapshot_path(folder, 0.0))
    pairs, r_min = snapshot.pairs, scene.particles.radius_min
    branch = snapshot.positions[pairs[:, 0]] - snapshot.positions[pairs[:, 1]]
    centres = np.linalg.norm(branch, axis=1)
    overlap = snapshot.radii[pairs[:, 0]] + snapshot.radii[pairs[:, 1]] - centres
    normal = np.sum(snapshot.forces * branch, axis=1) / centres
    top = float(np.max(snapshot.positions[:, 1] + snapshot.radii))
    median, p95, largest = np.percentile(overlap / r_min, [50, 95, 100])
    row = {"median": median, "p95": p95, "max": largest, "top": top, "thickness": scene.particles.thickness,
           "nominal_fill": float(np.sum(np.pi * snapshot.radii**2)) / (scene.box.width * top),
           "loading_ratio": float(np.median(normal / (law.kn * overlap)))}
    if isinstance(law, WaltonBraun):
        row.update(plastic=float(np.median(overlap - normal / law.unloading_stiffness)) / r_min,
                   on_unloading=float(np.mean(normal < law.kn * overlap)))
    return row


def print_overlaps(folders: list[Path]) -> None:
    """The `overlaps` of each run folder as a Markdown table."""
    print("## Overlaps after levelling (depth 0)\n")
    print("| run | thickness, m | median overlap / r_min | 95th percentile | max | bed top, m | disk area / (width x top) "
          "| median F_n / (kn delta) | median plastic overlap / r_min | on an unloading branch |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for folder in folders:
        row = overlaps(folder)
        plastic = f"{row['plastic']:.4f} | {row['on_unloading']:.3f}" if "plastic" in row else "- | -"
        print(f"| {folder.name} | {row['thickness']:g} | {row['median']:.4f} | {row['p95']:.4f} | {row['max']:.3f} | "
              f"{row['top']:.4f} | {row['nominal_fill']:.4f} | {row['loading_ratio']:.3f} | "
              + plastic + " |")
    print()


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
    print("# The full-scale Walton-Braun run, measured as the factor study measures its runs\n")
    for title, columns in (("Section VI, whole bed", [(t, k.format(r="bed"), d) for t, k, d in SECTION_VI] + per_disk),
                           ("Section VI, under the punch", [(t, k.format(r="punch"), d) for t, k, d in SECTION_VI]),
                           ("The bed and the cost", BED),
                           ("Alignment and the equivalent search angle", ALIGNMENT)):
        print(f"## {title}\n")
        print("\n".join(table(rows, columns)) + "\n")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the full-scale run folder")
    parser.add_argument("--json", type=Path, help="also write the run's measured row here")
    parser.add_argument("--overlaps-of", type=Path, nargs="*", default=[],
                        help="further run folders (e.g. runs/factors/*-seed-1) whose overlaps to list beside the run's")
    args = parser.parse_args()
    main(args.run, args.json)
    print_overlaps([args.run, *args.overlaps_of])
