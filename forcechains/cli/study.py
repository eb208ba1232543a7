"""Measure speed against accuracy on a scene, or which modelling choices move Section VI's numbers.

--plan speed (default): sweep time step, spring softening, physics ingredients, snapshot frequency,
scene scale and search angle on a shortened copy of SCENE; write study.csv, study.md and pareto.png.
--plan factors: change one modelling choice at a time (contact law, thickness, rotational stiffness,
rolling, friction, the pour, the settle damping), 3 seeds each; write runs.csv, factors.csv,
factors.md and shifts.png (forcechains.study.factors).

    forcechains study inputs/punch-default.toml --work runs/study --out docs/study
    forcechains study inputs/punch-tiny.toml --sweeps dt,alpha --dt-ratios 0.05 --out /tmp/s
    forcechains study inputs/punch-default.toml --plan factors --work runs/factors --out docs/paper-factors

Runs the sweeps of `forcechains.study.plan` (`forcechains.study.runner`: one
core per run, ``--workers`` at a time, resumable), measures every setting
against its sweep's reference (`forcechains.study.measure`) and writes
``study.csv``, ``study.md`` and ``pareto.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import sys
import time
import tomllib
from pathlib import Path

from forcechains.cli.arguments import positive_numbers
from forcechains.study.factors import FACTORS
from forcechains.study.plan import SWEEPS, PlanOptions

NAME = "study"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains study``."""
    defaults = PlanOptions()
    parser.add_argument("scene", type=Path, metavar="SCENE", help="base scene file (TOML, with a [punch])")
    parser.add_argument("--plan", choices=("speed", "factors"), default="speed",
                        help="speed against accuracy (default) or the factor study")
    parser.add_argument("--work", type=Path, default=None,
                        help="run folders (default runs/study, runs/factors with --plan factors)")
    parser.add_argument("--out", type=Path, default=None,
                        help="tables and plot (default docs/study, docs/paper-factors with --plan factors)")
    parser.add_argument("--workers", type=int, default=2, help="runs at a time, one core each (default 2)")
    parser.add_argument("--sweeps", default=",".join(SWEEPS), help=f"comma-separated subset of {','.join(SWEEPS)}")
    parser.add_argument("--final-depth", type=float, default=defaults.final_depth,
                        help=f"indent to this fraction of the bed height (default {defaults.final_depth})")
    parser.add_argument("--dt-ratios", type=positive_numbers, default=defaults.dt_ratios, metavar="R,R,...",
                        help="dt / t_c settings besides the scene's own (default 0.01,0.03,0.1,0.195)")
    parser.add_argument("--forced-dt-ratio", type=float, default=defaults.forced_dt_ratio, metavar="R",
                        help="one run forced past the guard at this dt / t_c (default 0.25; 0: none)")
    parser.add_argument("--softening", type=positive_numbers, default=defaults.softening, metavar="F,F,...",
                        help="spring softening factors (default 10,100,1000)")
    parser.add_argument("--snapshot-intervals", type=positive_numbers, default=defaults.snapshot_intervals,
                        metavar="D,D,...", help="snapshot intervals besides 1%% (default 0.0025)")
    parser.add_argument("--scales", type=positive_numbers, default=defaults.scales, metavar="S,S,...",
                        help="scene scales of the count sweep (default 0.3,0.6,1)")
    parser.add_argument("--seeds", type=int, default=defaults.seeds,
                        help="seeds per scale, or per factor with --plan factors (default 3)")
    parser.add_argument("--factors", default="", metavar="F,F,...",
                        help=f"--plan factors: a subset of {','.join(FACTORS[1:])} (default all; the base always runs)")
    parser.add_argument("--measure-only", action="store_true",
                        help="--plan factors: measure and publish the runs that have finished, start none")
    parser.add_argument("--alphas", type=positive_numbers, default=defaults.alphas, metavar="A,A,...",
                        help="search angles, degrees (default 15,30,45,60,75)")


def run(args: argparse.Namespace) -> int:
    from analysis.errors import InputError
    from forcechains.study.measure import measure
    from forcechains.study.plan import plan
    from forcechains.study.runner import run_all
    from forcechains.study.tables import publish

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
    if args.plan == "factors":
        return _factors(args, data)
    args.work, args.out = args.work or Path("runs/study"), args.out or Path("docs/study")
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
    command = "forcechains study " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["study"] else "forcechains study"
    files = publish(args.out, rows, args.scene, command, elapsed, args.workers)
    for folder, outcome in outcomes.items():
        if outcome.status != "done":
            print(f"study: {folder}: {outcome.status}: {outcome.message}", file=sys.stderr)
    print(f"study: {len(rows)} rows in {', '.join(map(str, files))}")
    return 0


def _factors(args: argparse.Namespace, data: dict) -> int:
    from forcechains.study.factor_study import run_factor_study
    from forcechains.study.factors import FactorOptions

    options = FactorOptions(seeds=args.seeds, factors=tuple(f.strip() for f in args.factors.split(",") if f.strip()))
    work, out = args.work or Path("runs/factors"), args.out or Path("docs/paper-factors")
    files, outcomes = run_factor_study(data, args.scene, work, out, args.workers, options,
                                       simulate=not args.measure_only)
    for folder, outcome in outcomes.items():
        if outcome.status != "done":
            print(f"study: {folder}: {outcome.status}: {outcome.message}", file=sys.stderr)
    print(f"study: factors in {', '.join(map(str, files))}")
    return 0
