"""Cross-check 2 of issue 5: the same scene in LAMMPS and LIGGGHTS, the same chain statistics.

    python -m workflow.crosscheck SCENE.toml --out runs/crosscheck [--seeds 1 2 3] [--ranks K]

SCENE must use the engine-matched model (``[contact] model = "matched"``).
For each seed (the fill grid's: both engines start from the same grid) and
engine the script runs ``forcechains simulate`` and ``forcechains analyze``
into ``OUT/<engine>-seed<S>``, compares the two runs of each seed with
`analysis.compare.compare`, and writes ``OUT/crosscheck.json`` and
``OUT/crosscheck.md``: per depth and chain statistic, each engine's mean
and sample standard deviation over the seeds, and whether the engines
agree, i.e. whether the difference of the means is within the
seed-to-seed spread (the larger of the two standard deviations).
DEM trajectories diverge, so only statistics can agree. Runs already
complete (``state.json`` phase ``done``) are not rerun.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

from analysis.compare import STATISTICS, compare
from analysis.run_folder import ANALYSIS_DIR, STATE_FILE

from .runstate import RunState
from .scene_file import seed_variant

ENGINES = ("lammps", "liggghts")


def forcechains(*args: str) -> None:
    """Run ``forcechains ARGS`` in a subprocess (LIGGGHTS errors end processes)."""
    subprocess.run([sys.executable, "-m", "workflow.cli", *args], check=True)


def run_pair(scene: Path, seed: int, out: Path, ranks: int) -> dict[str, Path]:
    """Simulate and analyse `scene` at `seed` in both engines; the run folders by engine."""
    folders = {}
    for engine in ENGINES:
        folder = out / f"{engine}-seed{seed}"
        finished = (folder / STATE_FILE).exists() and RunState.load(folder).phase == "done"
        if not finished:
            if (folder / STATE_FILE).exists():
                where = ["--resume", str(folder)]
            else:
                where = [str(seed_variant(scene, seed, out / f"scene-seed{seed}.toml")), "--out", str(folder)]
            extra = ["--engine", engine, "--ranks", str(ranks)] if engine == "liggghts" else []
            forcechains("simulate", *where, *extra)
        if not (folder / ANALYSIS_DIR).exists():
            forcechains("analyze", str(folder))
        folders[engine] = folder
    return folders


def summarise(comparisons: list[dict]) -> dict:
    """Per depth and statistic: means and spreads over seeds of each engine, difference, agreement."""
    rows = []
    for label in comparisons[0]["pairs"]:
        for key, name in STATISTICS:
            values = {engine: [c["pairs"][label][side][key] for c in comparisons] for engine, side in zip(ENGINES, "ab")}
            if any(v is None for vs in values.values() for v in vs):
                continue
            means = {engine: statistics.fmean(vs) for engine, vs in values.items()}
            spread = max(statistics.stdev(vs) if len(vs) > 1 else 0.0 for vs in values.values())
            difference = means["liggghts"] - means["lammps"]
            rows.append(
                {
                    "depth": label,
                    "statistic": name,
                    "values": values,
                    "means": means,
                    "spread": spread,
                    "difference": difference,
                    "agree": abs(difference) <= spread,
                }
            )
    return {"rows": rows, "agreeing": sum(r["agree"] for r in rows), "cells": len(rows)}


def markdown(summary: dict, seeds: list[int]) -> str:
    """The summary as a Markdown table."""
    lines = [
        f"# Cross-check 2: LAMMPS against LIGGGHTS, seeds {', '.join(map(str, seeds))}",
        "",
        f"{summary['agreeing']} of {summary['cells']} (depth, statistic) cells agree "
        "(|difference of the means| <= the larger seed-to-seed standard deviation).",
        "",
        "| depth | statistic | LAMMPS mean | LIGGGHTS mean | difference | spread | agree |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary["rows"]:
        lines.append(
            f"| {r['depth']} | {r['statistic']} | {r['means']['lammps']:.4g} | {r['means']['liggghts']:.4g} | "
            f"{r['difference']:.3g} | {r['spread']:.3g} | {'yes' if r['agree'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def crosscheck(scene: Path, out: Path, seeds: list[int], ranks: int = 1) -> dict:
    """Run, analyse and compare `scene` in both engines for each seed; write and return the summary."""
    out.mkdir(parents=True, exist_ok=True)
    comparisons = []
    for seed in seeds:
        folders = run_pair(scene, seed, out, ranks)
        comparisons.append(compare(folders["lammps"], folders["liggghts"]))
    summary = summarise(comparisons)
    (out / "crosscheck.json").write_text(json.dumps({"seeds": seeds, "comparisons": comparisons, **summary}, indent=2))
    (out / "crosscheck.md").write_text(markdown(summary, seeds))
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m workflow.crosscheck", description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", type=Path, help='scene file with [contact] model = "matched"')
    parser.add_argument("--out", type=Path, default=Path("runs/crosscheck"), help="folder of the runs and the summary")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="fill-grid seeds (default 1 2 3)")
    parser.add_argument("--ranks", type=int, default=1, help="MPI ranks of the LIGGGHTS runs")
    args = parser.parse_args(argv)
    crosscheck(args.scene, args.out, args.seeds, args.ranks)
    print((args.out / "crosscheck.md").read_text(), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
