"""The factor study's results: seed means and spreads per factor, the CSVs, the Markdown tables, the figure.

`publish` writes into the output folder:

* ``runs.csv``: one row per run (seed);
* ``factors.csv``: one row per factor, seed means and spreads (`summarise`);
* ``factors.md``: the tables;
* ``shifts.png``: each factor's Section VI numbers against the base's and the paper's.

`summarise` turns the per-run rows of `forcechains.study.factors.measure`
into one row a factor: for every measured column its mean over the seeds,
its spread (sample standard deviation, None with one seed) and the number
of seeds, plus the per-seed change of the chain count from 0% to the study
depth. A factor's mean *differs from the base* when
|mean - base mean| > sqrt(spread^2 + base spread^2), a factor with one seed
taking the base's spread as its own; the tables mark those cells with
``*``.
"""

from __future__ import annotations

import csv
import math
import statistics
from pathlib import Path

import numpy as np

from .measure import PAPER_FRACTION, PAPER_LENGTH_RANGE, PAPER_MEAN_LENGTH, READINGS, depth_tag


def publish(out: Path, results: dict, scene: Path, command: str, elapsed: float, workers: int) -> list[Path]:
    """Write ``runs.csv``, ``factors.csv``, ``factors.md`` and ``shifts.png`` into `out`; return their paths.

    `results` are `forcechains.study.factors.measure.measure`'s. ``factors.md``
    names the scene, the runs finished and the depths; the command, the time
    taken and the workers are not written (the runs' own wall times are in
    the tables).
    """
    per_factor, options = results["factors"], results["options"]
    per_run = [row for rows in per_factor.values() for row in rows]
    summary = summarise({name: rows for name, rows in per_factor.items() if rows})
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "runs.csv", out / "factors.csv", out / "factors.md", out / "shifts.png"]
    write_csv(files[0], per_run)
    write_csv(files[1], summary)
    heading = (f"# Factor study of {scene}\n\n"
               f"Runs: {len(per_run)} finished of {results['planned']}; depths 0% and "
               f"{depth_tag(options.depth)}% (the base also {depth_tag(options.deep_depth)}%).")
    files[2].write_text(markdown(summary, heading) + "\n")
    if summary:
        plot_shifts(files[3], summary)
    return files


CHANGES = (("chains_bed", "0", "10"), ("chains_punch", "0", "10"), ("chains_bed", "0", "20"), ("chains_punch", "0", "20"))
"""Chain-count changes computed per seed: (column, from depth %, to depth %)."""


def _with_changes(row: dict) -> dict:
    row = dict(row)
    for column, start, end in CHANGES:
        a, b = row.get(f"{column}_{start}"), row.get(f"{column}_{end}")
        if a is not None and b is not None:
            row[f"{column}_change_{start}_{end}"] = b - a
    return row


def summarise(runs: dict[str, list[dict]]) -> list[dict]:
    """One row per factor (in the order given) from its runs' rows: ``<column>``, ``<column>_spread``, ``seeds``.

    Parameters
    ----------
    runs : dict
        Factor name -> the rows of its finished runs (`measure_factor_run`),
        each with ``factor`` and ``label``.
    """
    rows = []
    for name, group in runs.items():
        group = [_with_changes(row) for row in group]
        row = {"factor": name, "label": group[0]["label"] if group else name, "seeds": len(group)}
        columns = [key for key in (group[0] if group else {}) if key not in ("factor", "label", "folder", "seed")]
        for key in columns:
            values = [r[key] for r in group if isinstance(r.get(key), (int, float)) and r.get(key) is not None]
            if not values:
                continue
            row[key] = statistics.fmean(values)
            row[f"{key}_spread"] = statistics.stdev(values) if len(values) > 1 else None
        rows.append(row)
    return rows


def differs(row: dict, base: dict, key: str) -> bool:
    """Whether a factor's mean of `key` differs from the base's by more than their combined spread."""
    if row is base or key not in row or key not in base:
        return False
    base_spread = base.get(f"{key}_spread")
    spread = row.get(f"{key}_spread")
    spread = base_spread if spread is None else spread
    if spread is None or base_spread is None:
        return False
    return abs(row[key] - base[key]) > math.hypot(spread, base_spread)


def write_csv(path: Path, rows: list[dict]) -> None:
    """All columns of all rows (the union of their keys, in first-seen order)."""
    keys: list[str] = []
    for row in rows:
        keys += [key for key in row if key not in keys]
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


def _cell(row: dict, base: dict, key: str, digits: int) -> str:
    if row.get(key) is None:
        return "-"
    text = f"{row[key]:.{digits}f}"
    spread = row.get(f"{key}_spread")
    if spread is not None:
        text += f" ± {spread:.{digits}f}"
    return text + (" *" if differs(row, base, key) else "")


def table(rows: list[dict], columns: list[tuple[str, str, int]]) -> list[str]:
    """A Markdown table, one line per row of `summarise`, its `columns` (title, key, digits); ``*`` against the first row."""
    base = rows[0]
    lines = ["| factor | seeds | " + " | ".join(title for title, _, _ in columns) + " |",
             "|---|---:|" + "---:|" * len(columns)]
    for row in rows:
        cells = [_cell(row, base, key, digits) for _, key, digits in columns]
        lines.append(f"| {row['label']} | {row['seeds']} | " + " | ".join(cells) + " |")
    return lines


SECTION_VI = [
    ("in chains / high, 0%", "in_chains_of_high_{r}_0", 3), ("in chains / high, 10%", "in_chains_of_high_{r}_10", 3),
    ("mean length, 0%", "mean_length_{r}_0", 2), ("mean length, 10%", "mean_length_{r}_10", 2),
    ("chains, 0%", "chains_{r}_0", 0), ("chains, 10%", "chains_{r}_10", 0),
    ("change 0-10%", "chains_{r}_change_0_10", 1),
]
BED = [
    ("packing fraction", "packing_fraction", 4), ("coordination", "coordination", 3),
    ("punch force 10%, N", "punch_force_10", 2), ("punch force 10% / bed weight", "punch_force_per_weight_10", 4),
    ("preparation, simulated s", "preparation_time", 2), ("preparation wall s", "preparation_wall_seconds", 0),
    ("re-settle wall s", "resettle_wall_seconds", 0), ("run wall s", "wall_seconds", 0),
]
ALIGNMENT = [
    ("mean abs cos(l, v3), 0%", "mean_abs_cos_0", 3), ("share within 45 deg, 0%", "within_45_0", 3),
    ("sigma3 spread, deg, 0%", "direction_spread_deg_0", 1), ("sxx / syy, 0%", "lateral_ratio_0", 3),
    ("sxx / syy, 10%", "lateral_ratio_10", 3), ("median deviator ratio, 0%", "deviator_ratio_0", 3),
    ("alpha: half in chains, 0%", "alpha_fraction_0", 1), ("alpha: half, 10%", "alpha_fraction_10", 1),
    ("alpha: length 4.65, 0%", "alpha_length_0", 1), ("alpha: length 4.65, 10%", "alpha_length_10", 1),
]


def markdown(rows: list[dict], heading: str) -> str:
    """The tables of the study: Section VI whole bed and under the punch, the bed, alignment, readings, 20%."""
    def section(region: str) -> list[tuple[str, str, int]]:
        return [(title, key.format(r=region), digits) for title, key, digits in SECTION_VI]

    deep = [(t.replace("10%", "20%"), k.replace("_10", "_20"), d) for t, k, d in SECTION_VI]
    lines = [heading, "",
             "Cells: mean ± sample standard deviation over the seeds; `*`: differs from the base by more than "
             "sqrt(spread² + base spread²) (a factor with one seed taking the base's spread).", "",
             "## Section VI, whole bed", "", *table(rows, section("bed")), "",
             "## Section VI, under the punch (a column 3 punch widths wide, the whole bed deep; eq. 5 mean of "
             "the column)", "", *table(rows, section("punch")), "",
             "## The bed and the cost", "", *table(rows, BED), "",
             "## Alignment of sigma3 with the strong network's contacts, and the equivalent search angle", "",
             *table(rows, ALIGNMENT), "",
             "## Analysis readings of Section V", ""]
    for statistic, title, digits in (("in_chains_of_high", "in chains / highly stressed", 3),
                                     ("mean_length", "mean length", 2)):
        for tag in ("0", "10"):
            columns = [("filed rules", f"{statistic}_bed_{tag}", digits)] + [
                (name, f"reading_{name.replace(' ', '_')}_{statistic}_{tag}", digits) for name in READINGS]
            lines += [f"{title}, depth {tag}%:", "", *table(rows, columns), ""]
    lines += ["## The deeper loading case: the base to 20%", "",
              *table(rows[:1], [(t, k.format(r="bed"), d) for t, k, d in deep]
                      + [(t + " (punch)", k.format(r="punch"), d) for t, k, d in deep]), ""]
    return "\n".join(lines)


def plot_shifts(path: Path, rows: list[dict]) -> None:
    """Each factor's Section VI numbers and equivalent alpha against the base's, the paper's values drawn in.

    Four panels, factors on the vertical axis (names as tick labels, so
    none overlaps): in chains / highly stressed and mean length (mean of
    0% and 10%, whole bed), the change of the chain count from 0% to 10%
    (whole bed and under the punch) and the equivalent search angles.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [row["label"] for row in rows]
    y = np.arange(len(rows))[::-1]
    fig, axes = plt.subplots(1, 4, figsize=(15, 0.45 * len(rows) + 2.6), sharey=True)

    def both(row: dict, key: str) -> tuple[float, float]:
        values = [row.get(key.format(d=d)) for d in ("0", "10")]
        spreads = [row.get(key.format(d=d) + "_spread") or 0.0 for d in ("0", "10")]
        if None in values:
            return math.nan, 0.0
        return float(np.mean(values)), float(np.mean(spreads))

    def panel(ax, series, title, paper=None, band=None, falls=False):
        for offset, (key, name, marker, combine) in zip((0.12, -0.12), series):
            points = [combine(row, key) for row in rows]
            shift = offset if len(series) > 1 else 0.0
            ax.errorbar([p[0] for p in points], y + shift, xerr=[p[1] for p in points], fmt=marker, capsize=3,
                        label=name)
        base = series[0][3](rows[0], series[0][0])[0]
        ax.axvline(base, color="0.6", lw=1, ls=":", label="base")
        if band is not None:
            ax.axvspan(*band, color="tab:red", alpha=0.15, label="paper")
        if paper is not None:
            ax.axvline(paper, color="tab:red", lw=1.5, label="paper")
        if falls:
            low, high = ax.get_xlim()
            ax.axvspan(min(low, -1.0), 0.0, color="tab:red", alpha=0.1, label="paper: falls")
            ax.set_xlim(min(low, -1.0), max(high, 1.0))
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.04), ncol=2, frameon=False)

    def single(row: dict, key: str) -> tuple[float, float]:
        value = row.get(key)
        return (math.nan, 0.0) if value is None else (float(value), row.get(key + "_spread") or 0.0)

    panel(axes[0], [("in_chains_of_high_bed_{d}", "whole bed", "o", both)],
          "in chains / highly stressed\n(mean of 0% and 10%)", paper=PAPER_FRACTION)
    panel(axes[1], [("mean_length_bed_{d}", "whole bed", "o", both)],
          "mean chain length, particles\n(mean of 0% and 10%)", band=PAPER_LENGTH_RANGE)
    panel(axes[2], [("chains_bed_change_0_10", "whole bed", "o", single),
                    ("chains_punch_change_0_10", "under the punch", "s", single)],
          "change of the chain count,\n0% to 10%", falls=True)
    panel(axes[3], [("alpha_fraction_{d}", "half in chains", "o", both),
                    ("alpha_length_{d}", f"length {PAPER_MEAN_LENGTH}", "s", both)],
          "alpha (deg) at which ours = the paper's\n(the paper's alpha: 45)", paper=45.0)
    axes[0].set_yticks(y, labels)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
