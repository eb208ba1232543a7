"""The engine cross-check: the same scene in LAMMPS and LIGGGHTS, the same chain statistics.

    forcechains crosscheck SCENE.toml --out runs/crosscheck [--seeds 1 2 3] [--ranks K]

SCENE must use the engine-matched model (``[contact] model = "matched"``).
For each seed (the fill grid's: both engines start from the same grid) and
engine it simulates and analyses the scene into ``OUT/<engine>-seed<S>``
(`forcechains.pipeline`), compares the two runs of each seed with
`analysis.compare.compare`, and writes ``OUT/crosscheck.json`` and
``OUT/crosscheck.md``: per depth and chain statistic, each engine's mean
and sample standard deviation over the seeds, and whether the engines
agree, i.e. whether the difference of the means is within the
seed-to-seed spread (the larger of the two standard deviations).
DEM trajectories diverge, so only statistics can agree. Runs already
complete (``state.json`` phase ``done``) are not rerun.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from analysis.compare import STATISTICS, compare
from workflow.scene_file import seed_variant

from .pipeline import DONE, run_pipeline

ENGINES = ("lammps", "liggghts")


def run_pair(scene: Path, seed: int, out: Path, ranks: int) -> dict[str, Path]:
    """Simulate and analyse `scene` at `seed` in both engines (LIGGGHTS on `ranks`); the run folders by engine.

    Raises
    ------
    RuntimeError
        When a run does not end (its last error line).
    """
    variant = seed_variant(scene, seed, out / f"scene-seed{seed}.toml")
    folders = {}
    for engine in ENGINES:
        folder = out / f"{engine}-seed{seed}"
        outcome = run_pipeline(folder, variant, engine=engine, ranks=ranks if engine == "liggghts" else 1)
        if outcome.status != DONE:
            raise RuntimeError(f"{folder}: {outcome.status}: {outcome.message}")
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
