"""The engine cross-check: the same scene in two or more engines, the same chain statistics.

    forcechains crosscheck SCENE.toml --out runs/crosscheck [--engines lammps,liggghts] [--seeds 1 2 3] [--ranks K]

SCENE must use a law every engine of the list runs with the same numbers
(``[contact] model = "matched"`` for LAMMPS and LIGGGHTS, ``"viscoelastic"``
for those and YADE). For each seed (the fill grid's: every engine starts
from the same grid) and engine it simulates and analyses the scene into
``OUT/<engine>-seed<S>`` (`forcechains.pipeline`), compares each engine's
runs with the first engine's of the same seed (`analysis.runs.compare.compare`),
and writes ``OUT/crosscheck.json`` and ``OUT/crosscheck.md``: per depth and
chain statistic, each engine's mean and sample standard deviation over the
seeds, and whether the engines agree, i.e. whether the difference of the
means is within the seed-to-seed spread (the larger of the two standard
deviations), and each engine's wall time. DEM trajectories diverge, so only
statistics can agree. Runs already complete (``state.json`` phase ``done``)
are not rerun. The same-state check is `forcechains.same_state`.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from analysis.runs.compare import STATISTICS, compare
from analysis.runs.folder import read_state
from workflow.scene_file import seed_variant

from .pipeline import DONE, run_pipeline

ENGINES = ("lammps", "liggghts")
"""The default engines, the first the reference."""


def run_engines(scene: Path, seed: int, out: Path, ranks: int, engines: tuple[str, ...] = ENGINES) -> dict[str, Path]:
    """Simulate and analyse `scene` at `seed` in each engine (LIGGGHTS on `ranks`); the run folders by engine.

    Raises
    ------
    RuntimeError
        When a run does not end (its last error line).
    """
    variant = seed_variant(scene, seed, out / f"scene-seed{seed}.toml")
    folders = {}
    for engine in engines:
        folder = out / f"{engine}-seed{seed}"
        outcome = run_pipeline(folder, variant, engine=engine, ranks=ranks if engine == "liggghts" else 1)
        if outcome.status != DONE:
            raise RuntimeError(f"{folder}: {outcome.status}: {outcome.message}")
        folders[engine] = folder
    return folders


def summarise(comparisons: list[dict], engines: tuple[str, str] = ENGINES) -> dict:
    """Per depth and statistic: means and spreads over seeds of the two engines, difference, agreement."""
    rows = []
    for label in comparisons[0]["pairs"]:
        for key, name in STATISTICS:
            values = {engine: [c["pairs"][label][side][key] for c in comparisons] for engine, side in zip(engines, "ab")}
            if any(v is None for vs in values.values() for v in vs):
                continue
            means = {engine: statistics.fmean(vs) for engine, vs in values.items()}
            spread = max(statistics.stdev(vs) if len(vs) > 1 else 0.0 for vs in values.values())
            difference = means[engines[1]] - means[engines[0]]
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
    return {"engines": list(engines), "rows": rows, "agreeing": sum(r["agree"] for r in rows), "cells": len(rows)}


def markdown(summary: dict, seeds: list[int], wall_seconds: dict[str, float] | None = None) -> str:
    """One engine pair's summary as a Markdown table (and each engine's wall time, summed over the seeds)."""
    first, second = summary["engines"]
    names = {"lammps": "LAMMPS", "liggghts": "LIGGGHTS", "yade": "YADE"}
    a, b = names.get(first, first), names.get(second, second)
    lines = [
        f"# Cross-check: {a} against {b}, seeds {', '.join(map(str, seeds))}",
        "",
        f"{summary['agreeing']} of {summary['cells']} (depth, statistic) cells agree "
        "(|difference of the means| <= the larger seed-to-seed standard deviation).",
        "",
    ]
    if wall_seconds:
        lines += ["Wall time (simulate, all seeds): " + ", ".join(
            f"{names.get(engine, engine)} {seconds / 60:.1f} min" for engine, seconds in wall_seconds.items()), ""]
    lines += [
        f"| depth | statistic | {a} mean | {b} mean | difference | spread | agree |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary["rows"]:
        lines.append(
            f"| {r['depth']} | {r['statistic']} | {r['means'][first]:.4g} | {r['means'][second]:.4g} | "
            f"{r['difference']:.3g} | {r['spread']:.3g} | {'yes' if r['agree'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def crosscheck(scene: Path, out: Path, seeds: list[int], ranks: int = 1, engines: tuple[str, ...] = ENGINES) -> dict:
    """Run, analyse and compare `scene` in each engine for each seed; write and return the summary.

    With two engines the summary is the pair's (`summarise`); with more, ``{"pairs": {other: summary}}``
    of each other engine against the first.
    """
    out.mkdir(parents=True, exist_ok=True)
    runs = [run_engines(scene, seed, out, ranks, engines) for seed in seeds]
    seconds = {engine: sum(sum((read_state(folders[engine]) or {}).get("wall_seconds", {}).values()) for folders in runs)
               for engine in engines}
    summaries, texts = {}, []
    for other in engines[1:]:
        comparisons = [compare(folders[engines[0]], folders[other]) for folders in runs]
        summaries[other] = {**summarise(comparisons, (engines[0], other)), "comparisons": comparisons}
        texts.append(markdown(summaries[other], seeds, {engines[0]: seconds[engines[0]], other: seconds[other]}))
    result = summaries[engines[1]] if len(engines) == 2 else {"pairs": summaries}
    (out / "crosscheck.json").write_text(json.dumps({"seeds": seeds, "wall_seconds": seconds, **result}, indent=2))
    (out / "crosscheck.md").write_text("\n".join(texts))
    return result
