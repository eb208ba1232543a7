"""Write a run's bed at one depth in a neutral form, for another DEM code to start from.

particles.csv (id, x, y, radius, mass, inertia, vx, vy, omegaz), contacts.csv (the CSV interchange, plus
overlap), bed.json (units, conventions, walls, the punch, the contact law). A scene starts from such a
folder with [fill] state = "DIR" (LAMMPS): the bed continues from the indent, the punch where it was.

    forcechains export RUN --depth 0.05 --out bed-5
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "export"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains export``."""
    parser.add_argument("run_folder", type=Path, metavar="RUN", help="run folder of forcechains simulate")
    parser.add_argument("--depth", type=float, default=0.0, help="snapshot depth, a fraction of the bed height (default 0)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write")


def run(args: argparse.Namespace) -> int:
    from forcechains.export import export_state

    path = export_state(args.run_folder, args.depth, args.out)
    print(f"{args.run_folder} at depth {args.depth:g}: {args.out}/particles.csv, contacts.csv, {path.name}")
    return 0
