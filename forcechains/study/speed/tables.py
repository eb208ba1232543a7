"""The speed study's tables and figure: ``study.csv``, ``study.md`` and ``pareto.png`` (time against error).

Errors are relative: (x - x_ref) / x_ref for the statistics, RMS over RMS
for the punch force curve, Kolmogorov-Smirnov distance for the
contact-force distribution, the Jaccard index for chain membership
(`forcechains.study.speed.measure`).

``pareto.png`` can be drawn again from ``study.csv`` alone, without running
anything (`redraw_pareto`): ``python -m forcechains.study.speed.tables docs/study``.
"""

from __future__ import annotations

import csv
import math
import os
import platform
import time
from pathlib import Path

from ...environment import installed_versions
from .measure import COLUMNS
from .plan import PARETO_SWEEPS, SWEEPS

CSV_FILE, MARKDOWN_FILE, PARETO_FILE = "study.csv", "study.md", "pareto.png"
_DPI, _MARKER = 120, math.sqrt(40)  # pareto.png's resolution; its markers' width, points (scatter s = 40)

_SHOWN = {
    "cost": ("disks", "wall_seconds", "indent_seconds", "atom_steps_per_second"),
    "errors": ("punch_force_error", "contact_force_ks", "fraction_in_chains_error", "mean_length_error",
               "decay_length_error", "jaccard_in_chains"),
    "count": ("fraction_in_chains_spread", "mean_length_spread", "decay_length_spread"),
    "format": ("disks", "bytes_per_snapshot", "read_seconds"),
    "prep": ("preparation_wall_seconds", "preparation_steps", "preparation_time", "settled_mean_ke",
             "wall_force_per_weight"),
}
_SHOWN["engine"] = _SHOWN["prep"]
_HEADINGS = {
    "disks": "disks", "wall_seconds": "wall s", "indent_seconds": "indent s", "atom_steps_per_second": "atom-steps/s",
    "punch_force_error": "punch force err", "contact_force_ks": "force KS", "fraction_in_chains_error": "in-chain err",
    "mean_length_error": "mean length err", "decay_length_error": "decay length err",
    "jaccard_in_chains": "chain Jaccard", "fraction_in_chains_spread": "in-chain spread",
    "mean_length_spread": "mean length spread", "decay_length_spread": "decay length spread",
    "bytes_per_snapshot": "bytes/snapshot", "read_seconds": "read s/snapshot",
    "preparation_wall_seconds": "preparation s", "preparation_steps": "preparation steps",
    "preparation_time": "simulated s", "settled_mean_ke": "KE/disk J", "wall_force_per_weight": "walls/weight",
}
_SWEEP_TITLES = {
    "dt": "Time step (dt / t_c; indentation from the same settled bed; reference: the smallest)",
    "stiffness": "Softened springs (kn, kt, rolling / f, dt x sqrt f; re-settled; reference: Table I)",
    "ingredients": "Physics ingredients dropped (re-settled; reference: all of them)",
    "snapshots": "Snapshot frequency (indentation from the same settled bed; reference: every 1%)",
    "format": "Snapshot format (one snapshot of the every-1% run)",
    "count": "Particle count (scene scale, fresh beds; errors of seed means against the largest scale)",
    "alpha": "Search angle alpha (analysis of the base run's deepest snapshot; reference: 45 degrees)",
    "prep": "Preparation (fresh beds; reference: the base run, Table I's protocol)",
    "punch": "Punch speed (indentation from the same settled bed; reference: Table I's 0.5 in/s)",
    "neighbor": "Neighbour-list skin (indentation from the same settled bed; reference: 0.2 r_min)",
    "checks": "Neighbour-list checks (neigh_modify every; the same settled bed; reference: every step)",
    "bins": "Neighbour bins (neigh_modify binsize; the same settled bed; reference: LAMMPS' half the cutoff)",
    "cadence": "Thermo and restart cadence (the same settled bed; reference: thermo every 200 steps, a restart "
               "every 300 s)",
    "engine": "Engine (fresh beds on the engine-matched law; reference: LAMMPS)",
}


def publish(out: Path, rows: list[dict], scene: Path, command: str, elapsed: float, workers: int) -> list[Path]:
    """Write ``study.csv``, ``pareto.png`` and ``study.md`` into `out`; return their paths.

    Rows of sweeps that `rows` does not hold are kept from a ``study.csv``
    already in `out` (a study of some sweeps adds to an earlier one: ``--sweeps
    prep,punch`` into ``docs/study``), and `study.md` says which.
    """
    out.mkdir(parents=True, exist_ok=True)
    ran = {row["sweep"] for row in rows} | ({"format"} if "snapshots" in {row["sweep"] for row in rows} else set())
    kept = [row for row in read_rows(out / CSV_FILE) if row["sweep"] not in ran] if (out / CSV_FILE).exists() else []
    order = {sweep: k for k, sweep in enumerate((*SWEEPS[:4], "format", *SWEEPS[4:]))}
    every = sorted(kept + rows, key=lambda row: order[row["sweep"]])  # stable: each sweep's rows keep their order
    write_csv(out / CSV_FILE, every)
    plot_pareto(out / PARETO_FILE, every)
    text = markdown(every, scene, command, elapsed, workers)
    if kept:
        sweeps = ", ".join(sorted({row["sweep"] for row in kept}, key=order.get))
        text = text.replace("\n\nErrors are", f"\n\nThe rows of {sweeps} are kept from the earlier `study.csv` of this "
                            "folder (their runs, dates and machine load are that study's).\n\nErrors are", 1)
    (out / MARKDOWN_FILE).write_text(text)
    return [out / CSV_FILE, out / MARKDOWN_FILE, out / PARETO_FILE]


def write_csv(path: Path, rows: list[dict]) -> None:
    """The study table, one row per setting, columns `COLUMNS` (empty: not applicable)."""
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, COLUMNS)
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1e5 else f"{value:.3e}"
    return str(value)


def markdown(rows: list[dict], scene: Path, command: str, elapsed: float, workers: int) -> str:
    """The study as Markdown: how it was made, then one table per sweep."""
    versions = installed_versions(("lammps", "numpy", "forcechains"))
    lines = [
        "# Speed against accuracy: the study",
        "",
        f"Made by `{command}` on `{scene}` ({time.strftime('%Y-%m-%d')}, {platform.machine()}, "
        f"{os.cpu_count()} cores, {workers} runs at a time on one core each; {', '.join(versions)}), "
        f"in {elapsed / 60:.1f} min.",
        "",
        "Errors are at the deepest depth a run and its reference share, relative to the reference: "
        "(x - x_ref) / x_ref for the fraction of particles in chains, the mean chain length and the decay length; "
        "RMS(F - F_ref) / RMS(F_ref) for the punch force curve over depth; the Kolmogorov-Smirnov distance "
        "between the distributions of |f| / <|f|> over the contacts; the Jaccard index of per-particle chain "
        "membership (same disks only). Wall times are of the phases a run ran (indent s: indentation alone), "
        "atom-steps/s of LAMMPS on one core. `spread`: seed-to-seed standard deviation over the reference mean.",
    ]
    for sweep in (*SWEEPS[:4], "format", *SWEEPS[4:]):
        chosen = [row for row in rows if row["sweep"] == sweep]
        if not chosen:
            continue
        if sweep == "format":
            keys = _SHOWN["format"]
        elif sweep == "alpha":
            keys = ("wall_seconds", "fraction_in_chains", "mean_length", "decay_length", *_SHOWN["errors"][2:])
        else:
            keys = _SHOWN["cost"] + _SHOWN["errors"] + _SHOWN.get(sweep, ())
        lines += ["", f"## {_SWEEP_TITLES[sweep]}", ""]
        lines.append("| setting | status | " + " | ".join(_HEADINGS.get(k, k.replace("_", " ")) for k in keys) + " |")
        lines.append("|---" * (len(keys) + 2) + "|")
        for row in chosen:
            lines.append(f"| {row['setting']} | {row['status']} | " + " | ".join(_cell(row[k]) for k in keys) + " |")
        notes = [f"- {row['setting']}: {row['message']}" for row in chosen if row["message"]]
        lines += [""] + notes if notes else []
    return "\n".join(lines) + "\n"


def chain_error(row: dict) -> float | None:
    """The largest |relative error| of the three chain statistics of a row, None when none is known."""
    errors = [abs(row[k]) for k in ("fraction_in_chains_error", "mean_length_error", "decay_length_error")
              if row[k] is not None]
    return max(errors) if errors else None


def _largest_spread(rows: list[dict]) -> float | None:
    """The largest seed-to-seed spread of the chain statistics at the count sweep's largest scale."""
    counts = [r for r in rows if r["sweep"] == "count" and r["status"] == "done"]
    if not counts:
        return None
    largest = max(counts, key=lambda r: r["value"])
    spreads = [largest[f"{k}_spread"] for k in ("fraction_in_chains", "mean_length", "decay_length")]
    spreads = [v for v in spreads if v is not None]
    return max(spreads) if spreads else None


def pareto_front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The points no other point beats in both time and error (lower is better), by increasing time."""
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def read_rows(path: Path) -> list[dict]:
    """The rows of a ``study.csv`` (`write_csv`) as `forcechains.study.speed.measure` made them: numbers, None when empty."""
    texts = {"sweep", "setting", "status", "message"}

    def number(text: str) -> int | float | None:
        if text == "":
            return None
        return int(text) if text.lstrip("-").isdigit() else float(text)

    with open(path, newline="") as stream:
        return [{key: value if key in texts else number(value) for key, value in row.items()}
                for row in csv.DictReader(stream)]


def redraw_pareto(folder: Path = Path("docs/study")) -> Path:
    """Draw ``pareto.png`` again from the ``study.csv`` of `folder`, without running anything; return its path.

    ``python -m forcechains.study.speed.tables [FOLDER]`` does the same (FOLDER: docs/study by default).
    """
    folder = Path(folder)
    plot_pareto(folder / PARETO_FILE, read_rows(folder / CSV_FILE))
    return folder / PARETO_FILE


def pareto_figure(rows: list[dict]):
    """Time of the indentation against the punch-force and the chain-statistics errors, one marker per sweep.

    Points are labelled by their setting (`forcechains.figures.place_labels`:
    no label overlaps another, a marker, the legend or the axes' edge).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ...figures import place_labels

    measures = (("punch force curve error", lambda r: r["punch_force_error"]),
                ("chain statistics error (largest |relative|)", chain_error))
    markers = dict(zip(PARETO_SWEEPS, "osD^vPX<>h"))
    figure, axes = plt.subplots(1, 2, figsize=(13, 6), dpi=_DPI, constrained_layout=True)
    labelled = []
    for axis, (title, error_of) in zip(axes, measures):
        points = []
        for sweep in PARETO_SWEEPS:
            chosen = [(r["indent_seconds"], error_of(r), r["setting"]) for r in rows if r["sweep"] == sweep
                      and r["status"] == "done" and r["indent_seconds"] and error_of(r) is not None]
            if not chosen:
                continue
            axis.scatter([c[0] for c in chosen], [c[1] for c in chosen], marker=markers[sweep], label=sweep,
                         s=_MARKER**2)
            width = _MARKER * (math.sqrt(2) if markers[sweep] == "D" else 1)  # a diamond is a square at 45 degrees
            points += [(*c, width) for c in chosen]
        front = pareto_front([(p[0], p[1]) for p in points])
        if front:
            axis.step([p[0] for p in front], [p[1] for p in front], where="post", color="grey", lw=1,
                      label="Pareto front")
        spread = _largest_spread(rows) if error_of is chain_error else None
        if spread is not None:
            axis.axhline(spread, color="tab:red", ls="--", lw=1, label="seed-to-seed spread, largest scale")
        axis.set_xscale("log")
        axis.set_yscale("symlog", linthresh=1e-3)
        axis.set_ylim(bottom=0)
        axis.set_xlabel("wall time of the indentation, s (one core)")
        axis.set_ylabel(title)
        axis.set_title(f"{title} against time")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
        labelled.append(points)
    for axis, points in zip(axes, labelled):  # once both axes are final: labelling draws the figure
        place_labels(axis, [p[0] for p in points], [p[1] for p in points], [p[2] for p in points],
                     fontsize=7, marker_size=[p[3] for p in points],
                     bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.8))
    return figure


def plot_pareto(path: Path, rows: list[dict]) -> None:
    """Write `pareto_figure` of `rows` to `path` (PNG)."""
    import matplotlib.pyplot as plt

    figure = pareto_figure(rows)
    figure.savefig(path, dpi=_DPI)
    plt.close(figure)


def main(argv: list[str]) -> None:
    """``python -m forcechains.study.speed.tables [FOLDER]``: `redraw_pareto` of FOLDER (docs/study by default)."""
    print(redraw_pareto(Path(argv[0]) if argv else Path("docs/study")))


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
