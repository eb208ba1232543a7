"""The spacing study's measurements and its files (`forcechains.study.spacing`).

* `matching_rows`: per seed, run, depth range and spacing, the tracking of
  the snapshots sub-sampled at that spacing: matching rate (share of chains
  continued at the next snapshot), survival to the range's last depth, ends
  and begins per chain per transition, whole bed and under the punch.
* `setup_rows`: per seed, coarse depth and statistic, the coarse and the fine
  run's value, and the per-disk chain membership Jaccard of the two.
* `summarise`: the seed means and spreads of both, and, per statistic and
  depth, whether the fine run differs from the coarse beyond the seed
  spread (the larger standard deviation of the two runs' seeds).
"""

from __future__ import annotations

import csv
import io
import statistics
from pathlib import Path

import numpy as np

from analysis.compare import compare_pair
from analysis.region import under_punch_box
from analysis.run_folder import read_run_analyses, read_run_scene, read_state, write_atomically
from analysis.run_tracks import pooled_matching_rate, run_steps, steps_in_window
from analysis.tracking import track_chains

from ..environment import installed_versions, python_and_machine
from .plan import BASE
from .spacing import COARSE, FINE, SpacingOptions

STATISTICS = ("n_chains", "fraction_high_stress", "fraction_in_chains", "mean_length", "decay_length")
"""The chain statistics compared between the coarse and the fine run."""
MATCHING = ("matching_rate", "under_matching_rate", "survival", "under_survival", "ends_share", "begins_share")
"""The tracking measures of a sub-sampled run."""


def _tracking(steps, scene: dict, min_overlap: float) -> dict:
    """The `MATCHING` measures of one sequence of steps."""
    whole = track_chains(steps, min_overlap)
    under = track_chains(steps_in_window(steps, under_punch_box(scene), float(scene["box"]["bed_height"]), True)[0],
                         min_overlap)
    chains = float(whole.events["n_chains_from"].sum())
    rate, under_rate = pooled_matching_rate(whole.events), pooled_matching_rate(under.events)
    return {
        "matching_rate": np.nan if rate is None else rate,
        "under_matching_rate": np.nan if under_rate is None else under_rate,
        "survival": float(whole.survival[-1]), "under_survival": float(under.survival[-1]),
        "ends_share": float(whole.events["ends"].sum()) / chains if chains else np.nan,
        "begins_share": float(whole.events["begins"].sum()) / chains if chains else np.nan,
    }


def matching_rows(work: Path, seeds: list[int], options: SpacingOptions) -> list[dict]:
    """One row per seed, run, range and spacing (module docstring)."""
    rows = []
    for seed in seeds:
        for run in (COARSE, FINE):
            folder = work / f"seed-{seed}" / run
            steps, _ = run_steps(folder)
            scene = read_run_scene(folder)
            by_depth = {round(step.label, 6): step for step in steps}
            cases = [(f"{100 * options.fine_from:g}-{100 * options.fine_to:g}%", spacing,
                      options.window_depths(spacing)) for spacing in options.spacings]
            cases += [(f"0-{100 * options.final_depth:g}%", spacing, options.whole_depths(spacing))
                      for spacing in options.spacings]
            for span, spacing, depths in cases:
                if depths is None or len(depths) < 2 or any(round(d, 6) not in by_depth for d in depths):
                    continue
                sequence = [by_depth[round(d, 6)] for d in depths]
                rows.append({"seed": seed, "run": run, "range": span, "spacing": spacing, "snapshots": len(depths),
                             **_tracking(sequence, scene, options.min_overlap)})
    return rows


def setup_rows(work: Path, seeds: list[int]) -> list[dict]:
    """One row per seed, depth of the coarse run and statistic: the coarse and the fine value, and the Jaccard."""
    rows = []
    for seed in seeds:
        coarse, fine = ({round(d["depth"], 6): d for d in read_run_analyses(work / f"seed-{seed}" / run)}
                        for run in (COARSE, FINE))
        for depth in sorted(set(coarse) & set(fine)):
            jaccard = compare_pair(coarse[depth], fine[depth])["jaccard_in_chains"]
            for key in STATISTICS:
                rows.append({"seed": seed, "depth": depth, "statistic": key, "coarse": coarse[depth]["stats"][key],
                             "fine": fine[depth]["stats"][key], "jaccard_in_chains": jaccard})
    return rows


def _spread(values: list[float]) -> float | None:
    """Sample standard deviation of the values that are numbers; None for fewer than two."""
    values = [v for v in values if v is not None and not np.isnan(v)]
    return statistics.stdev(values) if len(values) > 1 else None


def _mean(values: list[float]) -> float | None:
    """Mean of the values that are numbers; None for none."""
    values = [v for v in values if v is not None and not np.isnan(v)]
    return statistics.fmean(values) if values else None


def summarise(matching: list[dict], setups: list[dict]) -> dict[str, list[dict]]:
    """Seed means and spreads: ``matching`` per run, range and spacing; ``setups`` per depth and statistic."""
    groups: dict[tuple, list[dict]] = {}
    for row in matching:
        groups.setdefault((row["run"], row["range"], row["spacing"], row["snapshots"]), []).append(row)
    matching_summary = [{"run": run, "range": span, "spacing": spacing, "snapshots": snapshots, "seeds": len(rows),
                         **{f"{key}{suffix}": reduce([row[key] for row in rows]) for key in MATCHING
                            for suffix, reduce in (("", _mean), ("_sd", _spread))}}
                        for (run, span, spacing, snapshots), rows in groups.items()]
    cells: dict[tuple, list[dict]] = {}
    for row in setups:
        cells.setdefault((row["depth"], row["statistic"]), []).append(row)
    setup_summary = []
    for (depth, key), rows in sorted(cells.items()):
        coarse, fine = [row["coarse"] for row in rows], [row["fine"] for row in rows]
        spreads = [s for s in (_spread(coarse), _spread(fine)) if s is not None]
        difference = None if _mean(fine) is None or _mean(coarse) is None else _mean(fine) - _mean(coarse)
        spread = max(spreads) if spreads else None
        setup_summary.append({
            "depth": depth, "statistic": key, "seeds": len(rows), "coarse": _mean(coarse), "coarse_sd": _spread(coarse),
            "fine": _mean(fine), "fine_sd": _spread(fine), "difference": difference, "spread": spread,
            "beyond_spread": None if spread is None or difference is None else abs(difference) > spread,
            "jaccard_in_chains": _mean([row["jaccard_in_chains"] for row in rows]),
        })
    return {"matching": matching_summary, "setups": setup_summary}


def measure(work: Path, seeds: list[int], options: SpacingOptions) -> dict[str, list[dict]]:
    """Every row and summary of the study: ``matching``, ``setups`` (per seed) and their summaries."""
    matching, setups = matching_rows(work, seeds, options), setup_rows(work, seeds)
    summary = summarise(matching, setups)
    coarse = options.coarse_depths()
    focus = [d for d in coarse if options.fine_from <= d <= options.fine_to] + [options.final_depth]
    run_seconds = sum(sum((read_state(work / f"seed-{seed}" / run) or {}).get("wall_seconds", {}).values())
                      for seed in seeds for run in (BASE, COARSE, FINE))
    return {"matching_rows": matching, "setup_rows": setups, "matching": summary["matching"],
            "setups": summary["setups"], "focus": focus, "added_setups": len(options.fine_depths()) - len(coarse),
            "fine_range": f"{100 * options.fine_from:g}-{100 * options.fine_to:g}%", "fine_from": options.fine_from,
            "run_seconds": run_seconds,
            "chance_beyond": chance_beyond(len(seeds))}


def chance_beyond(seeds: int, samples: int = 100_000) -> float | None:
    """Share of cells beyond the spread when nothing changes: two groups of `seeds` normal values, the criterion above.

    A seeded Monte Carlo estimate (about 0.21 for three seeds a side); None for one seed (no spread).
    """
    if seeds < 2:
        return None
    draws = np.random.default_rng(0).normal(size=(2, samples, seeds))
    difference = np.abs(draws[0].mean(axis=1) - draws[1].mean(axis=1))
    return float(np.mean(difference > np.maximum(draws[0].std(axis=1, ddof=1), draws[1].std(axis=1, ddof=1))))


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
    from analysis import plots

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
