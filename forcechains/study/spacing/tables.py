"""The spacing study's files: ``spacing.md``, ``matching.csv``, ``setups.csv`` and ``matching.png``.

From the results of `forcechains.study.spacing.measure`: the per-seed rows
as CSV, the tables of the seed means and what they say (`conclusions`), and
the fine run's matching rate against spacing.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from analysis.runs.folder import write_atomically

from ...environment import installed_versions, python_and_machine
from .measure import MATCHING, STATISTICS
from .plan import FINE


def _csv(rows: list[dict]) -> str:
    """CSV text of rows with the same keys (a header from the first); empty for no rows."""
    text = io.StringIO()
    if rows:
        writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return text.getvalue()


def _value(mean: float | None, spread: float | None, digits: int = 3) -> str:
    """``mean +- spread`` at `digits` decimals (without the spread when None); ``-`` without a mean."""
    if mean is None or np.isnan(mean):
        return "-"
    return f"{mean:.{digits}f}" + ("" if spread is None else f" +- {spread:.{digits}f}")


def markdown(results: dict[str, list[dict]], scene: Path, command: str, elapsed: float, workers: int) -> str:
    """spacing.md: the matching rate by spacing, the set-ups' effect, and what they say."""
    lines = ["# Snapshot spacing and chain tracking", "",
             f"Scene `{scene}`; made with `{command}` ({workers} run(s) at a time, one core each): the runs took "
             f"{results['run_seconds'] / 60:.1f} minutes of wall time in all (their phases, from state.json), this "
             f"measurement {elapsed / 60:.1f} minutes; {python_and_machine()}, " + ", ".join(installed_versions()) + ".",
             "",
             "## Matching rate against snapshot spacing", "",
             "Share of the chains at one snapshot that are continued at the next (whole bed, and under the punch), "
             "survival of the first snapshot's tracks to the range's last, and ends and begins per chain per "
             "transition; mean +- standard deviation over seeds.", "",
             "| run | range | spacing % | snapshots | matching rate | under the punch | survival | survival under "
             "the punch | ends per chain | begins per chain |", "|---|---|---:|---:|" + "---:|" * 6]
    for row in sorted(results["matching"], key=lambda r: (r["range"] != results["fine_range"], r["run"], r["spacing"])):
        lines.append(f"| {row['run']} | {row['range']} | {100 * row['spacing']:g} | {row['snapshots']} | "
                     + " | ".join(_value(row[key], row[f"{key}_sd"], 2) for key in MATCHING) + " |")
    lines += ["", "## Do the added set-ups change the chain statistics?", "",
              f"The fine run ({results['added_setups']} more snapshot set-ups, over {results['fine_range']}) against "
              "the coarse run, both branched "
              "from the same settled bed; 'beyond' when the difference of the seed means exceeds the larger of the "
              "two seed-to-seed standard deviations. Jaccard: per-disk chain membership of the two runs at that "
              "depth (1: the same chains).", "",
              "| depth % | statistic | coarse | fine | difference | beyond the spread | chain Jaccard |",
              "|---:|---|---:|---:|---:|---|---:|"]
    shown = [row for row in results["setups"] if any(abs(row["depth"] - d) < 5e-7 for d in results["focus"])]
    for row in shown:
        beyond = "-" if row["beyond_spread"] is None else ("**yes**" if row["beyond_spread"] else "no")
        lines.append(f"| {100 * row['depth']:g} | {row['statistic']} | {_value(row['coarse'], row['coarse_sd'])} | "
                     f"{_value(row['fine'], row['fine_sd'])} | {_value(row['difference'], None)} | {beyond} | "
                     f"{_value(row['jaccard_in_chains'], None, 2)} |")
    lines += ["", "## What it says", "", *conclusions(results), ""]
    return "\n".join(lines) + "\n"


def conclusions(results: dict[str, list[dict]]) -> list[str]:
    """Sentences (Markdown bullets) read off the summaries."""
    fine = sorted((row for row in results["matching"] if row["run"] == FINE and row["range"] == results["fine_range"]),
                  key=lambda row: row["spacing"])
    lines = []
    if fine:
        rates = ", ".join(f"{_value(row['matching_rate'], row['matching_rate_sd'], 2)} at {100 * row['spacing']:g}%"
                          for row in fine)
        lines.append(f"* Matching rate (whole bed) by spacing over {fine[0]['range']}: {rates}.")
    after = [row for row in results["setups"]  # the focus depths after the first added set-up (before: the same run)
             if row["depth"] > results["fine_from"] + 5e-7 and any(abs(row["depth"] - d) < 5e-7 for d in results["focus"])]
    judged = [row for row in after if row["beyond_spread"] is not None]
    if not judged:
        lines.append("* One seed: no seed spread to judge the set-ups' effect by; the differences are in the table.")
    else:
        beyond = [f"{row['statistic']} at {100 * row['depth']:g}%" for row in judged if row["beyond_spread"]]
        chance = results.get("chance_beyond")
        lines.append(f"* The added set-ups change {len(beyond)} of {len(judged)} statistic x depth cells beyond the "
                     "seed spread" + (f" ({', '.join(beyond)})" if beyond else "")
                     + ("" if chance is None else f"; with these seeds, chance alone puts {100 * chance:.0f}% of the "
                        f"cells ({chance * len(judged):.1f} of {len(judged)}) beyond it when nothing changes") + ".")
    focus = [row for row in results["setups"] if any(abs(row["depth"] - d) < 5e-7 for d in results["focus"])]
    jaccard = [row for row in focus if row["statistic"] == STATISTICS[0] and row["jaccard_in_chains"] is not None]
    if jaccard:
        lines.append("* Chain membership of the fine against the coarse run (Jaccard, seed mean): "
                     + ", ".join(f"{row['jaccard_in_chains']:.2f} at {100 * row['depth']:g}%" for row in jaccard) + ".")
    return lines


def plot_matching(path: Path, results: dict[str, list[dict]]) -> None:
    """matching.png: the fine run's matching rate against spacing, whole bed and under the punch."""
    from forcechains.figures import paper as plots

    rows = sorted((row for row in results["matching"] if row["run"] == FINE and row["range"] == results["fine_range"]),
                  key=lambda row: row["spacing"])
    plots.matching_rates(path, [100 * row["spacing"] for row in rows],
                         {name: ([row[key] for row in rows], [row[f"{key}_sd"] for row in rows])
                          for name, key in (("whole bed", "matching_rate"), ("under the punch", "under_matching_rate"))},
                         f"Matching rate against snapshot spacing ({rows[0]['range'] if rows else ''})")


def publish(out: Path, results: dict[str, list[dict]], scene: Path, command: str, elapsed: float,
            workers: int) -> list[Path]:
    """Write ``spacing.md``, ``matching.csv``, ``setups.csv`` and ``matching.png``; return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "matching.csv", out / "setups.csv", out / "matching.png", out / "spacing.md"]
    write_atomically(files[0], _csv(results["matching_rows"]))
    write_atomically(files[1], _csv(results["setup_rows"]))
    plot_matching(files[2], results)
    write_atomically(files[3], markdown(results, scene, command, elapsed, workers))
    return files
