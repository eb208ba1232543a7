"""`forcechains simulate`: run a punch scene in LAMMPS and write a run folder.

    forcechains simulate inputs/punch-tiny.toml --out runs/tiny
    forcechains simulate --resume runs/tiny
    forcechains simulate --dry-run inputs/punch-paper.toml
    mpiexec -n 2 forcechains simulate inputs/punch-default.toml --out runs/default
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis.errors import InputError

from .lammps_input import input_script
from .runstate import SCENE_FILE, STATE_FILE
from .scene import read_scene
from .stability import check_stability


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="run a punch scene in LAMMPS",
        description="Fill, settle, level, settle and indent the 2D flat punch of a scene file with "
        "LAMMPS (GRANULAR), writing contact snapshots at each depth into a run folder. Runs on "
        "the MPI ranks it is started on (mpiexec -n K).",
    )
    parser.add_argument("scene", nargs="?", type=Path, metavar="SCENE", help="scene file (TOML)")
    parser.add_argument("--out", type=Path, metavar="RUN", help="run folder (default runs/<scene name>)")
    parser.add_argument("--resume", type=Path, metavar="RUN", help="continue the run in this folder")
    parser.add_argument("--dry-run", action="store_true", help="print the LAMMPS input and the time-step check")
    parser.add_argument(
        "--max-dt-ratio",
        type=float,
        metavar="R",
        help="accept dt/t_c up to R (default: the scene's [numerics] max_dt_ratio, 0.2)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.resume is not None:
        if args.scene is not None or args.out is not None:
            raise InputError("--resume RUN takes its scene from RUN; give no SCENE or --out")
        scene = read_scene(args.resume / SCENE_FILE)
        folder, resume = args.resume, True
    elif args.scene is None:
        raise InputError("give a SCENE file, or --resume RUN")
    else:
        scene = read_scene(args.scene)
        folder, resume = args.out or Path("runs") / scene.name, False
    report = check_stability(scene, args.max_dt_ratio)
    if args.dry_run:
        print(input_script(scene), end="")
        print("# " + "\n# ".join(report.lines()))
        return 0
    if not resume and (folder / STATE_FILE).exists():
        raise InputError(f"{folder} already holds a run: resume it with --resume {folder}, or choose another --out")

    from .lammps_run import Options, SimulationError, simulate
    from .mpi import world

    rank = world().Get_rank()
    if rank == 0:
        print("\n".join(report.lines()), file=sys.stderr)
    try:
        state = simulate(scene, folder, resume=resume, options=Options(max_dt_ratio=args.max_dt_ratio))
    except SimulationError as error:
        print(f"forcechains simulate: error: {error}", file=sys.stderr)
        return 1
    if rank == 0:
        print(f"{folder}: {state.particles} disks, phase {state.phase}", file=sys.stderr)
    return 0
