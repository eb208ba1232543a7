"""The same scene in LAMMPS and LIGGGHTS: do the statistics agree?.

Simulate and analyse SCENE ([contact] model = "matched") in both engines for each seed, compare them
depth by depth and write OUT/crosscheck.md and OUT/crosscheck.json.
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "crosscheck"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains crosscheck``."""
    parser.add_argument("scene", type=Path, help='scene file with [contact] model = "matched"')
    parser.add_argument("--out", type=Path, default=Path("runs/crosscheck"), help="folder of the runs and the summary")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="fill-grid seeds (default 1 2 3)")
    parser.add_argument("--ranks", type=int, default=1, help="MPI ranks of the LIGGGHTS runs")


def run(args: argparse.Namespace) -> int:
    from forcechains.crosscheck import crosscheck

    crosscheck(args.scene, args.out, args.seeds, args.ranks)
    print((args.out / "crosscheck.md").read_text(), end="")
    return 0
