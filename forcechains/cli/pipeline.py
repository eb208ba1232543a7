"""Simulate (or resume), analyse, track and report a scene.

Simulate SCENE into RUN (resuming RUN if it holds a run), analyse every snapshot (RUN/analysis/),
track the chains from depth to depth (RUN/tracks/) and write the report (RUN/report/).

    forcechains run inputs/punch-default.toml --out runs/punch-default --ranks 2     # what `make run` does
    forcechains run inputs/punch-default-matched.toml --engine liggghts --out runs/lig

A run folder that holds a run is resumed where it stopped (or only
re-analysed, if it is done); see `forcechains.pipeline`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from workflow.engines import ENGINES

NAME = "run"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains run``."""
    parser.add_argument("scene", type=Path, metavar="SCENE", help="scene file (TOML)")
    parser.add_argument("--out", type=Path, metavar="RUN", help="run folder (default runs/<scene file name>)")
    parser.add_argument("--engine", choices=tuple(ENGINES), default="lammps", help="engine of a new run (default lammps)")
    parser.add_argument("--ranks", type=int, default=1, metavar="K", help="MPI ranks of the simulation (default 1)")
    parser.add_argument("--no-track", dest="track", action="store_false", help="do not track the chains")
    parser.add_argument("--no-report", dest="report", action="store_false", help="do not write the report")


def run(args: argparse.Namespace) -> int:
    from analysis.errors import InputError
    from forcechains.pipeline import DONE, run_pipeline

    if args.ranks < 1:
        raise InputError(f"--ranks must be >= 1, got {args.ranks}")
    if not args.scene.is_file():
        raise InputError(f"{args.scene}: no such scene file")
    folder = args.out or Path("runs") / args.scene.stem
    outcome = run_pipeline(folder, args.scene, engine=args.engine, ranks=args.ranks, track=args.track,
                           report=args.report)
    return 0 if outcome.status == DONE else (2 if outcome.status == "refused" else 1)
