"""What the spacing study measures (`forcechains.study.spacing.plan`): the tracking of each run, and the set-ups' effect.

`measure` first tracks both branches of every seed (``RUN/tracks/``, as
``forcechains track`` does, for ``forcechains report``), and refuses to go
on when a run did not finish. Then:

* `matching_rows`: per seed, run, depth range and spacing, the tracking of
  the snapshots sub-sampled at that spacing (the fine run's between its
  bounds at each of the spacings; both runs over the whole indentation at
  the spacings that are multiples of the coarse step): matching rate (share
  of chains continued at the next snapshot), survival to the range's last
  depth, ends and begins per chain per transition, whole bed and under the
  punch.
* `setup_rows`: per seed, coarse depth and statistic, the coarse and the fine
  run's value, and the per-disk chain membership Jaccard of the two.
* `summarise`: the seed means and spreads of both, and, per statistic and
  depth, whether the fine run differs from the coarse beyond the seed
  spread (the larger standard deviation of the two runs' seeds).
"""

from __future__ import annotations

import statistics
from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.region import under_punch_box
from analysis.runs.compare import compare_pair
from analysis.runs.folder import read_run_analyses, read_run_scene, read_state
from analysis.runs.tracks import pooled_matching_rate, run_steps, steps_in_window, track_run, write_run_tracks
from analysis.tracking import track_chains

from ...figures.tracks import draw_run_tracks
from ...pipeline import DONE, Outcome
from ..scenes import BASE
from .plan import COARSE, FINE, SpacingOptions, SpacingPlan, folder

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
            steps, _ = run_steps(work / folder(seed, run))
            scene = read_run_scene(work / folder(seed, run))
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
        coarse, fine = ({round(d["depth"], 6): d for d in read_run_analyses(work / folder(seed, run))}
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


def track(plan: SpacingPlan, work: Path, outcomes: dict[str, Outcome]) -> None:
    """Track both branches of every seed that finished (``RUN/tracks/``, at the plan's min overlap)."""
    for seed in plan.seeds:
        for name in (COARSE, FINE):
            if outcomes[folder(seed, name)].status == DONE:
                tracks = track_run(work / folder(seed, name), plan.options.min_overlap)
                write_run_tracks(tracks)
                draw_run_tracks(tracks)


def measure(plan: SpacingPlan, work: Path, outcomes: dict[str, Outcome]) -> dict[str, list[dict]]:
    """Track the branches (`track`), then every row and summary of the study: ``matching``, ``setups`` and theirs.

    ``outcomes`` holds every run of the plan, by folder (`forcechains.study.runner.run_all`).

    Raises
    ------
    InputError
        When a run did not finish (its seed, name, status and message); the
        branches that did are tracked all the same.
    """
    track(plan, work, outcomes)
    failed = [f"seed {seed} {name}: {outcome.status}: {outcome.message}" for seed in plan.seeds
              for name in (BASE, COARSE, FINE) if (outcome := outcomes[folder(seed, name)]).status != DONE]
    if failed:
        raise InputError("; ".join(failed))
    seeds, options = list(plan.seeds), plan.options
    matching, setups = matching_rows(work, seeds, options), setup_rows(work, seeds)
    summary = summarise(matching, setups)
    coarse = options.coarse_depths()
    focus = [d for d in coarse if options.fine_from <= d <= options.fine_to] + [options.final_depth]
    run_seconds = sum(sum((read_state(work / folder(seed, run)) or {}).get("wall_seconds", {}).values())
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


