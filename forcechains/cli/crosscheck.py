"""`forcechains crosscheck SCENE`: one engine-matched scene in LAMMPS and LIGGGHTS, seeds compared (`forcechains.crosscheck`)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "crosscheck",
        help="the same scene in LAMMPS and LIGGGHTS: do the statistics agree?",
        description="Simulate and analyse SCENE ([contact] model = \"matched\") in both engines for each seed, "
        "compare them depth by depth and write OUT/crosscheck.md and OUT/crosscheck.json.",
    )
    parser.add_argument("scene", type=Path, help='scene file with [contact] model = "matched"')
    parser.add_argument("--out", type=Path, default=Path("runs/crosscheck"), help="folder of the runs and the summary")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="fill-grid seeds (default 1 2 3)")
    parser.add_argument("--ranks", type=int, default=1, help="MPI ranks of the LIGGGHTS runs")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from forcechains.crosscheck import crosscheck

    crosscheck(args.scene, args.out, args.seeds, args.ranks)
    print((args.out / "crosscheck.md").read_text(), end="")
    return 0
