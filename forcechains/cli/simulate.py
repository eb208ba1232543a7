"""Run a punch scene in LAMMPS, LIGGGHTS or YADE.

Fill, settle, level, settle and indent the 2D flat punch of a scene file, writing contact snapshots
at each depth into a run folder. --engine chooses the DEM code: lammps (the default: LAMMPS' GRANULAR
package in this process, on the MPI ranks it is started on, mpiexec -n K), liggghts (a subprocess on
--ranks K; [contact] model = "matched" or "walton-braun") or yade (a subprocess on one thread;
[contact] model = "viscoelastic").

    forcechains simulate inputs/punch-tiny.toml --out runs/tiny
    forcechains simulate --resume runs/tiny
    forcechains simulate --dry-run inputs/punch-paper.toml
    mpiexec -n 2 forcechains simulate inputs/punch-default.toml --out runs/default
    forcechains simulate inputs/punch-default.toml --out runs/seeds --seeds 3   # runs/seeds/seed-1, -2, -3
    forcechains simulate --engine liggghts --ranks 2 SCENE.toml --out runs/lig   # [contact] model = "matched"
    forcechains simulate --engine liggghts inputs/punch-paper-wb.toml           # model = "walton-braun": one rank
    forcechains simulate --engine yade inputs/punch-tiny-three.toml --out runs/yade  # model = "viscoelastic"
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis.errors import InputError
from analysis.runs.folder import SCENE_FILE, SNAPSHOT_DIR, STATE_FILE
from workflow.engines import ENGINES

NAME = "simulate"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains simulate``."""
    parser.add_argument("scene", nargs="?", type=Path, metavar="SCENE", help="scene file (TOML)")
    parser.add_argument("--out", type=Path, metavar="RUN", help="run folder (default runs/<scene name>)")
    parser.add_argument("--resume", type=Path, metavar="RUN", help="continue the run in this folder")
    parser.add_argument("--dry-run", action="store_true", help="print the engine's input (LAMMPS, LIGGGHTS or YADE script) and the time-step check; run nothing")
    parser.add_argument(
        "--seeds",
        type=int,
        default=1,
        metavar="K",
        help="run K packings of the scene (fill seeds seed, seed+1, ...) into RUN/seed-N/, for "
        "`forcechains report RUN/seed-*` (mean +- standard deviation); --resume RUN resumes them all",
    )
    parser.add_argument(
        "--max-dt-ratio",
        type=float,
        metavar="R",
        help="accept dt/t_c up to R (default: the scene's [numerics] max_dt_ratio, 0.2)",
    )
    parser.add_argument(
        "--engine",
        choices=tuple(ENGINES),
        default="lammps",
        help="the DEM code: lammps (default; in this process, on its MPI ranks), liggghts (a subprocess; "
        'needs [contact] model = "matched" or "walton-braun", the latter LIGGGHTS only) or yade (a subprocess, '
        'one thread; needs [contact] model = "viscoelastic"); --resume takes it from the run folder',
    )
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", default=None,
        help="with --seeds (or --resume of seed folders): run each seed as a task of the running dask.distributed "
        "scheduler at ADDRESS (tcp://host:port; forcechains.cluster), its output in RUN/seed-N.log; RUN on a file "
        "system the workers share; with --ranks K each task runs LAMMPS under mpiexec -n K",
    )
    parser.add_argument(
        "--no-snapshots",
        action="store_true",
        help="LAMMPS only: write no snapshots (the trajectory is the same; to time what snapshots cost)",
    )
    parser.add_argument(
        "--ranks", type=int, default=1, metavar="K", help='LIGGGHTS only: run it on K MPI ranks (default 1; 1 for model = "walton-braun"; LAMMPS takes '
        "the ranks of mpiexec -n K, YADE one thread)"
    )


def run(args: argparse.Namespace) -> int:
    from workflow.scene_file import read_scene, seed_variant

    if args.seeds < 1:
        raise InputError(f"--seeds must be >= 1, got {args.seeds}")
    if args.resume is not None:
        if args.scene is not None or args.out is not None:
            raise InputError("--resume RUN takes its scene from RUN; give no SCENE or --out")
        folders = sorted(args.resume.glob("seed-*/")) or [args.resume]
        if args.scheduler is not None:
            return _on_cluster(args, [(folder, None) for folder in folders])
        return max(_simulate(read_scene(folder / SCENE_FILE), folder, True, args) for folder in folders)
    if args.scene is None:
        raise InputError("give a SCENE file, or --resume RUN")
    scene = read_scene(args.scene)
    folder = args.out or Path("runs") / scene.name
    if args.seeds == 1 or args.dry_run:
        return _simulate(scene, folder, False, args)
    if scene.fill.positions is not None:
        raise InputError(f"{args.scene}: --seeds varies the grid fill; [fill] positions gives one packing")
    if args.scheduler is not None:
        for seed in range(scene.seed, scene.seed + args.seeds):
            if (folder / f"seed-{seed}" / STATE_FILE).exists():
                raise InputError(f"{folder / f'seed-{seed}'} already holds a run: resume it with --resume {folder}")
        runs = [(folder / f"seed-{seed}", seed_variant(args.scene, seed, folder / f"seed-{seed}.toml"))
                for seed in range(scene.seed, scene.seed + args.seeds)]
        return _on_cluster(args, runs)
    status = 0
    for seed in range(scene.seed, scene.seed + args.seeds):
        variant = seed_variant(args.scene, seed, folder / f"seed-{seed}.toml")
        status = max(status, _simulate(read_scene(variant), folder / f"seed-{seed}", False, args))
    return status


def _on_cluster(args: argparse.Namespace, runs: list[tuple[Path, Path | None]]) -> int:
    """Each (folder, scene) of `runs` as a task of the cluster at ``--scheduler``; 0 if all finished, else 1."""
    from forcechains import cluster
    from forcechains.pipeline import simulate_options

    extra = simulate_options(args.max_dt_ratio, not args.no_snapshots)
    outcomes = cluster.simulate_all(cluster.connect(args.scheduler), runs, args.engine, args.ranks, extra)
    for folder, outcome in outcomes.items():
        print(f"{folder}: {outcome.status}" + (f": {outcome.message}" if outcome.message else ""))
    return 0 if all(outcome.status == "done" for outcome in outcomes.values()) else 1


def _simulate(scene, folder: Path, resume: bool, args: argparse.Namespace) -> int:
    """Run (or resume, or with --dry-run print) one scene in one folder with the chosen engine."""
    from workflow.engine import Options, SimulationError
    from workflow.engines import engine_named, engine_of_run

    engine = engine_of_run(folder, args.engine) if resume else engine_named(args.engine)
    if engine.name != "lammps" and args.no_snapshots:
        raise InputError("--no-snapshots is for the LAMMPS engine only")
    report = engine.check(scene, args.max_dt_ratio)
    if args.dry_run:
        print(engine.input_script(scene), end="")
        print("# " + "\n# ".join(report.lines()))
        return 0
    if not resume and (folder / STATE_FILE).exists():
        raise InputError(f"{folder} already holds a run: resume it with --resume {folder}, or choose another --out")
    rank = engine.rank()
    if rank == 0:
        print("\n".join(report.lines()), file=sys.stderr)
    options = Options(max_dt_ratio=args.max_dt_ratio, snapshots=not args.no_snapshots, ranks=args.ranks)
    try:
        state = engine.simulate(scene, folder, resume=resume, options=options)
    except SimulationError as error:
        print(f"forcechains simulate: error: {error}", file=sys.stderr)
        return 1
    if rank == 0:
        print(f"{folder}: simulated, {state.particles} disks after levelling; snapshots in "
              f"{folder / SNAPSHOT_DIR} (next: forcechains analyze {folder})", file=sys.stderr)
    return 0
