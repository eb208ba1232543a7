"""Measure speed against accuracy on a scene, which modelling choices move Section VI's numbers, or snapshot spacing.

--plan speed (default): sweep time step, spring softening, physics ingredients, snapshot frequency,
scene scale and search angle on a shortened copy of SCENE; write study.csv, study.md and pareto.png.
--plan factors: change one modelling choice at a time (contact law, thickness, rotational stiffness,
rolling, friction, the pour, the settle damping), 3 seeds each; write runs.csv, factors.csv,
factors.md and shifts.png.
--plan spacing: per seed a settled bed and two branches of it, snapshots every 1% and every 0.1%
between 4% and 6%, analysed and tracked; the matching rate against snapshot spacing and what the added
snapshot set-ups change; write spacing.md, matching.csv, setups.csv and matching.png.

    forcechains study inputs/punch-default.toml --work runs/study --out docs/study
    forcechains study inputs/punch-tiny.toml --sweeps dt,alpha --dt-ratios 0.05 --out /tmp/s
    forcechains study inputs/punch-default.toml --plan factors --work runs/factors --out docs/paper-factors
    forcechains study inputs/punch-default.toml --plan spacing --work runs/spacing --out docs/tracking-spacing
    forcechains study inputs/punch-tiny.toml --plan spacing --seeds 1 --final-depth 0.03 \\
        --fine 0.01,0.02,0.002 --spacings 0.002,0.01 --work /tmp/spacing --out /tmp/spacing/out

Every plan is the same route: its runs (scene variants of SCENE, `forcechains.study.<plan>.plan`) go
through `forcechains.study.runner` (one core per run, ``--workers`` at a time, resumable), the
finished runs are measured (`forcechains.study.<plan>.measure`) and the tables and figure written
into ``--out`` (`forcechains.study.<plan>.tables`). Depths and steps are fractions of the bed height.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from analysis.errors import InputError
from forcechains.cli.arguments import positive_numbers
from forcechains.study.factors.plan import FACTORS, FactorOptions
from forcechains.study.spacing.plan import SpacingOptions
from forcechains.study.speed.plan import SWEEPS, SpeedOptions

NAME = "study"
PLANS = {  # plan: work folder, output folder, runs at a time, final depth
    "speed": ("runs/study", "docs/study", 2, SpeedOptions().final_depth),
    "factors": ("runs/factors", "docs/paper-factors", 2, None),
    "spacing": ("runs/spacing", "docs/tracking-spacing", 1, SpacingOptions().final_depth),
}


def fractions(text: str) -> tuple[float, ...]:
    """Parse comma-separated fractions of the bed height, each in [0, 1)."""
    try:
        values = tuple(float(value) for value in text.split(",") if value.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(0.0 <= value < 1.0 for value in values):
        raise argparse.ArgumentTypeError(f"expected fractions of the bed height in [0, 1), got {text!r}")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains study``."""
    speed, spacing = SpeedOptions(), SpacingOptions()
    parser.add_argument("scene", type=Path, metavar="SCENE", help="base scene file (TOML, with a [punch])")
    parser.add_argument("--plan", choices=tuple(PLANS), default="speed",
                        help="speed against accuracy (default), the factor study or the snapshot-spacing study")
    parser.add_argument("--work", type=Path, default=None,
                        help="run folders (default " + ", ".join(f"{w} with --plan {p}" for p, (w, *_) in PLANS.items())
                        + ")")
    parser.add_argument("--out", type=Path, default=None,
                        help="tables and figure (default " + ", ".join(f"{o} with --plan {p}" for p, (_, o, *_) in
                                                                     PLANS.items()) + ")")
    parser.add_argument("--workers", type=int, default=None,
                        help="runs at a time, one core each (default 2; 1 with --plan spacing; with --scheduler the "
                        "cluster's worker threads)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run each simulation as a task of the running dask.distributed scheduler at ADDRESS "
                        "(tcp://host:port; forcechains.cluster): the run folders (WORK, on a file system the "
                        "workers share) and tables are a local study's")
    parser.add_argument("--seeds", type=int, default=speed.seeds,
                        help="seeds per scale, per factor with --plan factors, fill seeds with --plan spacing (default 3)")
    parser.add_argument("--final-depth", type=float, default=None,
                        help=f"indent to this fraction of the bed height (default {speed.final_depth}; "
                        f"{spacing.final_depth} with --plan spacing)")
    speed_only = parser.add_argument_group("--plan speed")
    speed_only.add_argument("--sweeps", default=",".join(SWEEPS), help=f"comma-separated subset of {','.join(SWEEPS)}")
    speed_only.add_argument("--dt-ratios", type=positive_numbers, default=speed.dt_ratios, metavar="R,R,...",
                            help="dt / t_c settings besides the scene's own (default 0.01,0.03,0.1,0.195)")
    speed_only.add_argument("--forced-dt-ratio", type=float, default=speed.forced_dt_ratio, metavar="R",
                            help="one run forced past the guard at this dt / t_c (default 0.25; 0: none)")
    speed_only.add_argument("--softening", type=positive_numbers, default=speed.softening, metavar="F,F,...",
                            help="spring softening factors (default 10,100,1000)")
    speed_only.add_argument("--snapshot-intervals", type=positive_numbers, default=speed.snapshot_intervals,
                            metavar="D,D,...", help="snapshot intervals besides 1%% (default 0.0025)")
    speed_only.add_argument("--scales", type=positive_numbers, default=speed.scales, metavar="S,S,...",
                            help="scene scales of the count sweep (default 0.3,0.6,1)")
    speed_only.add_argument("--alphas", type=positive_numbers, default=speed.alphas, metavar="A,A,...",
                            help="search angles, degrees (default 15,30,45,60,75)")
    factors_only = parser.add_argument_group("--plan factors")
    factors_only.add_argument("--factors", default="", metavar="F,F,...",
                              help=f"a subset of {','.join(FACTORS[1:])} (default all; the base always runs)")
    factors_only.add_argument("--wb-dt-divisor", type=float, default=FactorOptions.wb_dt_divisor, metavar="D",
                              help="the walton-braun factor runs at the base scene's dt / D (default 3.5; 7 for "
                                   "two-disk rebounds within 1%% at 1 in)")
    factors_only.add_argument("--measure-only", action="store_true",
                              help="measure and publish the runs that have finished, start none")
    spacing_only = parser.add_argument_group("--plan spacing")
    spacing_only.add_argument("--coarse-step", type=float, default=spacing.coarse_step,
                              help=f"snapshot step of both branches (default {spacing.coarse_step})")
    spacing_only.add_argument("--fine", type=fractions, metavar="FROM,TO,STEP",
                              default=(spacing.fine_from, spacing.fine_to, spacing.fine_step),
                              help="the fine branch's added snapshots (default 0.04,0.06,0.001)")
    spacing_only.add_argument("--spacings", type=fractions, default=spacing.spacings, metavar="H,H,...",
                              help="spacings to sub-sample (default 0.001,0.002,0.005,0.01,0.02)")
    spacing_only.add_argument("--min-overlap", type=float, default=spacing.min_overlap,
                              help=f"tracking threshold (default {spacing.min_overlap})")


def run(args: argparse.Namespace) -> int:
    from forcechains.study.runner import recorded, run_all
    from forcechains.study.scenes import read_scene_data

    work, out, workers, final_depth = PLANS[args.plan]
    work, out = args.work or Path(work), args.out or Path(out)
    call = None
    if args.scheduler is not None and not args.measure_only:
        from forcechains import cluster

        client = cluster.connect(args.scheduler)
        call, workers = cluster.task_runner(client), cluster.slots(client)
    workers = workers if args.workers is None else args.workers
    final_depth = final_depth if args.final_depth is None else args.final_depth
    if workers < 1 or args.seeds < 1:
        raise InputError("--workers and --seeds must be >= 1")
    if final_depth is not None and not 0 < final_depth < 1:
        raise InputError(f"--final-depth must be within (0, 1), got {final_depth}")
    if args.measure_only and args.plan != "factors":
        raise InputError("--measure-only goes with --plan factors")
    data = read_scene_data(args.scene)
    if args.plan == "speed":
        from forcechains.study.speed import measure, plan, tables
    elif args.plan == "factors":
        from forcechains.study.factors import measure, plan, tables
    else:
        from forcechains.study.spacing import measure, plan, tables
    study = plan.plan(data, _options(args, final_depth))
    started = time.monotonic()
    outcomes = recorded(study.runs(), work) if args.measure_only else run_all(study.runs(), work, workers, call=call)
    for folder, outcome in outcomes.items():
        if outcome.status != "done":
            print(f"study: {folder}: {outcome.status}: {outcome.message}", file=sys.stderr)
    results = measure.measure(study, work, outcomes)
    command = "forcechains study " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["study"] else "forcechains study"
    files = tables.publish(out, results, args.scene, command, time.monotonic() - started, workers)
    print(f"study: wrote {', '.join(map(str, files))}")
    return 0


def _options(args: argparse.Namespace, final_depth: float | None) -> SpeedOptions | FactorOptions | SpacingOptions:
    """The options of the chosen plan, from the command line (``final_depth``: the plan's, or the one given)."""
    if args.plan == "speed":
        sweeps = tuple(s.strip() for s in args.sweeps.split(",") if s.strip())
        return SpeedOptions(
            final_depth=final_depth, dt_ratios=args.dt_ratios, forced_dt_ratio=args.forced_dt_ratio or None,
            softening=args.softening, snapshot_intervals=args.snapshot_intervals, scales=args.scales,
            seeds=args.seeds, alphas=args.alphas, sweeps=sweeps,
        )
    if args.plan == "factors":
        return FactorOptions(seeds=args.seeds, factors=tuple(f.strip() for f in args.factors.split(",") if f.strip()),
                             wb_dt_divisor=args.wb_dt_divisor)
    if len(args.fine) != 3:
        raise InputError("--fine takes FROM,TO,STEP")
    return SpacingOptions(seeds=args.seeds, final_depth=final_depth, coarse_step=args.coarse_step,
                          fine_from=args.fine[0], fine_to=args.fine[1], fine_step=args.fine[2],
                          spacings=args.spacings, min_overlap=args.min_overlap)
