"""``forcechains study --plan factors``: run the factor study, measure it, publish it.

Runs the factors of `forcechains.study.factors` (`forcechains.study.runner`:
one core per run, resumable), measures every finished run
(`forcechains.study.factor_measure`; measurements are kept beside the run
as ``WORK/<run>.measured.json``, so a re-run measures only new runs) and
writes into the output folder:

* ``runs.csv``: one row per run (seed);
* ``factors.csv``: one row per factor, seed means and spreads (`forcechains.study.factor_tables`);
* ``factors.md``: the tables;
* ``shifts.png``: each factor's Section VI numbers against the base's and the paper's.
"""

from __future__ import annotations

import json
from pathlib import Path

from analysis.run_folder import write_atomically

from ..pipeline import DONE
from .factor_measure import depth_tag, measure_factor_run
from .factor_tables import markdown, plot_shifts, summarise, write_csv
from .factors import Factor, FactorOptions, factor_plan, factor_runs
from .runner import read_outcome, run_all

MEASURED_SUFFIX = ".measured.json"


def measured(work: Path, factor: Factor, options: FactorOptions) -> list[dict]:
    """The measurement rows of the factor's finished runs (measured once, then read back)."""
    rows = []
    depths = (0.0, options.depth, options.deep_depth) if factor.name == "base" else (0.0, options.depth)
    for run in factor.runs:
        outcome = read_outcome(work, run)
        if outcome is None or outcome.status != DONE:
            continue
        cache = work / f"{run.folder}{MEASURED_SUFFIX}"
        if cache.exists():
            row = json.loads(cache.read_text())
        else:
            row = measure_factor_run(work / run.folder, depths)
            write_atomically(cache, json.dumps(row) + "\n")
        rows.append({"factor": factor.name, "label": factor.label, "folder": run.folder,
                     "seed": run.data["scene"]["seed"], **row})
    return rows


def run_factor_study(data: dict, scene: Path, work: Path, out: Path, workers: int,
                     options: FactorOptions = FactorOptions(), simulate: bool = True) -> tuple[list[Path], dict]:
    """Run (unless `simulate` is False), measure and publish the factor study of base scene `data`.

    Returns
    -------
    files : list of Path
        What was written into `out`.
    outcomes : dict
        Outcome of each run by folder (empty without `simulate`).
    """
    factors = factor_plan(data, options)
    outcomes = run_all(factor_runs(factors), work, workers) if simulate else {}
    per_factor = {factor.name: measured(work, factor, options) for factor in factors}
    per_run = [row for rows in per_factor.values() for row in rows]
    summary = summarise({name: rows for name, rows in per_factor.items() if rows})
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "runs.csv", out / "factors.csv", out / "factors.md", out / "shifts.png"]
    write_csv(files[0], per_run)
    write_csv(files[1], summary)
    heading = (f"# Factor study of {scene}\n\n"
               f"Runs: {len(per_run)} finished of {len(factor_runs(factors))}; depths 0% and "
               f"{depth_tag(options.depth)}% (the base also {depth_tag(options.deep_depth)}%).")
    files[2].write_text(markdown(summary, heading) + "\n")
    if summary:
        plot_shifts(files[3], summary)
    return files, outcomes
