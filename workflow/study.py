"""`forcechains study`: speed against accuracy on a scene, measured and published.

    forcechains study inputs/punch-default.toml --work runs/study --out docs/study
    forcechains study inputs/punch-tiny.toml --sweeps dt,alpha --dt-ratios 0.05 --out /tmp/s

Runs the sweeps of `workflow.study_plan` (`workflow.study_runner`: one core
per run, ``--workers`` at a time, resumable), measures every setting
against its sweep's reference (`workflow.study_measure`) and writes
``study.csv``, ``study.md`` and ``pareto.png`` (time against error) into
``--out``. Errors are relative: (x - x_ref) / x_ref for the statistics, RMS
over RMS for the punch force curve, Kolmogorov-Smirnov distance for the
contact-force distribution, the Jaccard index for chain membership.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import sys
import time
import tomllib
from pathlib import Path

from analysis.errors import InputError
from analysis.report import installed_versions

from .study_measure import COLUMNS, measure
from .study_plan import SIMULATED, SWEEPS, PlanOptions, plan
from .study_runner import run_all

CSV_FILE, MARKDOWN_FILE, PARETO_FILE = "study.csv", "study.md", "pareto.png"

_SHOWN = {
    "cost": ("disks", "wall_seconds", "indent_seconds", "atom_steps_per_second"),
    "errors": ("punch_force_error", "contact_force_ks", "fraction_in_chains_error", "mean_length_error",
               "decay_length_error", "jaccard_in_chains"),
    "count": ("fraction_in_chains_spread", "mean_length_spread", "decay_length_spread"),
    "format": ("disks", "bytes_per_snapshot", "read_seconds"),
}
_HEADINGS = {
    "disks": "disks", "wall_seconds": "wall s", "indent_seconds": "indent s", "atom_steps_per_second": "atom-steps/s",
    "punch_force_error": "punch force err", "contact_force_ks": "force KS", "fraction_in_chains_error": "in-chain err",
    "mean_length_error": "mean length err", "decay_length_error": "decay length err",
    "jaccard_in_chains": "chain Jaccard", "fraction_in_chains_spread": "in-chain spread",
    "mean_length_spread": "mean length spread", "decay_length_spread": "decay length spread",
    "bytes_per_snapshot": "bytes/snapshot", "read_seconds": "read s/snapshot",
}
_SWEEP_TITLES = {
    "dt": "Time step (dt / t_c; indentation from the same settled bed; reference: the smallest)",
    "stiffness": "Softened springs (kn, kt, rolling / f, dt x sqrt f; re-settled; reference: Table I)",
    "ingredients": "Physics ingredients dropped (re-settled; reference: all of them)",
    "snapshots": "Snapshot frequency (indentation from the same settled bed; reference: every 1%)",
    "format": "Snapshot format (one snapshot of the every-1% run)",
    "count": "Particle count (scene scale, fresh beds; errors of seed means against the largest scale)",
    "alpha": "Search angle alpha (analysis of the base run's deepest snapshot; reference: 45 degrees)",
}


def _numbers(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive numbers, got {text!r}")
    return values


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    defaults = PlanOptions()
    parser = subparsers.add_parser(
        "study",
        help="measure speed against accuracy on a scene",
        description="Sweep time step, spring softening, physics ingredients, snapshot frequency, scene "
        "scale and search angle on a shortened copy of SCENE; write study.csv, study.md and pareto.png.",
    )
    parser.add_argument("scene", type=Path, metavar="SCENE", help="base scene file (TOML, with a [punch])")
    parser.add_argument("--work", type=Path, default=Path("runs/study"), help="run folders (default runs/study)")
    parser.add_argument("--out", type=Path, default=Path("docs/study"), help="tables and plot (default docs/study)")
    parser.add_argument("--workers", type=int, default=2, help="runs at a time, one core each (default 2)")
    parser.add_argument("--sweeps", default=",".join(SWEEPS), help=f"comma-separated subset of {','.join(SWEEPS)}")
    parser.add_argument("--final-depth", type=float, default=defaults.final_depth,
                        help=f"indent to this fraction of the bed height (default {defaults.final_depth})")
    parser.add_argument("--dt-ratios", type=_numbers, default=defaults.dt_ratios, metavar="R,R,...",
                        help="dt / t_c settings besides the scene's own (default 0.01,0.03,0.1,0.195)")
    parser.add_argument("--forced-dt-ratio", type=float, default=defaults.forced_dt_ratio, metavar="R",
                        help="one run forced past the guard at this dt / t_c (default 0.25; 0: none)")
    parser.add_argument("--softening", type=_numbers, default=defaults.softening, metavar="F,F,...",
                        help="spring softening factors (default 10,100,1000)")
    parser.add_argument("--snapshot-intervals", type=_numbers, default=defaults.snapshot_intervals,
                        metavar="D,D,...", help="snapshot intervals besides 1%% (default 0.0025)")
    parser.add_argument("--scales", type=_numbers, default=defaults.scales, metavar="S,S,...",
                        help="scene scales of the count sweep (default 0.3,0.6,1)")
    parser.add_argument("--seeds", type=int, default=defaults.seeds, help="seeds per scale (default 3)")
    parser.add_argument("--alphas", type=_numbers, default=defaults.alphas, metavar="A,A,...",
                        help="search angles, degrees (default 15,30,45,60,75)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.workers < 1 or args.seeds < 1:
        raise InputError("--workers and --seeds must be >= 1")
    if not 0 < args.final_depth < 1:
        raise InputError(f"--final-depth must be within (0, 1), got {args.final_depth}")
    try:
        data = tomllib.loads(args.scene.read_text())
    except FileNotFoundError:
        raise InputError(f"{args.scene}: no such scene file") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{args.scene}: not valid TOML: {error}") from None
    sweeps = tuple(s.strip() for s in args.sweeps.split(",") if s.strip())
    options = PlanOptions(
        final_depth=args.final_depth, dt_ratios=args.dt_ratios, forced_dt_ratio=args.forced_dt_ratio or None,
        softening=args.softening, snapshot_intervals=args.snapshot_intervals, scales=args.scales,
        seeds=args.seeds, alphas=args.alphas, sweeps=sweeps,
    )
    study = plan(data, options)
    started = time.monotonic()
    outcomes = run_all(study.runs(), args.work, args.workers)
    rows = measure(study.settings, args.work, outcomes)
    elapsed = time.monotonic() - started
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / CSV_FILE, rows)
    plot_pareto(args.out / PARETO_FILE, rows)
    command = "forcechains study " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["study"] else "forcechains study"
    (args.out / MARKDOWN_FILE).write_text(markdown(rows, args.scene, command, elapsed, args.workers))
    for folder, outcome in outcomes.items():
        if outcome.status != "done":
            print(f"study: {folder}: {outcome.status}: {outcome.message}", file=sys.stderr)
    print(f"study: {len(rows)} rows in {args.out / CSV_FILE}, {args.out / MARKDOWN_FILE}, {args.out / PARETO_FILE}")
    return 0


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
            keys = _SHOWN["cost"] + _SHOWN["errors"] + (_SHOWN["count"] if sweep == "count" else ())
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


def plot_pareto(path: Path, rows: list[dict]) -> None:
    """Time of the indentation against the punch-force and the chain-statistics errors, one marker per sweep."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    measures = (("punch force curve error", lambda r: r["punch_force_error"]),
                ("chain statistics error (largest |relative|)", chain_error))
    markers = dict(zip(SIMULATED, "osD^v"))
    figure, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    for axis, (title, error_of) in zip(axes, measures):
        points = []
        for sweep in SIMULATED:
            chosen = [(r["indent_seconds"], error_of(r), r["setting"]) for r in rows if r["sweep"] == sweep
                      and r["status"] == "done" and r["indent_seconds"] and error_of(r) is not None]
            if not chosen:
                continue
            axis.scatter([c[0] for c in chosen], [c[1] for c in chosen], marker=markers[sweep], label=sweep, s=40)
            for t, e, label in chosen:
                axis.annotate(label, (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
            points += [(t, e) for t, e, _ in chosen]
        front = pareto_front(points)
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
    figure.savefig(path, dpi=120)
    plt.close(figure)
